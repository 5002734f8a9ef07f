"""The live viewer: :func:`play_live` streams results in real time to Pinocchio's
``MeshcatVisualizer`` through a MeshCat server bound to 127.0.0.1, once a browser has connected.

The server answers only requests addressed to a loopback name (``Host`` and, when sent,
``Origin``), so that a page whose host name resolves to 127.0.0.1 (DNS rebinding) cannot read
the scene.

meshcat, pinocchio, tornado, zmq and umsgpack are imported inside the functions.
"""

from __future__ import annotations

import contextlib
import io
import ipaddress
import math
import re
import threading
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.viz.meshcat.commands import mesh_objects
from hoctl.viz.meshcat.geometry import stable_uuid, translation
from hoctl.viz.meshcat.scene import Arm, prepare_scene, scene_view

__all__ = ["play_live"]

# a Host header: an ASCII name (or a bracketed IPv6 address), then an optional ``:port``
_HOST = re.compile(r"(?P<name>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+)(?::(?P<port>[0-9]+))?")


class _Command:
    """A pre-lowered MeshCat command for ``ViewerWindow.send`` (meshcat's ``SetObject`` takes
    one geometry and material, not the three.js object tree of :func:`mesh_objects`)."""

    def __init__(self, data: dict) -> None:
        self.data = data

    def lower(self) -> dict:
        return self.data


def _check_port(port: int) -> None:
    """Fail early (before the server starts) when ``port`` cannot be listened on at 127.0.0.1."""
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
    from meshcat.commands import CaptureImage

    # as meshcat's ViewerWindow.get_image sends it, but with a timeout on the answer
    sock = vis.window.zmq_socket
    sock.send_multipart([b"capture_image", b"", umsgpack.packb(CaptureImage().lower())])
    if sock.poll(int(timeout * 1000), zmq.POLLIN):
        sock.recv()
        return True
    return False


def _loopback_host(value: str, port: int) -> bool:
    """Whether a ``Host`` header value names this machine's loopback interface and ``port``.

    Args:
        value: The header's value, e.g. ``"127.0.0.1:7000"``.
        port: The server's port.

    Returns:
        True for ``localhost``, an IPv4 address in 127.0.0.0/8 (four decimal numbers) or
        ``[::1]``, alone or followed by ``:port``; False for anything else (another name, another
        port, an empty value).
    """
    match = _HOST.fullmatch(value)
    if match is None or match["port"] not in (None, str(port)):
        return False
    name = match["name"].lower()
    if name in ("localhost", "[::1]"):
        return True
    try:
        return ipaddress.IPv4Address(name).is_loopback
    except ValueError:
        return False


def _loopback_origin(value: str, port: int) -> bool:
    """Whether an ``Origin`` header value is an ``http://`` origin that passes
    :func:`_loopback_host` (``null`` and other schemes do not). An origin without a port means
    port 80: it is this server only if this server is on port 80."""
    scheme, sep, host = value.partition("://")
    if not sep or scheme.lower() != "http":
        return False
    if not host.rsplit("]", 1)[-1].count(":") and port != 80:
        return False  # another local server's page (port 80), not this one's
    return _loopback_host(host, port)


def _refusal(headers: Any, port: int) -> str | None:
    """Why a request with these headers is refused, or None when it is addressed to this server.

    Args:
        headers: The request's ``tornado.httputil.HTTPHeaders``.
        port: The server's port.

    Returns:
        A short reason when the request has no single loopback ``Host`` header (HTTP/1.0 may omit
        it) or an ``Origin`` (or the older ``Sec-WebSocket-Origin``) that is not a loopback
        origin; None otherwise.
    """
    hosts = headers.get_list("Host")
    if len(hosts) != 1 or not _loopback_host(hosts[0], port):
        return f"the Host header must be localhost, 127.x.y.z or [::1] (port {port})"
    for field in ("Origin", "Sec-WebSocket-Origin"):
        origins = headers.get_list(field)
        if origins and (len(origins) != 1 or not _loopback_origin(origins[0], port)):
            return f"the {field} header must be a loopback http:// origin (port {port})"
    return None


def _guard(app: Any, port: int) -> None:
    """Answer 403 with a plain-text reason to every request of the tornado ``app`` that
    :func:`_refusal` refuses, before it is routed (static files, websocket upgrade or 404)."""
    import tornado.web

    class Refused(tornado.web.RequestHandler):
        def initialize(self, reason: str) -> None:
            self.reason = reason
            self.SUPPORTED_METHODS = (self.request.method,)  # a 403 for any method, not a 405

        def prepare(self) -> None:
            self.set_status(403)
            self.set_header("Content-Type", "text/plain; charset=utf-8")
            self.finish(f"Forbidden: {self.reason}.\n")

    find_handler = app.find_handler

    def find_local_handler(request, **kwargs):
        reason = _refusal(request.headers, port)
        if reason is None:
            return find_handler(request, **kwargs)
        return app.get_handler_delegate(request, Refused, {"reason": reason})

    app.find_handler = find_local_handler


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
        """The viewer's URL (the page the browser opens)."""
        return f"http://127.0.0.1:{self.port}/static/"

    def _run(self) -> None:
        import asyncio

        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        http, port = self._http, self.port
        try:
            import zmq
            from meshcat.servers.zmqserver import ZMQWebSocketBridge

            class LocalBridge(ZMQWebSocketBridge):
                def make_app(self):
                    app = super().make_app()
                    _guard(app, port)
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
        """How many browsers are connected (websockets)."""
        return len(self.bridge.websocket_pool) if self.bridge is not None else 0

    def stop(self) -> None:
        """Stop the server and wait for its thread (at most 10 s)."""
        if self.bridge is not None and self._thread.is_alive():
            self.bridge.ioloop.add_callback(self.bridge.ioloop.stop)
        self._thread.join(10.0)


def _live_visualizer_class():
    """Pinocchio's ``MeshcatVisualizer`` with tinted arms (a class made on first use, since
    importing Pinocchio's visualizer is heavy)."""
    from pinocchio.visualize import MeshcatVisualizer

    class TintedMeshcatVisualizer(MeshcatVisualizer):
        """Pinocchio's MeshcatVisualizer; tinted arms get one colour on every geometry (mesh
        files included, which the base class only colours when their material is overridden)."""

        def __init__(self, arm: Arm, **kwargs):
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
            meshes = mesh_objects(arm, g, node, False, materials, geometries)
            obj = {
                "metadata": {"version": 4.5, "type": "Object"},
                "geometries": list(geometries.values()),
                "materials": list(materials.values()),
                "object": {"uuid": stable_uuid("live", node), "type": "Group", "children": meshes},
            }
            target = self.viewer[self.getViewerNodeName(geometry_object, geometry_type)]
            cmd = {"type": "set_object", "path": target.path.lower(), "object": obj}
            target.window.send(_Command(cmd))
            return None

    return TintedMeshcatVisualizer


def play_live(
    results: Any,
    *,
    port: int = 7000,
    timeout: float = 60.0,
    speed: float = 1.0,
    loop: bool = False,
    open_browser: bool = False,
    log: Callable[[str], None] | None = print,
    **scene_options: Any,
) -> dict:
    """Stream results in real time to the live MeshCat viewer (Pinocchio's MeshcatVisualizer).

    Starts a MeshCat server bound to 127.0.0.1 (HTTP and websocket on ``port``, ZMQ on a free
    port), loads each arm (and ghost reference) with ``pinocchio.visualize.MeshcatVisualizer``,
    prints the viewer's URL, waits until a browser has connected, then sends the poses frame by
    frame at ``fps`` (frames are dropped when sending falls behind real time). The server is
    stopped on return (the browser keeps the last pose).

    Args:
        results: As for :func:`~hoctl.viz.meshcat.render_html`.
        port: HTTP/websocket port on 127.0.0.1.
        timeout: How long to wait for a browser [s].
        speed: Playback speed factor (1 = real time).
        loop: Repeat until interrupted (Ctrl-C) instead of playing once.
        open_browser: Open the URL in the default web browser.
        log: Where progress lines go (default ``print``; ``None`` for silence).
        **scene_options: The scene's options ``labels``, ``layout``, ``fps``,
            ``ghost_reference``, ``colors``, ``robot``, ``spacing`` and ``opacity``, as for
            :func:`~hoctl.viz.meshcat.render_html`.

    Returns:
        ``{"url", "frames_sent", "frames", "wall_time" [s], "duration" [s]}``.

    Raises:
        HoctlError: Bad results or options (as :func:`~hoctl.viz.meshcat.render_html`), the
            port is in use, or no browser connected within ``timeout``.
    """
    say = log or (lambda _msg: None)
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise InvalidParameterError(f"speed must be a factor > 0, got {speed!r}.")
    if not (isinstance(timeout, (int, float)) and timeout > 0):
        raise InvalidParameterError(f"timeout must be > 0 seconds, got {timeout!r}.")
    scene = prepare_scene(results, **scene_options)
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
    import os

    logging.getLogger("tornado.access").setLevel(logging.ERROR)  # no log line per HTTP request
    if not os.environ.get("HOCTL_VERBOSE"):  # meshcat's "opened: <...WebSocketHandler...>" lines
        meshcat.servers.zmqserver.print = lambda *a, **k: None
    server = _LiveServer(port)
    vis = None
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own URL banner
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        viz_class = _live_visualizer_class()
        view = scene_view(scene)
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
                vis[f"hoctl/{arm.key}"].set_transform(translation(arm.offset - view["centre"]))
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
        say(f"streaming {scene.duration:g} s of motion ({n_frames} frames at {scene.fps:g} fps)")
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
