"""The self-contained playback page: :func:`render_html` (the page as a string),
:func:`export_html` (the page written to a file) and :func:`read_scene` (a written page decoded).

The page is ``page.html`` (package data) with the MeshCat viewer bundled with the ``meshcat``
package, the scene's MeshCat commands (msgpack, optionally gzip-compressed, in base64) and the
player ``player.js`` (package data) inlined. It makes no network request (its
Content-Security-Policy forbids them) and opens offline by double-click.
"""

from __future__ import annotations

import base64
import functools
import gzip
import html
import json
import math
import os
import re
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.viz.meshcat.commands import ROOT, decode_commands, encode_commands, scene_commands
from hoctl.viz.meshcat.scene import Scene, prepare_scene

__all__ = ["CSP", "export_html", "read_scene", "render_html"]

#: The page's Content-Security-Policy: inline scripts and styles, ``data:``/``blob:`` images,
#: nothing else (no request of any kind).
CSP = (
    "default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
    "img-src data: blob:; connect-src 'none'; font-src 'none'; media-src 'none'; "
    "object-src 'none'; worker-src 'none'; frame-src 'none'; form-action 'none'; base-uri 'none'"
)


#: A field of ``page.html``: ``@NAME@``.
_FIELD = re.compile(r"@([A-Z_]+)@")


@functools.cache
def _resource(name: str) -> str:
    """The text of a file of this package (``page.html``, ``player.js``), read once."""
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


@functools.lru_cache(maxsize=1)
def _meshcat_viewer_js() -> str:
    """The MeshCat viewer bundle (three.js included), safe inside a ``<script>`` element."""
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


def _page(
    scene: Scene,
    *,
    title: str | None,
    compress: bool,
    loop: bool,
    autoplay: bool,
    speed: float,
    tool_paths: bool = True,
    strip: bool = True,
    camera: str = "fit",
    light_meshes: bool = True,
) -> str:
    from importlib.metadata import PackageNotFoundError, version

    import hoctl
    from hoctl.viz.meshcat import overlays

    if camera not in overlays.CAMERAS:
        raise InvalidParameterError(
            f"camera must be one of {', '.join(overlays.CAMERAS)}, got {camera!r}."
        )
    from hoctl.viz.meshcat.scene import scene_view

    view = scene_view(scene)  # the camera framing, once for the page's parts that need it
    colors = overlays.arm_colors(scene)
    paths = overlays.tool_paths(scene) if tool_paths else []
    cmds, info = scene_commands(
        scene, autoplay=autoplay, paths=paths, path_colors=colors[: len(paths)],
        light_meshes=light_meshes, view=view,
    )  # fmt: skip
    raw = encode_commands(cmds)
    payload = gzip.compress(raw, compresslevel=5, mtime=0) if compress else raw
    b64 = base64.b64encode(payload).decode("ascii")
    scene_text = "\n".join(b64[i : i + 120] for i in range(0, len(b64), 120))
    if title is None:
        results = [a for a in scene.arms if a.kind == "result"]
        title = f"{', '.join(a.label for a in results)} on {', '.join(scene.robots)}"
    if scene.magnify is not None:
        title += f" — errors ×{scene.magnify:g}"
    notes, seen = [], set()
    for arm in scene.arms:
        drawn = arm.visual.drawn_instead or {}
        if arm.visual.name in seen:
            continue
        seen.add(arm.visual.name)
        for kind, what in (
            ("inertia", "as boxes of their inertia (meshes not found)"),
            ("collision", "with their collision geometry (visual unreadable)"),
        ):
            if drawn.get(kind):
                notes.append(f"{arm.visual.name}: {', '.join(drawn[kind])} drawn {what}")
    for arm in scene.arms:  # a plant other than hoctl's own is named
        plant = arm.plant or {}
        if plant.get("type") == "mujoco":
            from hoctl.sim.plant import plant_summary

            notes.append(f"{arm.label}: simulated by {plant_summary(plant)}")
    info.update(
        strip=overlays.error_strip(scene, colors) if strip else None,
        labels3d=overlays.label_anchors(scene, view),
        cameras=overlays.camera_presets(scene, view),
        camera=camera,
        magnify=scene.magnify,
        tool_paths=[p["key"] + "_tool" for p in paths],
        title=title,
        compressed=bool(compress),
        commands=len(cmds),
        loop=bool(loop),
        speed=float(speed),
        root=ROOT,
        multi_robot=len(scene.robots) > 1,
        scene_bytes=len(raw),
        notes=notes,
    )
    try:
        mc_version = version("meshcat")
    except PackageNotFoundError:
        mc_version = "unknown"
    fields = {
        "CSP": CSP,
        "VERSION": html.escape(hoctl.__version__),
        "TITLE": html.escape(title),
        "MESHCAT_VERSION": html.escape(mc_version),
        "INFO": json.dumps(info, allow_nan=False).replace("<", "\\u003c"),
        "SCENE": scene_text,
        "MESHCAT": _meshcat_viewer_js(),
        "PLAYER": _resource("player.js").strip(),
    }
    # one pass over the template: a marker inside a substituted text (a label, say) stays text
    return _FIELD.sub(lambda m: fields[m.group(1)], _resource("page.html"))


def render_html(
    results: Any,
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
    magnify: float | None = None,
    tool_paths: bool = True,
    strip: bool = True,
    camera: str = "fit",
    light_meshes: bool = True,
) -> str:
    """A self-contained HTML page that replays results in the MeshCat viewer.

    The page holds the MeshCat three.js viewer, each geometry once (mesh files embedded; arms of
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
        labels: One legend label per result (default: the controller names, made unique).
        layout: ``"side"`` (arms next to each other along y) or ``"overlay"`` (all at the
            origin; tell them apart by colour).
        fps: Playback frames per second (frames of the animation), in (0, 1000]; 30 keeps files
            small and looks smooth (the viewer interpolates between keyframes).
        ghost_reference: Also show the reference ``q_ref`` as a semi-transparent ghost arm (one
            per result side by side; one per distinct reference overlaid).
        colors: Arm colours, one per result (cycled): ``"#rrggbb"``, a name, ``0xRRGGBB``,
            ``(r, g, b)`` in [0, 1] or ``"own"`` for the robot's URDF colours. Default: the
            robot's own colours for a single result; for several, each controller's own colour,
            as in the plots (:func:`hoctl.viz.colors.assign_colors`).
        title: Page title (default: "<labels> on <robots>").
        robot: The robot of every result (:class:`~hoctl.Robot`, name or URDF path); default:
            loaded from each result's ``meta["robot"]`` and ``meta["joint_names"]``.
        spacing: Distance between neighbouring arms in the side layout [m] (default: the arms'
            widest lateral extent over the motion plus 15 %).
        opacity: Opacity of the result arms in (0, 1] (below 1, overlaid arms show through
            each other; the robot's own mesh materials are then replaced by its URDF colours).
        compress: Gzip the scene inside the page (about 3 times smaller with mesh robots; the
            page decompresses it with the browser's ``DecompressionStream``). ``False`` keeps it
            readable by browsers without that API.
        loop: Repeat the motion forever instead of stopping on the last pose.
        autoplay: Start playing when the page opens.
        speed: Initial playback speed factor (1 = real time), > 0.
        magnify: Draw each result arm at ``q_d + k (q − q_d)`` (``k`` = ``magnify`` ≥ 1, stated
            in the title and the legend), so that a 1e-4 rad difference becomes visible.
        tool_paths: Draw each result's tool path (its colour) and the reference's (dark grey)
            as lines (the tool frame: the result's, else the robot's).
        strip: Show the strip of the tool's position error [mm] per result under the view (log
            scale; its cursor follows the time, a click seeks).
        camera: The opening view: ``"fit"`` (every arm framed), ``"front"``, ``"side"`` or
            ``"top"``; buttons switch between them.
        light_meshes: Tinted arms (several results, the ghosts), which do not show a mesh
            file's own materials, take the mesh's light form: Pinocchio's triangles decimated
            to at most 3 000 per mesh (fast-simplification), as typed arrays — a UR5 page of
            four arms opens about 4 times faster. ``False`` embeds the mesh files for them too.

    Returns:
        The page (about 0.9 MB for the paper arm, 6 MB for the Panda's meshes; the MeshCat
        viewer is 0.85 MB of it). Equal inputs give the same page.

    Raises:
        HoctlError: Missing or invalid result file, empty or batched result, a robot that cannot
            be loaded or does not match the result, or bad options.
    """
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise InvalidParameterError(f"speed must be a factor > 0, got {speed!r}.")
    scene = prepare_scene(
        results,
        labels=labels,
        layout=layout,
        fps=fps,
        ghost_reference=ghost_reference,
        colors=colors,
        robot=robot,
        spacing=spacing,
        opacity=opacity,
        magnify=magnify,
    )
    return _page(
        scene, title=title, compress=compress, loop=loop, autoplay=autoplay, speed=speed,
        tool_paths=tool_paths, strip=strip, camera=camera, light_meshes=light_meshes,
    )  # fmt: skip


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


def export_html(results: Any, path: str | os.PathLike, **options: Any) -> Path:
    """Write the page of :func:`render_html` to a file.

    Args:
        results: As for :func:`render_html`.
        path: Output ``.html`` file; written atomically (a temporary file renamed over it),
            its folders created if needed.
        **options: The keyword arguments of :func:`render_html` (``labels``, ``layout``,
            ``fps``, ``ghost_reference``, ``colors``, ``title``, ``robot``, ``spacing``,
            ``opacity``, ``compress``, ``loop``, ``autoplay``, ``speed``, ``magnify``,
            ``tool_paths``, ``strip``, ``camera``, ``light_meshes``).

    Returns:
        The path written; the file holds exactly ``render_html(results, **options)`` in UTF-8.

    Raises:
        HoctlError: As :func:`render_html`, or an output path that is a folder, lies under a
            file or in an unwritable folder (checked before any work), or a failed write. No
            output file is created or changed then.
    """
    from hoctl._io import write_bytes

    path = Path(path)
    _check_output(path)
    # bytes, not text: no newline translation, the file is the page byte for byte
    data = render_html(results, **options).encode("utf-8")
    try:
        return write_bytes(path, data)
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
    try:
        info = json.loads(info_m.group(1))
        if not commands:
            return info, []
        raw = base64.b64decode("".join(scene_m.group(1).split()), validate=True)
        if info.get("compressed"):
            raw = gzip.decompress(raw)
    except (ValueError, OSError, EOFError) as exc:  # JSON, base64 (binascii), gzip errors
        raise HoctlError(f"'{path}' is a damaged hoctl playback file ({exc}).") from exc
    return info, decode_commands(raw)
