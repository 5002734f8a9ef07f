"""Shared fixtures: robots loaded once per session, matplotlib without a display."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


@pytest.fixture(scope="session")
def arm():
    """The paper's three-joint arm."""
    import hoctl

    return hoctl.load_robot("three_joint_arm")


@pytest.fixture(scope="session")
def ur5():
    import hoctl

    return hoctl.load_robot("ur5")


@pytest.fixture(scope="session")
def panda7():
    import hoctl

    return hoctl.load_robot("panda", joints=PANDA_ARM)


@pytest.fixture(scope="session")
def continuous_arm():
    """An arm whose joints are URDF ``continuous`` joints."""
    import hoctl

    return hoctl.load_robot("double_pendulum_continuous")


@pytest.fixture(scope="session")
def robots(arm, ur5, panda7, continuous_arm):
    return {"three_joint_arm": arm, "ur5": ur5, "panda7": panda7, "continuous": continuous_arm}


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


def wait_for_port(port: int, timeout: float = 30.0, poll: float = 0.05) -> bool:
    """Wait until something listens on 127.0.0.1:``port``; whether it did within ``timeout``
    (the live-viewer tests import it: ``from conftest import wait_for_port``)."""
    import socket
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return True
        time.sleep(poll)
    return False


GLTF_ARM = """<?xml version="1.0"?>
<robot name="gltf_arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.15"/><mass value="1.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="link1.glb"/></geometry>
      <material name="orange"><color rgba="0.9 0.4 0.1 1"/></material></visual></link>
  <link name="l2"><inertial><origin xyz="0 0 0.12"/><mass value="0.5"/>
    <inertia ixx="0.005" iyy="0.005" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="link2.gltf"/></geometry>
      <material name="blue"><color rgba="0.1 0.3 0.9 1"/></material></visual></link>
  <link name="l3"><inertial><origin xyz="0 0 0.08"/><mass value="0.3"/>
    <inertia ixx="0.002" iyy="0.002" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="broken.gltf"/></geometry></visual>
    <collision><origin xyz="0 0 0.08"/><geometry><box size="0.04 0.04 0.16"/></geometry>
    </collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.25"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="20" velocity="3"/></joint>
</robot>
"""


def gltf_arm(folder):
    """A three-link arm whose visuals are glTF: a binary ``.glb`` box, a ``.gltf`` cylinder
    with its ``.bin`` buffer beside it, and a ``.gltf`` whose buffer is missing (its link has
    a collision box). Written with trimesh; returns the URDF's path."""
    import trimesh

    box = trimesh.creation.box(extents=[0.06, 0.06, 0.3])
    box.apply_translation([0, 0, 0.15])
    box.export(folder / "link1.glb")
    cylinder = trimesh.creation.cylinder(radius=0.035, height=0.25, sections=48)
    cylinder.apply_translation([0, 0, 0.125])
    cylinder.export(folder / "link2.gltf")
    (folder / "broken.gltf").write_text(
        '{"asset": {"version": "2.0"}, "buffers": [{"uri": "missing.bin", "byteLength": 8}]}'
    )
    path = folder / "gltf_arm.urdf"
    path.write_text(GLTF_ARM)
    return path
