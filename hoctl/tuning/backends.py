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

from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.tuning.problem import Evaluation, TuningProblem

__all__ = [
    "BACKENDS",
    "Backend",
    "BatchedBackend",
    "ProcessBackend",
    "RayBackend",
    "SerialBackend",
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
    global _WORKER_PROBLEM
    # idle OpenMP threads must not spin on a core another worker needs
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    _WORKER_PROBLEM = problem


def _worker_scores(X: np.ndarray):
    return _WORKER_PROBLEM.raw_scores(X)


class ProcessBackend(Backend):
    """A local process pool (spawned workers); each iteration's particles split into sub-batches.

    Args:
        workers: Number of processes (default: the machine's cores).
    """

    name = "process"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = int(workers) if workers else (os.cpu_count() or 1)
        if self.workers < 1:
            raise InvalidParameterError(f"workers must be >= 1, got {workers}.")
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
        pool = self._get_pool(problem)
        parts = list(pool.map(_worker_scores, _chunks(X, self.workers)))
        return _combine(problem, parts)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


# ---------------------------------------------------------------- ray
def _ray_scores(problem: TuningProblem, X: np.ndarray):
    return problem.raw_scores(X)


class RayBackend(Backend):
    """Ray tasks, each simulating a sub-batch.

    Args:
        address: Ray cluster to join (``"auto"``, ``"ray://host:10001"``, ...); default: the
            ``RAY_ADDRESS`` environment variable if set, else a new local instance.
        tasks: Sub-batches per iteration (default: the cluster's CPUs).
    """

    name = "ray"

    def __init__(self, address: str | None = None, tasks: int | None = None) -> None:
        try:
            import ray
        except ImportError as exc:
            raise HoctlError(
                "the 'ray' backend needs Ray: pip install hoctl[ray] "
                "(or pip install 'ray[default]')."
            ) from exc
        self._ray = ray
        self.address = address
        self.tasks = tasks
        self._remote = None
        self._problem_ref = None
        self._problem_id = None

    def _ensure(self, problem):
        ray = self._ray
        if not ray.is_initialized():
            address = self.address or os.environ.get("RAY_ADDRESS") or None
            try:
                ray.init(
                    address=address,
                    ignore_reinit_error=True,
                    include_dashboard=False,
                    log_to_driver=False,
                    configure_logging=False,
                )
            except Exception as exc:  # ray raises ConnectionError, RuntimeError, ...
                raise HoctlError(f"cannot start or join Ray (address={address!r}): {exc}") from exc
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
        k = self.tasks or max(1, int(ray.cluster_resources().get("CPU", 1)))
        futures = [self._remote.remote(self._problem_ref, c) for c in _chunks(X, k)]
        return _combine(problem, ray.get(futures))


#: Backend classes by name.
BACKENDS: dict[str, type[Backend]] = {
    "serial": SerialBackend,
    "batched": BatchedBackend,
    "process": ProcessBackend,
    "ray": RayBackend,
}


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
