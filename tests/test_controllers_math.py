"""The control laws against their formulas (docs/controllers.md)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hoctl.controllers import (
    HOSMC,
    HOSMCNNA,
    SMC,
    RBFNetwork,
    RefSample,
    sig,
    super_twisting_lyapunov,
)
from hoctl.trajectories import paper_reference


def test_sig():
    x = np.array([-4.0, -0.25, 0.0, 0.25, 4.0])
    assert_allclose(sig(x, 0.5), [-2.0, -0.5, 0.0, 0.5, 2.0])
    assert sig(np.array([0.0]), 0.3)[0] == 0.0


def test_super_twisting_lyapunov_known_values():
    P = super_twisting_lyapunov(1.5, 1.1, 1.0)
    assert_allclose(P, [[2.1333, -1.0], [-1.0, 1.6515]], atol=1e-3)
    A = np.array([[-0.75, 0.5], [-1.1, 0.0]])
    assert_allclose(A.T @ P + P @ A, -np.eye(2), atol=1e-12)


def test_rbf_lyapunov_matrix():
    net = RBFNetwork(3)
    lam = np.array([[0.0, 1.0], [-30.0, -50.0]])
    assert_allclose(lam.T @ net.P + net.P @ lam, -500 * np.eye(2), atol=1e-9)
    assert np.linalg.eigvalsh(net.P).min() > 0


def test_rbf_features():
    net = RBFNetwork(2, width=0.2)
    h = net.features(np.array([0.0, 0.05]), np.array([0.0, 0.05]))
    assert h.shape == (2, 7)
    assert h[0, 3] == pytest.approx(1.0)  # centre (0, 0)
    assert h[1, 4] == pytest.approx(1.0)  # centre (0.05, 0.05)
    assert h[0, 0] == pytest.approx(np.exp(-(0.15**2 + 0.15**2) / 0.04))
    wide = RBFNetwork(1, width=0.2, width_factor="2b2").features(np.zeros(1), np.zeros(1))
    assert wide[0, 0] == pytest.approx(np.exp(-(0.15**2 + 0.15**2) / 0.08))
    liu = RBFNetwork(1, centers="liu").features(np.zeros(1), np.zeros(1))
    assert liu.min() > 0.95  # the network is an adaptive bias


def test_smc_law(arm):
    c = SMC(arm, c=10.0, epsilon=2.0, uncertainty="paper")
    q, dq = np.array([0.1, -0.2, 0.05]), np.array([0.3, 0.1, -0.4])
    ref = RefSample(np.zeros(3), np.array([0.1, 0.1, 0.1]), np.array([0.5, -0.5, 0.0]))
    c.reset(t=0.0, q=q, dq=dq, ref=ref, dt=1e-3)
    tau = c.compute(0.0, q, dq, ref)
    e, de = q - ref.q, dq - ref.dq
    s = 10 * e + de
    expected = arm.mass_matrix(q) @ (ref.ddq - 10 * de - 2.0 * np.sign(s))
    assert_allclose(tau, expected, atol=1e-9)
    assert_allclose(c.signals()["s"], s)


def test_hosmc_first_step_law(arm):
    c = HOSMC(arm, a1=20.0, a2=10.0, k1=0.5, uncertainty="exact")
    assert_allclose(c.k2, 2 * 0.5 / 1.5)
    q, dq = np.array([0.09, 0.09, 0.09]), np.zeros(3)
    ref = RefSample(*paper_reference()(0.0))
    c.reset(t=0.0, q=q, dq=dq, ref=ref, dt=1e-3)
    tau = c.compute(0.0, q, dq, ref)
    e, de = q - ref.q, dq - ref.dq
    u_nom = -20 * sig(e, 0.5) - 10 * sig(de, 2 / 3)
    # σ(0) = 0 for the integral sliding variable, u_ast(0) = 0: u = u_nom
    assert_allclose(c.signals()["sigma"], 0.0)
    expected = arm.inverse_dynamics(q, dq, ref.ddq + u_nom)
    assert_allclose(tau, expected, atol=1e-9)


@pytest.mark.parametrize("adapt", ["shtessel", "moreno", "none"])
def test_adaptive_gains_stay_within_projection(arm, adapt):
    from hoctl.paper import paper_scenario

    c = HOSMC(arm, adapt=adapt, alpha_bounds=(0.2, 4.0), beta_bounds=(0.2, 6.0))
    r = paper_scenario(T=3.0).run(c)
    for key, (lo, hi) in (("alpha", (0.2, 4.0)), ("beta", (0.2, 6.0))):
        assert r.signals[key].min() >= lo - 1e-12 and r.signals[key].max() <= hi + 1e-12
    if adapt == "none":
        assert np.ptp(r.signals["alpha"]) == 0.0


def test_weight_law_moves_fhat_toward_f(arm):
    """Sign of the adaptive law: with the true f unknown (paper mode), f̂ approaches f."""
    from hoctl.paper import paper_scenario

    scenario = paper_scenario(T=6.0)
    result = scenario.run("hosmc-nna")
    fhat = result.signals["fhat"]
    # true f = −M⁻¹(C q̇ + G) and d = −M⁻¹ τ_d along the run
    f = np.array(
        [
            -np.linalg.solve(arm.mass_matrix(q), arm.nonlinear_effects(q, v) + td)
            for q, v, td in zip(result.q, result.dq, result.tau_d, strict=True)
        ]
    )
    late = result.t >= 4.0
    # joint 2 carries the gravity: f ≈ −3.8 rad/s²; starting from Ŵ(0) = 0 the estimate gets there
    err_start = np.abs(f[0, 1] - fhat[0, 1])
    err_late = np.abs(f[late, 1] - fhat[late, 1]).max()
    assert err_start > 3.0
    assert err_late < 0.1 * err_start
    # flipping the sign of the law makes it diverge from f
    wrong = HOSMCNNA(arm, gamma=50.0)
    wrong.network.gamma = -wrong.network.gamma
    bad = scenario.replace(T=2.0).run(wrong)
    if not bad.diverged:
        k = bad.t >= 1.0
        f_bad = f[: bad.t.size]
        assert np.abs(f_bad[k, 1] - bad.signals["fhat"][k, 1]).mean() > err_late


def test_weights_stay_bounded(arm):
    from hoctl.paper import paper_scenario

    r = paper_scenario(T=10.0).run("hosmc-nna")
    norms = r.signals["W_norm"]
    assert np.all(np.isfinite(norms))
    late = r.t >= 5.0
    assert norms[late].max() < 2 * norms[r.t >= 2.0].max() + 1.0
    # settled: the last 5 s change the weights little
    assert np.ptp(norms[late], axis=0).max() < 0.5


def test_weight_bound_projects(arm):
    from hoctl.paper import paper_scenario

    r = paper_scenario(T=2.0).run(HOSMCNNA(arm, weight_bound=1.0))
    assert r.signals["W_norm"].max() <= 1.0 + 1e-9


def test_initial_weights_are_used(arm):
    W0 = np.full((3, 7), 0.5)
    c = HOSMCNNA(arm, W0=W0)
    ref = RefSample(*paper_reference()(0.0))
    c.reset(t=0.0, q=np.zeros(3), dq=np.zeros(3), ref=ref, dt=1e-3)
    c.compute(0.0, np.zeros(3), np.zeros(3), ref)
    h = c.network.features(np.zeros(3), np.zeros(3) - ref.dq)
    assert_allclose(c.signals()["fhat"], (W0 * h).sum(-1))
    batch = HOSMCNNA(arm, W0=np.stack([W0, -W0]))
    batch.reset(t=0.0, q=np.zeros((2, 3)), dq=np.zeros((2, 3)), ref=ref, dt=1e-3)
    batch.compute(0.0, np.zeros((2, 3)), np.zeros((2, 3)), ref)
    fh = batch.signals()["fhat"]
    assert_allclose(fh[0], -fh[1])
