"""Contract every optimiser satisfies: standard PSO, hoctl's default IPSO, the paper preset
(``IPSOOptions.paper()``) and the default IPSO with each component switched in turn."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_array_equal

from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.optim import (
    IPSOOptions,
    PSOOptions,
    Swarm,
    SwarmState,
    ipso,
    ipso_batch,
    pso,
    pso_batch,
    resume,
    sphere,
)


def _config(single, batch, options):
    return (
        functools.partial(single, options=options),
        functools.partial(batch, options=options),
        options,
    )


CONFIGS = {
    "pso": PSOOptions(),
    "pso/reflect": PSOOptions(boundary="reflect"),
    "ipso": IPSOOptions(),
    "ipso-paper": IPSOOptions.paper(),
    # The default IPSO with one component switched (each field away from its default once).
    "ipso/no-chaotic-init": IPSOOptions(chaotic_init=False),
    "ipso/linear-inertia": IPSOOptions(inertia="linear"),
    "ipso/aiwf-inertia": IPSOOptions(inertia="aiwf"),
    "ipso/literal-inertia": IPSOOptions(inertia="literal"),
    "ipso/tvac": IPSOOptions(acceleration="tvac"),
    "ipso/literal-tvac": IPSOOptions(acceleration="literal"),
    "ipso/gate-never-opens": IPSOOptions(epsilon=0.0),
    "ipso/paper-preset-gate": IPSOOptions(epsilon=1e-2),
    "ipso/escape": IPSOOptions(escape=True),
    "ipso/no-mutation": IPSOOptions(mutation=False),
    "ipso/reflect": IPSOOptions(boundary="reflect"),
    # The paper preset's escape move at every iteration, with reflecting bounds.
    "ipso-paper/escape-always-reflect": IPSOOptions.paper(epsilon=np.inf, boundary="reflect"),
}
OPTIMISERS = {
    name: _config(ipso, ipso_batch, o) if isinstance(o, IPSOOptions) else _config(pso, pso_batch, o)
    for name, o in CONFIGS.items()
}
NAMES = list(OPTIMISERS)

# Optimum outside the box: the swarm keeps pushing against the bounds.
BOUNDS = np.array([[-1.0, 2.0], [-3.0, 0.5], [0.0, 1.0], [-2.0, 2.0]])
TARGET = np.array([5.0, -7.0, 0.3, 10.0])


def shifted_sphere(x):
    z = x - TARGET
    return np.einsum("ij,ij->i", z, z)


class Recorder:
    """Wraps an objective and keeps every row and value it saw."""

    def __init__(self, fun):
        self.fun = fun
        self.rows: list[np.ndarray] = []
        self.values: list[np.ndarray] = []

    def __call__(self, x):
        assert x.ndim == 2 and not x.flags.writeable
        self.rows.append(np.array(x))
        out = self.fun(x)
        self.values.append(np.asarray(out, dtype=float))
        return out

    @property
    def all_rows(self):
        return np.concatenate(self.rows)

    @property
    def all_values(self):
        return np.concatenate(self.values)


def assert_same_result(a, b):
    assert_array_equal(a.x, b.x)
    assert a.fun == b.fun
    assert (a.nit, a.nfev, a.n_nonfinite, a.n_escapes) == (
        b.nit,
        b.nfev,
        b.n_nonfinite,
        b.n_escapes,
    )
    for field in ("best", "mean", "diversity", "delta2", "escaped"):
        assert_array_equal(getattr(a.history, field), getattr(b.history, field))


def run(name, fun=shifted_sphere, **kw):
    kw.setdefault("n_particles", 12)
    kw.setdefault("max_iter", 30)
    return OPTIMISERS[name][0](fun, kw.pop("bounds", BOUNDS), **kw)


@pytest.mark.parametrize("name", NAMES)
def test_same_rng_gives_identical_result(name):
    a = run(name, rng=1)
    b = run(name, rng=1)
    c = run(name, rng=np.random.default_rng(1))
    assert_same_result(a, b)
    assert_same_result(a, c)
    d = run(name, rng=2)
    assert not np.array_equal(a.history.mean, d.history.mean)


@pytest.mark.parametrize("name", NAMES)
def test_bounds_are_never_left(name):
    rec = Recorder(shifted_sphere)
    res = run(name, fun=rec, rng=3, max_iter=40)
    rows = rec.all_rows
    assert np.all(rows >= BOUNDS[:, 0]) and np.all(rows <= BOUNDS[:, 1])
    assert np.all(res.x >= BOUNDS[:, 0]) and np.all(res.x <= BOUNDS[:, 1])
    # The constrained optimum is the projection of TARGET on the box, with value 89.
    best = shifted_sphere(np.clip(TARGET, BOUNDS[:, 0], BOUNDS[:, 1])[None])[0]
    assert best == 89.0
    assert best <= res.fun <= best * (1 + 1e-3)


@pytest.mark.parametrize("name", NAMES)
def test_result_fields(name):
    rec = Recorder(shifted_sphere)
    res = run(name, fun=rec, rng=4, max_iter=25)
    values = rec.all_values
    assert res.x.shape == (4,)
    assert res.nit == 25
    assert res.nfev == values.size == sum(r.shape[0] for r in rec.rows)
    assert len(rec.rows) == 26  # initial swarm + one call per iteration
    assert res.fun == values.min() == shifted_sphere(res.x[None])[0]
    assert res.success and res.status == 0 and res.n_nonfinite == 0
    assert res.method == OPTIMISERS[name][2].method
    h = res.history
    for arr in (h.best, h.mean, h.diversity, h.delta2, h.escaped):
        assert arr.shape == (26,)
    assert np.all(np.diff(h.best) <= 0) and h.best[-1] == res.fun
    assert h.best[0] == rec.values[0].min()
    assert_array_equal(h.mean[0], rec.values[0].mean())
    assert np.all(h.diversity >= 0) and h.diversity[0] > 0.1
    assert np.all((h.delta2 >= 0) & (h.delta2 <= 1))
    assert int(h.escaped.sum()) == res.n_escapes
    assert isinstance(res.state, SwarmState) and res.state.nit == 25


@pytest.mark.parametrize("name", NAMES)
def test_velocities_are_clamped(name):
    options = OPTIMISERS[name][2]
    swarm = Swarm(BOUNDS, n_particles=10, max_iter=30, options=options, rng=5)
    vmax = options.velocity_clamp * (BOUNDS[:, 1] - BOUNDS[:, 0])
    while not swarm.done:
        swarm.step(shifted_sphere)
        v = swarm.state.v
        assert np.all(np.abs(v) <= vmax * (1 + 1e-12))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    ("bounds", "error"),
    [
        ([[0.0, 1.0], [2.0, 2.0]], InvalidParameterError),  # lo == hi
        ([[0.0, 1.0], [3.0, 2.0]], InvalidParameterError),  # lo > hi
        ([0.0, 1.0, 2.0], ShapeError),
        ([[0.0, 1.0, 2.0]], ShapeError),
        (np.zeros((0, 2)), ShapeError),
        ([[0.0, np.inf]], ShapeError),
        ([[np.nan, 1.0]], ShapeError),
        ("abc", ShapeError),
    ],
)
def test_bad_bounds(name, bounds, error):
    with pytest.raises(error) as info:
        run(name, bounds=bounds)
    assert isinstance(info.value, HoctlError)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    "kw",
    [
        {"n_particles": 1},
        {"n_particles": 0},
        {"n_particles": 2.5},
        {"n_particles": True},
        {"max_iter": 0},
        {"max_iter": -3},
        {"callback": "not callable"},
        {"not_an_option": 1},
        {"c1": -1.0},
        {"w_min": 0.95},
        {"velocity_clamp": 0.0},
        {"boundary": "wrap"},
    ],
)
def test_bad_parameters(name, kw):
    with pytest.raises(InvalidParameterError):
        run(name, **kw)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    "fun",
    [
        lambda x: np.zeros(x.shape[0] + 1),
        lambda x: np.zeros((x.shape[0], 1)),
        lambda x: 0.0,
        lambda x: None,
    ],
)
def test_objective_must_return_one_value_per_row(name, fun):
    with pytest.raises(ShapeError, match="one value per row"):
        run(name, fun=fun)


@pytest.mark.parametrize("name", NAMES)
def test_nonfinite_values_count_as_inf(name):
    rec = Recorder(
        lambda x: np.where(
            x[:, 0] > 0.5, np.nan, np.where(x[:, 1] > 0.0, -np.inf, shifted_sphere(x))
        )
    )
    res = run(name, fun=rec, rng=6)
    values = rec.all_values
    n_bad = int(np.sum(~np.isfinite(values)))
    assert n_bad > 0
    assert res.n_nonfinite == n_bad
    assert np.isfinite(res.fun) and res.fun == values[np.isfinite(values)].min()
    assert res.x[0] <= 0.5 and res.x[1] <= 0.0
    assert np.all(np.isfinite(res.history.mean))


@pytest.mark.parametrize("name", NAMES)
def test_all_nonfinite(name):
    res = run(name, fun=lambda x: np.full(x.shape[0], np.nan), rng=0, max_iter=5)
    assert res.fun == np.inf and not res.success
    assert res.n_nonfinite == res.nfev
    assert np.all(np.isnan(res.history.mean))


@pytest.mark.parametrize("name", NAMES)
def test_callback_can_stop(name):
    seen = []

    def callback(intermediate):
        seen.append(intermediate.nit)
        assert intermediate.status == 2 and intermediate.state.nit == intermediate.nit
        return intermediate.nit == 7

    res = run(name, rng=8, callback=callback)
    assert seen == list(range(1, 8))
    assert res.nit == 7 and res.status == 1 and "callback" in res.message
    assert res.history.best.shape == (8,)

    def raising(intermediate):
        if intermediate.nit == 3:
            raise StopIteration

    assert run(name, rng=8, callback=raising).nit == 3


@pytest.mark.parametrize("name", NAMES)
def test_resume_is_identical_to_an_uninterrupted_run(name, tmp_path):
    full = run(name, rng=9, max_iter=40)
    part = run(name, rng=9, max_iter=40, callback=lambda r: r.nit == 17)
    assert part.nit == 17
    path = tmp_path / "swarm.npz"
    part.state.save(path)
    loaded = SwarmState.load(path)
    assert_same_result(resume(shifted_sphere, loaded), full)
    # Resuming the in-memory state leaves it untouched, so it can be resumed twice.
    assert_same_result(resume(shifted_sphere, part.state), full)
    assert_same_result(resume(shifted_sphere, part.state), full)


@pytest.mark.parametrize("name", NAMES)
def test_batch_runs_equal_single_runs(name):
    single, batch, _ = OPTIMISERS[name]
    seeds = np.random.SeedSequence(42).spawn(4)
    calls = []

    def fun(x):
        calls.append(x.shape[0])
        return shifted_sphere(x)

    batched = batch(fun, BOUNDS, seeds, n_particles=9, max_iter=20)
    assert len(batched) == 4 and len(calls) == 21 and calls[0] == 4 * 9
    for seed, res in zip(seeds, batched, strict=True):
        assert_same_result(
            res, single(shifted_sphere, BOUNDS, n_particles=9, max_iter=20, rng=seed)
        )


@pytest.mark.parametrize("name", NAMES)
def test_ask_tell_loop_equals_the_function(name):
    options = OPTIMISERS[name][2]
    swarm = Swarm(BOUNDS, n_particles=8, max_iter=15, options=options, rng=10)
    while not swarm.done:
        rows = swarm.ask()
        assert_array_equal(swarm.ask(), rows)  # idempotent until tell
        swarm.tell(shifted_sphere(rows))
    expected = run(name, n_particles=8, max_iter=15, rng=10)
    assert_same_result(swarm.result(), expected)


@pytest.mark.parametrize("name", NAMES)
def test_solves_a_smooth_problem(name):
    # Not a benchmark: a sanity check that each optimiser actually optimises.
    res = run(name, fun=sphere, bounds=[(-5.0, 5.0)] * 3, n_particles=20, max_iter=80, rng=11)
    assert res.fun < 1e-3


@settings(max_examples=30, deadline=None)
@given(
    data=st.data(),
    dim=st.integers(1, 4),
    name=st.sampled_from(NAMES),
    seed=st.integers(0, 2**32 - 1),
)
def test_bounds_are_never_left_for_any_box(data, dim, name, seed):
    lo = np.array(data.draw(st.lists(st.floats(-1e3, 1e3), min_size=dim, max_size=dim)))
    width = np.array(data.draw(st.lists(st.floats(1e-3, 1e3), min_size=dim, max_size=dim)))
    box = np.stack([lo, lo + width], axis=1)
    target = lo + 3.0 * width  # outside the box: particles press against the upper bounds
    rec = Recorder(lambda x: np.sum((x - target) ** 2, axis=1))
    res = run(name, fun=rec, bounds=box, n_particles=5, max_iter=8, rng=seed)
    rows = rec.all_rows
    assert np.all(rows >= box[:, 0]) and np.all(rows <= box[:, 1])
    assert np.all(res.x >= box[:, 0]) and np.all(res.x <= box[:, 1])
