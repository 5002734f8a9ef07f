"""The compiled loop gives exactly the NumPy loop's numbers for batches of runs (the tuner's
and the studies' form) — every law with a kernel, gains per run, runs that diverge while the others
go on, other integrators and control periods, a 7-joint arm — and the swarm's compiled passes give
the NumPy forms' numbers. (The single runs are in tests/test_compiled.py; the two files are apart
so that a parallel test run can take them side by side.)"""

from __future__ import annotations

import numpy as np
import pytest
from test_compiled import LAWS, _assert_same, _batch

from hoctl.paper import paper_scenario
from hoctl.scenario import Scenario

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def paper():
    return paper_scenario(T=2.0)


@pytest.fixture(scope="module")
def panda_scenario(panda7):
    return Scenario.for_robot(panda7, T=2.0)


# ---------------------------------------------------------------- batches
def _per_run(values, B, n):
    return np.linspace(values[0], values[1], B)[:, None] * np.ones((B, n))


@pytest.mark.parametrize(("name", "params"), LAWS)
def test_batch_identical(arm, paper, name, params):
    numpy_run, compiled_run = _batch(paper, arm, name, params)
    _assert_same(numpy_run, compiled_run)


@pytest.mark.parametrize(
    ("name", "params"),
    [
        ("pd", {"kp": _per_run((200.0, 800.0), 4, 3)}),
        ("smc", {"epsilon": _per_run((1.0, 8.0), 4, 3)}),
        (
            "hosmc",
            {
                "a1": _per_run((20.0, 60.0), 4, 3),
                "gamma_alpha": _per_run((1, 20), 4, 3),
                "k1": _per_run((0.4, 0.7), 4, 3),
            },
        ),
        (
            "hosmc-nna",
            {
                "W0": np.random.default_rng(0).normal(scale=0.1, size=(4, 3, 7)),
                "width": _per_run((0.1, 0.3), 4, 7),
                "gamma": _per_run((10.0, 80.0), 4, 3),
            },
        ),
    ],
    ids=["pd-kp", "smc-epsilon", "hosmc-gains", "nna-weights-widths-rates"],
)
def test_batch_with_parameters_per_run_identical(arm, paper, name, params):
    """Every run of the batch with its own gains (as the tuner's particles)."""
    numpy_run, compiled_run = _batch(paper, arm, name, params)
    _assert_same(numpy_run, compiled_run)


@pytest.mark.parametrize("name", ["smc", "hosmc-nna"])
def test_batch_where_some_runs_diverge_identical(arm, paper, name):
    """Two of four runs start beyond the bound: they are frozen, the others go on."""
    numpy_run, compiled_run = _batch(paper, arm, name, max_error=0.1)
    assert 0 < int(np.sum(numpy_run.diverged)) < 4
    _assert_same(numpy_run, compiled_run)


@pytest.mark.parametrize("kwargs", [{"integrator": "euler"}, {"control_dt": 5e-3}])
def test_batch_options_identical(arm, paper, kwargs):
    numpy_run, compiled_run = _batch(paper, arm, "hosmc-nna", **kwargs)
    _assert_same(numpy_run, compiled_run)


@pytest.mark.slow  # the any-arm matrix (the paper arm's batches run in the default run)
@pytest.mark.parametrize("name", ["pd", "smc", "hosmc", "hosmc-nna"])
def test_seven_joint_batch_identical(panda7, panda_scenario, name):
    numpy_run, compiled_run = _batch(panda_scenario, panda7, name, B=3)
    _assert_same(numpy_run, compiled_run)


# ---------------------------------------------------------------- the swarm's move
@pytest.mark.parametrize("boundary", ["clip", "reflect"])
def test_swarm_passes_identical(monkeypatch, boundary):
    """The compiled passes (move, boundary and diversity, the commit of a move, the fitness
    statistics, the history, IPSO's inertia and mutation) give the NumPy forms' numbers exactly,
    non-finite objective values included."""
    import hoctl.optim._move as move_mod
    from hoctl.optim import IPSOOptions, get_benchmark, ipso_batch, pso_batch

    b = get_benchmark("f4")

    def holes(x):
        """f4 with holes: NaN, +inf and -inf on parts of the box (counted, never chosen)."""
        v = b.fun(x)
        v[x[:, 0] > 0.6 * b.bounds(6)[0, 1]] = np.nan
        v[x[:, 1] > 0.7 * b.bounds(6)[1, 1]] = np.inf
        v[x[:, 2] < 0.7 * b.bounds(6)[2, 0]] = -np.inf
        return v

    def run():
        kw = {"n_particles": 12, "max_iter": 30}
        out = pso_batch(b.fun, b.bounds(6), [1, 2], options=None, **kw)
        out += ipso_batch(b.fun, b.bounds(6), [3, 4], options=IPSOOptions(boundary=boundary), **kw)
        out += ipso_batch(holes, b.bounds(6), [5, 6], options=IPSOOptions(epsilon=0.5), **kw)
        out += ipso_batch(holes, b.bounds(6), [7], options=IPSOOptions.paper(), **kw)
        assert sum(r.n_nonfinite for r in out[4:]) > 0
        return [
            (r.x, r.fun, r.nfev, r.n_nonfinite, r.n_escapes, r.history.best, r.history.mean,
             r.history.diversity, r.history.delta2, r.history.escaped)
            for r in out
        ]  # fmt: skip

    monkeypatch.setenv("HOCTL_COMPILED", "1")  # these swarms are too small for the default rule
    compiled = run()
    assert move_mod._KERNEL and move_mod._SETTLE  # the compiled passes ran
    monkeypatch.setenv("HOCTL_COMPILED", "0")
    monkeypatch.setattr(move_mod, "_KERNEL", False)
    monkeypatch.setattr(move_mod, "_SETTLE", False)
    plain = run()
    for a, c in zip(plain, compiled, strict=True):
        for x, y in zip(a, c, strict=True):
            np.testing.assert_array_equal(x, y)
