"""Meshcat playback of simulation results: a self-contained HTML file, or the live viewer.

:func:`export_html` writes one HTML file that replays recorded motions in the browser without any
server: the MeshCat three.js viewer bundled with the ``meshcat`` package is inlined, every mesh
file is embedded once (arms of the same robot share it), and the motion is one MeshCat animation
(keyframes of each link's pose at ``fps`` frames per second) with play/pause, a time slider and a
speed selector. Several results are shown as arms of distinct colours, side by side or overlaid,
each with the reference ``q_ref`` as a semi-transparent ghost arm. The page makes no network
request (its Content-Security-Policy forbids them) and opens offline by double-click.

:func:`play_live` streams the same motions in real time to Pinocchio's ``MeshcatVisualizer``
through a MeshCat server bound to 127.0.0.1, once a browser has connected to it.

:func:`read_scene` decodes the MeshCat commands stored in an exported file (for checks and
debugging).

Everything heavy (Pinocchio, meshcat, msgpack) is imported inside the functions.
"""

from __future__ import annotations

import base64
import contextlib
import gzip
import html
import io
import json
import math
import os
import re
import struct
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, HoctlWarning, InvalidParameterError, ShapeError

__all__ = [
    "BACKGROUND",
    "GHOST_COLOR",
    "GHOST_OPACITY",
    "LAYOUTS",
    "PALETTE",
    "export_html",
    "parse_color",
    "play_live",
    "read_scene",
]

#: Arm colours of several results, in order (Okabe–Ito, distinguishable with colour blindness).
PALETTE: tuple[str, ...] = (
    "#e69f00",  # orange
    "#0072b2",  # blue
    "#009e73",  # bluish green
    "#d55e00",  # vermillion
    "#cc79a7",  # reddish purple
    "#56b4e9",  # sky blue
    "#f0e442",  # yellow
    "#000000",  # black
)
#: Colour and opacity of the reference ghost arm.
GHOST_COLOR = "#7f8c9a"
GHOST_OPACITY = 0.35
#: Background gradient (top, bottom), RGB in [0, 1].
BACKGROUND = ((0.93, 0.94, 0.96), (0.66, 0.70, 0.76))
#: ``side``: results next to each other along y; ``overlay``: all at the same place.
LAYOUTS = ("side", "overlay")

_NAMED_COLORS = {
    "orange": "#e69f00",
    "blue": "#0072b2",
    "green": "#009e73",
    "red": "#d55e00",
    "purple": "#cc79a7",
    "cyan": "#56b4e9",
    "yellow": "#f0e442",
    "black": "#000000",
    "white": "#ffffff",
    "grey": "#808080",
    "gray": "#808080",
}
#: Colour spec meaning "the robot's own (URDF) colours".
_OWN = ("own", "urdf", "robot")

_ROOT = "/meshcat/hoctl"  # MeshCat path of the played arms
_MESH_FORMATS = {".dae": "dae", ".obj": "obj", ".stl": "stl"}
_UUID_NS = uuid.UUID("8d7f6c2e-3b1a-4f5e-9c0d-2a6b4e8f1c37")
_EXT_UINT8, _EXT_FLOAT32 = 0x12, 0x17  # msgpack extension codes of MeshCat's typed arrays
_VFOV_DEG, _ASPECT = 45.0, 16 / 9  # camera framing: vertical field of view, assumed aspect
_MAX_FRAMES = 200_000


# ---------------------------------------------------------------------------------------------
# colours
def parse_color(spec: Any) -> tuple[float, float, float] | None:
    """An RGB colour in [0, 1] from ``"#rrggbb"``, ``"rrggbb"``, a name, an int ``0xRRGGBB`` or an
    ``(r, g, b)`` triple in [0, 1]; ``None`` for ``"own"`` (the robot's URDF colours).

    Raises:
        InvalidParameterError: Not a colour.
    """
    if isinstance(spec, str):
        s = spec.strip().lower()
        if s in _OWN:
            return None
        s = _NAMED_COLORS.get(s, s)
        m = re.fullmatch(r"#?([0-9a-f]{6})", s)
        if not m:
            raise InvalidParameterError(
                f"colour {spec!r} is not '#rrggbb', a name ({', '.join(sorted(_NAMED_COLORS))}) "
                "or 'own'."
            )
        v = int(m.group(1), 16)
        return ((v >> 16) / 255.0, ((v >> 8) & 255) / 255.0, (v & 255) / 255.0)
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool) and 0 <= spec <= 0xFFFFFF:
        v = int(spec)
        return ((v >> 16) / 255.0, ((v >> 8) & 255) / 255.0, (v & 255) / 255.0)
    try:
        rgb = np.asarray(spec, dtype=float)
    except (TypeError, ValueError):
        rgb = np.zeros(0)
    if rgb.shape in ((3,), (4,)) and np.all(np.isfinite(rgb)) and np.all((rgb >= 0) & (rgb <= 1)):
        return (float(rgb[0]), float(rgb[1]), float(rgb[2]))
    raise InvalidParameterError(f"colour {spec!r} is not '#rrggbb', a name, 0xRRGGBB or (r, g, b).")


def _hex(rgb: Sequence[float]) -> int:
    r, g, b = (min(255, max(0, round(float(c) * 255))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _css(rgb: Sequence[float]) -> str:
    return f"#{_hex(rgb):06x}"


# ---------------------------------------------------------------------------------------------
# scene preparation (shared by the HTML export and the live viewer)
@dataclass
class _Part:
    """One three.js mesh of a geometry object: a shared geometry and its intrinsic transform."""

    key: str  # geometry sharing key (mesh file or primitive and dimensions)
    geometry: dict  # three.js geometry JSON (uuid included)
    intrinsic: np.ndarray  # (4, 4) transform of the mesh in the geometry frame (no scale)


@dataclass
class _Visual:
    """The visual model of one robot, converted once."""

    name: str
    robot: Any
    model: Any
    geom: Any
    data: Any
    gdata: Any
    parts: list[list[_Part]]  # per geometry object
    colors: list[tuple[float, float, float, float]]  # URDF RGBA per geometry object
    scales: list[np.ndarray]  # (3,) mesh scale per geometry object
    native: list[bool]  # a Collada mesh shown with its own materials when the arm is not tinted
    spheres: list[tuple[np.ndarray, float]]  # local bounding sphere (centre (3,), radius [m])

    def placements(self, q: np.ndarray) -> np.ndarray:
        """``(F, G, 4, 4)`` geometry placements in the robot base frame for ``q`` ``(F, nq)``."""
        import pinocchio as pin

        n_geom = len(self.geom.geometryObjects)
        out = np.empty((q.shape[0], n_geom, 4, 4))
        for f, qf in enumerate(q):
            pin.forwardKinematics(self.model, self.data, qf)
            pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
            for g in range(n_geom):
                out[f, g] = self.gdata.oMg[g].homogeneous
        return out


@dataclass
class _Arm:
    key: str  # node name, unique in the scene
    label: str
    kind: str  # "result" or "reference"
    visual: _Visual
    q: np.ndarray  # (F, nq) playback frames
    color: tuple[float, float, float] | None  # None: the robot's own colours
    opacity: float
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    layer: int = 0  # polygon offset: coincident surfaces of later layers stay behind
    poses: np.ndarray | None = None  # (F, G, 4, 4) in the arm frame


@dataclass
class _Scene:
    arms: list[_Arm]
    times: np.ndarray  # (F,) playback times [s]
    duration: float
    fps: float
    layout: str
    labels: list[str]
    robots: list[str]


def _uuid(*parts: Any) -> str:
    return str(uuid.uuid5(_UUID_NS, "/".join(str(p) for p in parts)))


def _as_results(results: Any) -> list[tuple[Any, str | None]]:
    """``[(SimResult, file stem or None)]`` from a result, a path or a sequence of them."""
    from hoctl.sim.result import SimResult

    if isinstance(results, (SimResult, str, os.PathLike)):
        results = [results]
    try:
        items = list(results)
    except TypeError:
        raise InvalidParameterError(
            f"results must be SimResult objects or .npz paths, got {type(results).__name__}."
        ) from None
    if not items:
        raise InvalidParameterError("no results to play; give at least one result.")
    out = []
    for item in items:
        if isinstance(item, SimResult):
            out.append((item, None))
        elif isinstance(item, (str, os.PathLike)):
            out.append((SimResult.load(item), Path(item).stem))
        else:
            raise InvalidParameterError(
                f"results must be SimResult objects or .npz paths, got {type(item).__name__}."
            )
    return out


def _finite_motion(result: Any, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t (K,), q (K, n), q_ref (K, n))`` of a single run, cut at the first non-finite row."""
    t = np.asarray(result.t, dtype=float)
    q = np.asarray(result.q, dtype=float)
    q_ref = np.asarray(result.q_ref, dtype=float)
    if q.ndim == 3:
        raise ShapeError(
            f"{where} is a batch of {q.shape[1]} runs; play one run: result.select(b)."
        )
    if q.ndim != 2 or t.ndim != 1 or q.shape[0] != t.shape[0] or q_ref.shape != q.shape:
        raise ShapeError(
            f"{where} has inconsistent arrays: t {t.shape}, q {q.shape}, q_ref {q_ref.shape}."
        )
    if t.size == 0:
        raise HoctlError(f"{where} is empty (no samples); nothing to play.")
    ok = np.isfinite(t) & np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(q_ref), axis=1)
    k = int(np.argmin(ok)) if not ok.all() else t.size
    if k == 0:
        raise HoctlError(f"{where} has no finite sample; nothing to play.")
    t, q, q_ref = t[:k], q[:k], q_ref[:k]
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise ShapeError(f"{where}: the times t are not increasing.")
    return t - t[0], q, q_ref


def _robot_name(meta: Mapping[str, Any]) -> str | None:
    name = meta.get("robot")
    if not isinstance(name, str) or not name:
        return None
    return re.sub(r"\s*\(perturbed\)\s*$", "", name)


def _load_visual(robot: Any, cache: dict, where: str, joints: Sequence[str] | None) -> _Visual:
    """The converted visual model of a robot (a :class:`~hoctl.Robot` or a name/URDF path)."""
    import hoctl
    from hoctl.robot.model import Robot

    if isinstance(robot, Robot):
        key: Any = ("robot", id(robot))
    else:
        key = ("name", str(robot), tuple(joints) if joints else None)
    if key in cache:
        return cache[key]
    if not isinstance(robot, Robot):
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
    visual = _Visual(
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


_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])  # three.js y → z


def _translation(v: Sequence[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def _geometry_parts(gobj: Any, robot_name: str) -> list[_Part]:
    """three.js geometries of a Pinocchio geometry object (primitives or an embedded mesh)."""
    geo = gobj.geometry
    kind = type(geo).__name__
    eye = np.eye(4)

    def part(key: str, data: dict, intrinsic: np.ndarray = eye) -> _Part:
        return _Part(key, {"uuid": _uuid("geometry", key), **data}, intrinsic)

    def cylinder(length: float, r_top: float, r_bottom: float, at: np.ndarray = eye) -> _Part:
        key = f"cylinder:{length:.6g}:{r_top:.6g}:{r_bottom:.6g}"
        data = {
            "type": "CylinderGeometry",
            "radiusTop": r_top,
            "radiusBottom": r_bottom,
            "height": length,
            "radialSegments": 48,
        }
        return part(key, data, at @ _Y_TO_Z)

    def sphere(radius: float, at: np.ndarray = eye) -> _Part:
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
            sphere(r, _translation([0, 0, h])),
            sphere(r, _translation([0, 0, -h])),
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

            payload: Any = umsgpack.Ext(_EXT_UINT8, raw)
        else:
            payload = raw.decode("utf-8", errors="replace")
        key = f"mesh:{path.resolve()}"
        return [part(key, {"type": "_meshfile_geometry", "format": fmt, "data": payload})]
    warnings.warn(
        f"robot '{robot_name}': geometry '{gobj.name}' ({kind}, mesh '{gobj.meshPath}') cannot be "
        "shown (supported: boxes, cylinders, cones, spheres, capsules, ellipsoids and .dae, "
        ".obj, .stl meshes); it is left out.",
        HoctlWarning,
        stacklevel=3,
    )
    return []


def _unique_labels(labels: Sequence[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for lab in labels:
        n = seen.get(lab, 0)
        seen[lab] = n + 1
        out.append(lab if n == 0 else f"{lab} #{n + 1}")
    return out


def _prepare(
    results: Any,
    *,
    labels: Sequence[str] | None,
    layout: str,
    fps: float,
    ghost_reference: bool,
    colors: Sequence[Any] | None,
    robot: Any,
    spacing: float | None,
    opacity: float = 1.0,
) -> _Scene:
    if layout not in LAYOUTS:
        raise InvalidParameterError(f"layout must be one of {LAYOUTS}, got {layout!r}.")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 1000):
        raise InvalidParameterError(f"fps must be in (0, 1000] frames per second, got {fps!r}.")
    if not (isinstance(opacity, (int, float)) and 0 < opacity <= 1):
        raise InvalidParameterError(f"opacity must be in (0, 1], got {opacity!r}.")
    if spacing is not None and not (math.isfinite(spacing) and spacing >= 0):
        raise InvalidParameterError(f"spacing must be a distance >= 0 [m], got {spacing!r}.")
    items = _as_results(results)
    n = len(items)
    if labels is not None:
        labels = [str(x) for x in labels]
        if len(labels) != n:
            raise InvalidParameterError(f"{len(labels)} labels for {n} results; give one each.")
    else:
        labels = [
            str(r.meta.get("controller") or stem or f"result {i + 1}")
            for i, (r, stem) in enumerate(items)
        ]
    labels = _unique_labels(labels)
    if colors is not None:
        colors = list(colors)
        if not colors:
            raise InvalidParameterError("colors is empty; give one colour per result or none.")
        tints = [parse_color(colors[i % len(colors)]) for i in range(n)]
    elif n == 1:
        tints = [None]
    else:
        tints = [parse_color(PALETTE[i % len(PALETTE)]) for i in range(n)]

    motions = []
    for i, ((res, stem), label) in enumerate(zip(items, labels, strict=True)):
        where = f"result '{stem}'" if stem else f"result {i + 1} ({label})"
        motions.append((*_finite_motion(res, where), res, where))
    duration = max(float(m[0][-1]) for m in motions)
    n_frames = math.floor(duration * fps + 1e-9) + 1
    if n_frames > _MAX_FRAMES:
        raise InvalidParameterError(
            f"{n_frames} frames ({duration:g} s at {fps:g} fps) is too many; lower fps."
        )
    times = np.arange(n_frames) / float(fps)
    if duration - times[-1] > 1e-9:
        times = np.append(times, duration)  # the last recorded pose is always shown

    cache: dict = {}
    arms: list[_Arm] = []
    ghosts: list[_Arm] = []
    for i, ((t, q, q_ref, res, where), label) in enumerate(zip(motions, labels, strict=True)):
        joints = res.meta.get("joint_names")
        source = robot if robot is not None else _robot_name(res.meta)
        if source is None:
            raise HoctlError(
                f"{where} does not name its robot; pass the robot (robot=..., --robot NAME)."
            )
        visual = _load_visual(source, cache, where, joints)
        if visual.model.nq != q.shape[1]:
            raise ShapeError(
                f"{where} has {q.shape[1]} joint positions but robot '{visual.name}' has "
                f"{visual.model.nq} joints; pass the robot it was simulated with (--robot)."
            )
        qf = _resample(t, q, times)
        arms.append(_Arm(f"arm{i}", label, "result", visual, qf, tints[i], float(opacity)))
        if ghost_reference:
            qr = _resample(t, q_ref, times)
            if layout == "overlay":
                same = [
                    g
                    for g in ghosts
                    if g.visual is visual and np.allclose(g.q, qr, rtol=0, atol=1e-9)
                ]
                if same:
                    continue
            ghosts.append(
                _Arm(
                    f"ref{i}",
                    f"reference of {label}",
                    "reference",
                    visual,
                    qr,
                    parse_color(GHOST_COLOR),
                    GHOST_OPACITY,
                )
            )
    for arm in (*arms, *ghosts):
        arm.poses = arm.visual.placements(arm.q)
    for i, arm in enumerate(arms):
        arm.layer = i if layout == "overlay" else 0
    for j, ghost in enumerate(ghosts):
        ghost.layer = (len(arms) + j) if layout == "overlay" else 1
    if layout == "side" and len(arms) > 1:
        lo, hi = zip(*(_extent(a) for a in (*arms, *ghosts)), strict=True)
        width = float(np.max(np.array(hi)[:, 1]) - np.min(np.array(lo)[:, 1]))
        step = spacing if spacing is not None else 1.15 * width + 0.05
        for i, arm in enumerate(arms):
            arm.offset = np.array([0.0, (i - (len(arms) - 1) / 2.0) * step, 0.0])
        for ghost in ghosts:
            ghost.offset = arms[int(ghost.key[3:])].offset.copy()
    return _Scene(
        arms=[*arms, *ghosts],
        times=times,
        duration=float(times[-1]),
        fps=float(fps),
        layout=layout,
        labels=labels,
        robots=sorted({a.visual.name for a in arms}),
    )


def _resample(t: np.ndarray, x: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``x`` ``(K, n)`` sampled at ``times`` (linear interpolation, held after the end)."""
    if t.size == 1:
        return np.repeat(x[:1], times.size, axis=0)
    return np.stack([np.interp(times, t, x[:, j]) for j in range(x.shape[1])], axis=1)


def _extent(arm: _Arm) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box ``(lo (3,), hi (3,))`` of an arm over its motion, in its own frame [m]."""
    assert arm.poses is not None
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g, (centre, radius) in enumerate(arm.visual.spheres):
        if not arm.visual.parts[g]:
            continue
        pts = arm.poses[:, g, :3, :3] @ centre + arm.poses[:, g, :3, 3]
        lo = np.minimum(lo, pts.min(axis=0) - radius)
        hi = np.maximum(hi, pts.max(axis=0) + radius)
    if not np.all(np.isfinite(lo)):
        lo, hi = -np.full(3, 0.1), np.full(3, 0.1)
    return lo, hi


def _camera(scene: _Scene) -> tuple[np.ndarray, np.ndarray]:
    """Camera target and position (world frame, z up) that frame every arm [m]."""
    boxes = [_extent(a) for a in scene.arms]
    lo = np.min([b[0] + a.offset for a, b in zip(scene.arms, boxes, strict=True)], axis=0)
    hi = np.max([b[1] + a.offset for a, b in zip(scene.arms, boxes, strict=True)], axis=0)
    centre = 0.5 * (lo + hi)
    az, el = math.radians(25.0), math.radians(22.0)
    w = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    right = np.cross(-w, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -w)
    tv = math.tan(math.radians(_VFOV_DEG) / 2)
    th = tv * _ASPECT
    half = 0.5 * (hi - lo)
    dist = 0.3
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                p = half * np.array([sx, sy, sz])
                depth = float(p @ w)
                dist = max(
                    dist, depth + abs(float(p @ right)) / th, depth + abs(float(p @ up)) / tv
                )
    return centre, centre + 1.1 * dist * w


# ---------------------------------------------------------------------------------------------
# MeshCat commands
def _material(rgb: Sequence[float], opacity: float, layer: int = 0) -> dict:
    transparent = opacity < 1.0
    data = {
        "uuid": _uuid("material", _hex(rgb), f"{opacity:.3f}", layer),
        "type": "MeshPhongMaterial",
        "color": _hex(rgb),
        "shininess": 30,
        "side": 2,
        "transparent": transparent,
        "opacity": float(opacity),
        "depthWrite": not transparent,
    }
    if layer:
        data.update(polygonOffset=True, polygonOffsetFactor=layer, polygonOffsetUnits=4 * layer)
    return data


def _colmajor(m: np.ndarray) -> list[float]:
    return [float(x) for x in np.asarray(m, dtype=float).flatten(order="F")]


def _arm_materials(arm: _Arm, g: int) -> dict:
    if arm.color is not None:
        return _material(arm.color, arm.opacity, arm.layer)
    rgba = arm.visual.colors[g]
    return _material(rgba[:3], min(arm.opacity, rgba[3] if len(rgba) > 3 else 1.0), arm.layer)


#: Placeholder geometry of a mesh whose geometry the player takes from another mesh.
_SHARED = {
    "uuid": _uuid("geometry", "shared"),
    "type": "BufferGeometry",
    "data": {"attributes": {}},
}


def _native_owners(arms: Sequence[_Arm]) -> dict[str, str]:
    """For each Collada file shown with its own materials: the name of the mesh that embeds it
    (``_meshfile_object``); every other use of the file takes its geometry in the player."""
    owners: dict[str, str] = {}
    for arm in arms:
        for g, parts in enumerate(arm.visual.parts):
            if _native(arm, g):
                owners.setdefault(parts[0].key, f"{arm.key}_g{g}_0")
    return owners


def _native(arm: _Arm, g: int) -> bool:
    """Whether geometry ``g`` of ``arm`` is shown with the mesh file's own materials."""
    return arm.color is None and arm.opacity >= 1.0 and arm.visual.native[g]


def _mesh_objects(
    arm: _Arm,
    g: int,
    node: str,
    scaled: bool,
    materials: dict,
    geometries: dict,
    owners: Mapping[str, str] | None = None,
) -> list[dict]:
    """three.js Mesh objects of geometry ``g`` of ``arm`` (geometry and material registered).

    A mesh file is embedded once: as a shared ``_meshfile_geometry``, or, when an untinted arm
    shows a Collada file with its own materials, as the ``_meshfile_object`` named in
    ``owners``; the other meshes of that file then carry ``userData.hoctl_geometry`` (the name of
    the mesh to take the geometry from, and its materials too if ``hoctl_material``).
    """
    mat = _arm_materials(arm, g)
    materials.setdefault(mat["uuid"], mat)
    scale = np.diag([*arm.visual.scales[g], 1.0]) if scaled else np.eye(4)
    out = []
    for p, part in enumerate(arm.visual.parts[g]):
        name = f"{node}_{p}"
        obj = {
            "uuid": _uuid("mesh", node, p),
            "type": "Mesh",
            "name": name,
            "geometry": part.geometry["uuid"],
            "material": mat["uuid"],
            "matrix": _colmajor(scale @ part.intrinsic),
        }
        owner = owners.get(part.key) if owners is not None else None
        if owner == name:
            obj.update(
                type="_meshfile_object",
                format=part.geometry["format"],
                data=part.geometry["data"],
                resources={},
            )
            del obj["geometry"], obj["material"]
        elif owner is not None:
            geometries.setdefault(_SHARED["uuid"], _SHARED)
            obj["geometry"] = _SHARED["uuid"]
            obj["userData"] = {
                "hoctl_geometry": owner,
                "hoctl_material": _native(arm, g),
            }
        else:
            geometries.setdefault(part.geometry["uuid"], part.geometry)
        out.append(obj)
    return out


def _quaternions(rot: np.ndarray) -> np.ndarray:
    """``(F, 4)`` unit quaternions ``(x, y, z, w)`` of rotations ``(F, 3, 3)``, sign-continuous."""
    import pinocchio as pin

    q = np.array([pin.Quaternion(r).coeffs() for r in rot])
    for f in range(1, len(q)):
        if q[f] @ q[f - 1] < 0:
            q[f] = -q[f]
    return q


def _f32(x: np.ndarray):
    import umsgpack

    return umsgpack.Ext(_EXT_FLOAT32, np.ascontiguousarray(x, dtype="<f4").tobytes())


def _scene_commands(scene: _Scene, *, autoplay: bool) -> tuple[list[dict], dict]:
    """The MeshCat commands of the static scene, and the player's description of it."""
    geometries: dict[str, dict] = {}
    materials: dict[str, dict] = {}
    arm_objects, tracks, legend = [], [], []
    times = scene.times
    n_keyframes = 0
    owners = _native_owners(scene.arms)
    view = _view(scene)
    for arm in scene.arms:
        assert arm.poses is not None
        links = []
        for g in range(arm.poses.shape[1]):
            if not arm.visual.parts[g]:
                continue
            node = f"{arm.key}_g{g}"
            poses = arm.poses[:, g]
            links.append(
                {
                    "uuid": _uuid("node", node),
                    "type": "Group",
                    "name": node,
                    "matrix": _colmajor(poses[0]),
                    "children": _mesh_objects(arm, g, node, True, materials, geometries, owners),
                }
            )
            if np.ptp(poses, axis=0).max() <= 1e-9:
                continue  # a link that does not move needs no keyframes
            for prop, kind, values in (
                ("position", "vector3", poses[:, :3, 3]),
                ("quaternion", "quaternion", _quaternions(poses[:, :3, :3])),
            ):
                tracks.append(
                    {
                        "name": f"{node}.{prop}",
                        "type": kind,
                        "times": _f32(times),
                        "values": _f32(values.ravel()),
                    }
                )
            n_keyframes += len(times)
        arm_objects.append(
            {
                "uuid": _uuid("arm", arm.key),
                "type": "Group",
                "name": arm.key,
                "matrix": _colmajor(_translation(arm.offset - view["centre"])),
                "children": links,
            }
        )
        if arm.kind == "result":
            legend.append(_legend_entry(arm))
    ghosts = [a.key for a in scene.arms if a.kind == "reference"]
    if ghosts:
        legend.append(
            {
                "keys": ghosts,
                "label": "reference q_ref (ghost)",
                "kind": "reference",
                "robot": "",
                "swatch": GHOST_COLOR,
                "opacity": GHOST_OPACITY,
            }
        )
    root = {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": list(geometries.values()),
        "materials": list(materials.values()),
        "object": {
            "uuid": _uuid("root"),
            "type": "Group",
            "name": "hoctl",
            "children": arm_objects,
        },
    }
    cmds: list[dict] = [
        *(_prop(path, key, value) for path, key, value in view["properties"]),
        {"type": "set_transform", "path": "/Grid", "matrix": _colmajor(view["grid"])},
        {"type": "set_object", "path": _ROOT, "object": root},
    ]
    duration = scene.duration
    if tracks:
        cmds.append(
            {
                "type": "set_animation",
                "animations": [
                    {
                        "path": _ROOT,
                        "clip": {
                            "fps": 1,
                            "name": "default",
                            "duration": max(duration, 1e-6),
                            "tracks": tracks,
                        },
                    }
                ],
                "options": {"play": True, "repetitions": float("inf")},
                "path": "",
            }
        )
    info = {
        "duration": duration,
        "frames": len(times),
        "fps": scene.fps,
        "animated_links": len(tracks) // 2,
        "keyframes": n_keyframes,
        "arms": legend,
        "geometries": len(geometries),
        "layout": scene.layout,
        "robots": scene.robots,
        "autoplay": bool(autoplay),
        "animated": bool(tracks),
    }
    return cmds, info


def _view(scene: _Scene) -> dict:
    """Where things go so that the camera frames every arm.

    MeshCat 0.3's orbit controls always look at the world origin, so the scene is moved instead:
    the arms and the floor grid by ``-centre``, the camera to ``eye - centre``.

    Returns:
        ``{"centre": (3,), "grid": (4, 4) transform of the grid node, "properties": [(path,
        property, value)]}`` (background, axes hidden, camera position and field of view).
    """
    centre, eye = _camera(scene)
    rel = eye - centre
    s = _grid_scale(scene)
    grid = _translation(-centre) @ np.diag([s, s, s, 1.0])
    cam = "/Cameras/default/rotated/<object>"
    return {
        "centre": centre,
        "grid": grid,
        "properties": [
            ("/Background", "top_color", list(BACKGROUND[0])),
            ("/Background", "bottom_color", list(BACKGROUND[1])),
            ("/Axes", "visible", False),
            (cam, "position", [float(rel[0]), float(rel[2]), float(-rel[1])]),  # y-up frame
            (cam, "fov", _VFOV_DEG),
        ],
    }


def _grid_scale(scene: _Scene) -> float:
    """Scale of MeshCat's floor grid (20 m, 0.5 m cells) giving about 5 cells per arm height."""
    height = max(float(_extent(a)[1][2] - min(0.0, _extent(a)[0][2])) for a in scene.arms)
    cell = height / 5.0
    nice = min((0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0), key=lambda c: abs(math.log(c / cell)))
    return nice / 0.5


def _prop(path: str, key: str, value: Any) -> dict:
    return {"type": "set_property", "path": path, "property": key, "value": value}


def _legend_entry(arm: _Arm) -> dict:
    if arm.color is not None:
        swatch = _css(arm.color)
    else:
        seen: list[str] = []
        for g, rgba in enumerate(arm.visual.colors):
            if arm.visual.parts[g] and _css(rgba) not in seen:
                seen.append(_css(rgba))
        swatch = (
            (f"linear-gradient(90deg, {', '.join(seen[:4])})" if len(seen) > 1 else seen[0])
            if seen
            else "#cccccc"
        )
    return {
        "keys": [arm.key],
        "label": arm.label,
        "kind": arm.kind,
        "robot": arm.visual.name,
        "swatch": swatch,
        "opacity": arm.opacity,
    }


def _encode(cmds: list[dict]) -> bytes:
    import umsgpack

    out = io.BytesIO()
    for cmd in cmds:
        blob = umsgpack.packb(cmd)
        out.write(struct.pack("<I", len(blob)))
        out.write(blob)
    return out.getvalue()


# ---------------------------------------------------------------------------------------------
# HTML
def _meshcat_viewer_js() -> str:
    import importlib.util

    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise HoctlError(
            "the meshcat package is not installed; install it with `pip install meshcat` "
            "(or `pip install hoctl[viz]`)."
        )
    js = Path(next(iter(spec.submodule_search_locations))) / "viewer" / "dist" / "main.min.js"
    if not js.is_file():
        raise HoctlError(f"the meshcat viewer bundle '{js}' is missing; reinstall meshcat.")
    text = js.read_text(encoding="utf-8")
    return text.replace("</script", "<\\/script")


_CSP = (
    "default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
    "img-src data: blob:; connect-src 'none'; font-src 'none'; media-src 'none'; "
    "object-src 'none'; worker-src 'none'; frame-src 'none'; form-action 'none'; base-uri 'none'"
)

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="@CSP@">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="hoctl @VERSION@">
<title>@TITLE@</title>
<style>
html, body { margin: 0; height: 100%; overflow: hidden; font: 13px/1.35 system-ui, sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#hoctl-legend { position: absolute; left: 8px; top: 8px; max-width: 45vw; padding: 6px 9px;
  background: rgba(255, 255, 255, 0.85); border-radius: 5px; color: #222; }
#hoctl-legend b { display: block; margin-bottom: 3px; }
#hoctl-legend label { display: block; white-space: nowrap; cursor: pointer; }
.hoctl-swatch { display: inline-block; width: 14px; height: 12px; margin: 0 5px 0 3px;
  vertical-align: -2px; border: 1px solid rgba(0, 0, 0, 0.3); border-radius: 2px; }
#hoctl-bar { position: absolute; left: 0; right: 0; bottom: 0; display: flex; gap: 10px;
  align-items: center; padding: 6px 12px; background: rgba(255, 255, 255, 0.88);
  border-top: 1px solid #bbb; }
#hoctl-bar button { min-width: 64px; }
#hoctl-slider { flex: 1; }
#hoctl-time { font-variant-numeric: tabular-nums; min-width: 120px; text-align: right; }
#hoctl-status { position: absolute; left: 50%; top: 45%; transform: translate(-50%, -50%);
  padding: 10px 16px; background: rgba(255, 255, 255, 0.92); border-radius: 6px; }
#hoctl-status.error { color: #a00; border: 1px solid #a00; max-width: 70vw; }
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="hoctl-legend"><b id="hoctl-title"></b><div id="hoctl-items"></div></div>
<div id="hoctl-bar">
<button id="hoctl-play" type="button" title="play / pause (space)">Pause</button>
<input id="hoctl-slider" type="range" min="0" max="1" step="0.001" value="0" title="time [s]">
<span id="hoctl-time">0.00 / 0.00 s</span>
<label>speed <select id="hoctl-speed">
<option value="0.1">0.1x</option><option value="0.25">0.25x</option>
<option value="0.5">0.5x</option><option value="1" selected>1x</option>
<option value="2">2x</option><option value="4">4x</option>
</select></label>
</div>
<div id="hoctl-status">Loading the recording...</div>
<script type="application/json" id="hoctl-info">@INFO@</script>
<script type="text/plain" id="hoctl-scene">
@SCENE@
</script>
<!-- The MeshCat viewer (meshcat @MESHCAT_VERSION@, MIT licence; it bundles three.js, dat.gui,
     msgpack-lite and ccapture.js under their MIT/BSD licences, listed in the meshcat package's
     viewer/dist/main.min.js.LICENSE.txt). -->
<script>
@MESHCAT@
</script>
<script>
@PLAYER@
</script>
</body>
</html>
"""

_PLAYER_JS = r"""
(function () {
  "use strict";
  const info = JSON.parse(document.getElementById("hoctl-info").textContent);
  const status = document.getElementById("hoctl-status");
  window.hoctlPlayer = { ready: false, error: null };
  function fail(err) {
    const msg = (err && err.message) ? err.message : String(err);
    status.textContent = "Cannot show the recording: " + msg;
    status.className = "error";
    status.style.display = "block";
    window.hoctlPlayer.error = msg;
  }
  function fromBase64(text) {
    const s = atob(text.replace(/\s+/g, ""));
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  async function gunzip(bytes) {
    if (typeof DecompressionStream === "undefined") {
      throw new Error("this browser cannot decompress gzip (no DecompressionStream); open the " +
        "file in a current Chrome, Edge, Firefox or Safari, or export it with --no-compress");
    }
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }
  function fmt(t) { return (Math.round(t * 100) / 100).toFixed(2); }

  let viewer;
  try {
    viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  } catch (err) { fail(err); return; }
  window.viewer = viewer;

  async function load() {
    let bytes = fromBase64(document.getElementById("hoctl-scene").textContent);
    if (info.compressed) bytes = await gunzip(bytes);
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    let off = 0, count = 0;
    while (off + 4 <= bytes.length) {
      const len = view.getUint32(off, true);
      off += 4;
      viewer.handle_command_bytearray(bytes.slice(off, off + len));
      off += len;
      count++;
    }
    if (count !== info.commands) {
      throw new Error("the scene holds " + count + " commands, expected " + info.commands);
    }
    const root = viewer.scene_tree.find(info.root.split("/").filter(s => s.length > 0)).object;
    const byName = {};
    root.traverse(o => { if (o.name) byName[o.name] = o; });
    root.traverse(o => {
      const src = o.userData && o.userData.hoctl_geometry;
      if (!src) return;
      const owner = byName[src];
      if (!owner) throw new Error("mesh " + src + " is missing from the scene");
      o.geometry = owner.geometry;
      if (o.userData.hoctl_material) o.material = owner.material;
    });
    root.traverse(o => {
      if (o.isMesh && o.geometry && o.geometry.attributes &&
          o.geometry.attributes.normal === undefined && o.geometry.attributes.position) {
        o.geometry.computeVertexNormals();
      }
    });
    setup(root);
  }

  function setup(root) {
    const an = viewer.animator;
    const dur = info.duration;
    const slider = document.getElementById("hoctl-slider");
    const label = document.getElementById("hoctl-time");
    const button = document.getElementById("hoctl-play");
    const speed = document.getElementById("hoctl-speed");
    document.getElementById("hoctl-title").textContent = info.title;
    document.title = info.title;
    slider.max = String(dur);
    slider.step = String(Math.max(1e-3, 1 / (4 * info.fps)));
    const now = () => an.actions.reduce((acc, a) => Math.max(acc, a.time), 0);
    const playing = () => Boolean(an.playing);
    function refresh() {
      const t = now();
      slider.value = String(t);
      label.textContent = fmt(t) + " / " + fmt(dur) + " s";
      button.textContent = playing() ? "Pause" : "Play";
    }
    function seek(t) {
      t = Math.min(Math.max(Number(t) || 0, 0), dur);
      if (an.actions.length) { an.seek(t); an.display_progress(t); }
      viewer.set_dirty();
      refresh();
    }
    function pause() { if (an.actions.length) an.pause(); refresh(); }
    function play() {
      if (!an.actions.length) return;
      if (!info.loop && now() >= dur - 1e-6) seek(0);
      an.play();
      refresh();
    }
    function setSpeed(s) {
      s = Number(s);
      if (!(s > 0)) return;
      an.mixer.timeScale = s;
      let best = null;
      for (const o of speed.options) if (Math.abs(Number(o.value) - s) < 1e-9) best = o;
      if (best === null) {
        best = new Option(s + "x", String(s));
        speed.add(best);
      }
      speed.value = best.value;
    }
    // Play once and stop on the last pose unless looping (the clip itself repeats forever).
    const baseUpdate = an.update.bind(an);
    an.update = function () {
      const before = now();
      baseUpdate();
      if (!info.loop && an.playing && now() < before - 1e-9) { an.pause(); seek(dur); }
    };
    button.addEventListener("click", () => (playing() ? pause() : play()));
    slider.addEventListener("input", () => seek(slider.value));
    speed.addEventListener("change", () => setSpeed(speed.value));
    document.addEventListener("keydown", (ev) => {
      if (ev.code === "Space" && ev.target === document.body) {
        ev.preventDefault();
        playing() ? pause() : play();
      }
    });
    const items = document.getElementById("hoctl-items");
    for (const arm of info.arms) {
      const row = document.createElement("label");
      const box = document.createElement("input");
      box.type = "checkbox";
      box.checked = true;
      const sw = document.createElement("span");
      sw.className = "hoctl-swatch";
      sw.style.background = arm.swatch;
      sw.style.opacity = String(Math.max(arm.opacity, 0.35));
      const robot = (info.multi_robot && arm.robot) ? " (" + arm.robot + ")" : "";
      row.append(box, sw, document.createTextNode(arm.label + robot));
      box.addEventListener("change", () => {
        for (const key of arm.keys) {
          const node = root.getObjectByName(key);
          if (node) node.visible = box.checked;
        }
        viewer.set_dirty();
      });
      items.appendChild(row);
    }
    setSpeed(info.speed);
    const params = new URLSearchParams(location.hash.slice(1));
    if (params.has("speed")) setSpeed(params.get("speed"));
    if (!info.animated || !info.autoplay || params.has("t") || params.get("paused") === "1") {
      pause();
      seek(params.has("t") ? params.get("t") : 0);
    }
    (function tick() { refresh(); requestAnimationFrame(tick); })();
    status.style.display = "none";
    Object.assign(window.hoctlPlayer, {
      ready: true, duration: dur, frames: info.frames, time: now, playing,
      play, pause, seek, setSpeed,
      render: () => viewer.render(),
    });
  }
  load().catch(fail);
})();
"""


def _html_page(
    scene: _Scene, *, title: str | None, compress: bool, loop: bool, autoplay: bool, speed: float
) -> tuple[str, dict]:
    from importlib.metadata import PackageNotFoundError, version

    import hoctl

    cmds, info = _scene_commands(scene, autoplay=autoplay)
    raw = _encode(cmds)
    payload = gzip.compress(raw, compresslevel=5, mtime=0) if compress else raw
    b64 = base64.b64encode(payload).decode("ascii")
    scene_text = "\n".join(b64[i : i + 120] for i in range(0, len(b64), 120))
    if title is None:
        results = [a for a in scene.arms if a.kind == "result"]
        title = f"{', '.join(a.label for a in results)} on {', '.join(scene.robots)}"
    info.update(
        title=title,
        compressed=bool(compress),
        commands=len(cmds),
        loop=bool(loop),
        speed=float(speed),
        root=_ROOT,
        multi_robot=len(scene.robots) > 1,
        scene_bytes=len(raw),
    )
    try:
        mc_version = version("meshcat")
    except PackageNotFoundError:
        mc_version = "unknown"
    info_json = json.dumps(info, allow_nan=False).replace("<", "\\u003c")
    page = (
        _PAGE.replace("@CSP@", _CSP)
        .replace("@VERSION@", html.escape(hoctl.__version__))
        .replace("@TITLE@", html.escape(title))
        .replace("@MESHCAT_VERSION@", html.escape(mc_version))
        .replace("@INFO@", info_json)
        .replace("@PLAYER@", _PLAYER_JS.strip())
    )
    # the large blocks last, so that no template marker can be found inside them
    head, rest = page.split("@SCENE@")
    rest_head, rest_tail = rest.split("@MESHCAT@")
    page = head + scene_text + rest_head + _meshcat_viewer_js() + rest_tail
    return page, info


def _check_output(path: Path) -> None:
    """Fail early (before any work) when ``path`` cannot be written."""
    if path.is_dir():
        raise HoctlError(
            f"output '{path}' is a folder; give a file name such as '{path}/play.html'."
        )
    folder = path.parent if str(path.parent) else Path(".")
    probe = folder
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise HoctlError(f"cannot write '{path}': '{probe}' is not a folder.")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise HoctlError(f"cannot write '{path}': folder '{probe}' is not writable.")


def export_html(
    results: Any,
    path: str | os.PathLike,
    *,
    labels: Sequence[str] | None = None,
    layout: str = "side",
    fps: float = 30.0,
    ghost_reference: bool = True,
    colors: Sequence[Any] | None = None,
    title: str | None = None,
    robot: Any = None,
    spacing: float | None = None,
    opacity: float = 1.0,
    compress: bool = True,
    loop: bool = False,
    autoplay: bool = True,
    speed: float = 1.0,
) -> Path:
    """Write a self-contained HTML file that replays results in the MeshCat viewer.

    The file holds the MeshCat three.js viewer, each geometry once (mesh files embedded; arms of
    the same robot share them), and one MeshCat animation: the pose of every moving link at
    ``fps`` frames per second (the recorded motion is linearly interpolated onto that grid, so a
    1 kHz simulation is decimated). It opens offline by double-click, makes no network request
    (Content-Security-Policy ``default-src 'none'``) and needs no server. The page has
    play/pause, a time slider, a speed selector and a legend whose boxes hide arms. A URL
    fragment sets the start: ``file.html#t=2.5`` (paused at 2.5 s), ``#speed=0.5``,
    ``#paused=1``.

    Args:
        results: One :class:`~hoctl.sim.SimResult` or ``.npz`` path, or a sequence of them (each
            a single run, ``q`` of shape ``(K, n)``). Results may be of different robots.
        path: Output ``.html`` file; written atomically (a temporary file renamed over it).
        labels: One legend label per result (default: the controller names, made unique).
        layout: ``"side"`` (arms next to each other along y) or ``"overlay"`` (all at the
            origin; tell them apart by colour).
        fps: Playback frames per second (frames of the animation), in (0, 1000]; 30 keeps files
            small and looks smooth (the viewer interpolates between keyframes).
        ghost_reference: Also show the reference ``q_ref`` as a semi-transparent ghost arm (one
            per result side by side; one per distinct reference overlaid).
        colors: Arm colours, one per result (cycled): ``"#rrggbb"``, a name, ``0xRRGGBB``,
            ``(r, g, b)`` in [0, 1] or ``"own"`` for the robot's URDF colours. Default: the
            robot's own colours for a single result, :data:`PALETTE` for several.
        title: Page title (default: "<labels> on <robots>").
        robot: The robot of every result (:class:`~hoctl.Robot`, name or URDF path); default:
            loaded from each result's ``meta["robot"]`` and ``meta["joint_names"]``.
        spacing: Distance between neighbouring arms in the side layout [m] (default: the arms'
            widest lateral extent over the motion plus 15 %).
        opacity: Opacity of the result arms in (0, 1] (below 1, overlaid arms show through
            each other; the robot's own mesh materials are then replaced by its URDF colours).
        compress: Gzip the scene inside the file (about 3 times smaller with mesh robots; the
            page decompresses it with the browser's ``DecompressionStream``). ``False`` keeps it
            readable by browsers without that API.
        loop: Repeat the motion forever instead of stopping on the last pose.
        autoplay: Start playing when the page opens.
        speed: Initial playback speed factor (1 = real time).

    Returns:
        The path written.

    Raises:
        HoctlError: Missing or invalid result file, empty or batched result, a robot that cannot
            be loaded or does not match the result, bad options, or an unwritable output folder.
            No output file is created or changed then.
    """
    from hoctl._io import atomic_write

    path = Path(path)
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise InvalidParameterError(f"speed must be a factor > 0, got {speed!r}.")
    _check_output(path)
    scene = _prepare(
        results,
        labels=labels,
        layout=layout,
        fps=fps,
        ghost_reference=ghost_reference,
        colors=colors,
        robot=robot,
        spacing=spacing,
        opacity=opacity,
    )
    page, _ = _html_page(
        scene, title=title, compress=compress, loop=loop, autoplay=autoplay, speed=speed
    )
    data = page.encode("utf-8")

    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write(data)

    try:
        return atomic_write(path, write)
    except OSError as exc:
        raise HoctlError(f"cannot write '{path}': {exc.strerror or exc}.") from exc


def read_scene(path: str | os.PathLike, *, commands: bool = True) -> tuple[dict, list[dict]]:
    """Decode a file written by :func:`export_html`.

    Args:
        path: The HTML file.
        commands: Also decode the MeshCat commands (else an empty list is returned).

    Returns:
        ``(info, commands)``: the player's description (duration [s], frames, fps, arms, ...)
        and the MeshCat commands (dicts as sent to the viewer; typed arrays as ``umsgpack.Ext``).

    Raises:
        HoctlError: Missing file, or not a hoctl playback file.
    """
    import umsgpack

    path = Path(path)
    if not path.is_file():
        raise HoctlError(f"playback file '{path}' does not exist.")
    text = path.read_text(encoding="utf-8", errors="replace")
    info_m = re.search(
        r'<script type="application/json" id="hoctl-info">(.*?)</script>', text, re.S
    )
    scene_m = re.search(r'<script type="text/plain" id="hoctl-scene">(.*?)</script>', text, re.S)
    if not (info_m and scene_m):
        raise HoctlError(f"'{path}' is not a hoctl playback file.")
    info = json.loads(info_m.group(1))
    if not commands:
        return info, []
    raw = base64.b64decode("".join(scene_m.group(1).split()))
    if info.get("compressed"):
        raw = gzip.decompress(raw)
    cmds, off = [], 0
    while off + 4 <= len(raw):
        (n,) = struct.unpack_from("<I", raw, off)
        cmds.append(umsgpack.unpackb(raw[off + 4 : off + 4 + n]))
        off += 4 + n
    return info, cmds


# ---------------------------------------------------------------------------------------------
# live viewer
class _Command:
    """A pre-lowered MeshCat command for ``ViewerWindow.send``."""

    def __init__(self, data: dict) -> None:
        self.data = data

    def lower(self) -> dict:
        return self.data


def _check_port(port: int) -> None:
    import errno
    import socket

    if not (isinstance(port, int) and 1 <= port <= 65535):
        raise InvalidParameterError(f"port must be an integer in [1, 65535], got {port!r}.")
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("127.0.0.1", port))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise HoctlError(
                f"port {port} on 127.0.0.1 is already in use (another Meshcat viewer?); "
                "choose another one with --port."
            ) from exc
        raise HoctlError(
            f"cannot listen on 127.0.0.1:{port} ({exc.strerror}); choose another --port."
        ) from exc
    finally:
        sock.close()


def _sync(vis: Any, timeout: float) -> bool:
    """Whether the browser processed every command sent so far, within ``timeout`` [s].

    MeshCat forwards a ``capture_image`` request to the browser, which answers it (with a
    screenshot) only after it has handled the commands before it.
    """
    import umsgpack
    import zmq

    sock = vis.window.zmq_socket
    sock.send_multipart([b"capture_image", b"", umsgpack.packb({"type": "capture_image"})])
    if sock.poll(int(timeout * 1000), zmq.POLLIN):
        sock.recv()
        return True
    return False


class _LiveServer:
    """A MeshCat server (ZMQ ↔ websocket bridge) in a background thread, bound to 127.0.0.1."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.error: BaseException | None = None
        self.bridge: Any = None
        self.zmq_url = ""
        self._http: list[Any] = []
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, name="hoctl-meshcat", daemon=True)
        self._thread.start()
        if not self._ready.wait(20.0):
            raise HoctlError("the Meshcat server did not start within 20 s.")
        if self.error is not None:
            self._thread.join(5.0)
            if isinstance(self.error, OSError):
                raise HoctlError(
                    f"cannot start the Meshcat server on 127.0.0.1:{port}: "
                    f"{self.error.strerror or self.error}; choose another --port."
                ) from self.error
            raise HoctlError(f"cannot start the Meshcat server: {self.error}") from self.error

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/static/"

    def _run(self) -> None:
        import asyncio

        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        http = self._http
        try:
            import zmq
            from meshcat.servers.zmqserver import ZMQWebSocketBridge

            class LocalBridge(ZMQWebSocketBridge):
                def make_app(self):
                    app = super().make_app()
                    listen = app.listen

                    def listen_local(port, **kwargs):
                        server = listen(port, address="127.0.0.1", **kwargs)
                        http.append(server)
                        return server

                    app.listen = listen_local
                    return app

            self.bridge = LocalBridge(zmq_url="tcp://127.0.0.1:*", host="127.0.0.1", port=self.port)
            self.zmq_url = self.bridge.zmq_socket.getsockopt(zmq.LAST_ENDPOINT).decode()
        except BaseException as exc:
            self.error = exc
            self._ready.set()
            loop.close()
            return
        self._ready.set()
        try:
            self.bridge.run()
        finally:
            for server in http:
                server.stop()
            self.bridge.zmq_stream.close(linger=0)
            self.bridge.ioloop.close(all_fds=True)
            loop.close()

    def connections(self) -> int:
        return len(self.bridge.websocket_pool) if self.bridge is not None else 0

    def stop(self) -> None:
        if self.bridge is not None and self._thread.is_alive():
            self.bridge.ioloop.add_callback(self.bridge.ioloop.stop)
        self._thread.join(10.0)


def _live_visualizer_class():
    from pinocchio.visualize import MeshcatVisualizer

    class TintedMeshcatVisualizer(MeshcatVisualizer):
        """Pinocchio's MeshcatVisualizer; tinted arms get one colour on every geometry (mesh
        files included, which the base class only colours when their material is overridden)."""

        def __init__(self, arm: _Arm, **kwargs):
            super().__init__(arm.visual.model, None, arm.visual.geom, **kwargs)
            self.hoctl_arm = arm

        def loadViewerGeometryObject(self, geometry_object, geometry_type, color=None):
            arm = self.hoctl_arm
            if arm.color is None:
                return super().loadViewerGeometryObject(geometry_object, geometry_type, color)
            g = self.visual_model.getGeometryId(geometry_object.name)
            if not arm.visual.parts[g]:
                return None
            geometries: dict = {}
            materials: dict = {}
            node = f"{arm.key}_g{g}"
            # no scale in the mesh: Pinocchio applies it in every placement it sends
            meshes = _mesh_objects(arm, g, node, False, materials, geometries)
            obj = {
                "metadata": {"version": 4.5, "type": "Object"},
                "geometries": list(geometries.values()),
                "materials": list(materials.values()),
                "object": {"uuid": _uuid("live", node), "type": "Group", "children": meshes},
            }
            target = self.viewer[self.getViewerNodeName(geometry_object, geometry_type)]
            cmd = {"type": "set_object", "path": target.path.lower(), "object": obj}
            target.window.send(_Command(cmd))
            return None

    return TintedMeshcatVisualizer


def play_live(
    results: Any,
    *,
    labels: Sequence[str] | None = None,
    layout: str = "side",
    fps: float = 30.0,
    ghost_reference: bool = True,
    colors: Sequence[Any] | None = None,
    robot: Any = None,
    spacing: float | None = None,
    opacity: float = 1.0,
    port: int = 7000,
    timeout: float = 60.0,
    speed: float = 1.0,
    loop: bool = False,
    open_browser: bool = False,
    log: Callable[[str], None] | None = print,
) -> dict:
    """Stream results in real time to the live MeshCat viewer (Pinocchio's MeshcatVisualizer).

    Starts a MeshCat server bound to 127.0.0.1 (HTTP and websocket on ``port``, ZMQ on a free
    port), loads each arm (and ghost reference) with ``pinocchio.visualize.MeshcatVisualizer``,
    prints the viewer's URL, waits until a browser has connected, then sends the poses frame by
    frame at ``fps`` (frames are dropped when sending falls behind real time). The server is
    stopped on return (the browser keeps the last pose).

    Args:
        results, labels, layout, fps, ghost_reference, colors, robot, spacing, opacity: As for
            :func:`export_html`.
        port: HTTP/websocket port on 127.0.0.1.
        timeout: How long to wait for a browser [s].
        speed: Playback speed factor (1 = real time).
        loop: Repeat until interrupted (Ctrl-C) instead of playing once.
        open_browser: Open the URL in the default web browser.
        log: Where progress lines go (default ``print``; ``None`` for silence).

    Returns:
        ``{"url", "frames_sent", "frames", "wall_time" [s], "duration" [s]}``.

    Raises:
        HoctlError: Bad results or options (as :func:`export_html`), the port is in use, or no
            browser connected within ``timeout``.
    """
    say = log or (lambda _msg: None)
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise InvalidParameterError(f"speed must be a factor > 0, got {speed!r}.")
    if not (isinstance(timeout, (int, float)) and timeout > 0):
        raise InvalidParameterError(f"timeout must be > 0 seconds, got {timeout!r}.")
    scene = _prepare(
        results,
        labels=labels,
        layout=layout,
        fps=fps,
        ghost_reference=ghost_reference,
        colors=colors,
        robot=robot,
        spacing=spacing,
        opacity=opacity,
    )
    _check_port(port)
    try:
        with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq API
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.servers.zmqserver
    except ImportError as exc:
        raise HoctlError(
            "the live viewer needs meshcat: `pip install meshcat` (or `pip install hoctl[viz]`)."
        ) from exc
    import logging

    logging.getLogger("tornado.access").setLevel(logging.ERROR)  # no log line per HTTP request
    server = _LiveServer(port)
    vis = None
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own URL banner
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        viz_class = _live_visualizer_class()
        view = _view(scene)
        for path, key, value in view["properties"]:
            vis[path].set_property(key, value)
        vis["/Grid"].set_transform(view["grid"])
        vizs = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            for arm in scene.arms:
                viz = viz_class(arm)
                viz.initViewer(viewer=vis)
                viz.loadViewerModel(rootNodeName=f"hoctl/{arm.key}")
                vis[f"hoctl/{arm.key}"].set_transform(_translation(arm.offset - view["centre"]))
                viz.display(arm.q[0])
                vizs.append(viz)
        say(f"Meshcat viewer: {server.url}  (waiting up to {timeout:g} s for a browser)")
        if open_browser:
            import webbrowser

            webbrowser.open(server.url, new=2)
        deadline = time.monotonic() + timeout
        while server.connections() == 0:
            if time.monotonic() > deadline:
                raise HoctlError(
                    f"no browser connected to {server.url} within {timeout:g} s; open that URL "
                    "(or pass --open), or raise --timeout."
                )
            time.sleep(0.05)
        # the browser answers a capture request after it has built everything sent before it
        left = max(5.0, deadline - time.monotonic())
        if not _sync(vis, left):
            raise HoctlError(
                f"the browser connected to {server.url} but did not load the scene within "
                f"{left:.0f} s; reload the page, or raise --timeout."
            )
        n_frames, sent = len(scene.times), 0
        start = time.monotonic()
        say(f"streaming {scene.duration:g} s of motion ({n_frames} frames at {fps:g} fps)")
        while True:
            t0 = time.monotonic()
            k = -1
            while True:
                elapsed = (time.monotonic() - t0) * speed
                j = min(n_frames - 1, int(np.searchsorted(scene.times, elapsed, side="right")) - 1)
                if j > k:
                    for viz, arm in zip(vizs, scene.arms, strict=True):
                        viz.display(arm.q[j])
                    sent += 1
                    k = j
                if k >= n_frames - 1:
                    break
                nxt = scene.times[k + 1] / speed - (time.monotonic() - t0)
                if nxt > 0:
                    time.sleep(min(nxt, 0.05))
            if not loop:
                break
        wall = time.monotonic() - start
        shown = _sync(vis, 10.0)
        say(
            f"streamed {sent} of {n_frames} frames in {wall:.2f} s"
            + ("" if shown else " (the browser did not confirm the last frames)")
        )
        return {
            "url": server.url,
            "frames_sent": sent,
            "frames": n_frames,
            "wall_time": wall,
            "duration": scene.duration,
        }
    finally:
        if vis is not None:
            with contextlib.suppress(Exception):
                vis.window.zmq_socket.close(linger=0)
        server.stop()
