"""Write the MJCF test models of tests/data/mujoco from the URDFs of example-robot-data (run
once; the XML files are committed). Each is another model of the same arm than its URDF, as a
user brings one:

- ``panda_identified.xml``: Panda with rotor inertia 0.1 kg·m², damping 1 N·m·s/rad and
  frictionloss 0.3 N·m on every arm joint, link masses and inertias scaled by 0.8–1.2, position
  servos as actuators (kp 4500–2000, as published Panda MJCF models have), free fingers coupled by
  an equality constraint and driven through a tendon, a keyframe, and mesh geoms whose files are
  absent.
- ``ur5_offsets.xml``: UR5 with joints named ``j1``..``j6`` and the zeros of three joints moved
  (``q_mjcf = q_urdf + offset``: +π/2, −π/2, 0.3 rad), ranges shifted with them.

    python tests/data/mujoco/make_models.py
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
from lxml import etree

import hoctl

HERE = Path(__file__).parent
MASS_SCALE = (1.2, 0.8, 1.15, 0.85, 1.1, 0.9, 1.2, 0.8, 1.0)
OFFSETS = {"j2": math.pi / 2, "j4": -math.pi / 2, "j5": 0.3}


def urdf_spec(name: str) -> mujoco.MjSpec:
    robot = (
        hoctl.load_robot(name, lock_grippers=False) if name == "panda" else hoctl.load_robot(name)
    )
    root = etree.fromstring(robot.description.xml.encode())
    for el in list(root.iter("visual", "collision", "transmission", "gazebo")):
        el.getparent().remove(el)
    ext = etree.SubElement(root, "mujoco")
    etree.SubElement(ext, "compiler", discardvisual="true", fusestatic="false")
    return mujoco.MjSpec.from_string(etree.tostring(root, encoding="unicode"))


def panda() -> None:
    spec = urdf_spec("panda")
    spec.modelname = "panda_identified"
    arm = [j for j in spec.joints if "finger" not in j.name]
    fingers = [j for j in spec.joints if "finger" in j.name]
    for j in arm:
        j.armature = 0.1
        d = np.zeros(np.shape(j.damping)) if np.ndim(j.damping) else 0.0
        if np.ndim(d):
            d[0] = 1.0
        j.damping = d if np.ndim(d) else 1.0
        j.frictionloss = 0.3
    for body, scale in zip(list(spec.bodies)[1:], MASS_SCALE * 2, strict=False):
        body.mass *= scale
        body.inertia = np.asarray(body.inertia) * scale
    for j in fingers:
        j.range = [0.0, 0.04]
    spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=fingers[0].name, name2=fingers[1].name)
    tendon = spec.add_tendon(name="split")
    for j in fingers:
        tendon.wrap_joint(j.name, 0.5)
    for j, kp in zip(arm, (4500, 4500, 3500, 3500, 2000, 2000, 2000), strict=True):
        act = spec.add_actuator(name=f"servo_{j.name}", target=j.name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gainprm[0] = kp
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[:3] = [0.0, -kp, -kp / 10]
        act.ctrlrange = j.range
        act.ctrllimited = 1
    act = spec.add_actuator(name="fingers", target="split")
    act.trntype = mujoco.mjtTrn.mjTRN_TENDON
    act.gainprm[0] = 0.0157
    act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    act.biasprm[:3] = [0.0, -100.0, -10.0]
    spec.compiler.discardvisual = False  # keep the mesh geom whose file is absent
    spec.meshdir = "panda_meshes"
    spec.add_mesh(name="link7_visual", file="link7.obj")
    last = next(b for b in spec.bodies if b.name == "panda_link7")
    last.add_geom(
        type=mujoco.mjtGeom.mjGEOM_MESH, meshname="link7_visual", contype=0, conaffinity=0
    )
    spec.add_key(name="home", qpos=[0, 0, 0, -1.57079, 0, 1.57079, -0.7853, 0.04, 0.04])
    _write(spec, "panda_identified.xml", compile_meshes=False)


def ur5() -> None:
    spec = urdf_spec("ur5")
    spec.modelname = "ur5_offsets"
    for i, j in enumerate(spec.joints, start=1):
        j.name = f"j{i}"
    for j in spec.joints:
        off = OFFSETS.get(j.name)
        if off is None:
            continue
        body = j.parent  # body frame at the joint: turn it by -offset about the axis
        axis = np.asarray(j.axis, dtype=float)
        half = -0.5 * off
        turn = np.r_[math.cos(half), math.sin(half) * axis / np.linalg.norm(axis)]
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, np.asarray(body.quat, dtype=float), turn)
        body.quat = quat
        # children and inertia stay in the body's frame, which at q + offset is where it was
        j.range = np.asarray(j.range) + off
    _write(spec, "ur5_offsets.xml")


def _write(spec, name: str, compile_meshes: bool = True) -> None:
    if compile_meshes:
        spec.compile()
    xml = spec.to_xml() if compile_meshes else _xml_without_compiling(spec)
    (HERE / name).write_text(xml)
    print("wrote", HERE / name)


def _xml_without_compiling(spec) -> str:
    """to_xml compiles: write with the mesh file present for a moment, then remove it."""
    folder = HERE / spec.meshdir
    folder.mkdir(exist_ok=True)
    tmp = folder / "link7.obj"
    tmp.write_text(
        "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
    )
    try:
        spec.compile()
        return spec.to_xml()
    finally:
        tmp.unlink()
        folder.rmdir()


if __name__ == "__main__":
    import os

    os.chdir(HERE)  # the mesh folder is relative to the model
    panda()
    ur5()
