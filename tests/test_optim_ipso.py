"""IPSO components, options and the swarm state, checked against the formulas of docs/optim.md."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import hoctl.optim
from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.optim import IPSOOptions, PSOOptions, Swarm, SwarmState, ipso, pso, rastrigin, sphere

BOX = np.array([[-5.0, 5.0], [-1.0, 3.0], [0.0, 10.0]])
ALL_OFF = IPSOOptions(chaotic_init=False, inertia="linear", acceleration="constant", epsilon=0.0)


def test_every_exported_name_resolves():
    for name in hoctl.optim.__all__:
        assert getattr(hoctl.optim, name) is not None


def test_ipso_with_every_component_off_is_standard_pso():
    a = pso(rastrigin, BOX, n_particles=10, max_iter=30, rng=3)
    b = ipso(rastrigin, BOX, n_particles=10, max_iter=30, rng=3, options=ALL_OFF)
    assert_array_equal(a.x, b.x)
    assert_array_equal(a.history.best, b.history.best)
    assert_array_equal(a.history.diversity, b.history.diversity)
    assert b.n_escapes == 0


def test_chaotic_initialisation_follows_the_logistic_map():
    swarm = Swarm(BOX, n_particles=30, max_iter=5, options=IPSOOptions(), rng=4)
    x0 = np.array(swarm.ask())
    lam = (x0 - BOX[:, 0]) / (BOX[:, 1] - BOX[:, 0])
    assert np.all((lam > 0) & (lam < 1))
    assert_allclose(lam[1:], 4 * lam[:-1] * (1 - lam[:-1]), atol=1e-12)
    # The starting values avoid the fixed and pre-fixed points of the map.
    assert np.min(np.abs(lam[0][:, None] - np.array([0, 0.25, 0.5, 0.75, 1]))) >= 1e-3
    # Off: uniform positions, not a logistic sequence.
    plain = Swarm(BOX, n_particles=30, max_iter=5, options=ALL_OFF, rng=4)
    mu = (np.array(plain.ask()) - BOX[:, 0]) / (BOX[:, 1] - BOX[:, 0])
    assert np.max(np.abs(mu[1:] - 4 * mu[:-1] * (1 - mu[:-1]))) > 0.1


def delta2_formula(f):
    """docs/optim.md, IPSO table: delta2 = (1/n) sum(((f_i - mean f) / F)^2), F = max(1, max |f_i - mean f|)."""
    dev = f - f.mean()
    scale = max(1.0, np.max(np.abs(dev)))
    return np.mean((dev / scale) ** 2)


@pytest.mark.parametrize("scale", [1e-3, 0.3, 1.0, 50.0])
def test_group_fitness_variance_matches_the_formula(scale):
    seen = []

    def fun(x):
        out = scale * sphere(x)
        seen.append(out)
        return out

    res = ipso(fun, BOX, n_particles=15, max_iter=6, rng=5)
    for t in range(res.nit + 1):
        assert_allclose(res.history.delta2[t], delta2_formula(seen[t][:15]), rtol=1e-12)


def test_delta2_is_at_least_one_over_n_when_the_spread_exceeds_one():
    # Why a finite epsilon below 1/n opens the gate only for fitness spreads below 1.
    f = np.random.default_rng(0).normal(size=40) * 10
    assert delta2_formula(f) >= 1 / 40


@pytest.mark.parametrize(("epsilon", "expected"), [(0.0, 0), (math.inf, 12)])
def test_gate_threshold(epsilon, expected):
    res = ipso(sphere, BOX, n_particles=8, max_iter=12, rng=6, epsilon=epsilon)
    assert res.n_escapes == expected
    assert int(res.history.escaped.sum()) == expected


def test_paper_preset_gate_opens_only_when_the_fitness_spread_is_small():
    # A nearly flat objective: spread << 1, so delta2 << 1e-2 and every iteration escapes.
    preset = IPSOOptions.paper()
    res = ipso(lambda x: 1e-3 * sphere(x), BOX, n_particles=8, max_iter=10, rng=7, options=preset)
    assert res.n_escapes == 10
    assert np.all(res.history.delta2 < 1e-2)
    # A spread > 1 gives delta2 >= 1/n = 1/8 > 1e-2 at every iteration: the gate stays shut.
    res = ipso(lambda x: 1e3 * sphere(x), BOX, n_particles=8, max_iter=10, rng=7, options=preset)
    assert res.n_escapes == 0
    assert np.all(res.history.delta2 >= 1 / 8)


def test_escape_move_lands_between_the_particle_and_the_global_best():
    options = IPSOOptions(epsilon=math.inf, escape=True, mutation=False)
    swarm = Swarm(BOX, n_particles=10, max_iter=8, options=options, rng=8)
    swarm.step(sphere)
    while not swarm.done:
        before = swarm.state
        rows = np.array(swarm.ask())
        lo = np.minimum(before.x[0], before.gbest_x[0])
        hi = np.maximum(before.x[0], before.gbest_x[0])
        assert np.all(rows >= lo - 1e-12) and np.all(rows <= hi + 1e-12)
        swarm.tell(sphere(rows))
        assert_array_equal(swarm.state.v, before.v)  # velocities kept through the escape


def test_mutation_row_is_evaluated_and_kept_only_if_better():
    options = IPSOOptions()  # the gate is open at every iteration by default
    swarm = Swarm(BOX, n_particles=6, max_iter=20, options=options, rng=9)
    swarm.step(sphere)
    while not swarm.done:
        before = swarm.state
        rows = np.array(swarm.ask())
        assert rows.shape == (7, 3)  # six particles + the mutated global best
        values = sphere(rows)
        swarm.tell(values)
        after = swarm.state
        expected = min(before.gbest_f[0], values.min())
        assert after.gbest_f[0] == expected
        assert after.nfev[0] == before.nfev[0] + 7


def inertia_formula(f, r, t, T, w_min=0.4, w_max=0.9):
    """docs/optim.md, IPSO table: the bounded adaptive inertia."""
    fbar = f.mean()
    phi = np.clip((f - fbar) / max(abs(fbar), 1e-12), -1, 1)
    xi = (T - t) / T
    return np.clip(w_min + (w_max - w_min) / 2 * phi + xi * r * (w_max - w_min), w_min, w_max)


def test_adaptive_inertia_matches_the_formula():
    # Reconstruct w_i of one move from the state before it and the velocity after it, using a
    # problem where p = g = x for one particle, so v' = w v exactly (c1, c2 terms vanish).
    options = IPSOOptions(chaotic_init=False, velocity_clamp=None, epsilon=0.0)
    T = 10
    swarm = Swarm(BOX, n_particles=5, max_iter=T, options=options, rng=10)
    swarm.step(sphere)
    for t in range(3):
        before = swarm.state
        gen = np.random.Generator(np.random.PCG64())
        gen.bit_generator.state = before.rng_states[0]
        u = gen.random(2 * 5 * 3 + 5)
        r1, r2, rw = u[:15].reshape(5, 3), u[15:30].reshape(5, 3), u[30:]
        w = inertia_formula(before.f[0], rw, t, T)
        c1, c2 = options.accelerations(t, T)
        x, v, p, g = before.x[0], before.v[0], before.pbest_x[0], before.gbest_x[0]
        v_new = w[:, None] * v + c1 * r1 * (p - x) + c2 * r2 * (g - x)
        x_new = x + v_new
        rows = np.array(swarm.ask())
        inside = (x_new >= BOX[:, 0]) & (x_new <= BOX[:, 1])
        assert_allclose(rows[inside], x_new[inside], rtol=1e-12, atol=1e-12)
        swarm.tell(sphere(rows))
        assert np.all((w >= 0.4) & (w <= 0.9))


@pytest.mark.parametrize(
    ("form", "start", "end"),
    [
        ("tvac", (3.0, 1.5), (1.6, 3.1)),
        ("literal", (1.6, 3.1), (3.0, 1.5)),
        ("constant", (2.0, 2.0), (2.0, 2.0)),
    ],
)
def test_acceleration_schedules(form, start, end):
    o = IPSOOptions(acceleration=form)
    assert_allclose(o.accelerations(0, 200), start, rtol=1e-15)
    assert_allclose(o.accelerations(200, 200), end, rtol=1e-15)
    assert_allclose(o.accelerations(100, 200), np.add(start, end) / 2, rtol=1e-15)


def test_linear_inertia_schedule():
    o = PSOOptions()
    assert o.linear_inertia(0, 200) == 0.9
    assert_allclose(o.linear_inertia(100, 200), 0.65, rtol=1e-15)
    assert o.accelerations(57, 200) == (2.0, 2.0)


@pytest.mark.parametrize("inertia", ["adaptive", "aiwf", "literal", "linear"])
def test_every_inertia_form_runs_and_is_repeatable(inertia):
    a = ipso(rastrigin, BOX, n_particles=10, max_iter=15, rng=12, inertia=inertia)
    b = ipso(rastrigin, BOX, n_particles=10, max_iter=15, rng=12, inertia=inertia)
    assert_array_equal(a.history.best, b.history.best)
    assert np.isfinite(a.fun)


def test_reflect_boundary_mirrors_and_reverses():
    options = PSOOptions(boundary="reflect", velocity_clamp=None, init_velocity=3.0)
    swarm = Swarm([[0.0, 1.0]], n_particles=40, max_iter=1, options=options, rng=13)
    swarm.step(sphere)
    before = swarm.state
    rows = np.array(swarm.ask())
    swarm.tell(sphere(rows))
    after = swarm.state
    assert np.all((rows >= 0) & (rows <= 1))
    flipped = np.sign(after.v) != np.sign(before.v)
    assert flipped.any()  # some particles bounced


@pytest.mark.parametrize(
    "kw",
    [
        {"w_max": float("nan")},
        {"w_min": 1.0, "w_max": 0.5},
        {"c2": -0.1},
        {"velocity_clamp": -1.0},
        {"init_velocity": -0.1},
        {"boundary": "periodic"},
        {"inertia": "random"},
        {"acceleration": "tvac2"},
        {"epsilon": -1.0},
        {"epsilon": float("nan")},
        {"mutation_scale": 0.0},
        {"escape": "yes"},
        # c1 would run from 1.0 to -0.4 (checked when a time-varying form uses it)
        {"acceleration": "tvac", "c1_start": 1.0, "c1_change": -1.4},
        {"acceleration": "literal", "c2_start": 0.5, "c2_change": -1.0},
    ],
)
def test_invalid_options(kw):
    with pytest.raises(InvalidParameterError):
        IPSOOptions(**kw)


def test_options_type_must_match_the_function():
    with pytest.raises(InvalidParameterError, match="IPSOOptions"):
        ipso(sphere, BOX, options=PSOOptions())
    with pytest.raises(InvalidParameterError, match="PSOOptions"):
        pso(sphere, BOX, options=IPSOOptions())
    with pytest.raises(InvalidParameterError, match="chaotic_init"):
        pso(sphere, BOX, chaotic_init=False)


def test_defaults_are_the_amended_variant():
    o = IPSOOptions()
    assert (o.acceleration, o.c1, o.c2) == ("constant", 2.0, 2.0)
    assert (o.epsilon, o.escape, o.mutation, o.mutation_scale) == (math.inf, False, True, 0.5)
    assert o.chaotic_init and o.inertia == "adaptive" and (o.w_max, o.w_min) == (0.9, 0.4)
    assert (o.velocity_clamp, o.init_velocity, o.boundary) == (0.2, 0.2, "clip")
    for t in (0, 57, 200):
        assert o.accelerations(t, 200) == (2.0, 2.0)
    # The gate opens at every iteration (delta2 <= 1 < inf), so the mutation runs every time.
    res = ipso(sphere, BOX, n_particles=8, max_iter=12, rng=1)
    assert res.n_escapes == 12 and res.nfev == 8 * 13 + 12
    # amended() is an alias of the defaults.
    assert IPSOOptions.amended() == o
    assert IPSOOptions.amended(chaotic_init=False) == IPSOOptions(chaotic_init=False)
    assert dataclasses.replace(o, epsilon=0.01).epsilon == 0.01
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.c1 = 3.0  # type: ignore[misc]


def test_paper_preset_follows_its_formulas():
    """docs/optim.md, presets: c1 = 3 - 1.4 t/T (3 -> 1.6), c2 = 1.5 + 1.6 t/T (1.5 -> 3.1),
    epsilon = 1e-2, escape followed by the gbest mutation (scale 0.5)."""
    o = IPSOOptions.paper()
    T = 200
    assert_allclose(o.accelerations(0, T), (3.0, 1.5), rtol=0, atol=1e-15)
    assert_allclose(o.accelerations(T, T), (1.6, 3.1), rtol=0, atol=1e-15)
    for t in (1, 50, 123, 199):
        assert_allclose(o.accelerations(t, T), (3.0 - 1.4 * t / T, 1.5 + 1.6 * t / T), rtol=1e-15)
    assert o.acceleration == "tvac" and o.epsilon == 1e-2 and o.escape is True
    assert o.mutation is True and o.mutation_scale == 0.5
    assert o.chaotic_init is True and o.inertia == "adaptive" and (o.w_max, o.w_min) == (0.9, 0.4)
    # It differs from the defaults in exactly the three amended fields.
    diff = {
        f.name
        for f in dataclasses.fields(o)
        if getattr(o, f.name) != getattr(IPSOOptions(), f.name)
    }
    assert diff == {"acceleration", "epsilon", "escape"}
    # Overrides, validated like any option.
    assert IPSOOptions.paper(escape=False).escape is False
    assert IPSOOptions.paper(escape=False).acceleration == "tvac"
    with pytest.raises(InvalidParameterError, match="unknown option"):
        IPSOOptions.paper(not_a_field=1)
    with pytest.raises(InvalidParameterError):
        IPSOOptions.paper(epsilon=-1.0)
    # The preset runs and is repeatable.
    a = ipso(rastrigin, BOX, n_particles=10, max_iter=15, rng=2, options=o)
    b = ipso(rastrigin, BOX, n_particles=10, max_iter=15, rng=2, options=IPSOOptions.paper())
    assert_array_equal(a.history.best, b.history.best)


def test_state_round_trip_and_errors(tmp_path):
    swarm = Swarm(BOX, n_particles=6, max_iter=10, options=IPSOOptions(), rng=14)
    for _ in range(4):
        swarm.step(sphere)
    state = swarm.state
    path = tmp_path / "s.npz"
    state.save(path)
    loaded = SwarmState.load(path)
    assert loaded.options == state.options and loaded.rng_states == state.rng_states
    assert loaded.nit == 3  # the first step evaluates the initial swarm
    for name in ("x", "v", "f", "pbest_x", "gbest_f", "hist_best", "hist_escaped"):
        assert_array_equal(getattr(loaded, name), getattr(state, name))
    # Between ask() and tell() the random numbers of the move are drawn: no state then.
    swarm.ask()
    with pytest.raises(InvalidParameterError, match="between iterations"):
        _ = swarm.state
    with pytest.raises(ShapeError):
        swarm.tell(np.zeros(3))
    swarm.tell(sphere(np.array(swarm.ask())))
    with pytest.raises(InvalidParameterError, match="pending ask"):
        swarm.tell(np.zeros(7))
    swarm.run(sphere)
    with pytest.raises(InvalidParameterError, match="done"):
        swarm.ask()
    (tmp_path / "junk.npz").write_bytes(b"not a state")
    with pytest.raises(InvalidParameterError, match="not a readable"):
        SwarmState.load(tmp_path / "junk.npz")
    with pytest.raises(InvalidParameterError):
        SwarmState.load(tmp_path / "missing.npz")
    with pytest.raises(HoctlError, match="cannot write"):  # a file where a folder should be
        state.save(tmp_path / "junk.npz" / "s.npz")
    state.save(tmp_path / "new-folder" / "s.npz")  # a missing folder is created
    assert SwarmState.load(tmp_path / "new-folder" / "s.npz").nit == state.nit


def test_batch_state_select_and_resume():
    seeds = [21, 22, 23]
    batch = Swarm(BOX, n_particles=6, max_iter=12, options=IPSOOptions(), rngs=seeds)
    for _ in range(5):
        batch.step(sphere)
    one = Swarm.from_state(batch.state.select(1)).run(sphere).result()
    alone = ipso(sphere, BOX, n_particles=6, max_iter=12, rng=22)
    assert_array_equal(one.x, alone.x)
    assert_array_equal(one.history.best, alone.history.best)
    with pytest.raises(InvalidParameterError, match="select"):
        hoctl.optim.resume(sphere, batch.state)
    with pytest.raises(InvalidParameterError):
        batch.state.select(3)


def test_rng_and_rngs_are_exclusive_and_distinct():
    with pytest.raises(InvalidParameterError):
        Swarm(BOX, rng=1, rngs=[1, 2])
    g = np.random.default_rng(1)
    with pytest.raises(InvalidParameterError, match="twice"):
        Swarm(BOX, rngs=[g, g])
    with pytest.raises(InvalidParameterError):
        Swarm(BOX, rngs=[])
    with pytest.raises(InvalidParameterError):
        Swarm(BOX, rngs=5)
    # Any iterable of seeds works, e.g. a NumPy array.
    a = Swarm(BOX, n_particles=4, max_iter=3, rngs=np.array([7, 8])).run(sphere).results()
    b = Swarm(BOX, n_particles=4, max_iter=3, rngs=[7, 8]).run(sphere).results()
    assert [r.fun for r in a] == [r.fun for r in b]


def test_scipy_bounds_object():
    from scipy.optimize import Bounds

    a = pso(sphere, Bounds([-1, -2], [1, 2]), n_particles=5, max_iter=5, rng=0)
    b = pso(sphere, [(-1, 1), (-2, 2)], n_particles=5, max_iter=5, rng=0)
    assert_array_equal(a.x, b.x)
