"""Forward kinematics of Robot: against Pinocchio called directly and against finite differences,
on the paper's arm, UR5 and Panda; batches; bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import hoctl

ARMS = ["arm", "ur5", "panda7"]
REFS = ["local_world_aligned", "local", "world"]


@pytest.fixture(params=ARMS)
def robot(request):
    return request.getfixturevalue(request.param)


def _state(robot, seed):
    rng = np.random.default_rng(seed)
    lo, hi = robot.position_limits
    lo, hi = np.maximum(lo, -3.0), np.minimum(hi, 3.0)
    q = lo + (hi - lo) * rng.random(robot.nv)
    return q, rng.normal(size=robot.nv), rng.normal(size=robot.nv)


def test_the_tool_frame_is_the_tool_centre_point(arm, ur5, panda7):
    assert arm.tool_frame == "tool"
    assert ur5.tool_frame == "tool0"
    assert panda7.tool_frame == "panda_hand_tcp"
    for r in (arm, ur5, panda7):
        assert r.tool_frame in r.frames
        f = r.model.frames[r.frame_id()]
        assert f.parentJoint == r.model.njoints - 1  # carried by the last joint


@pytest.mark.parametrize("seed", [0, 1])
def test_pose_and_jacobian_equal_pinocchio(robot, seed):
    q, _, _ = _state(robot, seed)
    m = robot.model
    d = m.createData()
    fid = m.getFrameId(robot.tool_frame)
    pin.framesForwardKinematics(m, d, q)
    np.testing.assert_allclose(robot.frame_pose(q), d.oMf[fid].homogeneous, rtol=0, atol=1e-12)
    for ref in REFS:
        J = pin.computeFrameJacobian(m, d, q, fid, getattr(pin.ReferenceFrame, ref.upper()))
        np.testing.assert_allclose(robot.jacobian(q, reference=ref), J, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jacobian_equals_finite_differences(robot, seed):
    """Linear rows: ∂p/∂q; angular rows: the rotation vector of R(q + h eᵢ) R(q − h eᵢ)ᵀ / 2h (world
    axes), central differences: truncation ≈ h² ≈ 1e-12."""
    q, _, _ = _state(robot, seed)
    J = robot.jacobian(q)
    h = 1e-6
    for i in range(robot.nv):
        e = np.zeros(robot.nv)
        e[i] = h
        Tp, Tm = robot.frame_pose(q + e), robot.frame_pose(q - e)
        dp = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        w = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
        np.testing.assert_allclose(J[:3, i], dp, rtol=0, atol=1e-9)
        np.testing.assert_allclose(J[3:, i], w, rtol=0, atol=1e-9)


@pytest.mark.parametrize("ref", REFS)
def test_frame_velocity_is_the_jacobian_times_the_joint_velocity(robot, ref):
    q, dq, _ = _state(robot, 3)
    np.testing.assert_allclose(
        robot.frame_velocity(q, dq, reference=ref), robot.jacobian(q, reference=ref) @ dq,
        rtol=0, atol=1e-12,
    )  # fmt: skip


def test_frame_acceleration_is_the_derivative_of_the_velocity(robot):
    """Along q(t) = q + t q̇ + t²/2 q̈, the derivative at t = 0 of the origin's world velocity
    (and of ω) is the classical acceleration."""
    q, dq, ddq = _state(robot, 4)
    h = 1e-5

    def v(t):
        return robot.frame_velocity(q + t * dq + 0.5 * t * t * ddq, dq + t * ddq)

    np.testing.assert_allclose(
        robot.frame_acceleration(q, dq, ddq), (v(h) - v(-h)) / (2 * h), rtol=0, atol=1e-8
    )


def test_batches_equal_single_states(robot):
    states = [_state(robot, s) for s in range(3)]
    Q, DQ, DDQ = (np.array([s[i] for s in states]) for i in range(3))
    frame = robot.frames[len(robot.frames) // 2]  # another frame than the tool
    for b in range(3):
        q, dq, ddq = states[b]
        np.testing.assert_array_equal(robot.frame_pose(Q, frame)[b], robot.frame_pose(q, frame))
        np.testing.assert_array_equal(robot.jacobian(Q)[b], robot.jacobian(q))
        np.testing.assert_array_equal(robot.frame_velocity(Q, DQ)[b], robot.frame_velocity(q, dq))
        np.testing.assert_array_equal(
            robot.frame_acceleration(Q, DQ, DDQ)[b], robot.frame_acceleration(q, dq, ddq)
        )
    assert robot.frame_position(Q).shape == (3, 3)


def test_kinematics_do_not_disturb_the_dynamics(arm):
    """The kinematic calls use their own Pinocchio data."""
    q, dq, tau = _state(arm, 5)
    before = arm.forward_dynamics(q, dq, tau)
    arm.frame_velocity(q + 0.3, dq * 2)
    np.testing.assert_array_equal(arm.forward_dynamics(q, dq, tau), before)
    np.testing.assert_array_equal(arm.data.ddq, before)


def test_bad_frame_and_reference_are_refused(arm):
    q = np.zeros(arm.nv)
    with pytest.raises(hoctl.InvalidParameterError, match=r"no frame 'gripper'.*hoctl info"):
        arm.frame_pose(q, "gripper")
    with pytest.raises(hoctl.InvalidParameterError, match="reference must be one of"):
        arm.jacobian(q, reference="body")
    with pytest.raises(hoctl.ShapeError):
        arm.frame_pose(np.zeros(arm.nv + 1))
    with pytest.raises(hoctl.HoctlError, match="NaN"):
        arm.frame_pose(np.full(arm.nv, np.nan))
