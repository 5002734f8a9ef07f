"""Caps on what a URDF may declare: joint counts, nesting, size, magnitudes — each refused with a
message stating the cap, before anything expensive runs."""

from __future__ import annotations

import re

import pytest

import hoctl
from hoctl.robot import urdf as urdf_mod
from hoctl.robot.urdf import (
    MAX_ARMATURE,
    MAX_DEPTH,
    MAX_INERTIA,
    MAX_JOINTS,
    MAX_MASS,
    MAX_MOVABLE_JOINTS,
    read_urdf,
)


def chain(n: int, *, mass="1.0", inertia="0.01", fixed=0, extra="", link_extra="") -> str:
    """A serial chain of ``n`` revolute joints, then ``fixed`` fixed joints."""
    links, joints = ['<link name="l0"/>'], []
    for i in range(1, n + fixed + 1):
        links.append(
            f'<link name="l{i}"><inertial><mass value="{mass}"/><origin xyz="0 0 0.05"/>'
            f'<inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia}" ixy="0" ixz="0" iyz="0"/>'
            f"</inertial>{link_extra if i == 1 else ''}</link>"
        )
        kind = "revolute" if i <= n else "fixed"
        joints.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/><child link="l{i}"/>'
            f'<origin xyz="0 0 0.1"/><axis xyz="0 {i % 2} {1 - i % 2}"/>'
            '<limit lower="-3" upper="3" effort="50" velocity="3"/></joint>'
        )
    return f'<robot name="chain" xmlns:drake="http://drake.mit.edu">{"".join(links + joints)}{extra}</robot>'


def test_largest_chain_is_accepted():
    doc = read_urdf(chain(MAX_MOVABLE_JOINTS), from_string=True)
    assert len(doc.joints) == MAX_MOVABLE_JOINTS


def test_too_many_movable_joints():
    with pytest.raises(hoctl.URDFError, match=f"at most {MAX_MOVABLE_JOINTS}"):
        read_urdf(chain(MAX_MOVABLE_JOINTS + 1), from_string=True)


def test_too_many_joints_of_any_type():
    with pytest.raises(hoctl.URDFError, match=f"at most {MAX_JOINTS} joints"):
        read_urdf(chain(10, fixed=MAX_JOINTS - 9), from_string=True)
    assert read_urdf(chain(10, fixed=MAX_JOINTS - 10), from_string=True)


def test_deep_nesting_is_refused():
    deep = "<a>" * MAX_DEPTH + "</a>" * MAX_DEPTH
    with pytest.raises(hoctl.URDFError, match=f"accepts {MAX_DEPTH}"):
        read_urdf(chain(2, link_extra=f"<gazebo>{deep}</gazebo>"), from_string=True)
    very_deep = "<a>" * 10_000 + "</a>" * 10_000  # libxml2's own limit: still one clear error
    with pytest.raises(hoctl.URDFError):
        read_urdf(chain(2, link_extra=very_deep), from_string=True)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"mass": "1e308"}, f"between 0 and {MAX_MASS:g} kg"),
        ({"mass": "2e6"}, f"between 0 and {MAX_MASS:g} kg"),
        ({"inertia": "1e200"}, f"at most {MAX_INERTIA:g}"),
        ({"inertia": "1e300"}, f"at most {MAX_INERTIA:g}"),
    ],
)
def test_magnitudes_are_capped(kw, match):
    with pytest.raises(hoctl.URDFError, match=re.escape(match)):
        read_urdf(chain(2, **kw), from_string=True)


@pytest.mark.parametrize(("rotor", "gear"), [("1e200", "1"), ("1", "1e200"), ("2e6", "1")])
def test_rotor_inertia_is_capped(rotor, gear):
    tr = (
        '<transmission name="t1"><joint name="j1"/><actuator name="a1">'
        f'<drake:rotor_inertia value="{rotor}"/><drake:gear_ratio value="{gear}"/>'
        "</actuator></transmission>"
    )
    with pytest.raises(hoctl.URDFError, match=re.escape(f"at most {MAX_ARMATURE:g}")):
        read_urdf(chain(2, extra=tr), from_string=True)


def test_file_size_cap_is_stated_in_its_units(tmp_path, monkeypatch):
    big = tmp_path / "big.urdf"
    big.write_bytes(b" " * (urdf_mod.MAX_URDF_BYTES + 1))
    with pytest.raises(hoctl.URDFError, match=r"8\.00 MiB, more than the 8 MiB"):
        read_urdf(big)


def test_mimic_of_an_undefined_joint_is_said_and_the_joint_is_independent():
    text = chain(3).replace(
        '<joint name="j3" type="revolute">', '<joint name="j3" type="revolute"><mimic joint="x"/>'
    )
    with pytest.warns(hoctl.HoctlWarning, match=r"\['j3'\] mimic joints this URDF does not"):
        doc = read_urdf(text, from_string=True)
    assert doc.joint_map["j3"].mimic is None
