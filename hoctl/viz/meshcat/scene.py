"""The playback scene: results resampled onto the playback frames as arms (and ghost arms of
their references), laid out side by side or overlaid, and the camera view that frames them.

Shared by the HTML page (:mod:`hoctl.viz.meshcat.html`) and the live viewer
(:mod:`hoctl.viz.meshcat.live`). Pinocchio is imported inside the functions.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.viz.colors import BACKGROUND, GHOST_COLOR, GHOST_OPACITY, assign_colors, parse_color
from hoctl.viz.meshcat.geometry import Visual, load_visual, translation

__all__ = ["LAYOUTS", "Arm", "Scene", "extent", "prepare_scene", "scene_view"]

#: ``side``: results next to each other along y; ``overlay``: all at the same place.
LAYOUTS = ("side", "overlay")

_VFOV_DEG, _ASPECT = 45.0, 16 / 9  # camera framing: vertical field of view, assumed aspect
_MAX_FRAMES = 200_000


@dataclass
class Arm:
    """One arm of the scene: a result, or the ghost of its reference.

    Attributes:
        key: Node name, unique in the scene (``arm<i>`` or ``ref<i>``).
        label: Legend label.
        kind: ``"result"`` or ``"reference"``.
        visual: The robot's converted visual model.
        q: Joint positions at the playback frames, shape ``(F, nq)``.
        color: Tint ``(r, g, b)`` in [0, 1]; ``None`` for the robot's own colours.
        opacity: In (0, 1].
        offset: ``(3,)`` position of the arm's base in the scene [m].
        layer: Polygon offset: coincident surfaces of later layers stay behind.
        poses: Geometry placements in the arm frame, shape ``(F, G, 4, 4)`` [m] (set by
            :func:`prepare_scene`).
        motion: A result arm's recorded ``(t, q, q_ref)`` at the simulation's rate.
        tool_frame: The result's tool frame, if it names one (a Cartesian reference).
        plant: The result's ``meta["plant"]`` (the plant it was simulated on).
    """

    key: str
    label: str
    kind: str
    visual: Visual
    q: np.ndarray
    color: tuple[float, float, float] | None
    opacity: float
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    layer: int = 0
    poses: np.ndarray | None = None
    motion: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    tool_frame: str | None = None
    plant: dict | None = None


@dataclass
class Scene:
    """Everything played, ``F`` frames long.

    Attributes:
        arms: The result arms, then the ghost arms.
        times: Playback times, shape ``(F,)`` [s], from 0 to ``duration``.
        duration: The longest result's duration [s].
        fps: Playback frames per second.
        layout: One of :data:`LAYOUTS`.
        labels: The results' legend labels (unique).
        robots: The results' robot names, sorted, each once.
        magnify: The error magnification ``k`` of the result arms (they show
            ``q_d + k (q − q_d)``), or ``None``.
    """

    arms: list[Arm]
    times: np.ndarray
    duration: float
    fps: float
    layout: str
    labels: list[str]
    robots: list[str]
    magnify: float | None = None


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


def _robot_name(meta: Mapping[str, Any], where: str = "the result") -> str | None:
    """The robot a result without a robot record names: a robot name only (bundled or
    example-robot-data). A path is refused: a result is data, and the files hoctl reads are the
    user's to name (--robot PATH)."""
    name = meta.get("robot")
    if not isinstance(name, str) or not name:
        return None
    name = re.sub(r"\s*\(perturbed\)\s*$", "", name)
    if "/" in name or "\\" in name or name.lower().endswith((".urdf", ".xml", ".xacro")):
        raise HoctlError(
            f"{where} names its robot by a file path ({name!r}) without a record of that file; "
            "hoctl does not read a file a result names: pass the robot (--robot PATH)."
        )
    return name


def _check_same_robot(meta: Mapping[str, Any], visual: Visual, where: str) -> None:
    """A result is shown only on a robot with its joints (by name, in order); on a robot of
    another name with the same joints, with a warning."""
    import warnings

    from hoctl.errors import HoctlWarning

    joints = meta.get("joint_names")
    names = [str(n) for n in list(visual.model.names)[1:]]
    if isinstance(joints, (list, tuple)) and [str(j) for j in joints] != names:
        raise HoctlError(
            f"{where} was simulated with joints {list(joints)}, but robot '{visual.name}' has "
            f"joints {names}; pass the robot it was simulated with (--robot)."
        )
    recorded = meta.get("robot") if isinstance(meta.get("robot"), str) else None
    recorded = re.sub(r"\s*\(perturbed\)\s*$", "", recorded) if recorded else None
    if recorded and recorded != visual.name and Path(recorded).stem != visual.name:
        warnings.warn(
            f"{where} was simulated on robot '{recorded}' and is shown on '{visual.name}' "
            "(same joint names).",
            HoctlWarning,
            stacklevel=4,
        )


def _unique_labels(labels: Sequence[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for lab in labels:
        n = seen.get(lab, 0)
        seen[lab] = n + 1
        out.append(lab if n == 0 else f"{lab} #{n + 1}")
    return out


def prepare_scene(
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
    magnify: float | None = None,
) -> Scene:
    """The scene of ``results``: options checked, motions resampled, robots loaded, arms placed.

    Args:
        results, labels, layout, fps, ghost_reference, colors, robot, spacing, opacity,
            magnify: As for :func:`hoctl.viz.meshcat.render_html`.

    Returns:
        The scene, every arm's ``poses`` and ``offset`` set.

    Raises:
        HoctlError: Bad options, a bad, empty or batched result, or a robot that cannot be
            loaded or does not match its result.
    """
    if layout not in LAYOUTS:
        raise InvalidParameterError(f"layout must be one of {LAYOUTS}, got {layout!r}.")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 1000):
        raise InvalidParameterError(f"fps must be in (0, 1000] frames per second, got {fps!r}.")
    if not (isinstance(opacity, (int, float)) and 0 < opacity <= 1):
        raise InvalidParameterError(f"opacity must be in (0, 1], got {opacity!r}.")
    if magnify is not None and not (
        isinstance(magnify, (int, float)) and math.isfinite(magnify) and 1 <= magnify <= 1e9
    ):
        raise InvalidParameterError(f"magnify must be a factor in [1, 1e9], got {magnify!r}.")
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
        if len(colors) > n:
            raise InvalidParameterError(
                f"{len(colors)} colours for {n} result(s); give at most one each (fewer repeat)."
            )
        tints = [parse_color(colors[i % len(colors)]) for i in range(n)]
    elif n == 1:
        tints = [None]
    else:
        tints = [parse_color(c) for c in assign_colors(labels)]  # as in the plots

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
    arms: list[Arm] = []
    ghosts: list[Arm] = []
    for i, ((t, q, q_ref, res, where), label) in enumerate(zip(motions, labels, strict=True)):
        joints = res.meta.get("joint_names")
        record = res.meta.get("robot_source")
        if robot is not None:
            source = robot
        elif isinstance(record, Mapping) and record.get("origin") != "model":
            source = record
        else:
            source = _robot_name(res.meta, where)
        if source is None:
            raise HoctlError(
                f"{where} does not name its robot; pass the robot (robot=..., --robot NAME)."
            )
        visual = load_visual(source, cache, where, joints)
        if visual.model.nq != q.shape[1]:
            raise ShapeError(
                f"{where} has {q.shape[1]} joint positions but robot '{visual.name}' has "
                f"{visual.model.nq} joints; pass the robot it was simulated with (--robot)."
            )
        _check_same_robot(res.meta, visual, where)
        qf = _resample(t, q, times)
        if magnify is not None:  # q_d + k (q − q_d): the error k times larger
            qr_f = _resample(t, q_ref, times)
            qf = qr_f + float(magnify) * (qf - qr_f)
        arm = Arm(f"arm{i}", label, "result", visual, qf, tints[i], float(opacity))
        arm.motion, arm.tool_frame = (t, q, q_ref), res.meta.get("tool_frame")
        arm.plant = res.meta.get("plant")
        arms.append(arm)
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
                Arm(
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
        lo, hi = zip(*(extent(a) for a in (*arms, *ghosts)), strict=True)
        width = float(np.max(np.array(hi)[:, 1]) - np.min(np.array(lo)[:, 1]))
        step = spacing if spacing is not None else 1.15 * width + 0.05
        for i, arm in enumerate(arms):
            arm.offset = np.array([0.0, (i - (len(arms) - 1) / 2.0) * step, 0.0])
        for ghost in ghosts:
            ghost.offset = arms[int(ghost.key[3:])].offset.copy()
    return Scene(
        arms=[*arms, *ghosts],
        times=times,
        duration=float(times[-1]),
        fps=float(fps),
        layout=layout,
        labels=labels,
        robots=sorted({a.visual.name for a in arms}),
        magnify=None if magnify is None else float(magnify),
    )


def _resample(t: np.ndarray, x: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``x`` ``(K, n)`` sampled at ``times`` (linear interpolation, held after the end)."""
    if t.size == 1:
        return np.repeat(x[:1], times.size, axis=0)
    return np.stack([np.interp(times, t, x[:, j]) for j in range(x.shape[1])], axis=1)


def extent(arm: Arm) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of an arm over its whole motion, in its own frame.

    Args:
        arm: An arm whose ``poses`` are set.

    Returns:
        ``(lo, hi)``, each of shape ``(3,)`` [m].
    """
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


def _camera(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Camera target and position (world frame, z up) that frame every arm [m]."""
    boxes = [extent(a) for a in scene.arms]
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


def scene_view(scene: Scene) -> dict:
    """Where things go so that the camera frames every arm.

    MeshCat 0.3's orbit controls always look at the world origin, so the scene is moved instead:
    the arms and the floor grid by ``-centre``, the camera to ``eye - centre``.

    Args:
        scene: The scene (arms with their poses and offsets).

    Returns:
        ``{"centre": (3,) [m], "grid": (4, 4) transform of the grid node, "properties": [(path,
        property, value)]}`` (background, axes hidden, camera position [m] and vertical field of
        view [deg]), the MeshCat ``set_property`` commands of the view.
    """
    centre, eye = _camera(scene)
    rel = eye - centre
    s = _grid_scale(scene)
    grid = translation(-centre) @ np.diag([s, s, s, 1.0])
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


def _grid_scale(scene: Scene) -> float:
    """Scale of MeshCat's floor grid (20 m, 0.5 m cells) giving about 5 cells per arm height."""
    height = max(float(extent(a)[1][2] - min(0.0, extent(a)[0][2])) for a in scene.arms)
    cell = height / 5.0
    nice = min((0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0), key=lambda c: abs(math.log(c / cell)))
    return nice / 0.5
