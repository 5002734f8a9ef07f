"""The MeshCat commands of a scene: materials, meshes, the animation, the legend, msgpack.

:func:`scene_commands` turns a :class:`~hoctl.viz.meshcat.scene.Scene` into the commands the
MeshCat viewer handles (``set_property``, ``set_transform``, one ``set_object`` holding every arm
and one ``set_animation``), and the player's description of it; :func:`encode_commands` packs
them into one msgpack array with umsgpack (the library MeshCat packs its commands with), which
the page decodes with the viewer's own decoder. umsgpack and Pinocchio are imported inside the
functions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hoctl.errors import HoctlError
from hoctl.viz.colors import GHOST_COLOR, GHOST_OPACITY, css_color, hex_color, shaded
from hoctl.viz.meshcat.geometry import (
    EXT_FLOAT32,
    positions_attribute,
    simplified,
    stable_uuid,
    translation,
)
from hoctl.viz.meshcat.scene import Arm, Scene, scene_view

__all__ = ["ROOT", "decode_commands", "encode_commands", "mesh_objects", "scene_commands"]

#: MeshCat path of the played arms.
ROOT = "/meshcat/hoctl"


def _material(rgb: Sequence[float], opacity: float, layer: int = 0) -> dict:
    transparent = opacity < 1.0
    data = {
        "uuid": stable_uuid("material", hex_color(rgb), f"{opacity:.3f}", layer),
        "type": "MeshPhongMaterial",
        "color": hex_color(rgb),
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


def _arm_materials(arm: Arm, g: int) -> dict:
    if arm.color is not None:  # black (PD's) lit as a dark grey, or its links show no shading
        return _material(shaded(arm.color), arm.opacity, arm.layer)
    rgba = arm.visual.colors[g]
    return _material(rgba[:3], min(arm.opacity, rgba[3] if len(rgba) > 3 else 1.0), arm.layer)


#: Placeholder geometry of a mesh whose geometry the player takes from another mesh.
_SHARED = {
    "uuid": stable_uuid("geometry", "shared"),
    "type": "BufferGeometry",
    "data": {"attributes": {}},
}


def _native_owners(arms: Sequence[Arm]) -> dict[str, str]:
    """For each Collada file shown with its own materials: the name of the mesh that embeds it
    (``_meshfile_object``); every other use of the file takes its geometry in the player."""
    owners: dict[str, str] = {}
    for arm in arms:
        for g, parts in enumerate(arm.visual.parts):
            if _native(arm, g):
                owners.setdefault(parts[0].key, f"{arm.key}_g{g}_0")
    return owners


def _native(arm: Arm, g: int) -> bool:
    """Whether geometry ``g`` of ``arm`` is shown with the mesh file's own materials."""
    return arm.color is None and arm.opacity >= 1.0 and arm.visual.native[g]


def mesh_objects(
    arm: Arm,
    g: int,
    node: str,
    scaled: bool,
    materials: dict,
    geometries: dict,
    owners: Mapping[str, str] | None = None,
    light: bool = True,
) -> list[dict]:
    """three.js Mesh objects of geometry ``g`` of ``arm`` (geometry and material registered).

    A mesh file is embedded once: as a shared ``_meshfile_geometry``, or, when an untinted arm
    shows a Collada file with its own materials, as the ``_meshfile_object`` named in
    ``owners``; the other meshes of that file then carry ``userData.hoctl_geometry`` (the name of
    the mesh to take the geometry from, and its materials too if ``hoctl_material``).

    Args:
        arm: The arm.
        g: Index of the geometry object in the arm's visual model.
        node: Name of the geometry's node; the meshes are ``<node>_<part>``.
        scaled: Whether the meshes carry the mesh scale (the live viewer's placements do).
        materials: three.js materials by uuid (filled in).
        geometries: three.js geometries by uuid (filled in).
        owners: Per shared mesh file, the name of the mesh that embeds it (see
            :func:`scene_commands`); ``None``: every mesh file as a shared geometry.
        light: A tinted arm takes the meshes' light form (:func:`~hoctl.viz.meshcat.geometry.
            simplified`) where there is one, unless an untinted arm embeds the file anyway.

    Returns:
        The three.js Mesh JSON objects, one per part of the geometry.
    """
    mat = _arm_materials(arm, g)
    materials.setdefault(mat["uuid"], mat)
    scale = np.diag([*arm.visual.scales[g], 1.0]) if scaled else np.eye(4)
    out = []
    for p, part in enumerate(arm.visual.parts[g]):
        name = f"{node}_{p}"
        obj = {
            "uuid": stable_uuid("mesh", node, p),
            "type": "Mesh",
            "name": name,
            "geometry": part.geometry["uuid"],
            "material": mat["uuid"],
            "matrix": _colmajor(scale @ part.intrinsic),
        }
        owner = owners.get(part.key) if owners is not None else None
        lite = None
        if light and scaled and not _native(arm, g) and part.key not in (owners or {}):
            lite = simplified(part, arm.visual.scales[g])  # (a file parsed anyway is shared)
        if lite is not None:  # a tinted arm: the mesh's light form, no file to parse
            geometries.setdefault(lite["uuid"], lite)
            obj["geometry"] = lite["uuid"]
        elif owner == name:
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

    return umsgpack.Ext(EXT_FLOAT32, np.ascontiguousarray(x, dtype="<f4").tobytes())


def _line(name: str, points: np.ndarray, color: str, materials: dict, geometries: dict) -> dict:
    """A three.js Line through ``points`` ``(F, 3)`` [m] (geometry and material registered)."""
    rgb = tuple(int(color[i : i + 2], 16) / 255.0 for i in (1, 3, 5))
    mat = {
        "uuid": stable_uuid("line-material", color),
        "type": "LineBasicMaterial",
        "color": hex_color(rgb),
        "linewidth": 2,
    }
    geo = {
        "uuid": stable_uuid("line", name),
        "type": "BufferGeometry",
        "data": {"attributes": {"position": positions_attribute(points)}},
    }
    materials.setdefault(mat["uuid"], mat)
    geometries[geo["uuid"]] = geo
    return {
        "uuid": stable_uuid("line-object", name),
        "type": "Line",
        "name": name,
        "geometry": geo["uuid"],
        "material": mat["uuid"],
        "matrix": _colmajor(np.eye(4)),
    }


#: Colour of the desired tool path.
DESIRED_PATH_COLOR = "#333333"


def scene_commands(
    scene: Scene,
    *,
    autoplay: bool,
    paths: Sequence[dict] = (),
    path_colors: Sequence[str] = (),
    light_meshes: bool = True,
    view: dict | None = None,
) -> tuple[list[dict], dict]:
    """The MeshCat commands of the scene, and the player's description of it.

    Args:
        scene: The scene.
        autoplay: Whether the page starts playing when opened (recorded in the description).
        paths: Tool paths to draw as lines (:func:`hoctl.viz.meshcat.overlays.tool_paths`):
            each arm's ``<key>_tool`` (in ``path_colors``) and ``<key>_tool_desired``.
        path_colors: One ``"#rrggbb"`` per path.
        light_meshes: Tinted arms show the meshes' light form (see :func:`mesh_objects`).
        view: :func:`~hoctl.viz.meshcat.scene.scene_view` of the scene, if known.

    Returns:
        ``(commands, info)``: the commands as dicts (keyframe times [s] and values as
        Float32Array ``umsgpack.Ext``), and ``{"duration" [s], "frames", "fps",
        "animated_links", "keyframes", "arms" (legend entries), "geometries", "layout",
        "robots", "autoplay", "animated"}``.
    """
    geometries: dict[str, dict] = {}
    materials: dict[str, dict] = {}
    arm_objects, tracks, legend = [], [], []
    times = scene.times
    n_keyframes = 0
    owners = _native_owners(scene.arms)
    view = view or scene_view(scene)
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
                    "uuid": stable_uuid("node", node),
                    "type": "Group",
                    "name": node,
                    "matrix": _colmajor(poses[0]),
                    "children": mesh_objects(
                        arm, g, node, True, materials, geometries, owners, light_meshes
                    ),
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
        for path, color in zip(paths, path_colors, strict=True):
            if path["key"] == arm.key:
                links.append(_line(f"{arm.key}_tool", path["actual"], color, materials, geometries))
                links.append(
                    _line(
                        f"{arm.key}_tool_desired", path["desired"], DESIRED_PATH_COLOR,
                        materials, geometries,
                    )
                )  # fmt: skip
        arm_objects.append(
            {
                "uuid": stable_uuid("arm", arm.key),
                "type": "Group",
                "name": arm.key,
                "matrix": _colmajor(translation(arm.offset - view["centre"])),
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
            "uuid": stable_uuid("root"),
            "type": "Group",
            "name": "hoctl",
            "children": arm_objects,
        },
    }
    cmds: list[dict] = [
        *(_prop(path, key, value) for path, key, value in view["properties"]),
        {"type": "set_transform", "path": "/Grid", "matrix": _colmajor(view["grid"])},
        {"type": "set_object", "path": ROOT, "object": root},
    ]
    duration = scene.duration
    if tracks:
        cmds.append(
            {
                "type": "set_animation",
                "animations": [
                    {
                        "path": ROOT,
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


def _prop(path: str, key: str, value: Any) -> dict:
    return {"type": "set_property", "path": path, "property": key, "value": value}


def _legend_entry(arm: Arm) -> dict:
    if arm.color is not None:
        swatch = css_color(arm.color)
    else:
        seen: list[str] = []
        for g, rgba in enumerate(arm.visual.colors):
            if arm.visual.parts[g] and css_color(rgba) not in seen:
                seen.append(css_color(rgba))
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


def encode_commands(cmds: list[dict]) -> bytes:
    """The commands as one msgpack array (packed by umsgpack, as MeshCat packs its commands).

    Args:
        cmds: MeshCat commands (dicts; typed arrays as ``umsgpack.Ext``).

    Returns:
        The msgpack bytes; the page decodes them with the MeshCat viewer's own decoder.
    """
    import umsgpack

    return umsgpack.packb(cmds)


def decode_commands(raw: bytes) -> list[dict]:
    """The commands packed by :func:`encode_commands` (typed arrays as ``umsgpack.Ext``).

    Raises:
        HoctlError: ``raw`` is not a msgpack array.
    """
    import umsgpack

    try:
        cmds = umsgpack.unpackb(raw)
    except umsgpack.UnpackException as exc:
        raise HoctlError(f"the scene is not valid msgpack ({type(exc).__name__}).") from exc
    if not isinstance(cmds, list):
        raise HoctlError("the scene is not a list of MeshCat commands.")
    return cmds
