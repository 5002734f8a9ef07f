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

import os
import re
import struct
from collections.abc import Sequence
from pathlib import Path

from hoctl.errors import URDFError

__all__ = [
    "MAX_MESH_BYTES",
    "MESH_DIRS_ENV",
    "allowed_mesh_dirs",
    "confine_mesh",
    "mesh_problem",
    "resolve_mesh",
]

#: Largest mesh file read [bytes] (64 MiB; real meshes are a few MB).
MAX_MESH_BYTES = 64 * 1024 * 1024

_OBJ_VERTEX = re.compile(rb"^v\s+\S+\s+\S+\s+\S+", re.M)
_OBJ_FACE = re.compile(rb"^f\s+\S+", re.M)


def mesh_problem(path: str | Path) -> str | None:
    """Why the mesh at ``path`` cannot be shown, or ``None`` if it looks readable.

    Args:
        path: A mesh file (``.stl``, ``.dae``, ``.obj``; other formats are not checked).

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
    if suffix not in (".stl", ".dae", ".obj"):
        return None
    try:
        data = path.read_bytes()
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if not data:
        return "is empty"
    return {".stl": _stl, ".dae": _dae, ".obj": _obj}[suffix](data)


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
        dirs += [Path(d) for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
        for d in dirs:
            candidates.append((d / rest, d / pkg))
            # ROS_PACKAGE_PATH entries may point at the package folder itself
            if d.name == pkg and sub:
                candidates.append((d / sub, d))
    else:
        p = Path(filename[len("file://") :] if filename.startswith("file://") else filename)
        candidates.append((p if p.is_absolute() or base_dir is None else base_dir / p, base_dir))
    for c, root in candidates:
        if c.is_file():
            return c.resolve(), [t for t, _ in candidates], root.resolve() if root else None
    return None, [t for t, _ in candidates], None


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
