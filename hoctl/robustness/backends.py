"""Where a study's runs execute: one process, a local process pool, or Ray.

A study is a list of jobs — one controller on a chunk of the sampled plants — each a pure
function of the scenario, the controller's name and the samples, so every backend gives the
same numbers, bit for bit. Plants with different inertias cannot share one batched Pinocchio
call (a ``ModelPool`` serves copies of one model to its threads), so a study runs its plants one
by one inside each worker, on the compiled loop.

- ``serial``: this process.
- ``process``: a pool of spawned processes (one per CPU by default); a script that uses it must
  keep its code under ``if __name__ == "__main__":``.
- ``ray``: Ray tasks on a local instance started for the study (loopback only) or on a cluster
  (``address``); needs ``pip install hoctl[ray]``.
"""

from __future__ import annotations

import os
from typing import Any

from hoctl.errors import BackendError, InvalidParameterError

__all__ = ["CHUNK", "STUDY_BACKENDS", "run_jobs"]

#: The backends of :func:`hoctl.robustness.study`.
STUDY_BACKENDS = ("serial", "process", "ray")

#: Plants per job (a worker builds the robot and the controller once per job).
CHUNK = 10


def _worker_init() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the study
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def run_jobs(job, args: list[tuple], backend: str, *, workers: int | None = None,
             address: str | None = None, progress=None) -> list:  # fmt: skip
    """``[job(*a) for a in args]`` on ``backend``, in order (``job``: a module-level function,
    its first argument the same object for many jobs, sent to Ray once)."""
    if backend not in STUDY_BACKENDS:
        raise InvalidParameterError(
            f"unknown study backend {backend!r}; choose one of {', '.join(STUDY_BACKENDS)}."
        )
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # fmt: skip
        raise InvalidParameterError(f"workers must be a whole number >= 1, got {workers!r}.")
    if backend == "serial":
        out = []
        for k, a in enumerate(args):
            out.append(job(*a))
            if progress is not None:
                progress(f"{k + 1}/{len(args)} jobs")
        return out
    if backend == "process":
        return _process(job, args, workers or os.cpu_count() or 1)
    return _ray(job, args, address)


def _process(job, args, workers: int) -> list:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    # spawn, not fork: the parent's OpenMP threads (Pinocchio) must not be forked
    with ProcessPoolExecutor(
        max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_worker_init
    ) as pool:
        try:
            return list(pool.map(job, *zip(*args, strict=True)))
        except BrokenProcessPool as exc:
            raise BackendError(
                "the study's process pool broke (a worker was killed: out of memory, or by a "
                "signal; or, from a script, the script's code is not under "
                f'`if __name__ == "__main__":`): {exc}; try --backend serial.'
            ) from exc


def _ray(job, args, address: str | None) -> list:
    from hoctl.tuning.backends import RayBackend

    connection = RayBackend(address=address)
    connection.connect()
    ray = connection._ray
    try:
        remote = ray.remote(job)  # a top-level ObjectRef argument arrives resolved
        refs: dict[int, Any] = {}
        futures = []
        for a in args:
            if id(a[0]) not in refs:
                refs[id(a[0])] = ray.put(a[0])
            futures.append(remote.remote(refs[id(a[0])], *a[1:]))
        try:
            return ray.get(futures)
        except ray.exceptions.RayError as exc:
            raise BackendError(
                f"the Ray cluster failed during the study ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else ''})."
            ) from exc
    finally:
        connection.close()
