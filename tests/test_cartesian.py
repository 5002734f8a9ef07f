"""Cartesian references: task-space paths, their IK into joint references, Cartesian scenarios
and the task-space metrics."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

import hoctl
from hoctl import metrics
from hoctl.cli import main
from hoctl.scenario import CircleSection, LineSection, Scenario, scenario_from_dict
from hoctl.trajectories import (
    CartesianReference,
    Circle,
    IKError,
    Line,
    ViaPoses,
    ready_posture,
    solve_pose,
)

#: Bent, well-conditioned start postures.
UR5_Q = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
PANDA_Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def _samples(T):
    return np.linspace(0.0, T, round(T / 1e-3) + 1)  # the simulator's 1 kHz control instants


def _tracking(robot, ref, T):
    """Largest distance [m] of the tool (FK of the joint reference) from the path, and largest
    orientation error [rad], at every 1 kHz sample; the velocity error [m/s]."""
    t = _samples(T)
    q, dq, _ = ref(t)
    S = ref.path.evaluate(t)
    pose = robot.frame_pose(q, ref.frame)
    dist = np.linalg.norm(pose[:, :3, 3] - S.p, axis=1).max()
    rot = 0.0
    if S.R is not None:
        M = np.swapaxes(S.R, 1, 2) @ pose[:, :3, :3]
        rot = np.arccos(np.clip(0.5 * (np.trace(M, axis1=1, axis2=2) - 1), -1, 1)).max()
    vel = np.linalg.norm(robot.frame_velocity(q, dq, ref.frame)[:, :3] - S.v, axis=1).max()
    return dist, rot, vel


@pytest.mark.parametrize(("name", "q0"), [("ur5", UR5_Q), ("panda7", PANDA_Q)])
def test_a_10_cm_circle_is_tracked_to_a_micrometre(request, name, q0):
    robot = request.getfixturevalue(name)
    ref = CartesianReference(robot, Circle(radius=0.1, period=4.0), T=5.0, q_start=q0)
    dist, rot, vel = _tracking(robot, ref, 5.0)
    assert dist <= 1e-6 and rot <= 1e-6  # position [m] and the held orientation [rad]
    assert vel <= 1e-4  # the spline's derivative against the path's velocity [m/s]
    assert ref.path.orientation is not None  # six joints or more: the orientation is held
    np.testing.assert_allclose(ref(0.0)[0], q0, atol=1e-9)  # starts at the start posture


def test_the_reference_is_consistent_and_continuous(panda7):
    """q̇_d and q̈_d are the derivatives of q_d (the spline's), and nothing jumps."""
    ref = CartesianReference(panda7, Circle(radius=0.1, period=2.0), T=3.0, q_start=PANDA_Q)
    t = _samples(3.0)
    q, dq, ddq = ref(t)
    h = 1e-6
    qp, dqp, _ = ref(np.clip(t + h, 0, 3.0))
    qm, dqm, _ = ref(np.clip(t - h, 0, 3.0))
    inner = slice(1, -1)
    np.testing.assert_allclose(((qp - qm) / (2 * h))[inner], dq[inner], atol=1e-6)
    np.testing.assert_allclose(((dqp - dqm) / (2 * h))[inner], ddq[inner], atol=1e-4)
    assert np.abs(np.diff(q, axis=0)).max() < 5e-3  # 1 ms apart: no jump
    # the ramp starts the tool from rest
    np.testing.assert_allclose(dq[0], 0.0, atol=1e-3)


@pytest.mark.slow
def test_the_posture_task_keeps_a_redundant_arm_near_its_start(panda7):
    """Panda's one redundant degree of freedom: the posture task's solution is nearer the start
    posture than the pure (no posture) one, which drifts along the self-motion."""
    from hoctl.trajectories import IKOptions

    path = Circle(radius=0.1, period=4.0, ramp=0.5)
    T = 4.25  # one full turn: the ramp's half second counts half
    with_posture = CartesianReference(panda7, path, T=T, q_start=PANDA_Q)
    drift = CartesianReference(
        panda7, path, T=T, q_start=PANDA_Q, options=IKOptions(posture_gain=1e-12)
    )
    d_posture = np.abs(with_posture.knots - PANDA_Q).max()
    d_free = np.abs(drift.knots - PANDA_Q).max()
    assert d_posture < d_free
    # after one full turn the posture-task solution returns to where it started
    np.testing.assert_allclose(with_posture.knots[-1], with_posture.knots[0], atol=1e-6)


def test_a_line_and_via_poses(ur5, arm):
    ref = CartesianReference(arm, Line(end=[0.35, 0.1, 0.3], duration=2.0), T=3.0)
    dist, _, _ = _tracking(arm, ref, 3.0)
    assert dist <= 1e-6 and ref.path.orientation is None  # 3 joints: position only
    np.testing.assert_allclose(arm.frame_position(ref(3.0)[0]), [0.35, 0.1, 0.3], atol=1e-9)
    p0 = ur5.frame_position(UR5_Q)
    R0 = ur5.frame_pose(UR5_Q)[:3, :3]
    import pinocchio as pin

    R1 = R0 @ pin.exp3(np.array([0.0, 0.0, 0.3]))  # turn the tool 0.3 rad about its z axis
    steps = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.05, 0.05, 0.0]])
    via = ViaPoses(times=[0.0, 1.0, 2.0], positions=p0 + steps, orientations=[R0, R0, R1])
    ref = CartesianReference(ur5, via, T=2.5, q_start=UR5_Q)
    dist, rot, _ = _tracking(ur5, ref, 2.5)
    assert dist <= 1e-6 and rot <= 1e-6
    np.testing.assert_allclose(ur5.frame_pose(ref(2.5)[0])[:3, :3], R1, atol=1e-8)


def test_an_unreachable_circle_is_refused_with_the_time_and_pose(ur5):
    with pytest.raises(
        IKError, match=r"leaves the reachable workspace .*at t = .* s \(tool target"
    ):
        CartesianReference(ur5, Circle(centre=[1.5, 0.0, 0.3]), T=4.0, q_start=UR5_Q)
    with pytest.raises(IKError, match=r"jumps by .* rad between two knots .*edge of the workspace"):
        CartesianReference(ur5, Circle(radius=2.0, period=4.0), T=4.0, q_start=UR5_Q)


def test_a_circle_beyond_a_joint_limit_is_refused(arm):
    with pytest.raises(IKError, match=r"needs joint joint3 at .* beyond its limits") as info:
        CartesianReference(arm, Circle(radius=0.1, period=4.0), T=4.0, q_start=[0.0, 0.5, -1.0])
    assert 0.0 < info.value.t < 4.0 and info.value.target.shape == (3,)


def test_a_singular_start_is_refused_and_ready_posture_leaves_it(ur5):
    with pytest.raises(IKError, match=r"start posture .* is singular"):
        CartesianReference(ur5, Circle(radius=0.1), T=2.0, q_start=np.zeros(6))
    q = ready_posture(ur5, np.zeros(6))
    assert np.linalg.svd(ur5.jacobian(q), compute_uv=False)[-1] >= 0.05
    lo, hi = ur5.position_limits
    assert np.all((q > lo) & (q < hi))
    np.testing.assert_array_equal(ready_posture(ur5, UR5_Q), UR5_Q)  # already well conditioned


def test_solve_pose_reaches_a_pose(ur5):
    target = ur5.frame_pose(UR5_Q + 0.2)
    q, err, sigma = solve_pose(ur5, target[:3, 3], target[:3, :3], UR5_Q)
    assert err < 1e-10 and sigma > 1e-3
    np.testing.assert_allclose(ur5.frame_pose(q), target, atol=1e-9)


def test_bad_paths_and_times(arm):
    with pytest.raises(hoctl.InvalidParameterError, match="radius must be a positive"):
        CartesianReference(arm, Circle(radius=-0.1), T=1.0)
    with pytest.raises(hoctl.InvalidParameterError, match="plane must be one of"):
        CartesianReference(arm, Circle(plane="xw"), T=1.0)
    with pytest.raises(hoctl.InvalidParameterError, match="path must be a Line"):
        CartesianReference(arm, "circle", T=1.0)
    ref = CartesianReference(arm, Line(end=[0.35, 0.0, 0.3]), T=1.0)
    with pytest.raises(hoctl.InvalidParameterError, match=r"solved for t in \[0, 1\] s"):
        ref(1.5)


def test_hosmc_nna_keeps_the_ur5_tool_within_a_millimetre_of_a_circle(ur5):
    """The robot-aware UR5 scenario with a Cartesian circle (its zero posture is singular: the
    IK starts from the well-conditioned posture near it), the exact model."""
    scenario = Scenario.for_robot(
        ur5, reference=CircleSection(radius=0.1, period=4.0), T=3.0, uncertainty="exact"
    )
    result = scenario.run("hosmc-nna", ur5)
    assert not result.diverged
    assert metrics.ee_max_error(result, ur5, start=1.0) <= 1e-3
    pos, ang = metrics.ee_errors(result, ur5)
    assert pos.shape == (result.t.size, 3) and ang.shape == (result.t.size,)
    assert np.linalg.norm(pos[0]) > 1e-2  # the initial joint error moves the tool by centimetres


def test_task_metrics_of_a_batch_match_single_runs(arm):
    from hoctl.paper import paper_scenario

    sc = paper_scenario(T=1.0)
    single = sc.run("smc", arm)
    Q0 = np.stack([single.q[0]] * 2)
    batch = sc.run("smc", arm, batch=2, q0=Q0, dq0=np.zeros_like(Q0))
    np.testing.assert_allclose(metrics.ee_rmse(batch, arm), [metrics.ee_rmse(single, arm)] * 2)
    assert metrics.ee_max_error(single, arm, start=0.5) >= 0.0
    summary = metrics.task_summary(single, arm, late_start=0.5)
    assert summary["frame"] == "tool" and summary["ee_rmse"] == metrics.ee_rmse(single, arm)


def test_scenario_file_and_cli_circle(tmp_path, capsys):
    sc = scenario_from_dict(
        {"robot": {"name": "ur5"}, "T": 2.0, "uncertainty": "exact",
         "reference": {"type": "circle", "radius": 0.05, "plane": "xz", "period": 2.0}},
        source="test.toml",
    )  # fmt: skip
    assert isinstance(sc.reference, CircleSection) and sc.reference.plane == "xz"
    pickle.loads(pickle.dumps(sc))  # the tuner's workers get scenarios by pickle
    code = main(
        ["simulate", "--robot", "ur5", "--reference", "circle", "--reference-param",
         "radius=0.05", "--controller", "hosmc", "--T", "2", "--uncertainty", "exact",
         "--json"]
    )  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["task_space"]["frame"] == "tool0"
    assert out["task_space"]["units"]["ee_rmse"] == "mm"
    assert out["task_space"]["ee_max_error_late"] < 1.0  # [mm]
    line = scenario_from_dict({"reference": {"type": "line", "displacement": [0.0, 0.0, 0.05]}})
    assert isinstance(line.reference, LineSection)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"type": "circle", "radius": -1}, "reference.radius must be > 0"),
        ({"type": "circle", "plane": "ab"}, "reference.plane must be"),
        ({"type": "circle", "centre": [1, 2]}, "reference.centre must be 3 numbers"),
        ({"type": "circle", "orientation": "fixed"}, "reference.orientation must be one of"),
        ({"type": "circle", "radiuss": 0.1}, "unknown key 'reference.radiuss'"),
        ({"type": "line", "displacement": [1, 2]}, "reference.displacement must be 3 numbers"),
        ({"type": "spiral"}, "must be 'sinusoid', 'quintic', 'via_points', 'circle' or 'line'"),
    ],
)
def test_bad_cartesian_reference_tables(table, message):
    with pytest.raises(hoctl.InvalidParameterError, match=message):
        scenario_from_dict({"reference": table}, source="bad.toml")


def test_cli_reference_param_needs_a_reference(capsys):
    assert main(["simulate", "--reference-param", "radius=0.1"]) == 2
    assert "--reference-param needs --reference TYPE" in capsys.readouterr().err
