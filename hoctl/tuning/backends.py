"""Evaluation backends: how the particles of one iteration are simulated.

All four give the same fitness for the same particles (every closed loop is independent):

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

from hoctl.errors import BackendError, HoctlError, InvalidParameterError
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


# ---------------------------------------------------------------- process pool
_WORKER_PROBLEM: TuningProblem | None = None


def _worker_init(problem: TuningProblem) -> None:
    import signal

    global _WORKER_PROBLEM
    # Ctrl-C reaches the whole process group: the parent stops the run (and saves the
    # checkpoint); a worker must not die of it first and break the pool
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # idle OpenMP threads must not spin on a core another worker needs
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    _WORKER_PROBLEM = problem


def _worker_scores(X: np.ndarray):
    return _WORKER_PROBLEM.raw_scores(X)


class ProcessBackend(Backend):
    """A local process pool (spawned workers); each iteration's particles split into sub-batches.

    A pool that breaks (a worker killed by the OS, out of memory, ...) is restarted and the
    iteration evaluated again (every evaluation is a pure function of the particles, so the
    result is unchanged); if the new pool breaks too, :meth:`evaluate` raises
    :class:`~hoctl.errors.BackendError` (the command line exits 1).

    Args:
        workers: Number of processes, 1 to 1024 (default, ``None``: the machine's cores).
    """

    name = "process"

    def __init__(self, workers: int | None = None) -> None:
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)):
            raise InvalidParameterError(f"workers must be a whole number, got {workers!r}.")
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        if not 1 <= self.workers <= 1024:
            raise InvalidParameterError(
                f"workers must be between 1 and 1024, got {workers} (omit it for one per core)."
            )
        self._pool = None
        self._problem_id = None

    def _get_pool(self, problem):
        if self._pool is None or self._problem_id != id(problem):
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.close()
            # spawn, not fork: the parent's OpenMP threads (Pinocchio) must not be forked
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=mp.get_context("spawn"),
                initializer=_worker_init,
                initargs=(problem.single_threaded(),),
            )
            self._problem_id = id(problem)
        return self._pool

    def evaluate(self, problem, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        problem.baseline  # noqa: B018
        from concurrent.futures.process import BrokenProcessPool

        for attempt in (1, 2):
            pool = self._get_pool(problem)
            try:
                parts = list(pool.map(_worker_scores, _chunks(X, self.workers)))
                return _combine(problem, parts)
            except BrokenProcessPool as exc:
                pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
                if attempt == 2:
                    raise BackendError(
                        "the process pool broke twice in one iteration (a worker was killed: "
                        "out of memory, or by a signal; or, from a script, the script's code "
                        'is not under `if __name__ == "__main__":`, which spawned workers '
                        f"need): {exc}; try fewer --workers or --backend batched."
                    ) from exc
        raise AssertionError("unreachable")  # pragma: no cover

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


# ---------------------------------------------------------------- ray
def _ray_scores(problem: TuningProblem, X: np.ndarray):
    return problem.raw_scores(X)


#: Seconds to wait for a given Ray address to answer before giving up.
RAY_CONNECT_TIMEOUT_S = 10.0

#: Ray's own switch (documented for laptops) that makes a local instance use the loopback
#: address as its node IP; every server it starts then listens on 127.0.0.1 only.
_RAY_LOCAL_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _check_reachable(address: str, timeout: float) -> None:
    """Refuse quickly a ``host:port`` (or ``ray://host:port``) nobody answers on."""
    import socket

    target = address.removeprefix("ray://").rsplit("/", 1)[0]
    host, sep, port = target.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise HoctlError(
            f"Ray address {address!r} is not host:port (or ray://host:port, or 'auto'); "
            "give the head node's address, e.g. 10.0.0.5:6379."
        )
    host = host.strip("[]")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise HoctlError(
            f"no Ray cluster answers at {address!r} within {timeout:g} s ({exc.strerror or exc}); "
            "check the address (ray status on the head node prints it), or omit --ray-address "
            "to start a local instance."
        ) from exc


class RayBackend(Backend):
    """Ray tasks, each simulating a sub-batch.

    Without an address, a local Ray instance is started that listens on the loopback interface
    only (node IP 127.0.0.1, no dashboard): nothing on the network can reach it. With an
    address, the cluster is joined as given (its security is the cluster's: see the tuning
    guide); an address that does not answer within :data:`RAY_CONNECT_TIMEOUT_S` is an error.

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
        connect_timeout: float = RAY_CONNECT_TIMEOUT_S,
    ) -> None:
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        if self.address is None:
            # must be set before Ray reads its constants, and is inherited by its processes
            os.environ[_RAY_LOCAL_ONLY] = "0"
        try:
            import ray
        except ImportError as exc:
            raise HoctlError(
                "the 'ray' backend needs Ray: pip install hoctl[ray] "
                "(or pip install 'ray[default]')."
            ) from exc
        if tasks is not None and (isinstance(tasks, bool) or not isinstance(tasks, int)):
            raise InvalidParameterError(f"tasks must be a whole number, got {tasks!r}.")
        if tasks is not None and tasks < 1:
            raise InvalidParameterError(f"tasks must be >= 1, got {tasks}.")
        self._ray = ray
        self.tasks = tasks
        self.connect_timeout = float(connect_timeout)
        self._started = False
        self._remote = None
        self._problem_ref = None
        self._problem_id = None

    def connect(self) -> None:
        """Start the local instance or join ``address`` now (otherwise: at the first
        :meth:`evaluate`). Nothing happens if Ray is already initialised in this process.

        Raises:
            HoctlError: Ray cannot start, or ``address`` does not answer.
        """
        ray = self._ray
        if ray.is_initialized():
            return
        if self.address is None:
            from ray._private import ray_constants

            # Ray read its constants when first imported (maybe before this backend existed)
            ray_constants.ENABLE_RAY_CLUSTER = False
        elif self.address != "auto":
            _check_reachable(self.address, self.connect_timeout)
        try:
            ray.init(
                address=self.address,
                ignore_reinit_error=True,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        except Exception as exc:  # ray raises ConnectionError, RuntimeError, ...
            raise HoctlError(f"cannot start or join Ray (address={self.address!r}): {exc}") from exc
        self._started = True

    def _ensure(self, problem):
        ray = self._ray
        if not ray.is_initialized():
            self.connect()
        if self._remote is None:
            self._remote = ray.remote(_ray_scores)
        if self._problem_id != id(problem):
            self._problem_ref = ray.put(problem.single_threaded())
            self._problem_id = id(problem)

    def evaluate(self, problem, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        problem.baseline  # noqa: B018
        self._ensure(problem)
        ray = self._ray
        try:
            k = self.tasks or max(1, int(ray.cluster_resources().get("CPU", 1)))
            futures = [self._remote.remote(self._problem_ref, c) for c in _chunks(X, k)]
            parts = ray.get(futures)
        except ray.exceptions.RayError as exc:
            raise BackendError(
                f"the Ray cluster failed during an iteration ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else ''})."
            ) from exc
        return _combine(problem, parts)

    def close(self) -> None:
        """Shut down the Ray instance this backend started (a joined cluster keeps running)."""
        if self._started:
            self._ray.shutdown()
            self._started = False
            self._remote = self._problem_ref = self._problem_id = None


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
