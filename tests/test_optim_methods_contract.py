"""The contract of every registered optimiser behind hoctl.optim.minimize (pso, ipso,
ipso-paper, cma, de, and any a user registers): the objective sees whole populations inside the
box, the same seed gives the same result, the result's fields say what happened, a design given
as x0 is never beaten by the result, a callback stops the run, and a library-driven method's
replay log continues a run exactly."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from hoctl.controllers.plugins import import_controllers
from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.optim import (
    METHODS,
    Method,
    OptimizeResult,
    ReplayMismatch,
    make_optimizer,
    minimize,
    register_method,
    sphere,
)
from hoctl.optim.methods import CMAOptimizer, ReplayOptimizer, replay

pytest.importorskip("cma")

BUILTIN = ("pso", "ipso", "ipso-paper", "cma", "de")
#: The built-in methods and examples/own_optimizer.py's, registered when its file is imported
#: as a user's would be (hoctl tune --import FILE): one contract for all.
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "own_optimizer.py"
import_controllers(str(EXAMPLE))
EVERY = (*BUILTIN, "local-random")
BOX = np.array([[-5.0, 5.0], [-1.0, 3.0], [0.0, 10.0], [-2.0, -1.0]])
CENTRE = np.array([1.0, 0.5, 7.0, -1.2])  # the minimum, inside the box


def shifted(x):
    return np.sum((x - CENTRE) ** 2, axis=1)


class Recorder:
    def __init__(self, fun=shifted):
        self.fun, self.calls = fun, []

    def __call__(self, x):
        self.calls.append(np.array(x))
        return self.fun(x)


def test_the_builtin_methods_are_registered():
    assert set(BUILTIN) <= set(METHODS) and "local-random" in METHODS


@pytest.mark.parametrize("method", EVERY)
def test_populations_inside_the_box_and_vectorised(method):
    rec = Recorder()
    res = minimize(rec, BOX, method=method, rng=3, maxiter=15)
    assert len(rec.calls) == res.nit + 1 or method == "ipso"  # ipso adds a candidate row
    for rows in rec.calls:
        assert rows.ndim == 2 and rows.shape[1] == 4 and rows.shape[0] >= 2
        assert np.all(rows >= BOX[:, 0]) and np.all(rows <= BOX[:, 1])
    assert res.nfev == sum(r.shape[0] for r in rec.calls)


@pytest.mark.parametrize("method", EVERY)
def test_same_seed_same_result_other_seed_other_result(method):
    a = minimize(shifted, BOX, method=method, rng=11, maxiter=10)
    b = minimize(shifted, BOX, method=method, rng=11, maxiter=10)
    c = minimize(shifted, BOX, method=method, rng=12, maxiter=10)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.nfev == b.nfev
    np.testing.assert_array_equal(a.history.best, b.history.best)
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("method", EVERY)
def test_result_fields(method):
    rec = Recorder()
    res = minimize(rec, BOX, method=method, rng=0, maxiter=12)
    assert isinstance(res, OptimizeResult) and res.method == method
    assert res.x.shape == (4,) and res.nit == 12 and res.status == 0 and res.success
    seen = np.concatenate([shifted(r) for r in rec.calls])
    assert res.fun == pytest.approx(float(seen.min()), rel=0, abs=0)
    assert shifted(res.x[None])[0] == pytest.approx(res.fun, rel=1e-12)
    best = res.history.best
    assert best.shape == (13,) and np.all(np.diff(best) <= 0) and best[-1] == res.fun
    assert res.n_nonfinite == 0


@pytest.mark.parametrize("method", EVERY)
def test_solves_a_smooth_problem(method):
    res = minimize(shifted, BOX, method=method, rng=1, maxiter=150)
    assert res.fun < 1e-3
    np.testing.assert_allclose(res.x, CENTRE, atol=0.05)


@pytest.mark.parametrize("method", EVERY)
def test_the_design_as_x0_is_never_beaten_and_is_evaluated_first(method):
    design = CENTRE + 0.01
    rec = Recorder()
    res = minimize(rec, BOX, method=method, rng=5, maxiter=3, x0=design)
    assert any(np.any(np.all(r == design, axis=1)) for r in rec.calls[:1])
    assert res.fun <= shifted(design[None])[0]


@pytest.mark.parametrize("method", EVERY)
def test_callback_stops_the_run(method):
    seen = []

    def callback(r):
        seen.append(r.nit)
        return r.nit >= 3

    res = minimize(shifted, BOX, method=method, rng=0, maxiter=50, callback=callback)
    assert seen == [1, 2, 3] and res.nit == 3 and res.status == 1


@pytest.mark.parametrize("method", EVERY)
def test_nonfinite_values_count_as_the_worst(method):
    def holes(x):
        f = shifted(x)
        f[x[:, 0] > 2.0] = np.nan
        return f

    res = minimize(holes, BOX, method=method, rng=2, maxiter=20)
    assert res.n_nonfinite > 0 and np.isfinite(res.fun) and res.x[0] <= 2.0


@pytest.mark.parametrize("method", EVERY)
def test_bad_inputs(method):
    with pytest.raises(ShapeError):
        minimize(shifted, [[1.0, 2.0, 3.0]], method=method)
    with pytest.raises(InvalidParameterError):
        minimize(shifted, [[2.0, 1.0]], method=method)
    with pytest.raises(InvalidParameterError):
        minimize(shifted, BOX, method=method, maxiter=0)
    with pytest.raises(InvalidParameterError):
        minimize(shifted, BOX, method=method, popsize=1)
    with pytest.raises(ShapeError):
        minimize(lambda x: np.zeros(1), BOX, method=method, maxiter=2)
    with pytest.raises(ShapeError):
        minimize(shifted, BOX, method=method, x0=[1.0, 2.0])
    with pytest.raises(InvalidParameterError):
        minimize(shifted, BOX, method=method, callback=3)


def test_unknown_method_and_unknown_options():
    with pytest.raises(InvalidParameterError, match="choose one of"):
        minimize(shifted, BOX, method="nelder-mead")
    with pytest.raises(InvalidParameterError):
        minimize(shifted, BOX, method="ipso", no_such_option=1)
    with pytest.raises(InvalidParameterError, match="sigma0"):
        minimize(shifted, BOX, method="cma", sigma0=3.0)


def test_a_missing_package_names_the_install_command(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "cma" else real(name, *a))  # fmt: skip
    with pytest.raises(HoctlError, match=r"pip install 'hoctl\[cma\]'"):
        minimize(shifted, BOX, method="cma")


def test_the_swarm_methods_equal_their_own_functions():
    from hoctl.optim import IPSOOptions, ipso, pso

    a = minimize(sphere, BOX, method="ipso", rng=4, maxiter=20)
    b = ipso(sphere, BOX, rng=4, max_iter=20)
    c = minimize(sphere, BOX, method="ipso-paper", rng=4, maxiter=20, popsize=30)
    d = ipso(sphere, BOX, rng=4, max_iter=20, n_particles=30, options=IPSOOptions.paper())
    e = minimize(sphere, BOX, method="pso", rng=4, maxiter=20)
    f = pso(sphere, BOX, rng=4, max_iter=20)
    for x, y in ((a, b), (c, d), (e, f)):
        np.testing.assert_array_equal(x.x, y.x)
        assert x.fun == y.fun and x.nfev == y.nfev


@pytest.mark.parametrize("method", ["cma", "de"])
@pytest.mark.parametrize("cut", [0, 1, 6])
def test_replay_continues_a_run_exactly(method, cut):
    """A run replayed from its log after ``cut`` iterations (no objective call) and continued
    equals the uninterrupted run bit for bit."""
    full = make_optimizer(method, BOX, rng=9, max_iter=10, x0=CENTRE + 0.5)
    while not full.done:
        full.tell(shifted(full.ask()))
    first = make_optimizer(method, BOX, rng=9, max_iter=10, x0=CENTRE + 0.5)
    for _ in range(cut + 1):
        first.tell(shifted(first.ask()))
    rows, fit = list(first.log.rows), list(first.log.fitness)
    first.close()
    again = replay(make_optimizer(method, BOX, rng=9, max_iter=10, x0=CENTRE + 0.5), rows, fit)
    assert again.nit == cut
    while not again.done:
        again.tell(shifted(again.ask()))
    a, b = full.result(), again.result()
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history.best, b.history.best)
    assert a.nfev == b.nfev


@pytest.mark.parametrize("method", ["cma", "de"])
def test_a_log_of_another_run_is_refused(method):
    opt = make_optimizer(method, BOX, rng=9, max_iter=5)
    for _ in range(3):
        opt.tell(shifted(opt.ask()))
    rows = [r.copy() for r in opt.log.rows]
    rows[1][0, 0] = np.nextafter(rows[1][0, 0], np.inf)
    opt.close()
    with pytest.raises(ReplayMismatch, match="iteration 1"):
        replay(make_optimizer(method, BOX, rng=9, max_iter=5), rows, opt.log.fitness)
    with pytest.raises(ReplayMismatch, match="iteration 0"):
        replay(make_optimizer(method, BOX, rng=10, max_iter=5), opt.log.rows, opt.log.fitness)


def test_de_leaves_no_thread_behind():
    before = {t.ident for t in threading.enumerate()}
    minimize(shifted, BOX, method="de", rng=0, maxiter=3)
    minimize(shifted, BOX, method="de", rng=0, maxiter=30, callback=lambda r: r.nit >= 2)
    with pytest.raises(RuntimeError):
        minimize(lambda x: (_ for _ in ()).throw(RuntimeError("boom")), BOX, method="de")
    left = [t for t in threading.enumerate() if t.ident not in before and t.name == "hoctl-de"]
    for t in left:
        t.join(timeout=5)
    assert not [t for t in left if t.is_alive()]


def test_cma_leaves_numpy_global_state_and_the_folder_alone(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    np.random.seed(123)  # noqa: NPY002 - the global state pycma would use by default
    state = np.random.get_state()[1].copy()  # noqa: NPY002
    minimize(shifted, BOX, method="cma", rng=0, maxiter=5)
    np.testing.assert_array_equal(np.random.get_state()[1], state)  # noqa: NPY002
    assert list(tmp_path.iterdir()) == []


def test_a_user_registered_method_runs_under_the_same_contract():
    class RandomSearch(ReplayOptimizer):
        method = "random-search"

        def __init__(self, bounds, *, rng, max_iter, popsize, x0):
            super().__init__(bounds, max_iter, x0, {"popsize": popsize})
            self.gen, self.m = np.random.default_rng(rng), popsize

        def _propose(self):
            lo, hi = self.bounds[:, 0], self.bounds[:, 1]
            return lo + self.gen.random((self.m, lo.size)) * (hi - lo)

        def _learn(self, fitness):
            pass

    register_method(Method("random-search", RandomSearch, lambda d: 20, "uniform draws"),
                    replace=True)  # fmt: skip
    try:
        with pytest.raises(InvalidParameterError, match="registered already"):
            register_method(METHODS["random-search"])
        a = minimize(shifted, BOX, method="random-search", rng=1, maxiter=30)
        b = minimize(shifted, BOX, method="random-search", rng=1, maxiter=30)
        assert a.fun == b.fun and a.nfev == 31 * 20 and a.fun < shifted(BOX.mean(1)[None])[0]
    finally:
        METHODS.pop("random-search")


def test_cma_starts_at_the_design():
    opt = make_optimizer("cma", BOX, rng=0, max_iter=3, x0=CENTRE)
    assert isinstance(opt, CMAOptimizer)
    np.testing.assert_array_equal(opt.ask(), CENTRE[None])
    opt.tell(shifted(opt.ask()))
    rows = opt.ask()
    np.testing.assert_allclose(rows.mean(0), CENTRE, atol=0.6 * (BOX[:, 1] - BOX[:, 0]).max())
