"""A robot's Pinocchio visual model as three.js geometries, each converted once per robot.

URDF primitives (box, cylinder, cone, sphere, capsule, ellipsoid) become three.js geometries, mesh
files (``.dae``, ``.obj``, ``.stl``) are embedded byte for byte, and the meshes of other formats
Pinocchio reads (``.gltf``, ``.glb``, ...: assimp's) as the triangles it read, at most
:data:`MESH_TRIANGLES` of them. A tinted arm (several results,
the ghosts) does not show a mesh file's own materials, so it takes a lighter form of the mesh
instead (:func:`simplified`): the triangles Pinocchio loaded, reduced to at most
:data:`SIMPLIFY_TRIANGLES` by quadric decimation (fast-simplification), as typed arrays — which the
browser decodes without parsing Collada XML and draws with a few times fewer triangles. Pinocchio
is imported inside the functions.
"""

from __future__ import annotations

import json
import math
import uuid
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, HoctlWarning

__all__ = [
    "EXT_FLOAT32",
    "EXT_UINT8",
    "EXT_UINT32",
    "MESH_TRIANGLES",
    "SIMPLIFY_TRIANGLES",
    "Part",
    "Visual",
    "load_visual",
    "positions_attribute",
    "simplified",
    "stable_uuid",
    "translation",
]

#: msgpack extension codes of MeshCat's typed arrays (Uint8Array, Float32Array), as in
#: ``meshcat.geometry.threejs_type``; not imported from there because importing the meshcat
#: package takes 0.2-0.4 s and loads zmq, tornado, IPython and PIL, none of which the page needs.
EXT_UINT8, EXT_UINT32, EXT_FLOAT32 = 0x12, 0x16, 0x17
#: Most triangles of a simplified mesh (a link of UR5 has 2 000-30 000 as shipped).
SIMPLIFY_TRIANGLES = 3000
#: Most triangles of a mesh embedded as its triangles (a glTF link; more are decimated).
MESH_TRIANGLES = 100_000

_MESH_FORMATS = {".dae": "dae", ".obj": "obj", ".stl": "stl"}
_UUID_NS = uuid.UUID("8d7f6c2e-3b1a-4f5e-9c0d-2a6b4e8f1c37")
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])  # three.js y → z


def translation(v: Sequence[float]) -> np.ndarray:
    """The ``(4, 4)`` homogeneous transform of a translation ``v`` ``(3,)`` [m]."""
    m = np.eye(4)
    m[:3, 3] = v
    return m


@dataclass
class Part:
    """One three.js mesh of a geometry object: a shared geometry and its intrinsic transform.

    Attributes:
        key: Geometry sharing key (the mesh file, or the primitive and its dimensions).
        geometry: three.js geometry JSON, its ``uuid`` included.
        intrinsic: ``(4, 4)`` transform of the mesh in the geometry frame (no mesh scale).
        mesh: For a mesh file, Pinocchio's loaded mesh (vertices scaled), for :func:`simplified`.
        light: The simplified geometry, once made (:func:`simplified`).
    """

    key: str
    geometry: dict
    intrinsic: np.ndarray
    mesh: Any = None
    light: dict | None = None


@dataclass
class Visual:
    """The visual model of one robot, converted once (``G`` geometry objects).

    Attributes:
        name: The robot's name.
        robot: The :class:`~hoctl.Robot`.
        model: Its Pinocchio model (``nq`` joint positions).
        geom: Its Pinocchio visual ``GeometryModel``.
        data: Pinocchio data of ``model``.
        gdata: Pinocchio geometry data of ``geom``.
        parts: Per geometry object, its three.js meshes (empty: not shown).
        colors: Per geometry object, the URDF colour ``(r, g, b, a)`` in [0, 1].
        scales: Per geometry object, the ``(3,)`` mesh scale.
        native: Per geometry object, whether it is a Collada mesh shown with its own materials
            when the arm is not tinted.
        spheres: Per geometry object, its local bounding sphere ``(centre (3,) [m], radius
            [m])``.
        drawn_instead: The links drawn with something else than their URDF visual, by what
            (:meth:`hoctl.Robot.drawn_instead`), for the page to say so.
    """

    name: str
    robot: Any
    model: Any
    geom: Any
    data: Any
    gdata: Any
    parts: list[list[Part]]
    colors: list[tuple[float, float, float, float]]
    scales: list[np.ndarray]
    native: list[bool]
    spheres: list[tuple[np.ndarray, float]]
    drawn_instead: dict | None = None

    def placements(self, q: np.ndarray) -> np.ndarray:
        """Geometry placements in the robot base frame.

        Args:
            q: Joint positions, shape ``(F, nq)``.

        Returns:
            Homogeneous transforms, shape ``(F, G, 4, 4)`` [m].
        """
        import pinocchio as pin

        n_geom = len(self.geom.geometryObjects)
        out = np.empty((q.shape[0], n_geom, 4, 4))
        for f, qf in enumerate(q):
            pin.forwardKinematics(self.model, self.data, qf)
            pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
            for g in range(n_geom):
                out[f, g] = self.gdata.oMg[g].homogeneous
        return out


def stable_uuid(*parts: Any) -> str:
    """A UUID that depends only on ``parts`` (so that equal inputs give byte-identical pages)."""
    return str(uuid.uuid5(_UUID_NS, "/".join(str(p) for p in parts)))


def load_visual(robot: Any, cache: dict, where: str, joints: Sequence[str] | None) -> Visual:
    """The converted visual model of a robot, loaded and converted once per ``cache``.

    Args:
        robot: A :class:`~hoctl.Robot`, a robot name or URDF path to load, or a result's robot
            record (``meta["robot_source"]``, loaded with :func:`hoctl.robot.load_recorded`).
        cache: Visual models converted so far (filled in).
        where: The result the robot is for, as error messages name it.
        joints: The result's joint names (``meta["joint_names"]``), or ``None``: the robot is
            loaded with these joints if it can be, else with all of them.

    Returns:
        The robot's visual model, ``G`` geometry objects.

    Raises:
        HoctlError: The robot cannot be loaded or has no visual model.
    """
    import hoctl
    from hoctl.robot.model import Robot

    if isinstance(robot, Robot):
        key: Any = ("robot", id(robot))
    elif isinstance(robot, Mapping):  # a result's robot record
        key = ("record", json.dumps(robot, sort_keys=True, default=str))
    else:
        key = ("name", str(robot), tuple(joints) if joints else None)
    if key in cache:
        return cache[key]
    if isinstance(robot, Mapping):
        from hoctl.robot import load_recorded

        try:
            robot = load_recorded(robot)
        except HoctlError as exc:
            raise HoctlError(f"cannot load the robot of {where}: {exc}") from exc
    elif not isinstance(robot, Robot):
        try:
            try:
                robot = hoctl.load_robot(str(robot), joints=list(joints) if joints else None)
            except HoctlError:
                if not joints:
                    raise
                robot = hoctl.load_robot(str(robot))  # a robot without the result's joints
        except HoctlError as exc:
            raise HoctlError(
                f"cannot load robot '{robot}' for {where}: {exc} Pass the robot explicitly "
                "(robot=..., or --robot NAME_OR_URDF)."
            ) from exc
    try:
        model, geom = robot.visual_model()
    except HoctlError as exc:
        raise HoctlError(f"{where}: {exc}") from exc
    parts, colors, scales, spheres, native = [], [], [], [], []
    for gobj in geom.geometryObjects:
        parts.append(_geometry_parts(gobj, robot.name))
        native.append(
            len(parts[-1]) == 1
            and parts[-1][0].geometry.get("format") == "dae"
            and not bool(gobj.overrideMaterial)
        )
        colors.append(tuple(float(c) for c in np.asarray(gobj.meshColor).ravel()[:4]))
        scale = np.asarray(gobj.meshScale, dtype=float).ravel()[:3]
        scales.append(scale)
        spheres.append(_bounding_sphere(gobj, scale))
    visual = Visual(
        name=robot.name,
        robot=robot,
        model=model,
        geom=geom,
        data=model.createData(),
        gdata=geom.createData(),
        parts=parts,
        colors=colors,
        scales=scales,
        native=native,
        spheres=spheres,
        drawn_instead=robot.drawn_instead(),
    )
    cache[key] = visual
    return visual


def _bounding_sphere(gobj: Any, scale: np.ndarray) -> tuple[np.ndarray, float]:
    try:
        gobj.geometry.computeLocalAABB()
        centre = np.asarray(gobj.geometry.aabb_center, dtype=float) * scale
        radius = float(gobj.geometry.aabb_radius) * float(np.max(np.abs(scale)))
    except (AttributeError, RuntimeError, TypeError):
        centre, radius = np.zeros(3), 0.05
    if not (math.isfinite(radius) and np.all(np.isfinite(centre))):
        centre, radius = np.zeros(3), 0.05
    return centre, radius


def _geometry_parts(gobj: Any, robot_name: str) -> list[Part]:
    """three.js geometries of a Pinocchio geometry object (primitives or an embedded mesh)."""
    geo = gobj.geometry
    kind = type(geo).__name__
    eye = np.eye(4)

    def part(key: str, data: dict, intrinsic: np.ndarray = eye) -> Part:
        return Part(key, {"uuid": stable_uuid("geometry", key), **data}, intrinsic)

    def cylinder(length: float, r_top: float, r_bottom: float, at: np.ndarray = eye) -> Part:
        key = f"cylinder:{length:.6g}:{r_top:.6g}:{r_bottom:.6g}"
        data = {
            "type": "CylinderGeometry",
            "radiusTop": r_top,
            "radiusBottom": r_bottom,
            "height": length,
            "radialSegments": 48,
        }
        return part(key, data, at @ _Y_TO_Z)

    def sphere(radius: float, at: np.ndarray = eye) -> Part:
        data = {"type": "SphereGeometry", "radius": radius, "widthSegments": 32}
        return part(f"sphere:{radius:.6g}", {**data, "heightSegments": 16}, at)

    if kind == "Box":
        x, y, z = (2.0 * float(v) for v in geo.halfSide)
        data = {"type": "BoxGeometry", "width": x, "height": y, "depth": z}
        return [part(f"box:{x:.6g}:{y:.6g}:{z:.6g}", data)]
    if kind == "Cylinder":
        r = float(geo.radius)
        return [cylinder(2.0 * float(geo.halfLength), r, r)]
    if kind == "Cone":
        return [cylinder(2.0 * float(geo.halfLength), 0.0, float(geo.radius))]
    if kind == "Sphere":
        return [sphere(float(geo.radius))]
    if kind == "Capsule":
        r, h = float(geo.radius), float(geo.halfLength)
        return [
            cylinder(2.0 * h, r, r),
            sphere(r, translation([0, 0, h])),
            sphere(r, translation([0, 0, -h])),
        ]
    if kind == "Ellipsoid":
        radii = np.asarray(geo.radii, dtype=float)
        return [sphere(1.0, np.diag([*radii, 1.0]))]
    path = Path(gobj.meshPath) if gobj.meshPath else None
    fmt = _MESH_FORMATS.get(path.suffix.lower()) if path is not None else None
    if fmt is not None and path is not None and path.is_file():
        raw = path.read_bytes()
        if fmt == "stl":
            import umsgpack

            payload: Any = umsgpack.Ext(EXT_UINT8, raw)
        else:
            payload = raw.decode("utf-8", errors="replace")
        key = f"mesh:{path.resolve()}"
        p = part(key, {"type": "_meshfile_geometry", "format": fmt, "data": payload})
        p.mesh = geo if hasattr(geo, "num_tris") else None
        return [p]
    if path is not None and path.is_file() and int(getattr(geo, "num_tris", 0) or 0) > 0:
        # a format three.js's loaders here do not read (glTF: Drake's models): the triangles
        # Pinocchio read with assimp
        key = f"mesh:{path.resolve()}"
        scale = np.asarray(gobj.meshScale, dtype=float).ravel()[:3]
        data = _triangles(geo, scale, MESH_TRIANGLES, stable_uuid("geometry", key))
        if data is not None:
            p = part(key, data)
            p.mesh = geo
            p.light = _triangles(geo, scale, SIMPLIFY_TRIANGLES, stable_uuid("light", key))
            return [p]
    warnings.warn(
        f"robot '{robot_name}': geometry '{gobj.name}' ({kind}, mesh '{gobj.meshPath}') cannot be "
        "shown (supported: boxes, cylinders, cones, spheres, capsules, ellipsoids and the "
        "meshes Pinocchio reads: .dae, .obj, .stl, .gltf, .glb, ...); it is left out.",
        HoctlWarning,
        stacklevel=3,
    )
    return []


def positions_attribute(points: np.ndarray) -> dict:
    """A three.js BufferGeometry ``position`` attribute of ``points`` ``(F, 3)`` [m]
    (Float32Array, as a MeshCat msgpack typed array)."""
    import umsgpack

    data = np.ascontiguousarray(np.asarray(points).reshape(-1), "<f4").tobytes()
    return {
        "itemSize": 3,
        "type": "Float32Array",
        "array": umsgpack.Ext(EXT_FLOAT32, data),
        "normalized": False,
    }


def simplified(part: Part, scale: np.ndarray) -> dict | None:
    """The light form of a mesh part (its triangles reduced to :data:`SIMPLIFY_TRIANGLES` by
    quadric decimation), or ``None`` when there is none: not a mesh, fast-simplification missing,
    or the mesh empty. Made once per part.

    Args:
        part: A part of :func:`load_visual`.
        scale: The geometry's mesh scale ``(3,)`` (Pinocchio's vertices carry it already; the
            geometry is returned in unscaled units, as the mesh file is).

    Returns:
        three.js ``BufferGeometry`` JSON (positions Float32Array, index Uint32Array).
    """
    if part.light is not None or part.mesh is None:
        return part.light
    part.light = _triangles(part.mesh, scale, SIMPLIFY_TRIANGLES, stable_uuid("light", part.key))
    return part.light


def _triangles(mesh: Any, scale: np.ndarray, limit: int, uuid: str) -> dict | None:
    """three.js ``BufferGeometry`` JSON of Pinocchio's loaded mesh (positions Float32Array,
    index Uint32Array), at most ``limit`` triangles (quadric decimation when fast-simplification
    is installed, else ``None`` above it); ``None`` for an empty mesh."""
    import umsgpack

    n_tris = int(mesh.num_tris)
    if n_tris == 0:
        return None
    v = np.asarray(mesh.vertices(), dtype=float)
    t = np.empty((n_tris, 3), dtype=np.int64)
    for i in range(n_tris):
        tri = mesh.tri_indices(i)
        t[i] = (tri[0], tri[1], tri[2])
    if n_tris > limit:
        try:
            import fast_simplification
        except ImportError:
            return None
        # agg = 3, less aggressive than the default 7, keeps thin parts: at 7 the UR5 forearm
        # lost 12 cm of its end at the same triangle count
        v, t = fast_simplification.simplify(v, t, target_reduction=1.0 - limit / n_tris, agg=3)
    s = np.where(np.abs(scale) > 0, scale, 1.0)
    v = v / s  # the page applies the mesh scale, as for the file
    return {
        "uuid": uuid,
        "type": "BufferGeometry",
        "data": {
            "attributes": {"position": positions_attribute(v)},
            "index": {
                "type": "Uint32Array",
                "array": umsgpack.Ext(EXT_UINT32, np.ascontiguousarray(t, "<u4").tobytes()),
            },
        },
    }
