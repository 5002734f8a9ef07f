"""Mesh files: where they may be read from, and whether they can be read.

Meshes are read only from their package's folder or the URDF's (:func:`confine_mesh`), and
checked before a visual model is built: a mesh that cannot be read is left out with a
warning instead of failing the playback (or the whole visual model) deep inside a mesh loader.

The checks are cheap and structural — what a loader needs to not fail:

- ``.stl``: binary (an 80-byte header, a triangle count, 50 bytes per triangle: the size must
  match exactly) or ASCII (``solid`` ... ``facet`` ... ``endsolid``);
- ``.dae``: well-formed XML (no DTD, no entities, no network) whose root is ``COLLADA``;
- ``.obj``: UTF-8 text with at least one vertex (``v x y z``) and one face (``f ...``);
- any mesh: at most :data:`MAX_MESH_BYTES` (it is embedded byte for byte in the HTML player).
"""

from __future__ import annotations

import math
import os
import re
import struct
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hoctl.errors import HoctlWarning, URDFError

__all__ = [
    "DRAWN_ATTRIBUTE",
    "MAX_MESH_BYTES",
    "MESH_DIRS_ENV",
    "MESH_MODES",
    "NO_MESHES_ENV",
    "PACKAGE_PATH_ENV",
    "allowed_mesh_dirs",
    "confine_mesh",
    "drawn_instead",
    "env_package_path",
    "mesh_mode",
    "mesh_problem",
    "readable_visuals",
    "resolve_mesh",
    "rewrite_meshes",
]

#: Attribute of a ``<visual>`` hoctl drew instead of the URDF's: ``"inertia"`` (the box of
#: its link's inertia) or ``"collision"`` (its collision geometry).
DRAWN_ATTRIBUTE = "hoctl_drawn"
#: Largest mesh file read [bytes] (64 MiB; real meshes are a few MB).
MAX_MESH_BYTES = 64 * 1024 * 1024

_OBJ_VERTEX = re.compile(rb"^v\s+\S+\s+\S+\s+\S+", re.M)
_OBJ_FACE = re.compile(rb"^f\s+\S+", re.M)


def mesh_problem(path: str | Path) -> str | None:
    """Why the mesh at ``path`` cannot be shown, or ``None`` if it looks readable.

    Args:
        path: A mesh file (``.stl``, ``.dae``, ``.obj``, ``.gltf``, ``.glb``; other formats
            are not checked).

    Returns:
        A short reason (``"truncated binary STL: 1000 bytes for 20 triangles"``), or ``None``.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if size > MAX_MESH_BYTES:
        return f"is {size / 2**20:.1f} MiB, more than the {MAX_MESH_BYTES // 2**20} MiB cap"
    suffix = path.suffix.lower()
    if suffix not in (".stl", ".dae", ".obj", ".gltf", ".glb"):
        return None
    try:
        data = path.read_bytes()
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if not data:
        return "is empty"
    if suffix in (".gltf", ".glb"):
        return _gltf(data, path, binary=suffix == ".glb")
    return {".stl": _stl, ".dae": _dae, ".obj": _obj}[suffix](data)


def _gltf(data: bytes, path: Path, binary: bool) -> str | None:
    """A glTF 2.0 file: its JSON readable, and every buffer and image it names either embedded
    (``data:``) or a file beside it, inside its folder (no other file is read)."""
    import json

    if binary:
        if len(data) < 20 or data[:4] != b"glTF":
            return "is not a binary glTF file (no 'glTF' header)"
        version, length = struct.unpack_from("<II", data, 4)
        (chunk, kind) = struct.unpack_from("<I4s", data, 12)
        if version != 2 or length != len(data) or kind != b"JSON" or 20 + chunk > len(data):
            return "is a truncated or malformed binary glTF"
        text = data[20 : 20 + chunk]
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        return f"is not a readable glTF JSON ({exc})"
    if not isinstance(doc, dict) or not isinstance(doc.get("asset"), dict):
        return "is JSON but not glTF (no 'asset')"
    folder = path.resolve().parent
    for what in ("buffers", "images"):
        for entry in doc.get(what, []) or []:
            uri = entry.get("uri") if isinstance(entry, dict) else None
            if uri is None or uri.startswith("data:"):
                continue
            from urllib.parse import unquote

            target = (folder / unquote(uri)).resolve()
            if folder not in target.parents:
                return f"names the file '{uri}' outside its folder (refused)"
            if what == "buffers" and not target.is_file():
                return f"names the buffer '{uri}', which is not beside it"
    return None


def _stl(data: bytes) -> str | None:
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * count:
            return None if count > 0 else "is a binary STL without triangles"
    head = data[:512].lstrip().lower()
    if head.startswith(b"solid"):
        tail = data[-1024:].lower()
        if b"facet" in data[:4096].lower() and b"endsolid" in tail:
            return None
        return "is a truncated or malformed ASCII STL"
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        return f"is not a valid STL ({len(data)} bytes, but the header announces {count} triangles)"
    return f"is not a valid STL ({len(data)} bytes)"


def _dae(data: bytes) -> str | None:
    from lxml import etree

    if b"<!DOCTYPE" in data[:4096] or b"<!ENTITY" in data:
        return "is a Collada file with a DTD or entities (refused)"
    parser = etree.XMLParser(
        resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False
    )
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        return f"is not well-formed Collada XML ({exc})"
    if root.getroottree().docinfo.doctype:
        return "is a Collada file with a DTD (refused)"
    if etree.QName(root).localname != "COLLADA":
        return f"is XML but not Collada (root <{etree.QName(root).localname}>)"
    return None


def _obj(data: bytes) -> str | None:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return "is not a text OBJ file"
    if not _OBJ_VERTEX.search(data) or not _OBJ_FACE.search(data):
        return "is an OBJ file without vertices or faces"
    return None


# ---------------------------------------------------------------- where meshes come from
def resolve_mesh(filename: str, base_dir: Path | None, package_dirs: Sequence[str | os.PathLike]):
    """Find a mesh file referenced by a URDF.

    Args:
        filename: The ``<mesh filename>``: ``package://pkg/rest``, ``file:///abs`` or a path
            (absolute, or relative to the URDF's folder).
        base_dir: Folder of the URDF file (``None`` for a string).
        package_dirs: Folders that contain ROS packages (``<dir>/<pkg>/...``), searched in order,
            followed by the folders of the ``ROS_PACKAGE_PATH`` environment variable.

    Returns:
        tuple: ``(path, candidates, root)``: the absolute path found (symlinks resolved, or
        ``None``), every path tried, and the folder the file must stay inside — the package's
        folder for ``package://``, the URDF's folder for a path (``None`` for a path in a URDF
        string).
    """
    candidates: list[tuple[Path, Path | None]] = []
    if filename.startswith("package://"):
        rest = filename[len("package://") :].lstrip("/")
        pkg, _, sub = rest.partition("/")
        dirs = [Path(d) for d in package_dirs]
        dirs += [Path(d) for d in env_package_path()]
        if pkg in ("", ".", "..") or "\\" in pkg:
            dirs = []  # no package has such a name: its "folder" would be a search folder's parent
        for d in dirs:
            candidates.append((d / rest, d / pkg))
            # ROS_PACKAGE_PATH entries may point at the package folder itself
            if d.name == pkg and sub:
                candidates.append((d / sub, d))
        if base_dir is not None and sub and pkg not in ("", ".", ".."):
            # the URDF inside its own package (pkg/urdf/arm.urdf), or beside it in a workspace
            for parent in [base_dir, *list(base_dir.parents)[:_UP_THE_TREE]]:
                if parent.name == pkg:
                    candidates.append((parent / sub, parent))
                elif (parent / pkg).is_dir():
                    candidates.append((parent / pkg / sub, parent / pkg))
        tail = sub
    else:
        p = Path(filename[len("file://") :] if filename.startswith("file://") else filename)
        candidates.append((p if p.is_absolute() or base_dir is None else base_dir / p, base_dir))
        tail = p.as_posix()
    if base_dir is not None:
        candidates += _beside(tail, base_dir)
    for c, root in candidates:
        for option in (c, *_other_cases(c)):
            if option.is_file():
                return (
                    option.resolve(),
                    [t for t, _ in candidates],
                    root.resolve() if root else None,
                )
    return None, [t for t, _ in candidates], None


#: How many folders above the URDF's own a ``package://`` name is looked for.
_UP_THE_TREE = 6

#: Folders of ``package://`` packages besides the ones given (``os.pathsep``-separated), searched
#: before ``ROS_PACKAGE_PATH``; the command line's ``--package-dir`` adds to it.
PACKAGE_PATH_ENV = "HOCTL_PACKAGE_PATH"


def env_package_path() -> list[str]:
    """The folders of :data:`PACKAGE_PATH_ENV`, then of ``ROS_PACKAGE_PATH``."""
    out = []
    for var in (PACKAGE_PATH_ENV, "ROS_PACKAGE_PATH"):
        out += [d for d in os.environ.get(var, "").split(os.pathsep) if d]
    return out


def _beside(tail: str, base_dir: Path) -> list[tuple[Path, Path]]:
    """Where a CAD export or a copied description keeps its meshes: the part of the name from
    its ``meshes/`` folder on (else its file name), in a ``meshes/`` folder beside the URDF or
    beside the URDF's folder, or in the URDF's folder itself; each confined to that folder."""
    parts = [x for x in tail.replace("\\", "/").split("/") if x]
    if not parts or ".." in parts:
        return []
    low = [x.lower() for x in parts]
    inner = parts[low.index("meshes") + 1 :] if "meshes" in low[:-1] else parts[-1:]
    out = []
    for folder in (base_dir / "meshes", base_dir.parent / "meshes", base_dir):
        out.append((folder.joinpath(*inner), folder))
    return out


def _other_cases(path: Path) -> tuple[Path, ...]:
    """``path`` with its extension in lower and upper case (``.STL`` for ``.stl``, ...)."""
    suffix = path.suffix
    if not suffix:
        return ()
    return tuple(path.with_suffix(s) for s in {suffix.lower(), suffix.upper()} - {suffix})


def _inside(path: Path, root: Path) -> bool:
    try:
        path.relative_to(root)
    except ValueError:
        return False
    return True


#: Environment variable with extra folders meshes may be read from (``os.pathsep``-separated);
#: the command line's ``--allow-mesh-dir`` sets it.
MESH_DIRS_ENV = "HOCTL_ALLOW_MESH_DIRS"


def allowed_mesh_dirs(extra: Sequence[str | os.PathLike] = ()) -> list[Path]:
    """``extra`` and the folders of :data:`MESH_DIRS_ENV`, resolved."""
    dirs = [*extra, *(d for d in os.environ.get(MESH_DIRS_ENV, "").split(os.pathsep) if d)]
    return [Path(d).expanduser().resolve() for d in dirs]


def confine_mesh(found: Path, root: Path | None, allowed: list[Path], fname: str, where: str):
    """Refuse a mesh outside its package or the URDF's folder (and outside every allowed folder):
    its bytes would end up in a page the user shares."""
    roots = ([root] if root is not None else []) + allowed
    if any(_inside(found, r) for r in roots):
        return
    shown = ", ".join(f"'{r}'" for r in roots) or "(none: the URDF is a string)"
    raise URDFError(
        f"{where}: mesh '{fname}' resolves to '{found}', outside the folders meshes are read from "
        f"({shown}). hoctl reads meshes only from the URDF's folder and the packages' folders; "
        "if that file is meant, allow its folder: --allow-mesh-dir DIR (allow_mesh_dirs=[DIR])."
    )


def rewrite_meshes(root, base_dir, package_dirs, where: str, check_meshes, allowed) -> tuple:
    """Every ``<mesh>`` of the URDF tree ``root`` resolved (:func:`resolve_mesh`), confined
    (:func:`confine_mesh`) and given its absolute path, or, when it cannot be found, handled as
    ``check_meshes`` says (:func:`mesh_mode`): refused, left out with one warning, left out
    silently; ``"none"`` leaves every mesh out.

    Returns:
        The resolved paths.
    """
    meshes: list[str] = []
    mode = mesh_mode(check_meshes)
    missing: list[tuple[str, list]] = []
    for mesh in list(root.iter("mesh")):
        fname = mesh.get("filename")
        if not fname:
            raise URDFError(f"{where}: a <mesh> has no filename.")
        if mode == "none":  # --no-meshes: the dynamics only (playback draws stand-ins)
            if not _stand_in(mesh):
                _drop_geometry(mesh)
            continue
        found, tried, folder = resolve_mesh(fname, base_dir, package_dirs)
        if found is None:
            if mode == "error":
                tried_s = ", ".join(f"'{t}'" for t in tried) or "(no package_dirs given)"
                raise URDFError(
                    f"{where}: mesh '{fname}' not found (searched {tried_s}). Pass "
                    "package_dirs=[...] (the folder that contains the package) or fix the path; "
                    "check_meshes='warn' loads the robot without the meshes it cannot find."
                )
            if mode == "drop" or not _stand_in(mesh):
                _drop_geometry(mesh)
            missing.append((fname, tried))
            continue
        confine_mesh(found, folder, allowed, fname, where)
        mesh.set("filename", str(found))
        meshes.append(str(found))
    if missing and mode == "warn":
        message = _missing_message(where, missing)
        if message not in _WARNED_MISSING:  # once per file and process, however often loaded
            _WARNED_MISSING.add(message)
            warnings.warn(message, HoctlWarning, stacklevel=4)
    return tuple(meshes)


#: The missing-mesh warnings given in this process (a command may load a robot more than once).
_WARNED_MISSING: set[str] = set()


def _drop_geometry(mesh) -> None:
    """Remove the ``<visual>``/``<collision>`` a ``<mesh>`` belongs to (a ``<visual>`` left
    without geometry would make urdfdom print an error per element)."""
    geometry = mesh.getparent()
    element = geometry.getparent() if geometry is not None else None
    if element is not None and element.getparent() is not None:
        element.getparent().remove(element)
    elif geometry is not None and element is not None:
        element.remove(geometry)


def _missing_message(where: str, missing) -> str:
    """One line for every mesh a load could not find."""
    names = sorted({f for f, _ in missing})
    folders = []
    for _, tried in missing:
        for t in tried:
            folder = str(Path(t).parent)
            if folder not in folders:
                folders.append(folder)
    shown = f"'{names[0]}'" + (f" and {len(names) - 1} more" if len(names) > 1 else "")
    searched = ", ".join(f"'{f}'" for f in folders[:2]) + (
        f" and {len(folders) - 2} more" if len(folders) > 2 else ""
    )
    return (
        f"{where}: {len(names)} mesh file(s) not found, left out ({shown}; searched "
        f"{searched or 'nowhere: no package folder given'}); the dynamics do not need them, and "
        "playback draws such links as boxes of their inertia. To see the meshes, give the folder "
        "that holds the package: --package-dir DIR (package_dirs=[DIR], or HOCTL_PACKAGE_PATH); "
        "--no-meshes reads none."
    )


def _stand_in(mesh) -> bool:
    """Replace a ``<visual>``'s missing mesh by a box of its link's equivalent inertia (the
    box of uniform density with the link's mass and principal moments, at its centre of mass),
    so playback still shows the link; ``False`` if the link has no usable inertial (the visual
    is then dropped)."""
    geometry = mesh.getparent()
    visual = geometry.getparent() if geometry is not None else None
    link = visual.getparent() if visual is not None else None
    if visual is None or link is None or visual.tag != "visual":
        return False
    size, origin = _inertia_box(link)
    if size is None:
        return False
    from lxml import etree

    geometry.remove(mesh)
    etree.SubElement(geometry, "box", size=" ".join(f"{s:.6g}" for s in size))
    visual.set(DRAWN_ATTRIBUTE, "inertia")  # the page says which links are stand-ins
    old = visual.find("origin")
    if old is not None:
        visual.remove(old)
    visual.insert(0, origin)
    return True


def _inertia_box(link):
    """``(size (3,) [m], <origin>)`` of the box with ``link``'s mass and principal moments of
    inertia about its centre of mass, or ``(None, None)``."""
    from lxml import etree

    inertial = link.find("inertial")
    if inertial is None or inertial.find("mass") is None or inertial.find("inertia") is None:
        return None, None
    try:
        m = float(inertial.find("mass").get("value", "0"))
        inertia = inertial.find("inertia")
        ixx, iyy, izz = (float(inertia.get(k, "0")) for k in ("ixx", "iyy", "izz"))
        ixy, ixz, iyz = (float(inertia.get(k, "0")) for k in ("ixy", "ixz", "iyz"))
    except ValueError:
        return None, None
    if not (m > 0 and math.isfinite(m)):
        return None, None
    J = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    w, R = np.linalg.eigh(J)
    if not np.all(np.isfinite(w)):
        return None, None
    # a box of sides a, b, c: I_a = m (b² + c²) / 12, ...
    sq = 6.0 / m * np.array([w[1] + w[2] - w[0], w[0] + w[2] - w[1], w[0] + w[1] - w[2]])
    size = np.sqrt(np.clip(sq, 0.0, None))
    size = np.where(size > 1e-3, size, 0.01)  # a point mass or a rod: still visible
    size = np.minimum(size, _reach(link))  # inflated inertias (UR5's wrists) stay arm-sized
    if np.linalg.det(R) < 0:
        R[:, 0] = -R[:, 0]
    # the inertial frame's pose, then the principal axes within it
    o = inertial.find("origin")
    xyz = (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()
    rpy = [float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    R0 = _rpy_matrix(*rpy) @ R
    roll = math.atan2(R0[2, 1], R0[2, 2])
    pitch = math.asin(max(-1.0, min(1.0, -R0[2, 0])))
    yaw = math.atan2(R0[1, 0], R0[0, 0])
    origin = etree.Element("origin", xyz=" ".join(xyz),
                           rpy=f"{roll:.9g} {pitch:.9g} {yaw:.9g}")  # fmt: skip
    return size, origin


def _reach(link) -> float:
    """The largest side a stand-in of ``link`` may have [m]: 1.5 times the distance to its
    farthest child joint (a tip link: to its centre of mass, doubled), at least 5 cm."""
    robot = link.getparent()
    name = link.get("name")
    far = 0.0
    for joint in robot.findall("joint") if robot is not None else ():
        parent = joint.find("parent")
        origin = joint.find("origin")
        if parent is None or parent.get("link") != name or origin is None:
            continue
        try:
            far = max(
                far, math.dist((0, 0, 0), [float(x) for x in origin.get("xyz", "0 0 0").split()])
            )
        except ValueError:
            continue
    if far == 0.0:
        o = link.find("inertial/origin")
        try:
            xyz = [float(x) for x in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            far = 2.0 * math.dist((0, 0, 0), xyz)
        except ValueError:
            far = 0.0
    return max(0.05, 1.5 * far)


def _rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


#: What a loader does with the meshes (``check_meshes=``): ``"error"`` (True: one that cannot
#: be found is an error), ``"warn"`` (the default: one warning per load naming the missing files,
#: the robot loads without them), ``"drop"`` (False: missing ones dropped silently), ``"none"``
#: (no mesh read at all: ``--no-meshes``).
MESH_MODES = ("error", "warn", "drop", "none")

#: Set to ``1`` by the command line's ``--no-meshes``: loaders read no mesh (worker processes
#: included).
NO_MESHES_ENV = "HOCTL_NO_MESHES"


def mesh_mode(check_meshes) -> str:
    """``check_meshes`` as one of :data:`MESH_MODES` (``None``: ``"none"`` under
    :data:`NO_MESHES_ENV`, else ``"warn"``)."""
    from hoctl.errors import InvalidParameterError

    if check_meshes is None:
        return "none" if os.environ.get(NO_MESHES_ENV, "") == "1" else "warn"
    if check_meshes is True:
        return "error"
    if check_meshes is False:
        return "drop"
    if check_meshes in MESH_MODES:
        return check_meshes
    raise InvalidParameterError(
        f"check_meshes must be True, False or one of {', '.join(MESH_MODES)}, got {check_meshes!r}."
    )


def drawn_instead(xml: str) -> dict[str, tuple[str, ...]]:
    from lxml import etree

    """The links of ``xml`` whose ``<visual>`` hoctl drew instead of the URDF's, by what
    (:data:`DRAWN_ATTRIBUTE`)."""
    out: dict[str, list[str]] = {}
    for visual in etree.fromstring(xml.encode()).iter("visual"):
        kind = visual.get(DRAWN_ATTRIBUTE)
        if kind:
            out.setdefault(kind, []).append(visual.getparent().get("name"))
    return {k: tuple(dict.fromkeys(v)) for k, v in out.items()}


def readable_visuals(xml: str, name: str) -> str:
    """The URDF without the ``<visual>`` elements whose mesh cannot be read (each one warned
    about): one bad mesh must not take the whole visual model with it. Such a link is drawn
    with its ``<collision>`` geometry instead when that one can be read."""
    import copy
    import warnings

    from lxml import etree

    def problem_of(element) -> str | None:
        for mesh in element.iter("mesh"):
            found = mesh_problem(mesh.get("filename", ""))
            if found is not None:
                return found
        return None

    root = etree.fromstring(xml.encode())
    dropped = False
    for visual in list(root.iter("visual")):
        problem = problem_of(visual)
        if problem is None:
            continue
        link = visual.getparent()
        mesh = next(visual.iter("mesh")).get("filename")
        stand_in = next((c for c in link.findall("collision") if problem_of(c) is None), None)
        instead = "that part is left out of the view"
        if stand_in is not None:
            replacement = copy.deepcopy(stand_in)
            replacement.tag = "visual"
            replacement.set(DRAWN_ATTRIBUTE, "collision")
            link.insert(link.index(visual), replacement)
            instead = "its collision geometry is drawn instead"
        warnings.warn(
            f"robot '{name}': the mesh '{mesh}' of link '{link.get('name')}' {problem}; {instead}.",
            HoctlWarning,
            stacklevel=4,
        )
        link.remove(visual)
        dropped = True
    return etree.tostring(root, encoding="unicode") if dropped else xml
