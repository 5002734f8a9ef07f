"""The MuJoCo model of a plant: read from the URDF a :class:`~hoctl.Robot` was loaded from, or
from somebody else's MJCF file, and made ready to be driven by torques.

From the URDF, MuJoCo's own URDF reader builds the model (its own reading of the kinematics and
inertias: the independence is the point); hoctl hands it what the URDF reader of MuJoCo does not
take from hoctl: the joints hoctl locks (grippers, unselected joints) become fixed at their locked
position, the plant's joint damping, Coulomb friction (as ``frictionloss``) and rotor inertia
(``armature``), and the robot's gravity. Visual geometry is dropped; collision geometry is kept
only with contacts on (primitive shapes, and meshes whose files hoctl found and MuJoCo reads).

From an MJCF file, the model is the file's, with everything it says about the arm (armature,
damping, frictionloss, springs, gravity compensation); meshes whose files are absent are left out
when the dynamics does not need them (a body's inertia given by ``<inertial>``).
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError

__all__ = ["MJCF_MESH_TYPES", "MujocoModel", "from_mjcf", "from_robot", "require_mujoco"]

#: The mass [kg] and principal inertia [kg·m²] MuJoCo is given for a point mass or massless
#: link (it refuses zero): negligible beside any arm's.
TINY_INERTIA = 1e-10

#: Mesh files MuJoCo reads.
MJCF_MESH_TYPES = (".stl", ".obj", ".msh")


def require_mujoco():
    """Import ``mujoco``, or raise one clear line naming the extra that installs it."""
    try:
        import mujoco
    except ImportError:
        raise HoctlError(
            "the MuJoCo plant needs the mujoco package, which is not installed: "
            "pip install 'hoctl[mujoco]'"
        ) from None
    return mujoco


@dataclass
class MujocoModel:
    """A MuJoCo model spec and where it came from.

    Attributes:
        spec: The ``mujoco.MjSpec`` (edited in place by the joint mapping).
        source: ``"urdf"`` or ``"mjcf"``.
        file: The file read [path].
        sha256: Its SHA-256.
        notes: What was changed or left out, one sentence each.
    """

    spec: Any
    source: str
    file: str
    sha256: str
    notes: list[str] = field(default_factory=list)


def _sha256(path: str | os.PathLike) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# ---------------------------------------------------------------- from a Robot's URDF
def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` [rad] about the unit ``axis``."""
    x, y, z = axis / np.linalg.norm(axis)
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array(
        [
            [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
        ]
    )


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    return (
        _rotation(np.array([0, 0, 1.0]), y)
        @ _rotation(np.array([0, 1.0, 0]), p)
        @ _rotation(np.array([1.0, 0, 0]), r)
    )


def _matrix_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of a rotation matrix (R = Rz(y) Ry(p) Rx(r))."""
    p = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(p)) < 1e-12:  # gimbal lock: put everything in yaw
        return 0.0, p, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), p, math.atan2(R[1, 0], R[0, 0])


def _floats(text: str | None, default) -> np.ndarray:
    if not text:
        return np.array(default, dtype=float)
    return np.array([float(x) for x in text.split()], dtype=float)


def _fix_joint(joint, value: float) -> None:
    """Make a URDF ``<joint>`` element fixed at ``value`` [rad or m] (its origin composed with
    the joint's motion)."""
    from lxml import etree

    kind = joint.get("type")
    origin = joint.find("origin")
    if origin is None:
        origin = etree.SubElement(joint, "origin")
    xyz = _floats(origin.get("xyz"), [0, 0, 0])
    R = _rpy_matrix(_floats(origin.get("rpy"), [0, 0, 0]))
    axis_el = joint.find("axis")
    axis = _floats(None if axis_el is None else axis_el.get("xyz"), [1, 0, 0])
    if value and kind in ("revolute", "continuous"):
        R = R @ _rotation(axis, value)
    elif value and kind == "prismatic":
        xyz = xyz + R @ (axis / np.linalg.norm(axis)) * value
    origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
    origin.set("rpy", " ".join(repr(float(x)) for x in _matrix_rpy(R)))
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration"):
        for el in joint.findall(tag):
            joint.remove(el)


def _mesh_file(filename: str, package_dirs) -> str | None:
    """The file a collision mesh names, if hoctl finds it (absolute paths and ``package://``)."""
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        pkg, _, sub = rest.partition("/")
        for d in package_dirs:
            for cand in (Path(d) / pkg / sub, Path(d) / sub):
                if cand.is_file():
                    return str(cand)
        return None
    p = Path(filename)
    return str(p) if p.is_absolute() and p.is_file() else None


def urdf_for_mujoco(robot, contacts: bool) -> tuple[str, list[str]]:
    """The URDF text of ``robot`` as MuJoCo is to read it, and notes on what was changed."""
    from lxml import etree

    desc = robot.description
    if not desc.xml:
        raise InvalidParameterError(
            f"robot {robot.name!r} has no URDF text (it was built from a Pinocchio model): the "
            "MuJoCo plant reads the URDF; load the robot with hoctl.load_robot(...)."
        )
    root = etree.fromstring(desc.xml.encode())
    notes: list[str] = []
    locked = dict(desc.locked_values)
    for name in desc.locked_joints:
        if name not in locked:  # a floating base welded in Pinocchio
            raise InvalidParameterError(
                f"robot {robot.name!r} is a floating-base robot welded by hoctl; the MuJoCo plant "
                "is built for fixed-base URDFs only (give its MJCF with --plant mujoco:FILE.xml)."
            )
    for joint in root.iter("joint"):
        name = joint.get("name")
        if name in locked:
            _fix_joint(joint, locked[name])
    if locked:
        notes.append(
            "locked joints fixed in the MuJoCo model at their positions: "
            + ", ".join(f"{k} = {v:g}" for k, v in locked.items())
        )
    for tag in ("transmission", "gazebo", "mujoco"):
        for el in root.findall(tag):
            root.remove(el)
    dropped = 0
    for link in root.iter("link"):
        for el in link.findall("visual"):
            link.remove(el)
        for el in link.findall("collision"):
            mesh = el.find("geometry/mesh")
            keep = contacts
            if keep and mesh is not None:
                found = _mesh_file(mesh.get("filename", ""), desc.package_dirs)
                keep = found is not None and Path(found).suffix.lower() in MJCF_MESH_TYPES
                if keep:
                    mesh.set("filename", found)
            if not keep:
                link.remove(el)
                dropped += contacts
    if dropped:
        notes.append(
            f"{dropped} collision mesh(es) left out of the contacts (file not found, or a format "
            "MuJoCo does not read: it reads .stl, .obj and .msh)"
        )
    ext = etree.SubElement(root, "mujoco")
    etree.SubElement(
        ext,
        "compiler",
        discardvisual="true",
        fusestatic="false",
        balanceinertia="false",
        strippath="false",
    )
    return etree.tostring(root, encoding="unicode"), notes


def from_robot(robot, contacts: bool = False) -> MujocoModel:
    """MuJoCo's model of the URDF ``robot`` was loaded from (see the module's description)."""
    mujoco = require_mujoco()
    text, notes = urdf_for_mujoco(robot, contacts)
    spec = None
    for bound in (0.0, TINY_INERTIA):
        try:
            spec = mujoco.MjSpec.from_string(text)
            if bound:  # point masses, massless links: MuJoCo refuses a moving body without
                spec.compiler.boundmass = bound
                spec.compiler.boundinertia = bound
            spec.compile()
            break
        except Exception as exc:  # mujoco raises ValueError with its compiler's message
            message = " ".join(str(exc).split())
            if not bound and "mass and inertia of moving bodies" in message:
                continue
            raise InvalidParameterError(
                f"MuJoCo cannot build a model of robot {robot.name!r} from its URDF: {message}"
            ) from None
    if spec.compiler.boundinertia:
        notes.append(
            f"links with zero mass or inertia (point masses) given {TINY_INERTIA:g} kg and "
            f"{TINY_INERTIA:g} kg·m² (MuJoCo refuses a moving body without them)"
        )
    src = robot.description.source
    return MujocoModel(spec, "urdf", src, _sha256(src) if src else "", notes)


# ---------------------------------------------------------------- from an MJCF file
def _missing_meshes(spec, path: Path) -> list[str]:
    base = Path(spec.modelfiledir or path.parent)
    meshdir = spec.meshdir or ""
    missing = []
    for mesh in spec.meshes:
        f = mesh.file
        if not f:
            continue
        p = Path(f)
        if not p.is_absolute():
            p = base / meshdir / f
        if not p.is_file():
            missing.append(mesh.name or f)
    return missing


def from_mjcf(path: str | os.PathLike) -> MujocoModel:
    """The model of an MJCF file (see the module's description)."""
    mujoco = require_mujoco()
    p = Path(path)
    if not p.is_file():
        raise InvalidParameterError(f"MJCF file {str(path)!r} not found.")
    try:
        spec = mujoco.MjSpec.from_file(str(p))
    except Exception as exc:
        raise InvalidParameterError(
            f"MuJoCo cannot read {p}: {' '.join(str(exc).split())}"
        ) from None
    notes = []
    missing = set(_missing_meshes(spec, p))
    if missing:
        for geom in list(spec.geoms):
            if geom.type == mujoco.mjtGeom.mjGEOM_MESH and geom.meshname in missing:
                spec.delete(geom)
        for mesh in list(spec.meshes):
            if mesh.name in missing:
                spec.delete(mesh)
        notes.append(
            f"{len(missing)} mesh(es) whose files are absent left out (the bodies' <inertial> "
            "gives their inertia; no contact or drawing uses them)"
        )
    try:
        spec.compile()
    except Exception as exc:
        hint = (
            " (meshes were left out: a body without <inertial> takes its inertia from them)"
            if missing
            else ""
        )
        raise InvalidParameterError(
            f"MuJoCo cannot compile {p}: {' '.join(str(exc).split())}{hint}"
        ) from None
    return MujocoModel(spec, "mjcf", str(p.resolve()), _sha256(p), notes)
