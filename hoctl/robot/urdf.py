"""Safe URDF reading: validation before Pinocchio's C++ parser ever sees a file.

Pinocchio's URDF parser (urdfdom) trusts its input. hoctl reads every URDF here first:

1. size cap and a refusal of any ``<!DOCTYPE``/``<!ENTITY`` (URDF never needs a DTD; this refuses
   XML entity bombs before any parser expands them);
2. strict XML parsing with lxml (entity resolution, DTD loading and network access off);
3. structural validation with yourdfpy (required attributes, joint types, limits);
4. hoctl's own checks: unique names, a single kinematic tree, finite numbers, non-negative masses,
   physically consistent inertias (positive semi-definite, triangle inequality), limits with
   ``lower <= upper``;
5. mesh filenames resolved (``package://``, ``file://``, relative to the URDF's folder): a missing
   mesh is reported with every path searched;
6. rotor inertias read from Drake's ``<drake:rotor_inertia>``/``<drake:gear_ratio>`` in
   ``<transmission>`` blocks (armature = rotor_inertia · gear_ratio²).

The result is a :class:`URDFDocument` whose :attr:`~URDFDocument.xml` is a sanitised copy:
continuous joints rewritten as unbounded revolute joints (so configurations are plain angles,
nq = nv) and mesh filenames replaced by absolute paths.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hoctl.errors import HoctlWarning, URDFError, listed
from hoctl.robot.meshes import (
    MESH_DIRS_ENV,
    allowed_mesh_dirs,
    resolve_mesh,
    rewrite_meshes,
)
from hoctl.robot.urdf_checks import (
    MAX_ARMATURE,
    MAX_DEPTH,
    MAX_INERTIA,
    MAX_JOINTS,
    MAX_MASS,
    MAX_MOVABLE_JOINTS,
    check_inertial,
    check_inertial_elements,
    check_numbers,
    check_size,
    floats,
    mib,
)

__all__ = [
    "MAX_ARMATURE",
    "MAX_DEPTH",
    "MAX_INERTIA",
    "MAX_JOINTS",
    "MAX_MASS",
    "MAX_MOVABLE_JOINTS",
    "MAX_URDF_BYTES",
    "MESH_DIRS_ENV",
    "JointSpec",
    "URDFDocument",
    "allowed_mesh_dirs",
    "read_urdf",
    "resolve_mesh",
]

#: Largest URDF file accepted [bytes] (8 MiB). Real robot descriptions are a few hundred kB.
MAX_URDF_BYTES = 8 * 1024 * 1024
#: Position limit given to continuous joints in the sanitised XML (Pinocchio needs a number).
_UNBOUNDED = 1.0e10

_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_DRAKE_NS = "http://drake.mit.edu"
_MISSING_BOUND = re.compile(r"missing attribute '(lower|upper)'")


@dataclass(frozen=True)
class JointSpec:
    """One joint of the URDF as read from the file.

    Attributes:
        name: Joint name.
        type: URDF joint type (``revolute``, ``continuous``, ``prismatic``, ``fixed``, ...).
        parent: Parent link name.
        child: Child link name.
        lower: Lower position limit [rad or m] (``-inf`` for continuous joints).
        upper: Upper position limit [rad or m] (``+inf`` for continuous joints).
        velocity: Velocity limit [rad/s or m/s] (``inf`` if not given).
        effort: Effort limit [N·m or N] (``inf`` if not given or zero).
        mimic: Name of the joint this one mimics, or ``None``.
    """

    name: str
    type: str
    parent: str
    child: str
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf
    mimic: str | None = None


@dataclass(frozen=True)
class URDFDocument:
    """A validated, sanitised URDF.

    Attributes:
        name: The ``<robot name=...>``.
        path: The file it was read from (``None`` for a string).
        xml: Sanitised XML for Pinocchio (continuous → unbounded revolute, absolute mesh paths).
        joints: Every joint of the file, in file order.
        link_masses: Mass of every link [kg] (0 for links without ``<inertial>``).
        link_inertials: Per link with an ``<inertial>``: its mass [kg], the ``(4, 4)`` pose of
            its inertial frame in the link frame, and its ``(3, 3)`` rotational inertia about the
            centre of mass [kg·m²] — what the model Pinocchio builds is checked against.
        armature: Reflected rotor inertia per joint name [kg·m²] from ``<transmission>`` blocks.
        meshes: Resolved absolute path of every mesh file referenced.
    """

    name: str
    path: Path | None
    xml: str
    joints: tuple[JointSpec, ...]
    link_masses: dict[str, float]
    armature: dict[str, float] = field(default_factory=dict)
    link_inertials: dict[str, tuple] = field(default_factory=dict)
    meshes: tuple[str, ...] = ()

    @property
    def joint_map(self) -> dict[str, JointSpec]:
        """Joints by name."""
        return {j.name: j for j in self.joints}

    @property
    def movable_joints(self) -> tuple[JointSpec, ...]:
        """Joints that carry a degree of freedom (everything but ``fixed``)."""
        return tuple(j for j in self.joints if j.type != "fixed")


def _where(path: Path | None) -> str:
    return f"URDF '{path}'" if path is not None else "URDF string"


def _read_bytes(path: Path) -> bytes:
    if not path.exists():
        raise URDFError(f"URDF file '{path}' does not exist; check the path.")
    if not path.is_file():
        raise URDFError(f"URDF path '{path}' is not a file; pass the path of a .urdf file.")
    size = path.stat().st_size
    if size > MAX_URDF_BYTES:
        raise URDFError(
            f"URDF file '{path}' is {mib(size)}, more than the {mib(MAX_URDF_BYTES)} "
            "hoctl accepts; is this really a URDF?"
        )
    try:
        return path.read_bytes()
    except OSError as exc:
        raise URDFError(
            f"cannot read URDF file '{path}': {exc.strerror}; check permissions."
        ) from exc


def _parse_xml(data: bytes, where: str):
    from lxml import etree

    head = data.lower()
    if b"<!doctype" in head or b"<!entity" in head:
        raise URDFError(
            f"{where} contains a DOCTYPE/ENTITY declaration; URDF needs none and hoctl "
            "refuses them "
            "(they allow entity-expansion attacks). Remove the declaration."
        )
    parser = etree.XMLParser(
        resolve_entities=False,
        load_dtd=False,
        no_network=True,
        huge_tree=False,
        remove_comments=True,
        remove_pis=True,
    )
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        detail = " ".join(str(exc).split())  # libxml2's message may span lines
        raise URDFError(f"{where} is not well-formed XML: {detail}. Fix the file.") from exc
    # the byte check above misses other encodings (UTF-16): check the parsed document too
    info = root.getroottree().docinfo
    has_entities = any(isinstance(el, etree._Entity) for el in root.iter())
    if info.doctype or info.internalDTD is not None or has_entities:
        raise URDFError(
            f"{where} contains a DOCTYPE/ENTITY declaration or an entity reference; URDF needs "
            "none and hoctl refuses them (they allow entity-expansion attacks). Remove them."
        )
    if not isinstance(root.tag, str) or etree.QName(root).localname != "robot":
        raise URDFError(f"{where}: the root element must be <robot>, found <{root.tag}>.")
    check_size(root, where)
    return root


def _check_tree(root, where: str) -> None:
    links = [el.get("name") for el in root.findall("link")]
    if not links:
        raise URDFError(f"{where} has no <link>; a robot needs at least one.")
    if any(not n for n in links):
        raise URDFError(f"{where}: a <link> has no name.")
    dup = sorted({n for n in links if links.count(n) > 1})
    if dup:
        raise URDFError(f"{where}: duplicate link names {dup}; link names must be unique.")
    link_set = set(links)
    joints = root.findall("joint")
    names = [el.get("name") for el in joints]
    if any(not n for n in names):
        raise URDFError(f"{where}: a <joint> has no name.")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise URDFError(f"{where}: duplicate joint names {dup}; joint names must be unique.")
    parent_of: dict[str, str] = {}
    for el in joints:
        name, jtype = el.get("name"), el.get("type")
        if jtype not in _JOINT_TYPES:
            raise URDFError(
                f"{where}: joint '{name}' has type '{jtype}'; expected one of {list(_JOINT_TYPES)}."
            )
        p, c = el.find("parent"), el.find("child")
        parent = p.get("link") if p is not None else None
        child = c.get("link") if c is not None else None
        for role, link in (("parent", parent), ("child", child)):
            if link is None:
                raise URDFError(f"{where}: joint '{name}' has no <{role} link=...>.")
            if link not in link_set:
                raise URDFError(
                    f"{where}: joint '{name}' names {role} link '{link}', which is not defined."
                )
        if child in parent_of:
            raise URDFError(
                f"{where}: link '{child}' is the child of two joints; a URDF must be a tree."
            )
        parent_of[child] = parent
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        detail = f"roots {roots}" if roots else "a cycle"
        raise URDFError(f"{where}: the links do not form one tree ({detail}).")
    for start in links:  # cycle check: walk up to the root
        seen, node = set(), start
        while node in parent_of:
            if node in seen:
                raise URDFError(f"{where}: the joints form a cycle through link '{node}'.")
            seen.add(node)
            node = parent_of[node]


def _yourdfpy_model(data: bytes, where: str):
    import yourdfpy

    from hoctl._signals import raise_pending

    raise_pending()  # trimesh's import guards (through yourdfpy) swallow KeyboardInterrupt

    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(data), build_scene_graph=False, load_meshes=False, mesh_dir=""
        )
    except Exception as exc:  # yourdfpy raises ValueError/TypeError/AttributeError on bad data
        raise URDFError(f"{where} could not be read: {exc}. Fix the file.") from exc
    urdf.validate(validation_fn=lambda errors: True)
    fatal = [e for e in urdf.errors if not _MISSING_BOUND.search(str(e))]
    if fatal:
        msgs = "; ".join(str(e) for e in fatal)
        raise URDFError(f"{where} is not a valid URDF: {msgs}")
    return urdf


def _joint_specs(urdf, where: str) -> tuple[JointSpec, ...]:
    specs = []
    negative: list[str] = []
    for j in urdf.robot.joints:
        lim = j.limit
        lower, upper = -math.inf, math.inf
        velocity, effort = math.inf, math.inf
        if lim is not None:
            if lim.velocity is not None:
                velocity = float(lim.velocity)
            if lim.effort is not None:
                effort = float(lim.effort)
            if not (math.isfinite(velocity) or velocity == math.inf) or not (
                math.isfinite(effort) or effort == math.inf
            ):
                raise URDFError(
                    f"{where}: joint '{j.name}' has a velocity or effort limit that is not a "
                    "number; give one >= 0 (0: no limit)."
                )
            if velocity < 0 or effort < 0:
                negative.append(j.name)
            velocity = velocity if velocity > 0 else math.inf
            effort = effort if effort > 0 else math.inf
            if j.type in ("revolute", "prismatic"):
                lower = -math.inf if lim.lower is None else float(lim.lower)
                upper = math.inf if lim.upper is None else float(lim.upper)
                if lower > upper:
                    raise URDFError(
                        f"{where}: joint '{j.name}' has lower limit {lower} > upper limit {upper}."
                    )
        specs.append(
            JointSpec(
                name=j.name,
                type=j.type,
                parent=j.parent,
                child=j.child,
                lower=lower,
                upper=upper,
                velocity=velocity,
                effort=effort,
                mimic=j.mimic.joint if j.mimic is not None else None,
            )
        )
    names = {spec.name for spec in specs}
    if negative:
        warnings.warn(
            f"{where}: joints {listed(negative)} give a negative velocity or effort limit, read "
            "as no limit (as ROS tools read it); give the real limits if hoctl is to check them.",
            HoctlWarning,
            stacklevel=4,
        )
    dangling = [s.name for s in specs if s.mimic is not None and s.mimic not in names | {s.name}]
    selfish = [s.name for s in specs if s.mimic == s.name]
    if selfish:
        raise URDFError(f"{where}: joints {selfish} mimic themselves; fix <mimic joint=...>.")
    if dangling:
        # published files have them (example-robot-data's alex_psyonic_hands: 10 hand joints):
        # Pinocchio builds such a joint as an ordinary one, and so does hoctl — said, not silent
        warnings.warn(
            f"{where}: joints {listed(dangling)} mimic joints this URDF does not define; they "
            "are treated as ordinary, independent joints.",
            HoctlWarning,
            stacklevel=4,
        )
        specs = [dataclasses.replace(s, mimic=None) if s.name in dangling else s for s in specs]
    return tuple(specs)


def _read_armature(root, joint_names: set[str], where: str) -> dict[str, float]:
    """Rotor inertias in Drake's convention inside ``<transmission>`` blocks."""
    armature: dict[str, float] = {}
    for tr in root.iter("transmission"):
        joint_el = tr.find("joint")
        actuator = tr.find("actuator")
        if joint_el is None or actuator is None:
            continue
        rotor = actuator.find(f"{{{_DRAKE_NS}}}rotor_inertia")
        if rotor is None:
            continue
        jname = joint_el.get("name")
        if jname not in joint_names:
            raise URDFError(
                f"{where}: transmission '{tr.get('name')}' names joint '{jname}', "
                "which is not defined."
            )
        inertia = floats(rotor.get("value"), 1, "<drake:rotor_inertia value>", where)
        if inertia is None:
            raise URDFError(f"{where}: <drake:rotor_inertia> of joint '{jname}' has no value.")
        gear_el = actuator.find(f"{{{_DRAKE_NS}}}gear_ratio")
        gear = [1.0]
        if gear_el is not None:
            gear = floats(gear_el.get("value"), 1, "<drake:gear_ratio value>", where) or [1.0]
        if inertia[0] < 0:
            raise URDFError(
                f"{where}: joint '{jname}' has negative rotor inertia {inertia[0]} [kg·m²]."
            )
        reflected = inertia[0] * min(abs(gear[0]), 1e150) ** 2  # no float overflow
        if not math.isfinite(reflected) or reflected > MAX_ARMATURE:
            raise URDFError(
                f"{where}: joint '{jname}' has a reflected rotor inertia (rotor_inertia · "
                f"gear_ratio²) of {reflected:g} [kg·m²]; hoctl accepts at most "
                f"{MAX_ARMATURE:g} kg·m²."
            )
        armature[jname] = reflected
    return armature


def _rename_links_named_like_joints(root) -> dict[str, str]:
    """Rename each link that shares its name with a joint (``<link name="gripper">`` beside
    ``<joint name="gripper">``, as in so100): Pinocchio's ``buildReducedModel`` cannot tell the
    two frames apart (stack-of-tasks/pinocchio#2313). The joint keeps its name; the link becomes
    ``NAME_link`` (made unique), and every ``parent``/``child`` reference follows."""
    joints = {el.get("name") for el in root.findall("joint")}
    links = {el.get("name") for el in root.findall("link")}
    taken = joints | links
    renamed: dict[str, str] = {}
    for el in root.findall("link"):
        name = el.get("name")
        if name in joints:
            new, k = f"{name}_link", 2
            while new in taken:
                new, k = f"{name}_link{k}", k + 1
            taken.add(new)
            renamed[name] = new
            el.set("name", new)
    if renamed:
        for joint in root.findall("joint"):
            for tag in ("parent", "child"):
                ref = joint.find(tag)
                if ref is not None and ref.get("link") in renamed:
                    ref.set("link", renamed[ref.get("link")])
    return renamed


def _rewrite(
    root, base_dir: Path | None, package_dirs, where: str, check_meshes: bool, allowed: list[Path]
):
    """Continuous joints → unbounded revolute; negative effort and velocity limits → 0 (none);
    mesh filenames → absolute paths; links named like a joint renamed."""
    from lxml import etree

    renamed = _rename_links_named_like_joints(root)

    for el in root.findall("joint"):
        lim = el.find("limit")
        for key in ("effort", "velocity") if lim is not None else ():
            try:
                negative = float(lim.get(key, "0")) < 0
            except ValueError:
                negative = False
            if negative:  # ROS's "no limit" (the joint specs warn): Pinocchio's 0
                lim.set(key, "0")
        if el.get("type") == "continuous":
            el.set("type", "revolute")
            lim = el.find("limit")
            if lim is None:
                lim = etree.SubElement(el, "limit", effort="0", velocity="0")
            lim.set("lower", repr(-_UNBOUNDED))
            lim.set("upper", repr(_UNBOUNDED))
    meshes = rewrite_meshes(root, base_dir, package_dirs, where, check_meshes, allowed)
    return etree.tostring(root, encoding="unicode"), tuple(meshes), renamed


def read_urdf(
    source: str | os.PathLike,
    *,
    package_dirs: Sequence[str | os.PathLike] = (),
    check_meshes: bool | str | None = None,
    strict_inertia: bool = False,
    from_string: bool = False,
    allow_mesh_dirs: Sequence[str | os.PathLike] = (),
) -> URDFDocument:
    """Read, validate and sanitise a URDF.

    Args:
        source: Path of a ``.urdf`` file, or the XML itself with ``from_string=True``.
        package_dirs: Folders searched for ``package://`` meshes.
        check_meshes: What to do with a mesh that cannot be found
            (:data:`hoctl.robot.meshes.MESH_MODES`): ``None`` (default: ``"warn"``, or
            ``"none"`` under ``HOCTL_NO_MESHES=1``) — the visual/collision element that uses it
            is dropped and one :class:`~hoctl.HoctlWarning` names every such file and the folders
            searched (dynamics are unaffected); ``True``/``"error"``: an error; ``False``/
            ``"drop"``: dropped silently; ``"none"``: no mesh is read.
        strict_inertia: Refuse inertias that violate the triangle inequality and massless links
            with inertia (by default: a :class:`~hoctl.HoctlWarning`; a negative mass or a
            non-positive-semi-definite inertia is always an error).
        from_string: Treat ``source`` as XML text.
        allow_mesh_dirs: Folders meshes may also be read from (besides the URDF's folder and, for
            ``package://``, the package's folder; also :data:`MESH_DIRS_ENV`).

    Returns:
        The validated :class:`URDFDocument`.

    Raises:
        URDFError: The file is missing, unsafe, malformed, or describes a non-physical robot.
    """
    if from_string:
        path, base_dir = None, None
        data = source.encode() if isinstance(source, str) else bytes(source)
        if len(data) > MAX_URDF_BYTES:
            raise URDFError(
                f"URDF string is {mib(len(data))}, more than the {mib(MAX_URDF_BYTES)} hoctl "
                "accepts."
            )
    else:
        path = Path(source).expanduser()
        data = _read_bytes(path)
        path = path.resolve()
        base_dir = path.parent
    where = _where(path)
    root = _parse_xml(data, where)
    check_numbers(root, where)
    check_inertial_elements(root, where)
    _check_tree(root, where)
    if not (root.get("name") or "").strip():  # required by URDF, often missing in hand-made files
        from lxml import etree

        root.set("name", path.stem if path else "robot")
        warnings.warn(
            f"{where}: <robot> has no name; it is called '{root.get('name')}' (add "
            'name="..." to <robot> to choose).',
            HoctlWarning,
            stacklevel=2,
        )
        data = etree.tostring(root)
    name, masses, joints, inertials = _structure(data, where, strict_inertia)
    armature = _read_armature(root, {j.name for j in joints}, where)
    allowed = allowed_mesh_dirs(allow_mesh_dirs)
    xml, meshes, renamed = _rewrite(root, base_dir, package_dirs, where, check_meshes, allowed)
    return URDFDocument(
        name=name or (path.stem if path else "robot"),
        path=path,
        xml=xml,
        joints=joints,
        link_masses=masses,
        link_inertials={renamed.get(link, link): value for link, value in inertials.items()},
        armature=armature,
        meshes=meshes,
    )


def _structure(data: bytes, where: str, strict: bool):
    """The name, link masses [kg], joints and link inertials ``(mass, origin 4×4, inertia 3×3)``:
    read with yourdfpy and checked, or from :mod:`hoctl.robot.urdf_cache` (warnings replayed)."""
    from hoctl.robot import urdf_cache

    reading = urdf_cache.load(data, where, strict)
    if reading is None:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            reading = _read_structure(data, where, strict)
        ours = [str(w.message) for w in caught if issubclass(w.category, HoctlWarning)]
        for w in caught:  # others (yourdfpy's) given on from where they were raised
            if not issubclass(w.category, HoctlWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        urdf_cache.store(data, where, strict, reading := (*reading, ours))
    for message in reading[4]:  # hoctl's, fresh or cached, from read_urdf's caller
        warnings.warn(message, HoctlWarning, stacklevel=3)
    name, masses, rows, inertials = reading[:4]
    inertials = {k: (m, np.array(o), np.array(i)) for k, (m, o, i) in inertials.items()}
    return name, masses, tuple(JointSpec(*row) for row in rows), inertials


def _read_structure(data: bytes, where: str, strict: bool):
    """:func:`_structure`'s reading with yourdfpy, as plain lists (what the cache keeps)."""
    urdf = _yourdfpy_model(data, where)
    masses = {link.name: check_inertial(link, where, strict) for link in urdf.robot.links}
    rows = [list(dataclasses.astuple(j)) for j in _joint_specs(urdf, where)]
    inertials = {
        link.name: [
            masses[link.name],
            np.asarray(np.eye(4) if link.inertial.origin is None else link.inertial.origin,
                       dtype=float).tolist(),
            np.zeros((3, 3)).tolist() if link.inertial.inertia is None
            else np.asarray(link.inertial.inertia, dtype=float).tolist(),
        ]
        for link in urdf.robot.links
        if link.inertial is not None
    }  # fmt: skip
    return urdf.robot.name, masses, rows, inertials
