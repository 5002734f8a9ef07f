""":func:`load_robot`: URDF (file, bundled name or example-robot-data name) → :class:`Robot`."""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from hoctl.errors import InvalidParameterError, URDFError
from hoctl.robot.model import Robot
from hoctl.robot.sources import RobotDescription, resolve_source
from hoctl.robot.urdf import read_urdf

__all__ = ["GRIPPER_PATTERN", "load_recorded", "load_robot"]


def _search_dirs(urdf: Path, package_dirs: Sequence[str | os.PathLike] | None, extra) -> list[str]:
    """User dirs first, then the source's own, then the URDF's ancestors (ROS workspace layout)."""
    dirs: list[str] = [str(Path(d).expanduser()) for d in (package_dirs or ())]
    dirs += list(extra)
    parent = urdf.parent
    for _ in range(3):
        parent = parent.parent
        dirs.append(str(parent))
    seen: set[str] = set()
    return [d for d in dirs if not (d in seen or seen.add(d))]


def _build_model(xml: str, where: str):
    import pinocchio as pin

    try:
        return pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        raise URDFError(f"Pinocchio could not build a model from {where}: {exc}") from exc


#: Joint (or child link) names taken for a gripper's (locked unless ``lock_grippers=False`` or
#: named in ``joints``).
GRIPPER_PATTERN = re.compile(r"finger|gripper|grip|claw|jaw|knuckle|hand", re.IGNORECASE)


def _check_model_matches(model, doc, where: str) -> None:
    """The model Pinocchio built carries, value by value, what the validator read: every body's
    mass, centre of mass and inertia (the links merged into it through fixed joints summed), every
    joint's type and limits. A value Pinocchio's parser read differently — or dropped with its
    whole ``<inertial>`` — is an error instead of a different robot."""
    import pinocchio as pin

    def about_origin(mass, com, inertia):  # rotational inertia about the joint frame's origin
        return inertia + mass * (com @ com * np.eye(3) - np.outer(com, com))

    n = model.njoints
    mass, moment, second = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3, 3))
    for name, (m, origin, inertia) in doc.link_inertials.items():
        fid = model.getFrameId(name, pin.BODY)
        if fid >= len(model.frames):
            continue
        frame = model.frames[fid]
        j, rot = frame.parentJoint, frame.placement.rotation @ origin[:3, :3]
        com = frame.placement.act(np.asarray(origin[:3, 3], dtype=float))
        mass[j] += m
        moment[j] += m * com
        second[j] += about_origin(m, com, rot @ np.asarray(inertia, dtype=float) @ rot.T)
    for j in range(n):
        built = model.inertias[j]
        scale = max(1.0, float(mass[j]))
        same = (
            abs(built.mass - mass[j]) <= 1e-9 * scale
            and np.allclose(built.mass * built.lever, moment[j], rtol=1e-7, atol=1e-9 * scale)
            and np.allclose(
                about_origin(built.mass, built.lever, built.inertia),
                second[j],
                rtol=1e-7,
                atol=1e-9 * scale,
            )
        )
        if not same:
            body = model.names[j] if j else "the base"
            raise URDFError(
                f"{where}: Pinocchio built the body of {body!r} with mass {built.mass:.6g} kg "
                f"where the file gives {mass[j]:.6g} kg (or another centre of mass or "
                "inertia); a value it read differently was dropped. Write every number plainly."
            )
    spec = doc.joint_map
    for j in range(1, model.njoints):
        name, joint = model.names[j], model.joints[j]
        s = spec.get(name)
        if s is None or joint.nq != 1:
            continue
        kind = "prismatic" if "P" in joint.shortname().replace("JointModel", "")[:1] else "revolute"
        want = "prismatic" if s.type == "prismatic" else "revolute"
        lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        limits_ok = s.type == "continuous" or (
            np.isclose(lo, s.lower, rtol=1e-12, atol=0)
            and np.isclose(hi, s.upper, rtol=1e-12, atol=0)
        )
        effort, velocity = model.effortLimit[joint.idx_v], model.velocityLimit[joint.idx_v]
        for built, given in ((effort, s.effort), (velocity, s.velocity)):
            if np.isfinite(given):  # a limit the file states (none: hoctl reads it as inf)
                limits_ok = limits_ok and np.isclose(built, given, rtol=1e-12, atol=0)
        if kind != want or not limits_ok:
            raise URDFError(
                f"{where}: Pinocchio built joint {name!r} as {kind} with limits [{lo:g}, {hi:g}] "
                f"(effort {effort:g}, velocity {velocity:g}) where the file gives a {s.type} "
                f"joint with [{s.lower:g}, {s.upper:g}] (effort {s.effort:g}, velocity "
                f"{s.velocity:g})."
            )


def _below(doc) -> dict[str, list]:
    """The joints under each link: ``link name -> [joint specs whose parent it is]``."""
    under: dict[str, list] = {}
    for j in doc.joints:
        under.setdefault(j.parent, []).append(j)
    return under


def _subtree(under, link: str) -> list:
    """Every joint below ``link``."""
    out, todo = [], [link]
    while todo:
        for j in under.get(todo.pop(), ()):
            out.append(j)
            todo.append(j.child)
    return out


def gripper_joints(doc, candidates: list[str]) -> list[str]:
    """The joints of ``candidates`` that belong to a gripper, as grippers are built:

    - a joint whose name says so (:data:`GRIPPER_PATTERN`) and below which every movable
      joint is a gripper's too (or mimics one): the hand's joints, not an arm joint named
      ``hand_joint`` that carries the wrist;
    - the driver of a mimic group (a joint other joints mimic) below which every movable joint
      mimics it or is itself a gripper's (a Robotiq's or xArm's ``*_knuckle_joint`` /
      ``drive_joint``, not a palletizer's parallelogram, which carries more arm joints);
    - a last joint (nothing movable below it) whose child link is a gripper's by name (a
      single-jaw hobby arm's ``Revolute 7`` moving ``gripper-moving-part``).
    """
    under = _below(doc)
    spec = doc.joint_map
    drivers = {j.mimic for j in doc.joints if j.mimic is not None}
    found: set[str] = set()
    # from the leaves up: a joint is a gripper's when everything movable below it is
    for j in reversed(_topological(doc, under)):
        if j.type == "fixed":
            continue
        below = [b for b in _subtree(under, j.child) if b.type != "fixed"]
        if not all(b.name in found or b.mimic is not None for b in below):
            continue
        if (
            GRIPPER_PATTERN.search(j.name)
            or (j.name in drivers and below)
            or (not below and GRIPPER_PATTERN.search(j.child))
        ):
            found.add(j.name)
    return [n for n in candidates if n in found and spec[n].mimic is None]


def _moved_links(doc, joints) -> tuple[str, ...]:
    """The links the joints ``joints`` (and the joints mimicking them) move."""
    under, spec = _below(doc), doc.joint_map
    names = set(joints) | {j.name for j in doc.joints if j.mimic in set(joints)}
    links: list[str] = []
    for name in sorted(names):
        child = spec[name].child
        links += [child] + [j.child for j in _subtree(under, child)]
    return tuple(dict.fromkeys(links))


def _topological(doc, under) -> list:
    """The joints from the root down (parents before children); ``under`` is
    :func:`_below` of ``doc``."""
    children = {j.child for j in doc.joints}
    roots = [link for link in under if link not in children]
    out = []
    for root in roots:
        out.extend(_subtree(under, root))
    return out


def _select_joints(model, doc, joints, floating_base: bool, where: str, weld: bool, grippers: bool):
    """Return (actuated joint names in model order, locked joint ids, locked gripper names)."""
    movable = [model.names[j] for j in range(1, model.njoints)]
    spec = doc.joint_map
    gripper_locked: list[str] = []
    if joints is None:
        if floating_base and not weld:
            raise InvalidParameterError(
                f"{where} is a floating-base robot; hoctl controls fixed-base chains. Weld its "
                "base to the world with --fixed-base (Python: fixed_base=True), or choose the "
                f"chain to control with --joints J1 J2 ... (joints=[...]). Its joints: {movable}."
            )
        free = [n for n in movable if spec[n].type in ("floating", "planar")]
        if free and not weld:
            raise InvalidParameterError(
                f"{where} has floating/planar joints {free}; name the joints to control with "
                "--joints J1 J2 ... (Python: joints=[...]), or weld the base with --fixed-base "
                "(fixed_base=True)."
            )
        selected = [n for n in movable if spec[n].mimic is None and n not in free]
        if grippers:
            gripper_locked = gripper_joints(doc, selected)
            if len(gripper_locked) < len(selected):  # never lock the whole robot
                selected = [n for n in selected if n not in gripper_locked]
            else:
                gripper_locked = []
    else:
        if isinstance(joints, str):
            joints = [joints]
        joints = list(joints)
        if not joints:
            raise InvalidParameterError("joints=[] selects nothing; give at least one joint name.")
        dup = sorted({j for j in joints if joints.count(j) > 1})
        if dup:
            raise InvalidParameterError(f"joints lists {dup} more than once.")
        for j in joints:
            if j not in spec:
                raise InvalidParameterError(
                    f"unknown joint '{j}' in {where}; its movable joints are {movable}."
                )
            if spec[j].type == "fixed":
                raise InvalidParameterError(
                    f"joint '{j}' of {where} is fixed; choose among the movable joints {movable}."
                )
            if spec[j].type in ("floating", "planar"):
                raise InvalidParameterError(
                    f"joint '{j}' of {where} is a {spec[j].type} joint; hoctl controls revolute, "
                    "continuous and prismatic joints only."
                )
            if spec[j].mimic is not None:
                raise InvalidParameterError(
                    f"joint '{j}' of {where} mimics '{spec[j].mimic}'; a mimic joint cannot be "
                    "controlled independently. Leave it out (it is then locked)."
                )
        selected = [n for n in movable if n in set(joints)]
    locked = [model.getJointId(n) for n in movable if n not in set(selected)]
    return selected, locked, gripper_locked


def _reference_configuration(model, source, q_locked, locked_ids, where: str) -> np.ndarray:
    import pinocchio as pin

    q_ref = pin.neutral(model)
    if source.srdf is not None and source.ref_posture:
        try:
            pin.loadReferenceConfigurations(model, str(source.srdf), False)
            if source.ref_posture in model.referenceConfigurations:
                q_ref = np.array(model.referenceConfigurations[source.ref_posture])
        except (RuntimeError, ValueError):  # a broken SRDF leaves the neutral posture
            pass
    if q_locked is None:
        return q_ref
    locked_names = [model.names[j] for j in locked_ids]
    if isinstance(q_locked, Mapping):
        values = dict(q_locked)
    else:
        arr = np.asarray(q_locked, dtype=float).ravel()
        if arr.shape != (len(locked_names),):
            raise InvalidParameterError(
                f"q_locked has {arr.size} values but {len(locked_names)} joints are locked "
                f"({locked_names}); pass one value per locked joint or a mapping name → value."
            )
        values = dict(zip(locked_names, arr.tolist(), strict=True))
    for name, value in values.items():
        if name not in locked_names:
            raise InvalidParameterError(
                f"q_locked names joint '{name}', which is not locked in {where}; "
                f"the locked joints are {locked_names}."
            )
        jid = model.getJointId(name)
        joint = model.joints[jid]
        if joint.nq != 1:
            raise InvalidParameterError(
                f"q_locked: joint '{name}' has {joint.nq} coordinates; "
                "only scalar joints can be set."
            )
        value = float(value)
        if not np.isfinite(value):
            raise InvalidParameterError(f"q_locked['{name}'] = {value} is not finite.")
        q_ref[joint.idx_q] = value
    return q_ref


def _apply_rotor_srdf(model, source) -> None:
    import pinocchio as pin

    if not (source.rotor_srdf and source.srdf is not None):
        return
    try:
        pin.loadRotorParameters(model, str(source.srdf), False)
        model.armature = np.multiply(
            np.asarray(model.rotorInertia).ravel(),
            np.square(np.asarray(model.rotorGearRatio).ravel()),
        )
    except (RuntimeError, ValueError):  # no rotor parameters after all
        pass


def load_robot(
    source: str | os.PathLike,
    *,
    joints: Sequence[str] | None = None,
    q_locked: Mapping[str, float] | Sequence[float] | None = None,
    armature: float | Sequence[float] | Mapping[str, float] | None = None,
    package_dirs: Sequence[str | os.PathLike] | None = None,
    gravity: float | Sequence[float] | None = None,
    check_meshes: bool | str | None = None,
    strict_inertia: bool = False,
    n_threads: int | None = None,
    fixed_base: bool = False,
    lock_grippers: bool = True,
    allow_mesh_dirs: Sequence[str | os.PathLike] = (),
) -> Robot:
    """Load a robot arm and its dynamics.

    Args:
        source: A bundled name (``"three_joint_arm"``), an example-robot-data name (``"ur5"``,
            ``"panda"``, ...; see ``hoctl robots``) or the path of a URDF file.
        joints: Names of the joints to control; every other movable joint is locked (Pinocchio
            ``buildReducedModel``) at ``q_locked``. Default: all movable joints but the mimic
            joints and the gripper joints (names with finger, gripper, grip, claw or jaw; listed
            in ``robot.description.gripper_locked``). The robot's joint order is the
            kinematic-tree order, see :attr:`Robot.joint_names`.
        q_locked: Positions of the locked joints [rad or m]: a mapping name → value, or one value
            per locked joint in tree order. Default: the SRDF reference posture of
            example-robot-data robots, else zero.
        armature: Override the rotor inertias [kg·m²]: one value for all joints, ``(n,)`` values
            or a mapping joint name → value. Default: from the URDF's ``<transmission>`` blocks
            (``<drake:rotor_inertia>`` · ``<drake:gear_ratio>``²), else zero.
        package_dirs: Folders searched for ``package://`` meshes (before example-robot-data's and
            the URDF's ancestor folders).
        gravity: Gravity magnitude along −z [m/s²] or a ``(3,)`` vector. Default: 9.8 for the
            paper's ``three_joint_arm`` (as in the paper), 9.81 otherwise.
        check_meshes: What to do with a mesh file that cannot be found (the dynamics never need
            one): ``None`` (default) — leave it out with one :class:`~hoctl.HoctlWarning` naming
            every such file and the folders searched (``"none"`` under ``HOCTL_NO_MESHES=1``,
            the command line's ``--no-meshes``: read no mesh); ``True``/``"error"``: an error
            listing the paths searched; ``False``/``"drop"``: leave it out silently; ``"none"``:
            read no mesh. Searched for ``package://pkg/...``: ``package_dirs``, the folders of
            ``HOCTL_PACKAGE_PATH`` and ``ROS_PACKAGE_PATH``, a folder named ``pkg`` above the
            URDF or beside one of its parents; for any mesh also a ``meshes/`` folder beside the
            URDF or its folder, and the other case of its extension (``.STL``/``.stl``).
        strict_inertia: Refuse slightly non-physical inertias (triangle inequality violated,
            massless link with inertia) instead of warning about them.
        n_threads: Threads for batched dynamics.
        fixed_base: Weld a floating base to the world at its reference posture (robots that
            example-robot-data loads with a free flyer, such as so100/so101), and control the
            rest of the joints.
        lock_grippers: Lock the gripper joints when ``joints`` is not given (default).
        allow_mesh_dirs: Further folders meshes may be read from. By default a mesh is read only
            from the URDF's folder or, for ``package://``, its package's folder (symlinks
            resolved); anything else is refused (also the folders of ``HOCTL_ALLOW_MESH_DIRS``).

    Returns:
        The :class:`Robot`.

    Raises:
        RobotNotFoundError: Unknown name (the message lists the known ones).
        URDFError: Missing, unsafe, malformed or non-physical URDF, or a missing mesh.
        InvalidParameterError: Unknown joint names, floating base without ``joints``, bad options.
    """
    import pinocchio as pin

    src = resolve_source(source)
    where = f"robot '{src.name}' ({src.urdf})"
    dirs = _search_dirs(src.urdf, package_dirs, src.package_dirs)
    doc = read_urdf(
        src.urdf,
        package_dirs=dirs,
        check_meshes=check_meshes,
        strict_inertia=strict_inertia,
        allow_mesh_dirs=allow_mesh_dirs,
    )
    model = _build_model(doc.xml, where)
    # a URDF file's robot is called what its <robot name> says (a bundled or example-robot-data
    # one by the name it is loaded by); the file's path stays its provenance
    display = doc.name if src.origin == "urdf" and doc.name else src.name
    model.name = display
    _check_model_matches(model, doc, where)
    arm = np.array(model.armature, dtype=float)
    for name, value in doc.armature.items():
        jid = model.getJointId(name)
        if jid < model.njoints and model.joints[jid].nv == 1:
            arm[model.joints[jid].idx_v] = value
    model.armature = arm
    _apply_rotor_srdf(model, src)

    if fixed_base and not src.floating_base:
        raise InvalidParameterError(
            f"{where} has a fixed base already; fixed_base (--fixed-base) is for floating-base "
            "robots such as so100."
        )
    selected, locked_ids, gripper_locked = _select_joints(
        model, doc, joints, src.floating_base, where, weld=fixed_base, grippers=lock_grippers
    )
    q_ref = _reference_configuration(model, src, q_locked, locked_ids, where)
    locked_names = tuple(model.names[j] for j in locked_ids)
    locked_values = tuple(
        (model.names[j], float(q_ref[model.joints[j].idx_q]))
        for j in locked_ids
        if model.joints[j].nq == 1
    )
    if locked_ids:
        model = pin.buildReducedModel(model, locked_ids, q_ref)
        model.name = display

    spec = doc.joint_map
    continuous = tuple(n for n in selected if spec[n].type == "continuous")
    lower = np.array([spec[n].lower for n in selected], dtype=float)
    upper = np.array([spec[n].upper for n in selected], dtype=float)
    # lower = upper = 0 (URDF's defaults) means "no limits given"; equal elsewhere, a joint
    # that cannot move
    stuck = [n for n, lo, hi in zip(selected, lower, upper, strict=True) if lo == hi != 0]
    if stuck:
        j = stuck[0]
        raise URDFError(
            f"{where}: joint '{j}' has lower = upper = {spec[j].lower:g} in its <limit>, so it "
            "cannot move; fix its limits, or lock it (leave it out of --joints)."
        )
    unset = lower == upper
    lower[unset], upper[unset] = -np.inf, np.inf
    robot = Robot(
        model,
        name=display,
        position_limits=np.vstack([lower, upper]),
        velocity_limits=np.array([spec[n].velocity for n in selected]),
        effort_limits=np.array([spec[n].effort for n in selected]),
        description=RobotDescription(
            source=str(src.urdf),
            xml=doc.xml,
            package_dirs=tuple(dirs),
            locked_joints=locked_names,
            q_reference=tuple(float(x) for x in q_ref),
            continuous=continuous,
            origin=src.origin,
            name=src.name,
            sha256=hashlib.sha256(src.urdf.read_bytes()).hexdigest(),
            locked_values=locked_values,
            gripper_locked=tuple(gripper_locked),
            gripper_links=_moved_links(doc, gripper_locked),
        ),
        n_threads=n_threads,
    )
    robot = robot.with_gravity(src.gravity if gravity is None else gravity)
    if armature is not None:
        robot = robot.with_armature(armature)
    _check_invertible(robot, where)
    return robot


def _check_invertible(robot: Robot, where: str) -> None:
    """Refuse joints that move no inertia: M(q) would be singular and ABA meaningless."""
    lo, hi = robot.position_limits
    bounded = np.isfinite(lo) & np.isfinite(hi)
    q = np.zeros(robot.nv)
    q[bounded] = 0.5 * (lo[bounded] + hi[bounded])
    diag = np.diag(robot.mass_matrix(q))
    scale = max(1.0, float(diag.max()))
    massless = [n for n, m in zip(robot.joint_names, diag, strict=True) if m <= 1e-12 * scale]
    no_inertia = not np.any(np.asarray(robot.body_masses) > 0)
    if massless and len(massless) == robot.nv and no_inertia:  # the file lacks inertials
        raise URDFError(
            f"{where}: no moving link has mass or inertia (no <inertial> on them), so M(q) is "
            "singular and the dynamics are undefined; give each link its <inertial> (mass, "
            "centre of mass, inertia: CAD exporters write them when the parts have a material), "
            "or every joint rotor inertia: --armature VALUE (Python: armature=VALUE)."
        )
    if massless:
        raise InvalidParameterError(
            f"joints {massless} of {where} move no mass or inertia, so M(q) is singular and the "
            "dynamics are undefined. Leave them out with --joints (Python: joints=[...]; they are "
            "then locked) or give them rotor inertia with --armature JOINT=VALUE (Python: "
            "armature={joint: value})."
        )


def load_recorded(record: Mapping, *, n_threads: int | None = None) -> Robot:
    """The robot of a result, from the record :meth:`Robot.provenance` stored in its metadata
    (``result.meta["robot_source"]``).

    A bundled or example-robot-data robot is loaded by its name; a robot loaded from a URDF path
    is loaded from that path (never from a name that happens to match a folder of the working
    directory), with the same controlled joints and locked positions, and only when the file
    there is the one the result was made with (its SHA-256, which the record must carry: a
    result received from someone else cannot make hoctl read another file).

    Raises:
        HoctlError: The record is malformed, the URDF has moved or been deleted, or it has changed
            since the result was made (its SHA-256 differs); the message says to pass the robot.
    """
    from hoctl.errors import HoctlError

    try:
        origin, name = str(record["origin"]), str(record["name"])
        urdf, sha = record.get("urdf"), record.get("sha256")
        joints = [str(j) for j in record["joints"]]
        locked = {str(k): float(v) for k, v in dict(record.get("locked", {})).items()}
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise HoctlError(f"the result's robot record is malformed ({exc}).") from exc
    if origin == "model":
        raise HoctlError(
            f"robot '{name}' was built from a Pinocchio model, not a file; pass the robot."
        )
    if origin in ("bundled", "example-robot-data"):
        source: str | Path = name
    else:
        if not urdf:
            raise HoctlError("the result's robot record has no URDF path; pass the robot.")
        if not (isinstance(sha, str) and len(sha) == 64):
            raise HoctlError(
                "the result's robot record names a URDF without its SHA-256: hoctl loads a URDF "
                "a result names only when it is byte for byte the file the result was made with; "
                "pass the robot (--robot PATH, or robot=...)."
            )
        source = Path(str(urdf))
        if not source.is_file():
            raise HoctlError(
                f"the URDF this result was made with, '{source}', has moved or been deleted; "
                "pass the robot (--robot PATH, or robot=...)."
            )
        if hashlib.sha256(source.read_bytes()).hexdigest() != sha:
            raise HoctlError(
                f"the URDF '{source}' has changed since this result was made (its SHA-256 "
                "differs); pass the robot (--robot PATH, or robot=...) to use it as it is now."
            )
    return load_robot(source, joints=joints, q_locked=locked or None, n_threads=n_threads)
