"""The robot-aware default scenario: every joint's reference inside its position and velocity
limits, units per joint type, initial error and disturbance sized per joint."""

from __future__ import annotations

import numpy as np
import pytest

import hoctl

ARMS = ["ur5", "ur10", "panda", "kinova", "xarm7", "talos_arm", "double_pendulum", "z1"]


@pytest.mark.parametrize("name", ARMS)
def test_reference_stays_inside_the_limits(name):
    scenario = hoctl.Scenario.for_robot(name, T=20.0)
    robot = scenario.load_robot()
    ref = scenario.build_reference(robot)
    t = np.linspace(0.0, 20.0, 2001)
    q, dq, _ = ref(t)
    lo, hi = robot.position_limits
    err = np.broadcast_to(np.asarray(scenario.initial_error, dtype=float), (robot.nv,))
    assert np.all(q - err >= lo) and np.all(q + err <= hi)
    vmax = np.where(robot.velocity_limits > 0, robot.velocity_limits, np.inf)
    assert np.all(np.abs(dq) <= 0.5 * vmax + 1e-12)
    amp = np.asarray(scenario.reference.amplitude)
    assert np.all((amp > 0) & (amp <= 0.1 + 1e-12))
    np.testing.assert_allclose(err, 0.9 * amp)
    eff = robot.effort_limits
    dist = scenario.disturbance_for(robot)
    m_jj = np.diag(robot.mass_matrix(ref(0.0)[0]))
    expected = np.minimum(np.where(np.isfinite(eff), 0.01 * eff, np.inf), 0.5 * m_jj)
    np.testing.assert_allclose(dist(np.pi / 2), expected)


def test_prismatic_joints_get_metres():
    import tempfile
    from pathlib import Path

    from test_simulate_limits import SCARA  # the 4-dof arm with a [0, 0.3] m lift

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scara4.urdf"
        path.write_text(SCARA)
        scenario = hoctl.Scenario.for_robot(str(path), T=5.0, uncertainty="exact")
        robot = scenario.load_robot()
        amp = np.asarray(scenario.reference.amplitude)
        assert amp[2] == pytest.approx(0.02)  # 2 cm on the lift, 0.1 rad on the others
        assert amp[0] == pytest.approx(0.1)
        center = np.asarray(scenario.reference.offset)
        assert 0.02 + 0.018 < center[2] < 0.3 - 0.02 - 0.018
        result = scenario.run("computed-torque", robot=robot, T=1.0)
        assert not result.limits_violated and not result.diverged


def test_a_loaded_robot_gives_the_same_scenario(ur5):
    a = hoctl.Scenario.for_robot("ur5")
    b = hoctl.Scenario.for_robot(ur5)
    np.testing.assert_array_equal(a.reference.offset, b.reference.offset)
    assert b.robot == "ur5" and b.joints == ur5.joint_names


def test_cli_uses_it_for_other_robots_and_notes_the_gripper(capsys):
    import json

    from hoctl.cli import main

    code = main(
        [
            "simulate",
            "--robot",
            "panda",
            "--controller",
            "computed-torque",
            "--uncertainty",
            "exact",
            "--T",
            "1",
        ]
    )
    out = capsys.readouterr()
    assert code == 0 and "panda_finger_joint1" in out.err and "gripper joints locked" in out.err
    assert main(
        [
            "simulate",
            "--robot",
            "so100",
            "--fixed-base",
            "--controller",
            "pd",
            "--T",
            "0.5",
            "--json",
        ]
    ) in (0, 1)
    data = json.loads(capsys.readouterr().out)
    assert len(data["metrics"]["rmse"]) == 5
    assert main(["simulate", "--robot", "ur5", "--fixed-base", "--T", "0.5"]) == 2
    assert "has a fixed base already" in capsys.readouterr().err
