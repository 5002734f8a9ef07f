"""A real browser: headless Chromium opens exported playback files from disk and the live viewer.

Checks that the WebGL canvas shows the arm (pixel statistics of screenshots), that the animation
advances (screenshots at two animation times differ; the clock runs while playing), and that the
page makes no network request (Chromium's network log, with every host name unresolvable).
Skipped when /usr/bin/chromium is absent (.ci/run installs it with chromium-driver).
"""

from __future__ import annotations

import io
import json
import socket
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import wait_for_port

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))

pytestmark = [
    pytest.mark.slow,  # a real browser: run by `pytest -m slow` (CI runs both)
    pytest.mark.skipif(
        not CHROMIUM.exists(),
        reason="needs Chromium at /usr/bin/chromium (apt-get install chromium chromium-driver)",
    ),
]


@pytest.fixture(scope="module")
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    assert CHROMEDRIVER.exists(), (
        "Chromium is installed but not chromedriver: apt-get install chromium-driver"
    )
    profile = tempfile.TemporaryDirectory(prefix="hoctl-chromium-")
    opts = Options()
    opts.binary_location = str(CHROMIUM)
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",  # WebGL on the CPU
        "--disable-background-networking",
        "--disable-quic",
        "--no-first-run",
        "--disable-component-update",
        "--disable-sync",
        "--disable-extensions",
        "--window-size=1000,700",
        # any host name is unresolvable (the live viewer's 127.0.0.1 stays reachable)
        "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
        f"--user-data-dir={profile.name}",
    ):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_script_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()
        profile.cleanup()


def _open(driver, url: str, timeout: float = 90.0) -> list[str]:
    """Load ``url``, wait for the player; return the URLs the page requested."""
    driver.get("about:blank")
    driver.get_log("performance")  # drop what came before
    driver.get_log("browser")
    driver.get(url)
    deadline = time.monotonic() + timeout
    state = None
    while time.monotonic() < deadline:
        state = driver.execute_script("return window.hoctlPlayer || null")
        if state and (state.get("ready") or state.get("error")):
            break
        time.sleep(0.2)
    assert state and state.get("ready"), f"the player did not start: {state}"
    requests = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg["method"] == "Network.requestWillBeSent":
            requests.append(msg["params"]["request"]["url"])
        elif msg["method"] == "Network.webSocketCreated":
            requests.append(msg["params"]["url"])
    return requests


def _frame(driver) -> np.ndarray:
    """A screenshot ``(H, W, 3)`` uint8 after the viewer has drawn the current state."""
    from PIL import Image

    driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "requestAnimationFrame(() => requestAnimationFrame(() => done(true)));"
    )
    png = driver.get_screenshot_as_png()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def _at(driver, t: float) -> np.ndarray:
    driver.execute_script(f"hoctlPlayer.pause(); hoctlPlayer.seek({t});")
    assert driver.execute_script("return hoctlPlayer.time()") == pytest.approx(t, abs=1e-6)
    return _frame(driver)


def _scene(img: np.ndarray) -> np.ndarray:
    """The 3-D view without the page's legend (top left), error strip and control bar (bottom)."""
    view = img[: img.shape[0] - 150].copy()  # the error strip and the bar
    view[:170, :300] = 128  # the legend's area, in a grey that no arm check counts
    return view


def _not_blank(img: np.ndarray) -> None:
    """A drawn 3-D view: contrast, and more colours than the empty scene (gradient background
    and grid: about 600 distinct colours; with an arm 1100-1400)."""
    view = _scene(img).reshape(-1, 3)
    colours = len(np.unique(view, axis=0))
    assert view.std() > 12, f"flat screenshot (std {view.std():.1f})"
    assert colours > 800, f"only {colours} distinct colours"


def _orange_and_blue(img: np.ndarray) -> tuple[int, int]:
    """Pixels of the paper arm's orange and blue links (URDF colours, Phong-shaded)."""
    v = _scene(img).astype(int)
    r, g, b = v[..., 0], v[..., 1], v[..., 2]
    orange = (r > 140) & (r - b > 90) & (g > 50) & (g < r - 30)
    blue = (b > 100) & (b - r > 60) & (b > g)
    return int(orange.sum()), int(blue.sum())


def _hidden_arms_change(driver, min_pixels: int) -> int:
    """Pixels that change when every arm is hidden with the legend's check boxes."""
    shown = _scene(_frame(driver))
    driver.execute_script(
        "for (const b of document.querySelectorAll('#hoctl-items input')) b.click();"
    )
    hidden = _scene(_frame(driver))
    driver.execute_script(
        "for (const b of document.querySelectorAll('#hoctl-items input')) b.click();"
    )
    changed = int((np.abs(shown.astype(int) - hidden.astype(int)).sum(axis=2) > 30).sum())
    assert changed > min_pixels, f"hiding the arms changed only {changed} pixels"
    return changed


def _only_local(requests: list[str]) -> None:
    """Only the file itself and in-page data (dat.gui's data: images) were requested; Chromium
    logs an attempt even when the page's Content-Security-Policy blocks it."""
    remote = [u for u in requests if not u.startswith(("file://", "data:", "blob:"))]
    assert requests and not remote, f"network requests: {remote}"


def _no_errors(driver) -> None:
    """No error in the console (a blocked request or a script failure would show here)."""
    errors = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors


@pytest.fixture(scope="module")
def paper_result():
    from hoctl.paper import paper_scenario

    return paper_scenario(T=2.0).run("hosmc-nna")


def test_paper_arm_renders_animates_and_stays_offline(browser, paper_result, tmp_path):
    from hoctl.viz.meshcat import export_html

    page = export_html(paper_result, tmp_path / "paper arm.html")
    requests = _open(browser, page.as_uri() + "#paused=1")
    _only_local(requests)
    assert browser.execute_script("return hoctlPlayer.duration") == pytest.approx(2.0)

    start = _at(browser, 0.0)
    _not_blank(start)
    orange, blue = _orange_and_blue(start)
    assert orange > 800 and blue > 150, (orange, blue)  # the orange and blue links are drawn
    _hidden_arms_change(browser, 3000)

    # the pose at t = 1.6 s differs from t = 0 (the reference moves 0.1 sin t, plus q(0) error)
    later = _at(browser, 1.6)
    _not_blank(later)
    diff = np.abs(_scene(start).astype(int) - _scene(later).astype(int)).sum(axis=2)
    assert (diff > 40).sum() > 300, f"only {(diff > 40).sum()} pixels differ"
    again = _at(browser, 0.0)
    assert (
        np.abs(_scene(again).astype(int) - _scene(start).astype(int)).sum(axis=2) > 40
    ).sum() < 50

    # playing advances the animation clock, the play button stops it (at a tenth of real time
    # the 2 s last 20 s: the click comes well before the end even on a loaded machine)
    browser.execute_script("hoctlPlayer.setSpeed(0.1); hoctlPlayer.seek(0); hoctlPlayer.play();")
    time.sleep(1.5)
    t1 = browser.execute_script("return hoctlPlayer.playing() && hoctlPlayer.time()")
    assert 0.05 < t1 < 2.0, t1
    browser.execute_script("document.getElementById('hoctl-play').click();")
    t2 = browser.execute_script("return !hoctlPlayer.playing() && hoctlPlayer.time()")
    assert t1 <= t2 < 2.0, (t1, t2)
    assert browser.find_element("id", "hoctl-play").text == "Play"
    time.sleep(0.3)
    assert browser.execute_script("return hoctlPlayer.time()") == pytest.approx(t2)
    _no_errors(browser)


def test_several_arms_side_by_side(browser, paper_result, tmp_path):
    from hoctl.viz.meshcat import PALETTE, export_html

    page = export_html(  # uncompressed: the page's other decoding path
        [paper_result] * 3, tmp_path / "three.html", labels=list("abc"), compress=False
    )
    _only_local(_open(browser, page.as_uri() + "#t=0.5"))
    img = _scene(_frame(browser)).astype(int)
    for colour in PALETTE[:3]:
        rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)])
        near = (np.abs(img - rgb).max(axis=2) < 40).sum()
        assert near > 300, f"arm colour {colour}: {near} pixels"
    _no_errors(browser)


def test_panda_renders(browser, tmp_path):
    from hoctl.paper import paper_scenario
    from hoctl.viz.meshcat import export_html

    scenario = paper_scenario(
        robot="panda",
        joints=PANDA_ARM,
        T=1.0,
        uncertainty="exact",
        disturbance="none",
        controller_params={},
    )
    page = export_html(scenario.run("hosmc"), tmp_path / "panda.html")
    _only_local(_open(browser, page.as_uri() + "#t=0.5", timeout=120))
    img = _frame(browser)
    _not_blank(img)
    _hidden_arms_change(browser, 5000)
    # the Collada materials: white shells and dark joint rings
    view = _scene(img).astype(int)
    dark = (view.max(axis=2) < 60).sum()
    assert dark > 300, f"{dark} dark pixels"
    _no_errors(browser)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_live_viewer_streams_to_a_connected_browser(browser, paper_result):
    from hoctl.viz.meshcat import play_live

    port = _free_port()
    out: dict = {}

    def run():
        try:
            out["stats"] = play_live(paper_result, port=port, fps=20, timeout=30, log=None)
        except BaseException as exc:
            out["error"] = exc

    thread = threading.Thread(target=run)
    thread.start()
    try:
        wait_for_port(port)
        browser.get(f"http://127.0.0.1:{port}/static/")
        thread.join(90)
        assert not thread.is_alive(), "the live session did not end"
    finally:
        thread.join(90)
    assert "error" not in out, out.get("error")
    stats = out["stats"]
    # 2 s at 20 fps; how many a loaded machine drops is measured by benchmarks, not asserted
    assert stats["frames"] == 41 and 1 <= stats["frames_sent"] <= 41
    received = browser.execute_script("return viewer.num_messages_received")
    # scene, then 5 moving geometries of the arm and of its ghost per frame
    assert received > 10 * stats["frames_sent"]
    orange, blue = _orange_and_blue(_frame(browser))
    assert orange > 800 and blue > 150, (orange, blue)
    with socket.socket() as s:  # the server is gone
        assert s.connect_ex(("127.0.0.1", port)) != 0


# ------------------------------------------------------------------ what differs, views, load time
@pytest.fixture(scope="module")
def two_controllers():
    from hoctl.paper import paper_scenario

    sc = paper_scenario(T=2.0)
    robot = sc.load_robot()
    return [sc.run(c, robot) for c in ("smc", "hosmc-nna")]


def test_strip_labels_tool_paths_and_cameras(browser, two_controllers, tmp_path):
    from hoctl.viz.colors import CONTROLLER_COLORS
    from hoctl.viz.meshcat import export_html

    page = export_html(two_controllers, tmp_path / "two.html", magnify=50)
    _only_local(_open(browser, page.as_uri() + "#paused=1"))
    # the strip: two series, its cursor follows the time (slider input included)
    strip = browser.execute_script("return hoctlPlayer.strip && hoctlPlayer.strip.series")
    assert strip == 2
    _at(browser, 0.2)
    x0 = browser.execute_script("return hoctlPlayer.strip.cursorX()")
    browser.execute_script(
        "const s = document.getElementById('hoctl-slider'); s.value = '1.6';"
        "s.dispatchEvent(new Event('input'));"
    )
    _frame(browser)
    x1 = browser.execute_script("return hoctlPlayer.strip.cursorX()")
    assert browser.execute_script("return hoctlPlayer.time()") == pytest.approx(1.6, abs=1e-3)
    assert x1 > x0 + 100, (x0, x1)
    t_at = browser.execute_script("return hoctlPlayer.strip.timeAt(arguments[0])", x1)
    assert t_at == pytest.approx(1.6, abs=0.01)
    # the strip is drawn in the controllers' colours
    img = _frame(browser)
    band = img[img.shape[0] - 140 : img.shape[0] - 40].astype(int)
    for name in ("smc", "hosmc-nna"):
        c = CONTROLLER_COLORS[name]
        rgb = np.array([int(c[i : i + 2], 16) for i in (1, 3, 5)])
        assert (np.abs(band - rgb).max(axis=2) < 40).sum() > 50, name
    # a label over each arm, on screen
    tags = browser.execute_script("return hoctlPlayer.tags()")
    assert [t["key"] for t in tags] == ["arm0", "arm1"] and all(t["shown"] for t in tags)
    texts = browser.execute_script(
        "return [...document.querySelectorAll('.hoctl-tag')].map(e => e.textContent)"
    )
    assert texts == ["smc", "hosmc-nna"]
    # the tool paths are lines of the scene; the magnification is stated
    lines = browser.execute_script(
        "const out = []; viewer.scene.traverse(o => {"
        "  if (o.isLine && o.name.startsWith('arm')) out.push(o.name); });"
        "return out.sort();"
    )
    assert lines == ["arm0_tool", "arm0_tool_desired", "arm1_tool", "arm1_tool_desired"]
    assert "×50" in browser.find_element("id", "hoctl-magnify").text
    # a camera preset changes the view
    before = _scene(_frame(browser))
    browser.execute_script("hoctlPlayer.setCamera('top')")
    after = _scene(_frame(browser))
    assert browser.execute_script("return hoctlPlayer.camera()") == "top"
    changed = (np.abs(before.astype(int) - after.astype(int)).sum(axis=2) > 40).sum()
    assert changed > 5000, changed
    browser.find_element("css selector", ".hoctl-cam[data-camera='fit']").click()
    assert browser.execute_script("return hoctlPlayer.camera()") == "fit"
    # a click on the strip seeks
    browser.execute_script(
        "const c = document.getElementById('hoctl-strip-over'); const r = c.getBoundingClientRect();"
        "const x = r.left + hoctlPlayer.strip.left + 0.25 * (r.width - hoctlPlayer.strip.left"
        " - hoctlPlayer.strip.right);"
        "c.dispatchEvent(new MouseEvent('click', {clientX: x, clientY: r.top + 30}));"
    )
    assert browser.execute_script("return hoctlPlayer.time()") == pytest.approx(0.5, abs=0.02)
    _no_errors(browser)


def test_autoplay_starts_once_the_scene_is_drawn(browser, two_controllers, tmp_path):
    from hoctl.viz.meshcat import export_html

    page = export_html(two_controllers, tmp_path / "auto.html", speed=0.1)
    _open(browser, page.as_uri())
    deadline = time.monotonic() + 30
    while not browser.execute_script("return hoctlPlayer.drawn === true"):
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.3)
    assert browser.execute_script("return hoctlPlayer.playing()")
    # from the start: at speed 0.1 the player is at most 0.1 × the page's age, however slow the
    # machine (performance.now() counts from the page's navigation) [s]
    t, age = browser.execute_script("return [hoctlPlayer.time(), performance.now() / 1000]")
    assert 0.0 < t <= 0.1 * age + 0.02, (t, age)


def test_ur5_page_becomes_interactive(browser, tmp_path):
    """Four UR5 arms (and their ghosts) load, draw and answer scripts; how fast is measured by
    benchmarks/bench_playback.py (docs/performance.md), not asserted here."""
    import hoctl
    from hoctl.scenario import Scenario
    from hoctl.viz.meshcat import export_html

    robot = hoctl.load_robot("ur5")
    run = Scenario.for_robot(robot, T=2.0).run("pd", robot)
    page = export_html([run] * 4, tmp_path / "ur5x4.html", labels=list("abcd"))
    browser.get("about:blank")
    t0 = time.monotonic()
    browser.get(page.as_uri())
    while not browser.execute_script("return !!(window.hoctlPlayer && hoctlPlayer.drawn)"):
        assert time.monotonic() - t0 < 90, "the page never drew"
        time.sleep(0.05)
    assert browser.execute_script("hoctlPlayer.seek(1.0); return hoctlPlayer.time()") == (
        pytest.approx(1.0, abs=1e-6)
    )
    assert browser.execute_script("return hoctlPlayer.strip.series") == 4
    _no_errors(browser)


_LINK_BOXES = """
const res = {};
viewer.scene.updateMatrixWorld(true);
const V = viewer.camera.position.constructor;
for (let g = 0; g < 64; g++) {
  const o = viewer.scene.getObjectByName('arm0_g' + g);
  if (!o) continue;
  let lo = [1e9, 1e9, 1e9], hi = [-1e9, -1e9, -1e9];
  o.traverse((m) => {
    if (!(m.isMesh && m.geometry && m.geometry.attributes.position)) return;
    const a = m.geometry.attributes.position, v = new V();
    for (let i = 0; i < a.count; i++) {
      v.fromBufferAttribute(a, i).applyMatrix4(m.matrixWorld);
      lo = [Math.min(lo[0], v.x), Math.min(lo[1], v.y), Math.min(lo[2], v.z)];
      hi = [Math.max(hi[0], v.x), Math.max(hi[1], v.y), Math.max(hi[2], v.z)];
    }
  });
  res[g] = [lo, hi];
}
return res;"""


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_light_meshes_match_the_mesh_files(browser, name, tmp_path):
    """Every link's light form (Pinocchio's triangles, decimated) fills the box the mesh file
    fills in the viewer, to 1 cm, at the same pose."""
    import hoctl
    from hoctl.scenario import Scenario
    from hoctl.viz.meshcat import export_html

    robot = hoctl.load_robot(name)
    run = Scenario.for_robot(robot, T=1.0).run("pd", robot)
    boxes = []
    for colors in (None, ["orange"]):  # the file with its materials; the light form
        page = export_html(
            run, tmp_path / f"{name}.html", colors=colors, ghost_reference=False,
            tool_paths=False, strip=False,
        )  # fmt: skip
        _open(browser, page.as_uri() + "#t=0.5")
        boxes.append(browser.execute_script(_LINK_BOXES))
    assert boxes[0].keys() == boxes[1].keys() and len(boxes[0]) >= 7
    for g in boxes[0]:
        np.testing.assert_allclose(boxes[1][g], boxes[0][g], atol=0.01, err_msg=f"link {g}")


def test_gltf_arm_renders(browser, tmp_path):
    """An arm whose visuals are glTF (.glb and .gltf, as Drake's models ship them) shows in the
    page: its orange box and blue cylinder, and the collision box of the link whose glTF is
    broken; hiding the arm changes the view. The page is made by `hoctl simulate` and
    `hoctl play`, as a user makes it."""
    import subprocess
    import sys

    from conftest import gltf_arm

    urdf = gltf_arm(tmp_path)
    for args in (
        ["simulate", "--robot", str(urdf), "--controller", "hosmc", "--T", "1",
         "--out", str(tmp_path)],
        ["play", str(tmp_path / "hosmc.npz"), "--html", str(tmp_path / "gltf.html")],
    ):  # fmt: skip
        done = subprocess.run(
            [sys.executable, "-m", "hoctl.cli", *args], capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
    page = tmp_path / "gltf.html"
    _only_local(_open(browser, page.as_uri() + "#t=0.5"))
    img = _frame(browser)
    _not_blank(img)
    orange, blue = _orange_and_blue(img)
    assert orange > 400 and blue > 400, (orange, blue)
    legend = browser.execute_script("return document.getElementById('hoctl-legend').innerText")
    assert "l3 drawn with their collision geometry" in legend
    _hidden_arms_change(browser, 2000)
    _no_errors(browser)


def test_video_frames_film_no_control_and_keep_the_arm_clear_of_the_strip(
    browser, two_controllers, tmp_path
):
    """The layout a GIF/MP4 is filmed in: the time bar, meshcat's panel and the status line
    hidden; the error strip on the bottom edge with the 3-D view above it, not under it."""
    from hoctl.viz.meshcat import export_html
    from hoctl.viz.meshcat.video import _FILM_LAYOUT

    page = export_html(two_controllers, tmp_path / "film.html", autoplay=False)
    _open(browser, page.as_uri())
    assert browser.execute_script("return !document.getElementById('hoctl-strip-box').hidden")
    browser.execute_script(_FILM_LAYOUT)
    shown = browser.execute_script(
        "return ['hoctl-bar', 'hoctl-status'].map(id => getComputedStyle("
        "document.getElementById(id)).display)"
        ".concat([...document.querySelectorAll('.dg.main')].map(e => getComputedStyle(e).display))"
    )
    assert set(shown) == {"none"}, shown
    strip, pane, height = browser.execute_script(
        "const s = document.getElementById('hoctl-strip-box').getBoundingClientRect();"
        "const p = document.getElementById('meshcat-pane').getBoundingClientRect();"
        "return [[s.top, s.bottom], [p.top, p.bottom], window.innerHeight]"
    )
    assert strip[1] == pytest.approx(height, abs=1)  # the strip on the bottom edge
    assert pane[1] <= strip[0] + 1  # the 3-D view ends where the strip begins
    _no_errors(browser)
