"""What the playback shows besides the arms: the tool's paths, the error strip, the labels over the
arms and the camera presets. Plain data for the page (:mod:`hoctl.viz.meshcat.html`) and line
objects for the scene (:mod:`hoctl.viz.meshcat.commands`).

Positions are in the scene's world frame (z up) unless said otherwise; MeshCat's three.js frame is
y up: a point ``(x, y, z)`` is ``(x, z, −y)`` there (:func:`threejs`).
"""

from __future__ import annotations

import math

import numpy as np

from hoctl.viz.colors import css_color
from hoctl.viz.meshcat.scene import Arm, Scene, extent, scene_view

__all__ = [
    "CAMERAS",
    "arm_colors",
    "camera_presets",
    "error_strip",
    "label_anchors",
    "threejs",
    "tool_paths",
]

#: The camera presets: ``fit`` (the opening view, every arm framed), ``front`` (looking along
#: −x), ``side`` (looking along +y), ``top`` (looking down).
CAMERAS = ("fit", "front", "side", "top")


def threejs(p) -> list[float]:
    """A z-up point as MeshCat's y-up three.js coordinates."""
    return [float(p[0]), float(p[2]), float(-p[1])]


def _tool(arm: Arm) -> str:
    return arm.tool_frame or arm.visual.robot.tool_frame


def tool_paths(scene: Scene) -> list[dict]:
    """Per result arm, the tool's path over the playback frames in the arm's frame [m]: as shown
    (``actual``, magnified with the arm) and the reference's (``desired``)."""
    out = []
    for arm in scene.arms:
        if arm.kind != "result" or arm.motion is None:
            continue
        robot, frame = arm.visual.robot, _tool(arm)
        t, _, q_ref = arm.motion
        qr = np.stack([np.interp(scene.times, t, q_ref[:, j]) for j in range(q_ref.shape[1])], 1)
        out.append(
            {
                "key": arm.key,
                "frame": frame,
                "actual": robot.frame_position(arm.q, frame),
                "desired": robot.frame_position(qr, frame),
            }
        )
    return out


def error_strip(scene: Scene, colors: list[str]) -> dict:
    """The strip under the 3-D view: per result, the tool's position error ``‖p(q) − p(q_d)‖``
    [mm] of the recorded motion (every simulation sample, not the magnified one), reduced to its
    largest value within each playback frame (so chattering between frames is not hidden).

    Returns:
        ``{"label", "unit", "times" (F,), "series": [{"key", "label", "color", "values" (F,)}]}``.
    """
    series = []
    times = scene.times
    edges = np.concatenate([[-np.inf], 0.5 * (times[1:] + times[:-1]), [np.inf]])
    results = [a for a in scene.arms if a.kind == "result" and a.motion is not None]
    for arm, color in zip(results, colors, strict=True):
        t, q, q_ref = arm.motion
        robot, frame = arm.visual.robot, _tool(arm)
        err = 1e3 * np.linalg.norm(
            robot.frame_position(q, frame) - robot.frame_position(q_ref, frame), axis=1
        )
        bins = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, times.size - 1)
        values = np.full(times.size, np.nan)
        np.fmax.at(values, bins, err)
        filled = np.isfinite(values)  # frames between two samples take the nearest sample
        if not filled.all():
            values = np.interp(times, times[filled], values[filled])
        series.append(
            {
                "key": arm.key,
                "label": arm.label,
                "color": color,
                "values": [float(v) for v in np.round(values, 9)],
            }
        )
    return {
        "label": "tool position error [mm]",
        "unit": "mm",
        "times": [float(x) for x in times],
        "series": series,
    }


def arm_colors(scene: Scene) -> list[str]:
    """The CSS colour of each result arm (its tint; an untinted arm: orange)."""
    return [
        css_color(a.color) if a.color is not None else "#e69f00"
        for a in scene.arms
        if a.kind == "result"
    ]


def label_anchors(scene: Scene, view: dict | None = None) -> list[dict]:
    """Where each result arm's label floats: above the top of its bounding box over the motion,
    in three.js coordinates of the moved scene (``view``: :func:`scene_view`'s, if known)."""
    centre = (view or scene_view(scene))["centre"]
    out = []
    for arm in scene.arms:
        if arm.kind != "result":
            continue
        lo, hi = extent(arm)
        top = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), hi[2]])
        top[2] += 0.08 * max(float(hi[2] - lo[2]), 0.1)
        anchor = threejs(top + arm.offset - centre)
        out.append({"key": arm.key, "label": arm.label, "anchor": anchor})
    return out


def camera_presets(scene: Scene, view: dict | None = None) -> dict[str, list[float]]:
    """The camera position of each of :data:`CAMERAS` (three.js coordinates; the orbit controls
    look at the scene's centre, which the scene is moved to; ``view``: :func:`scene_view`'s)."""
    view = view or scene_view(scene)
    fit = next(v for path, key, v in view["properties"] if key == "position" and "Cameras" in path)
    d = math.dist(fit, (0.0, 0.0, 0.0))
    up = 1e-3 * d  # "top" looks almost straight down (the controls need a direction off the axis)
    return {
        "fit": [float(x) for x in fit],
        "front": threejs((d, 0.0, 0.0)),
        "side": threejs((0.0, -d, 0.0)),
        "top": threejs((up, 0.0, d)),
    }
