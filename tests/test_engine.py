"""The engine rule (hoctl._engine): a loop runs compiled only when it is long enough to repay
Numba's start-up, or Numba is already loaded, unless HOCTL_COMPILED says otherwise; a short run
or a small swarm in a fresh process never loads Numba; the numbers are the same either way."""

from __future__ import annotations

import subprocess
import sys

import pytest

import hoctl._engine as engine
from hoctl._engine import COMPILED_FROM_STEPS, compiled_mode, worth_compiling


@pytest.fixture(autouse=True)
def _no_work_counted():
    """Each test starts with no NumPy work counted in this process."""
    engine.reset_spent()
    yield
    engine.reset_spent()


@pytest.mark.parametrize(
    ("value", "mode"),
    [(None, "auto"), ("auto", "auto"), ("1", "on"), ("ON", "on"), ("yes", "on"),
     ("0", "off"), (" off ", "off"), ("false", "off"), ("maybe", "auto")],
)  # fmt: skip
def test_mode_from_the_environment(monkeypatch, value, mode):
    if value is None:
        monkeypatch.delenv("HOCTL_COMPILED", raising=False)
    else:
        monkeypatch.setenv("HOCTL_COMPILED", value)
    assert compiled_mode() == mode


def test_rule_without_numba_loaded(monkeypatch):
    monkeypatch.delenv("HOCTL_COMPILED", raising=False)
    monkeypatch.setattr(engine, "numba_loaded", lambda: False)
    assert not worth_compiling(COMPILED_FROM_STEPS - 1, COMPILED_FROM_STEPS)
    assert worth_compiling(COMPILED_FROM_STEPS, COMPILED_FROM_STEPS)
    monkeypatch.setenv("HOCTL_COMPILED", "1")
    assert worth_compiling(1, COMPILED_FROM_STEPS)
    monkeypatch.setenv("HOCTL_COMPILED", "0")
    assert not worth_compiling(1e12, COMPILED_FROM_STEPS)


def test_rule_before_the_kernels_are_compiled(monkeypatch, tmp_path):
    """No marker in the kernel cache: only a loop long enough to repay the compilation runs
    compiled, Numba loaded or not; the marker is the one the compiled loop leaves."""
    monkeypatch.delenv("HOCTL_COMPILED", raising=False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert engine.kernel_cache_folder() == tmp_path
    assert not engine.kernels_cached("simulation")
    for loaded in (False, True):
        engine.reset_spent()
        monkeypatch.setattr(engine, "numba_loaded", lambda loaded=loaded: loaded)
        assert not worth_compiling(99_999, 5000, "simulation", 100_000)
        engine.reset_spent()
        assert worth_compiling(100_000, 5000, "simulation", 100_000)
    from hoctl._jit import announce_compilation

    announce_compilation("simulation")
    assert engine.kernels_cached("simulation") and engine.marker("simulation").parent == tmp_path
    assert worth_compiling(5000, 5000, "simulation", 100_000)
    assert not engine.kernels_cached("swarm")


def test_short_loops_add_up_to_the_price(monkeypatch, tmp_path):
    """Many loops each too short to repay compiling: the NumPy work they run is counted, per set
    of kernels, and the loop that brings it to the threshold runs compiled (and is not counted);
    HOCTL_COMPILED=0 counts nothing."""
    monkeypatch.delenv("HOCTL_COMPILED", raising=False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(engine, "numba_loaded", lambda: False)
    runs = [worth_compiling(30_000, 5000, "simulation", 100_000) for _ in range(5)]
    assert runs == [False, False, False, True, True]
    assert engine._SPENT["simulation"] == 90_000
    # another set of kernels keeps its own count; the warm rule counts the same way
    assert not worth_compiling(4000, 5000, "swarm", 1e9)
    assert not engine.kernels_cached("swarm")
    engine.marker("swarm").touch()
    assert worth_compiling(1000, 5000, "swarm", 1e9)
    monkeypatch.setenv("HOCTL_COMPILED", "0")
    engine.reset_spent()
    assert not worth_compiling(1e12, 5000, "simulation", 100_000)
    assert engine._SPENT == {}


def test_rule_with_numba_loaded(monkeypatch):
    import numba  # noqa: F401 - loaded: the start-up is paid

    monkeypatch.delenv("HOCTL_COMPILED", raising=False)
    assert engine.numba_loaded()
    assert worth_compiling(1, COMPILED_FROM_STEPS)


_FRESH = """
import sys
import numpy as np
import hoctl
from hoctl.paper import paper_scenario
from hoctl.optim import ipso
from hoctl.optim.functions import sphere

r = paper_scenario(T=float(sys.argv[1])).run("hosmc-nna", hoctl.load_robot("three_joint_arm"))
s = ipso(sphere, np.array([[-5.0, 5.0]] * 10), n_particles=50, max_iter=200, rng=0)
print("numba" in sys.modules, repr(float(r.q[-1, 1])), repr(float(s.fun)))
"""


def _fresh(T: float, env: str | None) -> list[str]:
    import os

    environ = {k: v for k, v in os.environ.items() if k != "HOCTL_COMPILED"}
    if env is not None:
        environ["HOCTL_COMPILED"] = env
    out = subprocess.run([sys.executable, "-c", _FRESH, str(T)], capture_output=True,
                         text=True, env=environ, check=True)  # fmt: skip
    return out.stdout.split()


def test_a_short_run_and_a_small_swarm_never_load_numba_and_give_the_compiled_numbers():
    """A 1 s run (1000 steps) and a 50 × 10 × 200 swarm in a fresh process run NumPy, and the
    numbers equal those of the same process forced compiled (HOCTL_COMPILED=1)."""
    auto = _fresh(1.0, None)
    forced = _fresh(1.0, "1")
    assert auto[0] == "False" and forced[0] == "True"
    assert auto[1:] == forced[1:]


def test_a_long_run_runs_compiled_by_default(monkeypatch, arm):
    """Once the kernels are compiled, a 5 s run (5000 steps) runs the compiled loop with the
    default rule, a 0.5 s one the NumPy loop."""
    import hoctl.sim.compiled as compiled_mod
    from hoctl.paper import paper_scenario

    monkeypatch.delenv("HOCTL_COMPILED", raising=False)
    monkeypatch.setattr(engine, "numba_loaded", lambda: False)  # as in a fresh process
    monkeypatch.setattr(engine, "kernels_cached", lambda kernels: True)  # after the first
    ran = []
    real = compiled_mod.run_compiled

    def spy(*a, **k):
        ran.append(True)
        return real(*a, **k)

    monkeypatch.setattr(compiled_mod, "run_compiled", spy)
    paper_scenario(T=0.5).run("smc", arm)
    assert not ran
    paper_scenario(T=COMPILED_FROM_STEPS * 1e-3).run("smc", arm)
    assert ran
