"""Evaluation backends: how the particles of one iteration are simulated.

The process pool and Ray are hoctl's one backend system, :mod:`hoctl.backends` (robustness
studies use it too). All four give the same fitness for the same particles (every closed loop
is independent):

- ``serial``: one simulation after another (the reference);
- ``batched`` (default): all particles in one batched simulation (Pinocchio's parallel ABA/RNEA);
- ``process``: a local process pool, each worker simulating a sub-batch;
- ``ray``: Ray tasks, each a sub-batch, on a local Ray instance or an existing cluster
  (``address=...``); needs ``pip install hoctl[ray]``.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.tuning.problem import Evaluation, TuningProblem

__all__ = [
    "BACKENDS",
    "Backend",
    "BatchedBackend",
    "ProcessBackend",
    "RayBackend",
    "SerialBackend",
    "auto_backend",
    "make_backend",
]


class Backend(ABC):
    """Scores particles of a :class:`~hoctl.tuning.TuningProblem`."""

    name: ClassVar[str] = "backend"

    @abstractmethod
    def evaluate(self, problem: TuningProblem, X: np.ndarray) -> Evaluation:
        """Fitness of particles ``X`` ``(P, dim)``."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release workers (no-op for in-process backends)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SerialBackend(Backend):
    """One simulation per particle, one after another (each a batch of one).

    The batched kernels are used even for one particle: the chattering term of the fitness (the
    total variation of a sliding-mode torque) amplifies last-bit differences between the plain
    and the parallel Pinocchio calls to ~1e-3 of the fitness, so every backend computes each
    closed loop with the same kernels and all give bit-identical fitness.
    """

    name = "serial"

    def evaluate(self, problem, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        problem.baseline  # noqa: B018
        parts = [problem.raw_scores(x[None, :]) for x in X]
        return _combine(problem, parts)


class BatchedBackend(Backend):
    """All particles of an iteration in one batched simulation."""

    name = "batched"

    def evaluate(self, problem, X):
        return problem.evaluate(X)


def _chunks(X: np.ndarray, k: int) -> list[np.ndarray]:
    k = max(1, min(k, X.shape[0]))
    return [c for c in np.array_split(X, k) if c.shape[0]]


def _combine(problem: TuningProblem, parts) -> Evaluation:
    itae, tv, div, sat = (np.concatenate([p[k] for p in parts]) for k in range(4))
    return Evaluation(problem.fitness_from_scores(itae, tv, div, sat), div, itae, tv, sat)


# ---------------------------------------------------------------- process pool and Ray
def _scores(problem: TuningProblem, X: np.ndarray):
    """One sub-batch's raw scores (a job of :mod:`hoctl.backends`)."""
    return problem.raw_scores(X)


class ProcessBackend(Backend):
    """A local process pool (spawned workers, :class:`hoctl.backends.ProcessExecutor`); each
    iteration's particles split into sub-batches.

    A pool that breaks (a worker killed by the OS, out of memory, ...) is restarted and the
    iteration evaluated again (every evaluation is a pure function of the particles, so the
    result is unchanged); if the new pool breaks too, :meth:`evaluate` raises
    :class:`~hoctl.errors.BackendError` (the command line exits 1).

    Args:
        workers: Number of processes, 1 to 1024 (default, ``None``: the machine's cores).
    """

    name = "process"

    def __init__(self, workers: int | None = None) -> None:
        from hoctl.backends import ProcessExecutor

        self.executor = ProcessExecutor(workers, hint="try fewer --workers or --backend batched")
        self.workers = self.executor.workers
        self._worker_problem = (None, None)

    @property
    def _pool(self):
        """The live worker pool (``None`` before the first iteration)."""
        return self.executor.pool

    def _shared(self, problem):
        """The problem as the workers get it (one OpenMP thread), made once per problem."""
        pid, shared = self._worker_problem
        if pid != id(problem):
            shared = problem.single_threaded()
            self._worker_problem = (id(problem), shared)
        return shared

    def evaluate(self, problem, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        problem.baseline  # noqa: B018
        parts = self.executor.map(
            _scores, _chunks(X, self.workers), self._shared(problem), key=id(problem)
        )
        return _combine(problem, parts)

    def close(self) -> None:
        self.executor.close()


class RayBackend(Backend):
    """Ray tasks (:class:`hoctl.backends.RayExecutor`), each simulating a sub-batch.

    Without an address, a local Ray instance is started that listens on the loopback interface
    only (node IP 127.0.0.1, no dashboard): nothing on the network can reach it. With an
    address, the cluster is joined as given (its security is the cluster's: see the tuning
    guide); an address that does not answer within
    :data:`hoctl.backends.RAY_CONNECT_TIMEOUT_S` is an error.

    Args:
        address: Ray cluster to join (``"auto"``, ``"host:port"``, ``"ray://host:10001"``);
            default: the ``RAY_ADDRESS`` environment variable if set, else a new local instance.
        tasks: Sub-batches per iteration (default: the cluster's CPUs).
        connect_timeout: Seconds to wait for ``address`` to answer.
    """

    name = "ray"

    def __init__(
        self,
        address: str | None = None,
        tasks: int | None = None,
        connect_timeout: float | None = None,
    ) -> None:
        from hoctl.backends import RAY_CONNECT_TIMEOUT_S, RayExecutor

        if tasks is not None and (isinstance(tasks, bool) or not isinstance(tasks, int)):
            raise InvalidParameterError(f"tasks must be a whole number, got {tasks!r}.")
        if tasks is not None and tasks < 1:
            raise InvalidParameterError(f"tasks must be >= 1, got {tasks}.")
        timeout = RAY_CONNECT_TIMEOUT_S if connect_timeout is None else connect_timeout
        self.executor = RayExecutor(address, timeout)
        self.address = self.executor.address
        self.tasks = tasks
        self._worker_problem = (None, None)

    def connect(self) -> None:
        """Start the local instance or join ``address`` now (otherwise: at the first
        :meth:`evaluate`). Nothing happens if Ray is already initialised in this process.

        Raises:
            HoctlError: Ray cannot start, or ``address`` does not answer.
        """
        self.executor.connect()

    _shared = ProcessBackend._shared

    def evaluate(self, problem, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        problem.baseline  # noqa: B018
        k = self.tasks or self.executor.cpus()
        parts = self.executor.map(_scores, _chunks(X, k), self._shared(problem), key=id(problem))
        return _combine(problem, parts)

    def close(self) -> None:
        """Shut down the Ray instance this backend started (a joined cluster keeps running)."""
        self.executor.close()


#: Backend classes by name.
BACKENDS: dict[str, type[Backend]] = {
    "serial": SerialBackend,
    "batched": BatchedBackend,
    "process": ProcessBackend,
    "ray": RayBackend,
}


#: Robot-steps per iteration from which ``auto`` uses the process backend: below it (≈ 0.3 s an
#: iteration batched) the workers' start (≈ 2 s) is not repaid.
AUTO_PROCESS_STEPS = 100_000


def available_cpus() -> int:
    """The CPUs this process may run on (its affinity mask, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        return os.cpu_count() or 1


def auto_backend(problem, n_particles: int) -> tuple[str, dict]:
    """The backend ``hoctl tune --backend auto`` (its default) uses, with its options.

    ``process`` with one worker per available CPU (at most one per particle) when at least two
    CPUs are available and an iteration is at least :data:`AUTO_PROCESS_STEPS` robot-steps
    (particles × steps of the horizon), else ``batched``. Every backend gives the same fitness
    values, so the choice changes the run's speed only. (The command-line default only: spawned
    workers re-import the main script, which a script calling :func:`~hoctl.tuning.tune` must
    guard with ``if __name__ == "__main__":``.)
    """
    steps = round(problem.scenario.T / problem.scenario.dt) + 1
    cpus = available_cpus()
    if cpus >= 2 and n_particles * steps >= AUTO_PROCESS_STEPS:
        return "process", {"workers": min(cpus, n_particles)}
    return "batched", {}


def make_backend(name: str, **options) -> Backend:
    """Build the backend ``name`` (``serial``, ``batched``, ``process``, ``ray``).

    Raises:
        InvalidParameterError: Unknown name (the message lists the backends).
        HoctlError: ``ray`` without Ray installed (says how to install it).
    """
    cls = BACKENDS.get(name)
    if cls is None:
        raise InvalidParameterError(
            f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)}."
        )
    return cls(**options)
