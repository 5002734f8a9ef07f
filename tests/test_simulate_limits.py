"""Joint limits in the simulator: references outside the limits are refused, runs that leave them
are flagged, and the divergence bound follows the joint type (rad or m)."""

from __future__ import annotations

import numpy as np
import pytest

import hoctl
from hoctl.trajectories import Constant, Sinusoid

SCARA = """<?xml version="1.0"?>
<robot name="scara4">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="3.0"/>
    <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.03" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="quill"><inertial><mass value="1.0"/>
    <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"><inertial><mass value="0.3"/>
    <inertia ixx="0.0005" iyy="0.0005" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="80" velocity="3"/></joint>
  <joint name="elbow" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="40" velocity="3"/></joint>
  <joint name="lift" type="prismatic"><parent link="l2"/><child link="quill"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 -1"/><limit lower="0" upper="0.3" effort="200" velocity="0.5"/></joint>
  <joint name="wrist" type="revolute"><parent link="quill"/><child link="tool"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def scara(tmp_path_factory):
    path = tmp_path_factory.mktemp("scara") / "scara4.urdf"
    path.write_text(SCARA)
    return hoctl.load_robot(path)


def test_joint_types(scara):
    assert scara.joint_types == ("revolute", "revolute", "prismatic", "revolute")


def test_a_reference_outside_the_limits_is_refused(scara):
    ctrl = hoctl.make_controller("computed-torque", scara, uncertainty="exact")
    ref = Sinusoid(0.1, 1.0, n=4)  # the lift joint goes to -0.1 m, below its 0 m stop
    with pytest.raises(
        hoctl.InvalidParameterError, match=r"limits of joint lift: q_d = -[0-9.e-]+ m at t = 3.14"
    ):
        hoctl.simulate(scara, ctrl, ref, T=5.0)
    # accepted when asked, and then the run is flagged
    r = hoctl.simulate(scara, ctrl, ref, T=5.0, check_limits=False)
    assert r.limits_violated and not r.diverged
    (ev,) = [e for e in r.meta["limit_violations"] if e["joint"] == "lift"]
    assert ev["lower"] == 0.0 and ev["q"] < 0.0 and 3.0 < ev["t"] < 3.3  # sin t < 0 after π
    assert "position limits left" in r.message and "lift" in r.message


def test_a_falling_prismatic_joint_diverges_in_metres(scara):
    """Without control the quill falls: flagged at its stroke (0.3 m) past the error bound."""

    class Off(hoctl.controllers.Controller):
        name = "off"

        def compute(self, t, q, dq, ref):
            return np.zeros_like(q)

    ref = Constant([0.0, 0.0, 0.15, 0.0])
    r = hoctl.simulate(scara, Off(scara, uncertainty="exact"), ref, T=3.0)
    assert r.diverged and "m > 0.3 m on joint lift" in r.message
    assert r.limits_violated
    assert r.meta["max_error"] == [1.0, 1.0, 0.3, 1.0]


def test_batches_flag_each_run(scara):
    ctrl = hoctl.make_controller("computed-torque", scara, uncertainty="exact")
    ref = Constant([0.0, 0.0, 0.15, 0.0])
    q0 = np.array([[0.0, 0.0, 0.15, 0.0], [0.0, 0.0, 0.29, 0.0]])
    dq0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0]])  # runs through the stop
    r = hoctl.simulate(scara, ctrl, ref, T=1.0, q0=q0, dq0=dq0, batch=2)
    assert r.limits_violated.tolist() == [False, True]
    assert [e["run"] for e in r.meta["limit_violations"]] == [1]
    assert r.select(1).limits_violated and not r.select(0).limits_violated


def test_the_flag_survives_save_and_load(scara, tmp_path):
    ctrl = hoctl.make_controller("computed-torque", scara, uncertainty="exact")
    r = hoctl.simulate(scara, ctrl, Sinusoid(0.1, 1.0, n=4), T=4.0, check_limits=False)
    back = hoctl.SimResult.load(r.save(tmp_path / "r.npz"))
    assert (
        back.limits_violated is True and back.meta["limit_violations"] == r.meta["limit_violations"]
    )


def test_cli_reports_and_fails_on_a_limit_violation(tmp_path, capsys):
    import json

    from hoctl.cli import main

    path = tmp_path / "scara4.urdf"
    path.write_text(SCARA)
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        f'T = 5.0\n[robot]\nname = "{path}"\n[reference]\noffset = "zero"\n'
        '[disturbance]\ntype = "none"\n'
    )
    # a sinusoid about zero leaves the lift's [0, 0.3] m after π s: refused before the run
    assert main(["simulate", "--scenario", str(scenario), "--controller", "computed-torque"]) == 2
    assert "limits of joint lift" in capsys.readouterr().err
    args = ["simulate", "--robot", str(path), "--disturbance", "none", "--json"]
    # smc with too small a switching gain (ε = 0.5; the design gives what the lift needs) lets
    # the quill fall through its stop: flagged, exit 1
    assert main([*args, "--controller", "smc", "--T", "2", "--param", "epsilon=0.5"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["limits_violated"] and data["limit_violations"][0]["joint"] == "lift"
    assert "m > 0.39 m on joint lift" in data["message"]


def test_bad_max_error(scara):
    ctrl = hoctl.make_controller("pd", scara, uncertainty="exact")
    with pytest.raises(hoctl.InvalidParameterError, match="max_error must be > 0"):
        hoctl.simulate(scara, ctrl, Constant([0, 0, 0.1, 0]), T=0.1, max_error=[1.0, 2.0])
