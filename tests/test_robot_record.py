"""Results remember their robot: name, origin, URDF path and SHA-256, joints and locked positions;
playback finds the robot from the result, and says clearly when the file moved or changed."""

from __future__ import annotations

import hashlib
import shutil

import numpy as np
import pytest

import hoctl
from hoctl.robot import load_recorded

PLANAR = """<?xml version="1.0"?>
<robot name="planar2">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></visual></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="1.0"/>
    <inertia ixx="0.005" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.04 0.04"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
</robot>
"""


@pytest.fixture
def planar(tmp_path):
    path = tmp_path / "urdf" / "planar2.urdf"
    path.parent.mkdir()
    path.write_text(PLANAR)
    return path


def short_run(robot, name="computed-torque"):
    ctrl = hoctl.make_controller(name, robot, uncertainty="exact")
    ref = hoctl.trajectories.Sinusoid(0.1, 1.0, n=robot.nv)
    return hoctl.simulate(robot, ctrl, ref, T=0.2, q0=np.full(robot.nv, 0.05))


def test_provenance_of_each_origin(arm, panda7, planar):
    rec = arm.provenance()
    assert rec["origin"] == "bundled" and rec["name"] == "three_joint_arm"
    assert rec["sha256"] == hashlib.sha256(open(rec["urdf"], "rb").read()).hexdigest()
    rec = panda7.provenance()
    assert rec["origin"] == "example-robot-data" and rec["joints"] == list(panda7.joint_names)
    assert set(rec["locked"]) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert load_recorded(rec).joint_names == panda7.joint_names
    rec = hoctl.load_robot(planar).provenance()
    assert rec["origin"] == "urdf" and rec["urdf"] == str(planar.resolve())
    assert rec["joints"] == ["j1", "j2"] and rec["locked"] == {}


def test_locked_positions_are_recorded_and_restored(planar):
    robot = hoctl.load_robot(planar, joints=["j2"], q_locked={"j1": 0.7})
    rec = robot.provenance()
    assert rec["locked"] == {"j1": 0.7}
    back = load_recorded(rec)
    assert back.joint_names == ("j2",)
    q = np.array([0.3])
    np.testing.assert_allclose(back.gravity(q), robot.gravity(q), rtol=0, atol=1e-12)


def test_results_store_the_record_and_reload_it(planar, tmp_path):
    robot = hoctl.load_robot(planar)
    result = short_run(robot)
    back = hoctl.SimResult.load(result.save(tmp_path / "r.npz"))
    assert back.meta["robot_source"] == robot.provenance()
    again = load_recorded(back.meta["robot_source"])
    np.testing.assert_array_equal(again.mass_matrix(np.zeros(2)), robot.mass_matrix(np.zeros(2)))


def test_playback_finds_the_robot_of_a_urdf_result(planar, tmp_path, monkeypatch):
    from hoctl.cli import main

    robot = hoctl.load_robot(planar)
    path = short_run(robot).save(tmp_path / "r.npz")
    monkeypatch.chdir(tmp_path)  # a folder named like the robot must not be taken for it
    (tmp_path / "planar2").mkdir()
    assert main(["play", str(path), "--html", str(tmp_path / "p.html")]) == 0
    assert (tmp_path / "p.html").stat().st_size > 10_000


def test_moved_or_changed_urdf_is_a_clear_error(planar, tmp_path, capsys):
    from hoctl.cli import main

    path = short_run(hoctl.load_robot(planar)).save(tmp_path / "r.npz")
    moved = planar.with_name("moved.urdf")
    shutil.move(planar, moved)
    assert main(["play", str(path), "--html", str(tmp_path / "p.html")]) == 2
    assert "has moved or been deleted" in capsys.readouterr().err
    planar.write_text(PLANAR.replace("2.0", "2.5", 1))
    assert main(["play", str(path), "--html", str(tmp_path / "p.html")]) == 2
    assert "has changed since this result was made" in capsys.readouterr().err
    # the robot given explicitly still plays it
    assert main(["play", str(path), "--robot", str(moved), "--html", str(tmp_path / "p.html")]) == 0


@pytest.mark.parametrize(
    ("record", "match"),
    [
        ({"origin": "urdf"}, "malformed"),
        ({"origin": "model", "name": "m", "joints": []}, "built from a Pinocchio model"),
        ({"origin": "urdf", "name": "x", "joints": ["a"], "urdf": None}, "no URDF path"),
    ],
)
def test_bad_records(record, match):
    with pytest.raises(hoctl.HoctlError, match=match):
        load_recorded(record)


def test_a_result_cannot_make_play_read_a_file_it_names(tmp_path, capsys):
    """A result is data (issue S4): a recorded URDF path without its SHA-256, or a bare file
    path as the robot's name, is not read; the user names the robot."""
    from hoctl.cli import main
    from hoctl.sim import SimResult

    arm = hoctl.load_robot("three_joint_arm")
    ctrl = hoctl.make_controller("pd", arm)
    res = hoctl.simulate(arm, ctrl, hoctl.trajectories.paper_reference(), T=0.05)
    other = tmp_path / "elsewhere" / "other.urdf"
    other.parent.mkdir()
    other.write_text(arm.description.xml)
    forged = dict(res.meta)
    forged["robot_source"] = {**res.meta["robot_source"], "origin": "urdf", "urdf": str(other),
                              "sha256": None}  # fmt: skip
    bad = SimResult(**{**res.__dict__, "meta": forged})
    bad.save(tmp_path / "a.npz")
    assert main(["play", str(tmp_path / "a.npz"), "--html", str(tmp_path / "a.html")]) == 2
    err = capsys.readouterr().err
    assert "without its SHA-256" in err and not (tmp_path / "a.html").exists()
    forged = {k: v for k, v in res.meta.items() if k != "robot_source"}
    forged["robot"] = str(other)
    SimResult(**{**res.__dict__, "meta": forged}).save(tmp_path / "b.npz")
    assert main(["play", str(tmp_path / "b.npz"), "--html", str(tmp_path / "b.html")]) == 2
    err = capsys.readouterr().err
    assert "names its robot by a file path" in err and not (tmp_path / "b.html").exists()
    # the user naming it is fine
    assert main(["play", str(tmp_path / "b.npz"), "--robot", str(other),
                 "--html", str(tmp_path / "c.html")]) == 0  # fmt: skip
