"""Animated GIF and MP4 files of the playback: the page of :func:`~hoctl.viz.meshcat.render_html`
rendered frame by frame in headless Chromium (through Selenium and chromedriver), encoded with
Pillow (GIF) or imageio-ffmpeg's ffmpeg (MP4).

The renderer is the system's Chromium and chromedriver — found on ``PATH`` as ``chromium``,
``chromium-browser``, ``google-chrome`` or ``google-chrome-stable`` and ``chromedriver``, or named
by ``HOCTL_CHROMIUM`` and ``HOCTL_CHROMEDRIVER`` — never downloaded: without them the export
stops with one line saying what to install. The browser runs offline (every host name
unresolvable, background networking off) on a temporary profile that is removed afterwards.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hoctl.errors import HoctlError, InvalidParameterError

__all__ = [
    "BROWSERS",
    "check_prerequisites",
    "export_gif",
    "export_mp4",
    "find_renderer",
    "render_frames",
]

#: Chromium executables looked for on ``PATH``, in order.
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
_INSTALL = (
    "install Chromium and its driver (Debian/Ubuntu: apt-get install chromium chromium-driver) "
    "or name them in HOCTL_CHROMIUM and HOCTL_CHROMEDRIVER"
)


def find_renderer() -> tuple[str, str]:
    """The Chromium and chromedriver executables.

    Raises:
        HoctlError: One is missing (the message says what to install).
    """
    browser, driver, missing = _renderer()
    if missing:
        raise HoctlError(
            f"video export renders the playback in headless Chromium, and {' and '.join(missing)} "
            f"{'is' if len(missing) == 1 else 'are'} not found: {_INSTALL}."
        )
    return str(browser), str(driver)


def _renderer() -> tuple[str | None, str | None, list[str]]:
    """The Chromium and chromedriver found, and the names of those missing."""
    browser = os.environ.get("HOCTL_CHROMIUM") or next(
        (p for p in map(shutil.which, BROWSERS) if p), None
    )
    driver = os.environ.get("HOCTL_CHROMEDRIVER") or shutil.which("chromedriver")
    missing = [
        what
        for what, path in (("Chromium", browser), ("chromedriver", driver))
        if not (path and Path(path).is_file() and os.access(path, os.X_OK))
    ]
    return browser, driver, missing


def check_prerequisites(kind: str = "gif") -> None:
    """Refuse, in one message, video export without everything it needs: selenium and Pillow
    (``hoctl[video]``), imageio-ffmpeg for ``"mp4"``, Chromium and chromedriver.

    Raises:
        HoctlError: Something is missing; the message lists all of it and how to install it.
    """
    import importlib.util

    packages = [("selenium", "selenium"), ("PIL", "pillow")]
    if kind == "mp4":
        packages.append(("imageio_ffmpeg", "imageio-ffmpeg"))
    missing_py = [pip for mod, pip in packages if importlib.util.find_spec(mod) is None]
    missing_sys = _renderer()[2]
    if not (missing_py or missing_sys):
        return
    needs = []
    if missing_py:
        needs.append(f"{' and '.join(missing_py)} (pip install 'hoctl[video]')")
    if missing_sys:
        needs.append(
            f"{' and '.join(missing_sys)} (Debian/Ubuntu: apt-get install chromium "
            "chromium-driver; or name them in HOCTL_CHROMIUM and HOCTL_CHROMEDRIVER)"
        )
    raise HoctlError(
        f"{kind.upper()} export renders the playback in headless Chromium and lacks "
        f"{'; and '.join(needs)}."
    )


#: Run in the page before the frames: the controls (the time bar, meshcat's panel, the status
#: line) hidden, the error strip moved to the bottom edge and the 3-D view shrunk above it, so
#: that no control is filmed and the strip covers none of the arm.
_FILM_LAYOUT = """
for (const id of ['hoctl-bar', 'hoctl-status']) {
  const e = document.getElementById(id); if (e) e.style.display = 'none';
}
document.querySelectorAll('.dg.ac, .dg.main').forEach(e => { e.style.display = 'none'; });
const strip = document.getElementById('hoctl-strip-box');
const pane = document.getElementById('meshcat-pane');
if (strip && !strip.hidden) {
  strip.style.bottom = '0px';
  pane.style.height = 'calc(100vh - ' + strip.offsetHeight + 'px)';
}
window.dispatchEvent(new Event('resize'));
"""


def _driver(size: tuple[int, int]):
    try:
        from selenium import webdriver
        from selenium.common.exceptions import WebDriverException
        from selenium.webdriver.chrome.options import Options
        from selenium.webdriver.chrome.service import Service
    except ImportError as exc:
        raise HoctlError(
            "video export needs selenium to drive Chromium: pip install 'hoctl[video]'."
        ) from exc
    browser, driver = find_renderer()
    profile = tempfile.mkdtemp(prefix="hoctl-render-")
    opts = Options()
    opts.binary_location = browser
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",
        "--disable-background-networking",
        "--disable-component-update",
        "--no-first-run",
        "--disable-extensions",
        "--hide-scrollbars",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        f"--window-size={size[0]},{size[1]}",
        f"--user-data-dir={profile}",
    ):
        opts.add_argument(flag)
    try:
        d = webdriver.Chrome(service=Service(driver), options=opts)
    except WebDriverException as exc:
        shutil.rmtree(profile, ignore_errors=True)
        first = str(exc.msg or exc).strip().splitlines()[0] if str(exc).strip() else "no reason"
        raise HoctlError(f"Chromium did not start ({first}): {_INSTALL}.") from None
    d.set_script_timeout(120)
    try:  # the frame is the page's viewport: exactly ``size``
        d.execute_cdp_cmd(
            "Emulation.setDeviceMetricsOverride",
            {"width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False},
        )
    except WebDriverException:  # pragma: no cover - a driver without the DevTools protocol
        pass
    return d, profile


def render_frames(
    results: Any,
    *,
    fps: float = 10.0,
    size: tuple[int, int] = (960, 600),
    progress: bool = True,
    **page_options: Any,
) -> Iterator[Any]:
    """The playback's frames as PIL images: the page rendered at ``t = 0, 1/fps, ...`` up to
    the end of the motion.

    Args:
        results: As for :func:`~hoctl.viz.meshcat.render_html`.
        fps: Frames per second of the video, in (0, 60].
        size: ``(width, height)`` of a frame [px].
        progress: A bar over the frames on stderr (on a terminal only).
        **page_options: Options of :func:`~hoctl.viz.meshcat.render_html`.

    Yields:
        ``PIL.Image.Image`` (RGB), one per frame.

    Raises:
        HoctlError: No renderer, or the page fails to load.
    """
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 60):
        raise InvalidParameterError(f"fps must be in (0, 60] for a video, got {fps!r}.")
    width, height = (int(x) for x in size)
    if not (64 <= width <= 4096 and 64 <= height <= 4096):
        raise InvalidParameterError(f"size must be within 64-4096 px, got {size!r}.")
    check_prerequisites("gif")  # before any work
    from io import BytesIO

    from PIL import Image

    from hoctl.viz.meshcat.html import render_html

    page_options = {**page_options, "autoplay": False}
    html = render_html(results, **page_options)
    with tempfile.TemporaryDirectory(prefix="hoctl-video-") as tmp:
        page = Path(tmp) / "page.html"
        page.write_text(html, encoding="utf-8")
        d, profile = _driver((width, height))
        bar = None
        try:
            d.get(page.as_uri())
            deadline = time.monotonic() + 120
            state = None
            while time.monotonic() < deadline:
                state = d.execute_script(
                    "const p = window.hoctlPlayer; return p && (p.error || (p.drawn && 'ok'));"
                )
                if state:
                    break
                time.sleep(0.05)
            if state != "ok":
                why = state or "timeout"
                raise HoctlError(f"the playback page did not load in Chromium: {why}.")
            duration = float(d.execute_script("return hoctlPlayer.duration"))
            n = math.floor(duration * fps + 1e-9) + 1
            d.execute_script(_FILM_LAYOUT)
            if progress:
                from tqdm import tqdm

                bar = tqdm(total=n, desc="frames", unit="frame", leave=False, disable=None)
            for k in range(n):
                if bar is not None:
                    bar.update(1)
                d.execute_script("hoctlPlayer.seek(arguments[0]); hoctlPlayer.render();", k / fps)
                # two animation frames: the strip's cursor and the labels follow the time
                d.execute_async_script(
                    "const done = arguments[0]; requestAnimationFrame(() => "
                    "requestAnimationFrame(() => { hoctlPlayer.render(); done(); }));"
                )
                png = d.get_screenshot_as_png()
                yield Image.open(BytesIO(png)).convert("RGB")
        finally:
            if bar is not None:
                bar.close()
            d.quit()
            shutil.rmtree(profile, ignore_errors=True)


def export_gif(results: Any, path: str | os.PathLike, *, fps: float = 10.0, **options: Any) -> Path:
    """Write an animated GIF of the playback (looping; written atomically).

    Args:
        results: As for :func:`~hoctl.viz.meshcat.render_html`.
        path: The ``.gif`` file.
        fps: Frames per second (default 10: a 10 s motion is 101 frames).
        **options: ``size`` and the options of :func:`~hoctl.viz.meshcat.render_html`.

    Returns:
        The path written.
    """
    from hoctl._io import atomic_write

    frames = [f.quantize(colors=255, dither=0) for f in render_frames(results, fps=fps, **options)]

    def write(tmp):
        frames[0].save(
            tmp, format="GIF", save_all=True, append_images=frames[1:],
            duration=max(20, round(1000 / fps)), loop=0, disposal=1,
        )  # fmt: skip

    return atomic_write(Path(path), write)


def export_mp4(results: Any, path: str | os.PathLike, *, fps: float = 30.0, **options: Any) -> Path:
    """Write an H.264 MP4 of the playback (written atomically), with imageio-ffmpeg's ffmpeg.

    Args:
        results, path, fps, options: As for :func:`export_gif` (default 30 fps).

    Returns:
        The path written.
    """
    check_prerequisites("mp4")
    import imageio_ffmpeg
    import numpy as np

    from hoctl._io import atomic_write

    path = Path(path)

    def write(tmp):
        writer = None
        try:
            for frame in render_frames(results, fps=fps, **options):
                w, h = frame.size
                w2, h2 = w - w % 2, h - h % 2  # H.264 wants even sizes
                if writer is None:
                    writer = imageio_ffmpeg.write_frames(
                        str(tmp), (w2, h2), fps=fps, codec="libx264", output_params=["-f", "mp4"],
                        macro_block_size=1, ffmpeg_log_level="error",
                    )  # fmt: skip
                    writer.send(None)
                writer.send(np.ascontiguousarray(np.asarray(frame)[:h2, :w2]))
        finally:
            if writer is not None:
                writer.close()

    return atomic_write(path, write)
