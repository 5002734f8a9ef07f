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

All three are the executors of :mod:`hoctl.backends`, the tuner's too.
"""

from __future__ import annotations

from hoctl.errors import InvalidParameterError

__all__ = ["CHUNK", "STUDY_BACKENDS", "run_jobs"]

#: The backends of :func:`hoctl.robustness.study`.
STUDY_BACKENDS = ("serial", "process", "ray")

#: Plants per job (a worker builds the robot and the controller once per job).
CHUNK = 10


def _job(job_and_shared, item):
    """``job(shared, *item)``: a study's job, as :mod:`hoctl.backends` calls it."""
    job, shared = job_and_shared
    return job(shared, *item)


def run_jobs(job, args: list[tuple], backend: str, *, workers: int | None = None,
             address: str | None = None, progress=None,
             started: str | None = None) -> list:  # fmt: skip
    """``[job(*a) for a in args]`` on ``backend`` (:mod:`hoctl.backends`), in order (``job``: a
    module-level function; the first argument of every job is the same object, sent to each
    worker once); ``started``: a progress line said once the backend is up (a backend that
    cannot start is then the only line)."""
    from hoctl.backends import make_executor

    if backend not in STUDY_BACKENDS:
        raise InvalidParameterError(
            f"unknown study backend {backend!r}; choose one of {', '.join(STUDY_BACKENDS)}."
        )
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # fmt: skip
        raise InvalidParameterError(f"workers must be a whole number >= 1, got {workers!r}.")
    if not args:
        return []
    shared = args[0][0]
    if any(a[0] is not shared for a in args):
        raise InvalidParameterError("every job of a study shares its first argument.")
    options = {"serial": {}, "process": {"workers": workers, "hint": "try --backend serial"},
               "ray": {"address": address}}[backend]  # fmt: skip
    with make_executor(backend, **options) as executor:
        if started is not None and progress is not None:
            connect = getattr(executor, "connect", None)
            if connect is not None:
                connect()
            progress(started)
        return executor.map(_job, [a[1:] for a in args], (job, shared), progress=progress)
