"""Meshcat playback of simulation results: a self-contained HTML page, or the live viewer.

:func:`render_html` returns one HTML page that replays recorded motions in the browser without
any server (:func:`export_html` writes it to a file): the MeshCat three.js viewer bundled with
the ``meshcat`` package is inlined, every mesh file is embedded once (arms of the same robot
share it), and the motion is one MeshCat animation (keyframes of each link's pose at ``fps``
frames per second) with play/pause, a time slider and a speed selector. Several results are
shown as arms of distinct colours, side by side or overlaid, each with the reference ``q_ref``
as a semi-transparent ghost arm. The page makes no network request (its
Content-Security-Policy forbids them) and opens offline by double-click.

:func:`play_live` streams the same motions in real time to Pinocchio's ``MeshcatVisualizer``
through a MeshCat server bound to 127.0.0.1, once a browser has connected to it.

:func:`read_scene` decodes the MeshCat commands stored in an exported file (for checks and
debugging).

Modules: the palette and colour parsing are :mod:`hoctl.viz.colors` (shared with the plots);
:mod:`~hoctl.viz.meshcat.geometry` (Pinocchio geometry as three.js geometries),
:mod:`~hoctl.viz.meshcat.scene` (results as arms, layout, camera),
:mod:`~hoctl.viz.meshcat.commands` (the MeshCat commands), :mod:`~hoctl.viz.meshcat.html` (the
page, from the package files ``page.html`` and ``player.js``) and
:mod:`~hoctl.viz.meshcat.live` (the live viewer). Everything heavy (Pinocchio, meshcat, msgpack)
is imported inside the functions.
"""

from hoctl.viz.colors import (
    BACKGROUND,
    GHOST_COLOR,
    GHOST_OPACITY,
    NAMED_COLORS,
    PALETTE,
    parse_color,
)
from hoctl.viz.meshcat.html import export_html, read_scene, render_html
from hoctl.viz.meshcat.live import play_live
from hoctl.viz.meshcat.scene import LAYOUTS

__all__ = [
    "BACKGROUND",
    "GHOST_COLOR",
    "GHOST_OPACITY",
    "LAYOUTS",
    "NAMED_COLORS",
    "PALETTE",
    "export_html",
    "parse_color",
    "play_live",
    "read_scene",
    "render_html",
]
