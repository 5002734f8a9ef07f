"""The engine runs whatever step rules the options build: standard PSO's, IPSO's, or a user's."""

from __future__ import annotations

import hashlib
import inspect
from dataclasses import dataclass

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import hoctl.optim.swarm
from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.optim import (
    IPSOOptions,
    IPSORules,
    PSOOptions,
    PSORules,
    Swarm,
    SwarmState,
    get_benchmark,
    ipso,
    ipso_batch,
    pso,
    pso_batch,
    sphere,
)
from hoctl.optim.options import options_from_dict, options_to_dict

BOX = np.array([[-5.0, 5.0], [-1.0, 3.0], [0.0, 10.0]])
CENTRE = BOX.mean(axis=1)


def test_the_engine_knows_no_variant():
    source = inspect.getsource(hoctl.optim.swarm)
    for word in ("IPSO", "ipso", "escape move", "mutation", "logistic", "chaotic"):
        assert word not in source, word


def test_each_options_class_builds_its_rules():
    assert type(Swarm(BOX, options=PSOOptions(), rng=0).rules) is PSORules
    assert type(Swarm(BOX, options=IPSOOptions(), rng=0).rules) is IPSORules
    assert type(Swarm(BOX, rng=0).rules) is PSORules  # no options: standard PSO


# ---------------------------------------------------------------- a variant of the user's own
class TowardsCentre(PSORules):
    """Start at the centre, draw one uniform per particle for the inertia, open the gate of every
    run, move the gated runs onto the centre and propose the centre as the global best."""

    inertia_draws = 1

    def __init__(self, *args) -> None:
        super().__init__(*args)
        self.seen_u: list[np.ndarray] = []

    def initial_positions(self, gen, n, d):
        return np.full((n, d), 0.5)

    def inertia(self, t, T, f, stats, u):
        self.seen_u.append(u.copy())
        return 0.5 * u[..., None]

    def gate(self, stats):
        return np.ones(stats.delta2.shape, dtype=bool)

    def gated_move(self, runs, x, v, gbest, xn, vn):
        for r in runs:
            xn[r] = (self.lo + self.hi) / 2

    def gated_candidates(self, runs, gbest, out):
        out[:] = (self.lo + self.hi) / 2
        return runs


@dataclass(frozen=True)
class TowardsCentreOptions(PSOOptions):
    def make_rules(self, gens, n_particles, dim, lo, hi):
        return TowardsCentre(self, gens, n_particles, dim, lo, hi)


def shifted_sphere(x):
    return sphere(x - CENTRE)


def test_a_rules_subclass_plugs_into_the_engine():
    swarm = Swarm(BOX, n_particles=4, max_iter=3, options=TowardsCentreOptions(), rngs=[1, 2])
    assert_array_equal(swarm.ask(), np.tile(CENTRE, (8, 1)))  # initial_positions
    swarm.tell(shifted_sphere(swarm.ask()))
    while not swarm.done:
        before = swarm.state
        rows = np.array(swarm.ask())
        assert rows.shape == (2 * 4 + 2, 3)  # the swarm's rows, then one candidate per run
        assert_array_equal(rows, np.tile(CENTRE, (10, 1)))  # gated_move and gated_candidates
        # The inertia's uniforms follow r1, r2 in each run's block (R, inertia_draws * n).
        u = swarm.rules.seen_u[-1]
        assert u.shape == (2, 4)
        for r in range(2):
            gen = np.random.Generator(np.random.PCG64())
            gen.bit_generator.state = before.rng_states[r]
            assert_array_equal(u[r], gen.random(2 * 4 * 3 + 4)[24:])
        swarm.tell(shifted_sphere(rows))
    res = swarm.results()
    assert [r.n_escapes for r in res] == [3, 3]  # the gate counts as the variance gate does
    assert [r.nfev for r in res] == [4 * 4 + 3] * 2
    assert [r.fun for r in res] == [0.0, 0.0] and res[0].method == "pso"
    assert_array_equal(res[1].history.escaped, [False, True, True, True])


def test_a_rules_subclass_survives_save_load_and_resume(tmp_path):
    opts = TowardsCentreOptions(c1=1.0)
    full = Swarm(BOX, n_particles=4, max_iter=3, options=opts, rng=5).run(shifted_sphere)
    part = Swarm(BOX, n_particles=4, max_iter=3, options=opts, rng=5)
    part.step(shifted_sphere)
    part.step(shifted_sphere)
    path = tmp_path / "s.npz"
    part.state.save(path)
    loaded = SwarmState.load(path)
    assert type(loaded.options) is TowardsCentreOptions and loaded.options == opts
    again = Swarm.from_state(loaded).run(shifted_sphere)
    assert_array_equal(again.result().history.best, full.result().history.best)
    assert again.result().nfev == full.result().nfev
    assert options_from_dict(options_to_dict(opts)) == opts


def test_options_types_are_found_by_name():
    assert type(options_from_dict({"type": "IPSOOptions", "epsilon": 0.5})) is IPSOOptions
    with pytest.raises(InvalidParameterError, match="unknown options type 'NoSuchOptions'"):
        options_from_dict({"type": "NoSuchOptions"})


def test_badly_behaved_rules_are_clear_errors():
    @dataclass(frozen=True)
    class NoRules(PSOOptions):
        def make_rules(self, gens, n_particles, dim, lo, hi):
            return object()

    with pytest.raises(InvalidParameterError, match="make_rules"):
        Swarm(BOX, options=NoRules(), rng=0)

    class WrongGate(PSORules):
        def gate(self, stats):
            return np.ones(5, dtype=bool)

    @dataclass(frozen=True)
    class WrongGateOptions(PSOOptions):
        def make_rules(self, gens, n_particles, dim, lo, hi):
            return WrongGate(self, gens, n_particles, dim, lo, hi)

    swarm = Swarm(BOX, n_particles=4, max_iter=3, options=WrongGateOptions(), rng=0)
    swarm.step(sphere)
    with pytest.raises(ShapeError, match="gate"):
        swarm.ask()
    with pytest.raises(InvalidParameterError, match="PSOOptions"):
        Swarm(BOX, options={"c1": 2.0}, rng=0)


# ---------------------------------------------------------------- repeatability fingerprint
def _digest(results) -> str:
    h = hashlib.sha256()
    for r in results:
        hist = r.history
        for a in (r.x, hist.best, hist.mean, hist.diversity, hist.delta2, hist.escaped):
            h.update(np.ascontiguousarray(a).tobytes())
        h.update(repr((r.fun, r.nfev, r.n_escapes)).encode())
    return h.hexdigest()[:16]


#: Digests of single runs (seed 3) and batches (seeds 4, 5, 6) on f4, D = 5, 10 particles,
#: 25 iterations, recorded before the engine was split into engine and rules, and again when the
#: diversity's sums became NumPy sums instead of einsum (so the compiled pass can follow their
#: order; only ``history.diversity`` changed, in its last bits). A change means the random draws
#: or the arithmetic changed: every result of every optimiser would differ. The compiled and the
#: NumPy passes (``HOCTL_COMPILED=0``) give these same digests.
FINGERPRINTS = {
    "pso": (PSOOptions(), "0506e5675281b6be", "339af1bfa46b78a9"),
    "pso/reflect-noclamp": (
        PSOOptions(boundary="reflect", velocity_clamp=None),
        "6f3843a9a6c2363f",
        "66da4e9fb4509c5e",
    ),
    "ipso": (IPSOOptions(), "30026834e383fc51", "82dd8bdff8507b63"),
    "ipso-paper": (IPSOOptions.paper(), "140ac085c3f41869", "4702e02d4f8f6cdb"),
    "ipso/aiwf": (IPSOOptions(inertia="aiwf"), "25eb909e9190321b", "0875f87aca9c305f"),
    "ipso/literal": (
        IPSOOptions(inertia="literal", acceleration="literal"),
        "73a56ee7197dfcdd",
        "50df39e13c6a4fcf",
    ),
    "ipso/escape-always": (
        IPSOOptions.paper(epsilon=np.inf),
        "8bbbb8d6fc073256",
        "00b51bea591bab99",
    ),
}


@pytest.mark.parametrize("name", list(FINGERPRINTS))
def test_results_are_those_recorded(name):
    options, one, many = FINGERPRINTS[name]
    single, batch = (ipso, ipso_batch) if isinstance(options, IPSOOptions) else (pso, pso_batch)
    b = get_benchmark("f4")
    kw = {"n_particles": 10, "max_iter": 25, "options": options}
    assert _digest([single(b.fun, b.bounds(5), rng=3, **kw)]) == one
    assert _digest(batch(b.fun, b.bounds(5), [4, 5, 6], **kw)) == many


def test_gates_open_in_some_runs_only_are_recorded():
    # Runs whose gates open at different iterations (the mutation of a part of the batch).
    options = IPSOOptions(epsilon=0.2, escape=True)
    box = [(-5, 5)] * 3
    res = ipso_batch(
        lambda x: 0.1 * sphere(x), box, [1, 2, 3, 4], n_particles=9, max_iter=25, options=options
    )
    assert [r.n_escapes for r in res] == [23, 22, 23, 23]
    assert _digest(res) == "28d1f1fecbcfdf09"
