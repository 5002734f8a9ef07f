"""Faults during ``hoctl tune``: signals at any moment (start-up included), a killed worker, a
full disk. Each time the run stops cleanly or finishes, the checkpoint on disk is valid, and
``--resume`` reaches the bit-identical result of an uninterrupted run."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from hoctl.paper import paper_scenario
from hoctl.tuning import ProcessBackend, TuningProblem, load_checkpoint, tune

ARGS = ["--particles", "6", "--iters", "8", "--horizon", "0.6", "--no-progress"]
PARAMS = "hosmc-nn-ipso.json"
#: Keys of the params file that a resumed run must reproduce exactly.
SAME = ("params", "best_fitness", "baseline_fitness", "evaluations", "nit")


def _hoctl(args, cwd, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "hoctl.cli", "tune", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def _finish(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def _params(folder: Path) -> dict:
    data = json.loads((folder / PARAMS).read_text())
    return {k: data[k] for k in SAME}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run's params file, and its duration [s]."""
    cwd = tmp_path_factory.mktemp("reference")
    t0 = time.perf_counter()
    code, _, err = _finish(_hoctl([*ARGS, "--out", "ref"], cwd))
    assert code == 0, err
    return _params(cwd / "ref"), time.perf_counter() - t0


def _no_leftovers(folder: Path) -> None:
    if folder.exists():
        stray = [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]
        assert stray == [], stray


def _resume_to_the_end(cwd: Path, out: str, reference: dict) -> None:
    ckpt = cwd / out / "checkpoint.npz"
    if ckpt.exists():
        state, meta = load_checkpoint(ckpt)  # valid: loads, and its counters are consistent
        assert meta["nit"] == state.nit >= 0  # 0: the initial swarm was scored
        args = [*ARGS, "--out", out, "--resume"]
    else:
        args = [*ARGS, "--out", out]
    code, _, err = _finish(_hoctl(args, cwd))
    assert code == 0, err
    assert _params(cwd / out) == reference


@pytest.mark.parametrize(
    ("signum", "fraction"),
    [
        (signal.SIGINT, 0.05),  # during start-up (imports, robot loading)
        pytest.param(signal.SIGTERM, 0.1, marks=pytest.mark.slow),
        (signal.SIGINT, 0.6),
        pytest.param(signal.SIGTERM, 0.75, marks=pytest.mark.slow),
        pytest.param(signal.SIGINT, 0.9, marks=pytest.mark.slow),
    ],
)
def test_signal_at_any_moment_then_resume(tmp_path, reference, signum, fraction):
    ref, duration = reference
    rng = np.random.default_rng(int(fraction * 100) + signum)
    delay = duration * fraction * rng.uniform(0.8, 1.2)
    proc = _hoctl([*ARGS, "--out", "run"], tmp_path)
    time.sleep(delay)
    proc.send_signal(signum)
    code, _, err = _finish(proc)
    assert "Traceback" not in err, err
    assert code in (0, 128 + signum), (code, err)
    if code != 0:
        assert "interrupted" in err
        ckpt = tmp_path / "run" / "checkpoint.npz"
        if ckpt.exists():  # the hint names a file that exists, and only then
            assert str(ckpt.relative_to(tmp_path)) in err and "--resume" in err
        else:  # stopped before the first iteration: no file is promised
            assert "checkpoint.npz" not in err
    _no_leftovers(tmp_path / "run")
    _resume_to_the_end(tmp_path, "run", ref)


@pytest.mark.slow  # subprocess runs under a file-size limit, then a resume
def test_full_disk_stops_cleanly_and_resumes(tmp_path, reference):
    """Once a few checkpoints are on disk, the running process's file-size limit drops below a
    checkpoint's size (``prlimit``, as a disk filling up): the next checkpoint cannot be written;
    the run stops with one clear line, the previous checkpoint intact, and ``--resume`` (without
    the limit) finishes with the uninterrupted result."""
    ref, _ = reference
    proc = _hoctl([*ARGS, "--out", "run"], tmp_path)
    ckpt = tmp_path / "run" / "checkpoint.npz"
    deadline = time.perf_counter() + 120
    while proc.poll() is None and time.perf_counter() < deadline:
        try:
            if load_checkpoint(ckpt)[1]["nit"] >= 2:
                break
        except Exception:  # not written yet
            pass
        time.sleep(0.005)
    resource.prlimit(proc.pid, resource.RLIMIT_FSIZE, (4096, 4096))
    code, _, err = _finish(proc)
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "cannot write" in err and "File too large" in err, err
    assert str(ckpt.relative_to(tmp_path)) in err and "--resume" in err, err
    _no_leftovers(tmp_path / "run")
    _, meta = load_checkpoint(ckpt)
    assert 2 <= meta["nit"] < 8  # the last complete iteration before the disk filled
    assert not (tmp_path / "run" / PARAMS).exists()
    _resume_to_the_end(tmp_path, "run", ref)


def _kill_one_worker(backend: ProcessBackend, after: float, done: threading.Event) -> None:
    deadline = time.perf_counter() + 120
    time.sleep(after)
    while time.perf_counter() < deadline and not done.is_set():
        pool = backend._pool
        procs = list(getattr(pool, "_processes", {}).values()) if pool is not None else []
        if procs:
            os.kill(procs[0].pid, signal.SIGKILL)
            return
        time.sleep(0.01)


@pytest.mark.parametrize("after", [0.0, 0.8])
def test_killed_worker_is_replaced_and_the_result_unchanged(tmp_path, after):
    problem = TuningProblem(scenario=paper_scenario(T=0.4), late_start=0.2)
    expected = tune(problem, n_particles=6, max_iter=4, seed=1)
    backend = ProcessBackend(workers=2)
    done = threading.Event()
    killer = threading.Thread(target=_kill_one_worker, args=(backend, after, done))
    killer.start()
    try:
        got = tune(
            problem,
            n_particles=6,
            max_iter=4,
            seed=1,
            backend=backend,
            checkpoint=tmp_path / "ckpt.npz",
        )
    finally:
        done.set()
        killer.join()
        backend.close()
    assert_array_equal(got.best_x, expected.best_x)
    assert got.history == expected.history
    assert load_checkpoint(tmp_path / "ckpt.npz")[0].nit == 4


def test_a_pool_that_keeps_breaking_stops_with_a_true_resume_hint(tmp_path, monkeypatch):
    from concurrent.futures.process import BrokenProcessPool

    import hoctl

    problem = TuningProblem(scenario=paper_scenario(T=0.3), late_start=0.1)
    calls = {"n": 0}
    real = ProcessBackend.evaluate

    class Flaky(ProcessBackend):
        def evaluate(self, problem, X):
            calls["n"] += 1
            if calls["n"] > 2:  # two good iterations, then every pool dies

                def broken(*a, **k):
                    raise BrokenProcessPool("a child process terminated abruptly")

                monkeypatch.setattr(
                    self.executor,
                    "_get_pool",
                    lambda shared, key: type(
                        "P", (), {"map": broken, "shutdown": lambda *a, **k: None}
                    )(),
                )
            return real(self, problem, X)

    ckpt = tmp_path / "ckpt.npz"
    with pytest.raises(hoctl.errors.BackendError, match="broke twice"):
        tune(problem, n_particles=4, max_iter=6, seed=0, backend=Flaky(workers=1), checkpoint=ckpt)
    assert load_checkpoint(ckpt)[0].nit == 1  # iterations 0 (the initial swarm) and 1


class _Pool:
    """A stand-in pool: ``map`` raises ``exc`` (marking itself broken or not) or works."""

    def __init__(self, exc=None, broken=False):
        self.exc, self._broken = exc, broken

    def map(self, fn, *iterables):
        if self.exc is not None:
            raise self.exc
        return map(fn, *iterables)

    def shutdown(self, *args, **kwargs):
        pass


def _twice(exc, broken):
    from hoctl.backends import ProcessExecutor

    executor = ProcessExecutor(workers=1)
    pools = iter([_Pool(exc, broken), _Pool()])
    executor._get_pool = lambda shared, key: next(pools)
    return executor.map(lambda shared, item: item * 2, [1, 2, 3])


def test_a_spawn_failing_in_a_pool_broken_meanwhile_is_retried():
    """A worker killed while the pool still spawns the others can surface as the next spawn's
    ValueError (the manager thread closed the descriptors it was passing on): the pool is
    marked broken, so a new pool takes the work, as for BrokenProcessPool."""
    assert _twice(ValueError("bad value(s) in fds_to_keep"), broken=True) == [2, 4, 6]
    assert _twice(OSError(9, "Bad file descriptor"), broken=True) == [2, 4, 6]


def test_a_workers_own_value_error_is_not_retried():
    with pytest.raises(ValueError, match="from the objective"):
        _twice(ValueError("from the objective"), broken=False)


def test_a_broken_worker_pool_exits_1_not_2(tmp_path, monkeypatch, capsys):
    """A pool that breaks is a failure of the machinery, not bad input: exit 1, one line."""
    from hoctl import backends
    from hoctl.cli import main
    from hoctl.errors import BackendError

    def broken(self, fn, items, shared=None, **kwargs):
        raise BackendError("the study's process pool broke (a worker was killed)")

    monkeypatch.setattr(backends.ProcessExecutor, "map", broken)
    args = ["robustness", "--samples", "2", "--T", "0.2", "--backend", "process",
            "--out", str(tmp_path / "study")]  # fmt: skip
    assert main(args) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (
        "hoctl robustness: error: the study's process pool broke (a worker was killed)"
    )
    assert main(["robustness", "--samples", "0"]) == 2  # bad input stays 2
