"""Rigid-body dynamics identities on real arms, and the paper's closed-form model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose

from hoctl.paper.arm import A1, A2, A3, B1, B2, I1, I2, I3, L2, M1, M2, M3
from hoctl.paper.arm import coriolis_times_velocity as paper_Cdq
from hoctl.paper.arm import gravity as paper_G
from hoctl.paper.arm import mass_matrix as paper_M
from hoctl.paper.arm import mass_matrix_derivative as paper_dM

ROBOTS = ("three_joint_arm", "ur5", "panda7", "continuous")


def random_state(robot, rng, batch=None):
    shape = (robot.nv,) if batch is None else (batch, robot.nv)
    lo, hi = robot.position_limits
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    q = lo + (hi - lo) * rng.random(shape)
    return q, rng.uniform(-2, 2, shape), rng.uniform(-3, 3, shape)


# ---------------------------------------------------------------- the paper's closed form
def test_paper_christoffel_helper_matches_finite_difference():
    """The hand-derived ∂M/∂q used by the closed form is itself checked."""
    q = np.array([0.2, -0.4, 0.9])
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (paper_M(q + e) - paper_M(q - e)) / (2 * h)
        assert_allclose(paper_dM(q)[k], fd, atol=1e-8)


def test_three_joint_arm_matches_paper_closed_form(arm):
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 3)
        dq = rng.uniform(-3, 3, 3)
        assert_allclose(arm.mass_matrix(q), paper_M(q), rtol=0, atol=1e-9)
        assert_allclose(arm.gravity(q), paper_G(q), rtol=0, atol=1e-9)
        assert_allclose(arm.nonlinear_effects(q, dq) - arm.gravity(q), paper_Cdq(q, dq), atol=1e-9)
        assert_allclose(arm.coriolis_matrix(q, dq) @ dq, paper_Cdq(q, dq), atol=1e-9)


def test_three_joint_arm_reference_values(arm):
    """Known numbers: at q = 0 the arm is horizontal and stretched out."""
    assert arm.nv == arm.nq == 3
    assert arm.joint_names == ("joint1", "joint2", "joint3")
    assert_allclose(arm.armature, [I1, I2, I3])
    assert_allclose(arm.gravity_vector, [0, 0, -9.8])
    assert_allclose(arm.gravity(np.zeros(3)), [0.0, B1 + B2, B2], atol=1e-12)
    assert_allclose(arm.mass_matrix(np.zeros(3))[0, 0], I1 + A1 + A2 + 2 * A3, atol=1e-12)
    # arm pointing straight up (q2 = π/2): no gravity torque
    assert_allclose(arm.gravity(np.array([0.3, np.pi / 2, 0.0])), 0.0, atol=1e-12)


# ---------------------------------------------------------------- identities on several arms
@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matrix_symmetric_positive_definite(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, _, _ = random_state(robot, rng)
        M = robot.mass_matrix(q)
        assert M.shape == (robot.nv, robot.nv)
        assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("name", ROBOTS)
def test_gravity_and_coriolis_from_rnea(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(2)
    zero = np.zeros(robot.nv)
    for _ in range(20):
        q, dq, _ = random_state(robot, rng)
        G = robot.gravity(q)
        assert_allclose(G, robot.inverse_dynamics(q, zero, zero), atol=1e-10)
        assert_allclose(
            robot.coriolis_matrix(q, dq) @ dq, robot.inverse_dynamics(q, dq, zero) - G, atol=1e-9
        )
        assert_allclose(
            robot.nonlinear_effects(q, dq), robot.inverse_dynamics(q, dq, zero), atol=1e-10
        )


@pytest.mark.parametrize("name", ROBOTS)
def test_mdot_equals_c_plus_ct(robots, name):
    """Ṁ = C + Cᵀ (skew-symmetry of Ṁ − 2C), Ṁ by central finite difference along q̇."""
    robot = robots[name]
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(10):
        q, dq, _ = random_state(robot, rng)
        Mdot = (robot.mass_matrix(q + h * dq) - robot.mass_matrix(q - h * dq)) / (2 * h)
        C = robot.coriolis_matrix(q, dq)
        scale = max(1.0, np.abs(Mdot).max())
        assert_allclose(Mdot, C + C.T, atol=1e-6 * scale)


@pytest.mark.parametrize("name", ROBOTS)
def test_forward_inverts_inverse_dynamics(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(4)
    for _ in range(20):
        q, dq, ddq = random_state(robot, rng)
        tau = robot.inverse_dynamics(q, dq, ddq)
        assert_allclose(robot.forward_dynamics(q, dq, tau), ddq, atol=1e-8)
        # and M q̈ + h = τ
        assert_allclose(robot.mass_matrix(q) @ ddq + robot.nonlinear_effects(q, dq), tau, atol=1e-8)


@pytest.mark.parametrize("name", ROBOTS)
def test_armature_on_mass_matrix_diagonal(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(5)
    q, _, _ = random_state(robot, rng)
    extra = np.linspace(0.1, 0.7, robot.nv)
    heavier = robot.with_armature(robot.armature + extra)
    assert_allclose(heavier.mass_matrix(q) - robot.mass_matrix(q), np.diag(extra), atol=1e-12)
    # forward dynamics uses the armature too
    dq = rng.uniform(-1, 1, robot.nv)
    ddq = rng.uniform(-1, 1, robot.nv)
    tau = heavier.inverse_dynamics(q, dq, ddq)
    assert_allclose(heavier.forward_dynamics(q, dq, tau), ddq, atol=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("batch", [1, 7, 50])
def test_batch_equals_per_state(robots, name, batch):
    robot = robots[name]
    rng = np.random.default_rng(6 + batch)
    Q, V, A = random_state(robot, rng, batch=batch)
    T = robot.inverse_dynamics(Q, V, A)
    assert T.shape == (batch, robot.nv)
    for i in range(batch):
        assert_allclose(T[i], robot.inverse_dynamics(Q[i], V[i], A[i]), atol=1e-10)
    acc = robot.forward_dynamics(Q, V, T)
    assert acc.shape == (batch, robot.nv)
    assert_allclose(acc, A, atol=1e-8)
    checks = {
        "mass_matrix": (robot.mass_matrix(Q), lambda i: robot.mass_matrix(Q[i])),
        "gravity": (robot.gravity(Q), lambda i: robot.gravity(Q[i])),
        "nle": (robot.nonlinear_effects(Q, V), lambda i: robot.nonlinear_effects(Q[i], V[i])),
        "coriolis": (robot.coriolis_matrix(Q, V), lambda i: robot.coriolis_matrix(Q[i], V[i])),
    }
    for key, (batched, single) in checks.items():
        assert batched.shape[0] == batch, key
        for i in range(batch):
            assert_allclose(batched[i], single(i), atol=1e-10, err_msg=key)


def test_batch_accepts_non_contiguous_input(arm):
    rng = np.random.default_rng(8)
    Q = rng.uniform(-1, 1, (3, 10)).T  # F-ordered (10, 3)
    V = np.asfortranarray(rng.uniform(-1, 1, (10, 3)))
    T = arm.nonlinear_effects(Q, V)
    for i in range(10):
        assert_allclose(T[i], arm.nonlinear_effects(np.ascontiguousarray(Q[i]), V[i]), atol=1e-12)


def test_outputs_are_independent_copies(arm):
    q1, q2 = np.zeros(3), np.array([0.1, 0.5, -0.3])
    M1 = arm.mass_matrix(q1)
    keep = M1.copy()
    arm.mass_matrix(q2)
    assert_allclose(M1, keep)


def test_continuous_joints_are_plain_angles(continuous_arm):
    robot = continuous_arm
    assert robot.nq == robot.nv == 2
    assert set(robot.description.continuous) == set(robot.joint_names)
    lo, hi = robot.position_limits
    assert np.all(np.isinf(lo)) and np.all(np.isinf(hi))
    # 2π-periodic in the angle, and far beyond ±π
    q = np.array([0.4, -1.1])
    for shift in (2 * np.pi, -4 * np.pi, 20 * np.pi):
        assert_allclose(robot.mass_matrix(q + shift), robot.mass_matrix(q), atol=1e-9)
        assert_allclose(robot.gravity(q + shift), robot.gravity(q), atol=1e-9)


def test_gravity_option_scales_gravity(arm):
    q = np.array([0.0, 0.3, 0.2])
    moon = arm.with_gravity(1.62)
    assert_allclose(moon.gravity(q), arm.gravity(q) * 1.62 / 9.8, atol=1e-12)
    zero_g = arm.with_gravity([0.0, 0.0, 0.0])
    assert_allclose(zero_g.gravity(q), 0.0, atol=1e-14)


def test_perturbed_masses(arm):
    q = np.array([0.2, 0.3, -0.4])
    heavy = arm.perturbed(mass_scale=1.25)
    # G is linear in the masses
    assert_allclose(heavy.gravity(q), 1.25 * arm.gravity(q), atol=1e-10)
    # M = armature + mass part, mass part scales
    scale_part = heavy.mass_matrix(q) - np.diag(heavy.armature)
    assert_allclose(scale_part, 1.25 * (arm.mass_matrix(q) - np.diag(arm.armature)), atol=1e-10)
    assert heavy.name != arm.name and arm.total_mass == pytest.approx(M1 + M2 + M3)


def test_perturbed_payload_adds_gravity_at_the_tool(arm):
    q = np.array([0.0, 0.0, 0.0])  # stretched out horizontally
    m = 2.0
    loaded = arm.perturbed(payload=m)
    # payload at the tool (l3 = 0.121 m beyond joint 3)
    dg = loaded.gravity(q) - arm.gravity(q)
    assert_allclose(dg, [0.0, m * 9.8 * (L2 + 0.121), m * 9.8 * 0.121], atol=1e-10)


def test_perturbed_random_masses_reproducible(ur5):
    a = ur5.perturbed(mass_std=0.1, rng=3)
    b = ur5.perturbed(mass_std=0.1, rng=3)
    c = ur5.perturbed(mass_std=0.1, rng=4)
    assert_allclose(a.body_masses, b.body_masses)
    assert not np.allclose(a.body_masses, c.body_masses)


# ---------------------------------------------------------------- property tests
finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(q=arrays(float, 3, elements=finite), dq=arrays(float, 3, elements=finite))
def test_property_energy_rate(arm, q, dq):
    """With τ = G (gravity compensation) the kinetic energy is conserved: q̇ᵀ(M q̈ + ½ Ṁ q̇) = 0."""
    ddq = arm.forward_dynamics(q, dq, arm.gravity(q))
    C = arm.coriolis_matrix(q, dq)
    Mdot = C + C.T
    power = dq @ (arm.mass_matrix(q) @ ddq + 0.5 * Mdot @ dq)
    assert abs(power) <= 1e-8 * max(1.0, dq @ dq) ** 1.5


@settings(max_examples=40, deadline=None)
@given(q=arrays(float, 6, elements=finite))
def test_property_ur5_mass_matrix_bounds(ur5, q):
    M = ur5.mass_matrix(q)
    eig = np.linalg.eigvalsh(M)
    assert eig.min() > 0
    assert_allclose(M, M.T, atol=1e-12)
