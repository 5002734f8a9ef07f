"""Bad input: every failure is a HoctlError that says what is wrong and what to do."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

import hoctl
from hoctl.robot import read_urdf

BUNDLED = Path(__file__).resolve().parents[1] / "urdf" / "three_joint_arm.urdf"
ARM_XML = BUNDLED.read_text()


def write(tmp_path: Path, text: str, name: str = "robot.urdf") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_all_errors_derive_from_hoctl_error():
    for cls in (
        hoctl.URDFError,
        hoctl.RobotNotFoundError,
        hoctl.ShapeError,
        hoctl.InvalidParameterError,
    ):
        assert issubclass(cls, hoctl.HoctlError)


def test_nonexistent_file(tmp_path):
    with pytest.raises(hoctl.URDFError, match="does not exist"):
        hoctl.load_robot(tmp_path / "nope.urdf")


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(hoctl.URDFError, match="not a file"):
        read_urdf(tmp_path)


def test_unknown_robot_name_lists_known_ones():
    with pytest.raises(hoctl.RobotNotFoundError) as info:
        hoctl.load_robot("ur55")
    msg = str(info.value)
    assert "three_joint_arm" in msg and "panda" in msg and "'ur5'" in msg  # suggestion


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("<robot name='x'><link name='a'></robot>", "not well-formed"),
        ("", "not well-formed"),
        ("<robt name='x'/>", "root element must be <robot>"),
        ("<robot name='x'/>", "no <link>"),
    ],
)
def test_malformed_xml(tmp_path, text, match):
    with pytest.raises(hoctl.URDFError, match=match):
        hoctl.load_robot(write(tmp_path, text))


def test_entity_bomb_is_refused_quickly(tmp_path):
    lol = "".join(f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, 10))
    bomb = f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY lol0 "lol">{lol}]><robot name="&lol9;"><link name="a"/></robot>'
    path = write(tmp_path, bomb)
    t0 = time.perf_counter()
    with pytest.raises(hoctl.URDFError, match="DOCTYPE/ENTITY"):
        hoctl.load_robot(path)
    assert time.perf_counter() - t0 < 5.0  # generous: the refusal does not expand anything


def test_external_entity_is_refused(tmp_path):
    xxe = '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"><link name="a"/></robot>'
    with pytest.raises(hoctl.URDFError, match="DOCTYPE/ENTITY"):
        hoctl.load_robot(write(tmp_path, xxe))


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('<mass value="10.764"/>', '<mass value="-1.0"/>', "masses must be between 0 and"),
        (
            '<origin xyz="0.145 0 0" rpy="0 0 0"/>\n      <mass value="10.764"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
            '<origin xyz="0.145 0 0" rpy="0 0 0"/>\n      <mass value="10.764"/>\n      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="-1"/>',
            "non-physical inertia",
        ),
        ('<limit lower="-2.6" upper="2.6"', '<limit lower="2.6" upper="-2.6"', "lower limit"),
        ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', "zero vector"),
        ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 nan"/>', "non-finite"),
        (
            '<origin xyz="0.29 0 0" rpy="0 0 0"/>',
            '<origin xyz="0.29 0" rpy="0 0 0"/>',
            "must have 3 numbers",
        ),
        ('<parent link="link2"/>', '<parent link="link9"/>', "not defined"),
        ('<child link="link3"/>', '<child link="link2"/>', "child of two joints"),
        (
            '<joint name="joint3" type="revolute">',
            '<joint name="joint2" type="revolute">',
            "duplicate joint",
        ),
        (
            '<joint name="joint3" type="revolute">',
            '<joint name="joint3" type="hinge">',
            "has type 'hinge'",
        ),
        ('<mass value="10.386"/>', '<mass value="heavy"/>', "not a list of numbers"),
        (
            '<drake:rotor_inertia value="10.54"/>',
            '<drake:rotor_inertia value="-1"/>',
            "negative rotor inertia",
        ),
    ],
)
def test_invalid_urdf_content(tmp_path, old, new, match):
    assert old in ARM_XML, old
    with pytest.raises(hoctl.URDFError, match=match):
        hoctl.load_robot(write(tmp_path, ARM_XML.replace(old, new, 1)))


TRIANGLE = ARM_XML.replace(
    '<mass value="10.764"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
    '<mass value="10.764"/>\n      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.5"/>',
)


def test_triangle_inequality_warns_or_refuses_when_strict(tmp_path):
    assert TRIANGLE != ARM_XML
    path = write(tmp_path, TRIANGLE)
    with pytest.warns(hoctl.HoctlWarning, match="triangle inequality"):
        hoctl.load_robot(path)
    with pytest.raises(hoctl.URDFError, match="triangle inequality"):
        hoctl.load_robot(path, strict_inertia=True)


def test_slightly_negative_inertia_warns(tmp_path):
    text = ARM_XML.replace(
        '<mass value="10.764"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        '<mass value="10.764"/>\n      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="-1e-8"/>',
    )
    with pytest.warns(hoctl.HoctlWarning, match="slightly negative"):
        hoctl.load_robot(write(tmp_path, text))


def test_cycle_is_refused(tmp_path):
    text = """<robot name="c"><link name="a"/><link name="b"/>
      <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"""
    with pytest.raises(hoctl.URDFError, match=r"one tree|cycle"):
        hoctl.load_robot(write(tmp_path, text))


def test_unknown_joint_lists_joints():
    with pytest.raises(hoctl.InvalidParameterError, match=r"unknown joint 'elbow'.*joint1"):
        hoctl.load_robot("three_joint_arm", joints=["joint1", "elbow"])


def test_fixed_joint_cannot_be_selected():
    with pytest.raises(hoctl.InvalidParameterError, match="is fixed"):
        hoctl.load_robot("three_joint_arm", joints=["tool_fixed"])


def test_floating_joint_in_urdf_needs_locking(tmp_path):
    text = ARM_XML.replace(
        '<joint name="base_fixed" type="fixed">', '<joint name="base_fixed" type="floating">'
    )
    path = write(tmp_path, text)
    with pytest.raises(hoctl.InvalidParameterError, match="floating"):
        hoctl.load_robot(path)
    locked = hoctl.load_robot(path, joints=["joint1", "joint2", "joint3"])
    assert locked.nv == 3


def test_floating_base_name_without_joints():
    with pytest.raises(hoctl.InvalidParameterError, match="joints="):
        hoctl.load_robot("go1")


@pytest.mark.parametrize(
    "call",
    [
        lambda r: r.mass_matrix(np.zeros(2)),
        lambda r: r.mass_matrix(np.zeros((4, 2))),
        lambda r: r.mass_matrix(np.zeros((2, 3, 3))),
        lambda r: r.gravity([[0.0, 0.0]]),
        lambda r: r.forward_dynamics(np.zeros(3), np.zeros(3), np.zeros(4)),
        lambda r: r.forward_dynamics(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3))),
        lambda r: r.inverse_dynamics(np.zeros(3), np.zeros((1, 3)), np.zeros(3)),
        lambda r: r.nonlinear_effects("abc", np.zeros(3)),
    ],
)
def test_wrong_shapes(arm, call):
    with pytest.raises(hoctl.ShapeError):
        call(arm)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs(arm, bad):
    q = np.array([0.0, bad, 0.0])
    with pytest.raises(hoctl.ShapeError, match="NaN or inf"):
        arm.mass_matrix(q)
    with pytest.raises(hoctl.ShapeError, match="NaN or inf"):
        arm.forward_dynamics(np.zeros(3), np.zeros(3), q)
    Q = np.zeros((5, 3))
    Q[3, 1] = bad
    with pytest.raises(hoctl.ShapeError, match=r"rows \[3\]"):
        arm.gravity(Q)
    for call in (
        lambda: arm.forward_dynamics(Q, np.zeros((5, 3)), np.zeros((5, 3))),
        lambda: arm.inverse_dynamics(np.zeros((5, 3)), Q, np.zeros((5, 3))),
        lambda: arm.nonlinear_effects(Q, np.zeros((5, 3))),
        lambda: arm.mass_matrix(Q),
    ):
        with pytest.raises(hoctl.ShapeError, match=r"rows \[3\]"):
            call()


def test_huge_finite_input_is_not_mistaken_for_nan(arm):
    q = np.array([1e200, 0.0, 0.0])  # q·q would overflow; the check must not
    assert np.isfinite(arm.gravity(q)).all()


def test_bad_variants(arm):
    with pytest.raises(hoctl.InvalidParameterError, match="armature"):
        arm.with_armature(-1.0)
    with pytest.raises(hoctl.ShapeError):
        arm.with_armature([1.0, 2.0])
    with pytest.raises(hoctl.InvalidParameterError, match="unknown joint"):
        arm.with_armature({"elbow": 1.0})
    with pytest.raises(hoctl.InvalidParameterError, match="gravity"):
        arm.with_gravity([0, 1])
    with pytest.raises(hoctl.InvalidParameterError, match="payload"):
        arm.perturbed(payload=-1)
    with pytest.raises(hoctl.InvalidParameterError, match="rng"):
        arm.perturbed(mass_std=0.1)
    with pytest.raises(hoctl.InvalidParameterError, match="mass_scale"):
        arm.perturbed(mass_scale=-2)


def test_robot_rejects_non_model_and_unsupported_joints():
    import pinocchio as pin

    with pytest.raises(hoctl.InvalidParameterError, match=r"pinocchio\.Model"):
        hoctl.Robot("not a model")
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    with pytest.raises(hoctl.InvalidParameterError, match="plain coordinates"):
        hoctl.Robot(model)


def test_armature_override_wrong_size():
    with pytest.raises(hoctl.ShapeError, match="armature"):
        hoctl.load_robot("three_joint_arm", armature=[1.0, 2.0])


def test_oversized_file_refused(tmp_path, monkeypatch):
    import hoctl.robot.urdf as urdf_mod

    monkeypatch.setattr(urdf_mod, "MAX_URDF_BYTES", 100)
    with pytest.raises(hoctl.URDFError, match="MiB"):
        hoctl.load_robot(BUNDLED)


@pytest.mark.parametrize("value", [" 2 ", "2 ", "1_000", "２", "٢", "0x10", "2.0kg"])
def test_numbers_follow_the_urdf_grammar(tmp_path, value):
    """What Python's float() accepts but Pinocchio's URDF parser refuses (it would then drop the
    whole <inertial> without an error) is refused with the attribute named."""
    text = BUNDLED.read_text().replace('<mass value="10.386"/>', f'<mass value="{value}"/>')
    path = tmp_path / "robot.urdf"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(hoctl.URDFError, match=r"<mass value> = .* as URDF writes them"):
        hoctl.load_robot(path)


def test_vectors_accept_ascii_blanks_only(tmp_path):
    text = BUNDLED.read_text()
    path = tmp_path / "robot.urdf"
    path.write_text(text.replace('<axis xyz="0 0 1"/>', '<axis xyz="  0\t0\n1 "/>', 1))
    hoctl.load_robot(path)  # blanks and tabs between and around the numbers are fine
    path.write_text(text.replace('<axis xyz="0 0 1"/>', '<axis xyz="0\u30000\u30001"/>', 1))
    with pytest.raises(hoctl.URDFError, match="as URDF writes them"):
        hoctl.load_robot(path)


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-be", "utf-32"])
def test_dtd_is_refused_in_any_encoding(tmp_path, encoding):
    body = BUNDLED.read_text().split("?>", 1)[1]
    text = (
        f'<?xml version="1.0" encoding="{encoding.upper()}"?>\n'
        '<!DOCTYPE robot [<!ENTITY e "joint1">]>\n' + body.replace('name="joint1"', 'name="&e;"', 1)
    )
    path = tmp_path / "robot.urdf"
    path.write_bytes(text.encode(encoding))
    with pytest.raises(hoctl.URDFError, match="DOCTYPE/ENTITY"):
        hoctl.load_robot(path)


def test_the_built_model_carries_the_files_masses_inertias_and_limits(arm):
    """Value by value: a body whose mass, centre of mass or inertia, or a joint whose type or
    limits, Pinocchio read differently from the validator is an error."""
    import dataclasses

    import pinocchio as pin

    from hoctl.robot.loader import _check_model_matches
    from hoctl.robot.urdf import read_urdf

    doc = read_urdf(arm.description.source)
    full = pin.buildModelFromXML(doc.xml)
    _check_model_matches(full, doc, "paper arm")  # consistent: no error
    name = next(n for n, (m, _, _) in doc.link_inertials.items() if m > 0)
    m, origin, inertia = doc.link_inertials[name]
    shifted = origin.copy()
    shifted[0, 3] += 0.01  # the centre of mass 1 cm away
    for changed in (
        (m + 1.0, origin, inertia),  # as if Pinocchio had dropped 1 kg
        (m, shifted, inertia),
        (m, origin, inertia + 0.5 * np.eye(3)),
    ):
        bad = dataclasses.replace(doc, link_inertials={**doc.link_inertials, name: changed})
        with pytest.raises(hoctl.URDFError, match=r"Pinocchio built the body of"):
            _check_model_matches(full, bad, "paper arm")
    spec = doc.joint_map["joint2"]
    joints = tuple(
        dataclasses.replace(j, lower=j.lower - 0.1) if j.name == "joint2" else j for j in doc.joints
    )
    with pytest.raises(hoctl.URDFError, match=r"joint 'joint2' as revolute with limits"):
        _check_model_matches(full, dataclasses.replace(doc, joints=joints), "paper arm")
    assert spec.type == "revolute"
