"""Meshcat playback: the self-contained HTML export, its CLI and the live viewer's error paths.

The real browser checks (rendering, animation, no network request, a live session) are in
tests/test_browser.py.
"""

from __future__ import annotations

import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hoctl.cli import main
from hoctl.errors import HoctlError
from hoctl.sim import SimResult
from hoctl.viz import meshcat as playback
from hoctl.viz.meshcat import export_html, parse_color, play_live, read_scene

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))
ARRAYS = ("t", "q", "dq", "q_ref", "dq_ref", "ddq_ref", "tau", "tau_cmd", "tau_d")
CONTROLLERS = ("hosmc-nna", "hosmc", "smc", "pd")


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory):
    """The paper's scenario, 1.5 s, for the four controllers: {name: .npz path}."""
    from hoctl.paper import paper_scenario

    folder = tmp_path_factory.mktemp("paper")
    scenario = paper_scenario(T=1.5)
    return {c: scenario.run(c).save(folder / f"{c}.npz") for c in CONTROLLERS}


@pytest.fixture(scope="module")
def paper_10s(tmp_path_factory):
    """The paper's 10 s run of HOSMC-NNA (the size budget's case)."""
    from hoctl.paper import paper_scenario

    return paper_scenario(T=10).run("hosmc-nna").save(tmp_path_factory.mktemp("p10") / "r.npz")


def _mesh_run(robot, joints=None, T=1.0):
    from hoctl.paper import paper_scenario

    scenario = paper_scenario(
        robot=robot,
        joints=joints,
        T=T,
        uncertainty="exact",
        disturbance="none",
        controller_params={},
    )
    return scenario.run("hosmc")


@pytest.fixture(scope="module")
def panda_run():
    return _mesh_run("panda", PANDA_ARM)


@pytest.fixture(scope="module")
def ur5_run():
    return _mesh_run("ur5")


def _animation(cmds):
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    (clip,) = anim["animations"]
    return clip["clip"]


def _object(cmds):
    (obj,) = [c for c in cmds if c["type"] == "set_object"]
    return obj["object"]


def _f32(ext) -> np.ndarray:
    return np.frombuffer(ext.data, dtype="<f4")


def _walk(node):
    yield node
    for child in node.get("children", []):
        yield from _walk(child)


def _no_temp_files(folder: Path) -> bool:
    return not [p for p in folder.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"]


# ------------------------------------------------------------------------------ the file
def test_html_is_self_contained_and_cannot_reach_the_network(paper_runs, tmp_path):
    out = export_html(paper_runs["hosmc-nna"], tmp_path / "play.html")
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    # the three.js viewer is inlined, not referenced
    assert "MeshCat" in text and len(text) > 800_000
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.I)
    assert not re.search(r"<link\b", text, re.I)
    markup = re.sub(r"<script\b.*?</script>", "", text, flags=re.S | re.I)
    assert not re.search(r"\b(src|href)\s*=", markup, re.I), "resource attribute in the markup"
    # the only absolute URL anywhere is the XHTML namespace name inside three.js (not fetched)
    urls = set(re.findall(r"(?:https?|ftp)://[^\s\"'`<>)]*", text))
    assert urls <= {"http://www.w3.org/1999/xhtml"}, urls
    # the viewer's websocket client (ws://${location.host}) is never started, nothing fetched
    assert "viewer.connect(" not in text and "fetch(" not in text.split("</script>")[-2]
    # and the page forbids every request: Content-Security-Policy default-src 'none'
    csp = re.search(r'http-equiv="Content-Security-Policy" content="([^"]+)"', text)
    assert csp and "default-src 'none'" in csp.group(1) and "connect-src 'none'" in csp.group(1)
    assert _no_temp_files(tmp_path)


def _meshes(obj):
    """The scene's mesh geometries (not the tool paths' lines)."""
    lines = {n["geometry"] for n in _walk(obj["object"]) if n["type"] == "Line"}
    return [g for g in obj["geometries"] if g["uuid"] not in lines]


def test_scene_holds_the_geometry_once_and_the_motion_as_one_animation(paper_runs, tmp_path):
    info, cmds = read_scene(export_html(paper_runs["hosmc"], tmp_path / "a.html"))
    types = [c["type"] for c in cmds]
    assert types.count("set_object") == 1 and types.count("set_animation") == 1
    assert info["commands"] == len(cmds) and info["compressed"] is True
    obj = _object(cmds)
    # the URDF's 6 primitives, each sent once for the arm and its ghost
    kinds = sorted(g["type"] for g in _meshes(obj))
    assert kinds == ["BoxGeometry"] * 2 + ["CylinderGeometry"] * 4
    # the tool's path and the reference's, as two lines of one point per frame in the arm
    lines = {n["name"]: n for n in _walk(obj["object"]) if n["type"] == "Line"}
    assert set(lines) == {"arm0_tool", "arm0_tool_desired"} and info["tool_paths"] == ["arm0_tool"]
    geos = {g["uuid"]: g for g in obj["geometries"]}
    points = geos[lines["arm0_tool"]["geometry"]]["data"]["attributes"]["position"]["array"]
    assert len(points.data) == 4 * 3 * info["frames"]  # float32 x, y, z per frame
    names = [n["name"] for n in _walk(obj["object"]) if n["type"] == "Group"]
    assert {"hoctl", "arm0", "ref0"} <= set(names)
    # URDF colours for a single result (orange and blue links), a translucent grey ghost
    colors = {m["color"]: m for m in obj["materials"]}
    assert 0xED8221 in colors and 0x2970C7 in colors
    ghost = colors[int(playback.GHOST_COLOR[1:], 16)]
    assert ghost["transparent"] and ghost["opacity"] == pytest.approx(playback.GHOST_OPACITY)
    # only moving links get keyframes: joints 1-3 move 5 geometries, the base does not
    clip = _animation(cmds)
    tracked = {t["name"].split(".")[0] for t in clip["tracks"]}
    assert len(tracked) == 2 * 5 and not any(n.endswith("_g0") for n in tracked)


def test_frames_are_decimated_and_match_the_forward_kinematics(paper_runs, tmp_path):
    import pinocchio as pin

    import hoctl

    result = SimResult.load(paper_runs["smc"])
    for fps in (30, 12):
        info, cmds = read_scene(export_html(result, tmp_path / f"f{fps}.html", fps=fps))
        frames = int(np.floor(1.5 * fps + 1e-9)) + 1
        assert info["frames"] == frames and info["fps"] == fps and info["duration"] == 1.5
        clip = _animation(cmds)
        times = _f32(clip["tracks"][0]["times"])
        assert times.shape == (frames,)  # 1501 samples -> 46 or 19 keyframes
        np.testing.assert_allclose(np.diff(times), 1 / fps, rtol=1e-5)
    # the last link's keyframes are its placements for the recorded q, interpolated at k / fps
    model, geom = hoctl.load_robot("three_joint_arm").visual_model()
    data, gdata = model.createData(), geom.createData()
    g = geom.getGeometryId("link3_1")
    tracks = {t["name"]: t for t in clip["tracks"]}
    pos = _f32(tracks[f"arm0_g{g}.position"]["values"]).reshape(-1, 3)
    quat = _f32(tracks[f"arm0_g{g}.quaternion"]["values"]).reshape(-1, 4)
    for k in (0, 7, frames - 1):
        q = [np.interp(k / 12, result.t, result.q[:, j]) for j in range(3)]
        pin.forwardKinematics(model, data, np.array(q))
        pin.updateGeometryPlacements(model, data, geom, gdata)
        np.testing.assert_allclose(pos[k], gdata.oMg[g].translation, atol=1e-6)
        expected = pin.Quaternion(gdata.oMg[g].rotation).coeffs()
        assert abs(abs(float(quat[k] @ expected)) - 1.0) < 1e-6


def test_size_budget_of_the_paper_arm_10s_run(paper_10s, tmp_path):
    one = export_html(paper_10s, tmp_path / "one.html")
    four = export_html([paper_10s] * 4, tmp_path / "four.html", labels=list("abcd"))
    info, _ = read_scene(four, commands=False)
    assert info["frames"] == 301 and info["duration"] == pytest.approx(10.0)
    assert one.stat().st_size < 2_000_000  # measured: 0.94 MB (the viewer is 0.85 MB of it)
    assert four.stat().st_size < 2_500_000  # measured: 1.18 MB, 4 arms and 4 ghosts
    assert one.stat().st_size < 20_000_000 and four.stat().st_size < 20_000_000


def test_several_results_side_by_side_and_overlaid(paper_runs, tmp_path):
    paths = [paper_runs[c] for c in CONTROLLERS]
    info, cmds = read_scene(export_html(paths, tmp_path / "side.html"))
    assert [a["label"] for a in info["arms"]] == [*CONTROLLERS, "reference q_ref (ghost)"]
    assert info["arms"][-1]["keys"] == ["ref0", "ref1", "ref2", "ref3"]
    swatches = [a["swatch"] for a in info["arms"][:4]]
    from hoctl.viz.colors import CONTROLLER_COLORS

    assert swatches == [CONTROLLER_COLORS[c] for c in CONTROLLERS]  # as in the plots
    assert len(set(swatches)) == 4
    obj = _object(cmds)
    arms = {n["name"]: n for n in obj["object"]["children"]}
    y = [arms[f"arm{i}"]["matrix"][13] for i in range(4)]
    assert np.all(np.diff(y) > 0.3)  # the arm spans about 0.4 m laterally
    assert [arms[f"ref{i}"]["matrix"][13] for i in range(4)] == y  # each ghost on its arm
    assert len(_meshes(obj)) == 6  # shared by the 8 arms
    # overlaid: one place, one ghost for the common reference, coincident surfaces ordered
    info, cmds = read_scene(export_html(paths, tmp_path / "overlay.html", layout="overlay"))
    obj = _object(cmds)
    groups = obj["object"]["children"]
    assert [g["name"] for g in groups] == ["arm0", "arm1", "arm2", "arm3", "ref0"]
    assert all(g["matrix"][12:15] == groups[0]["matrix"][12:15] for g in groups)
    offsets = sorted(
        m.get("polygonOffsetFactor", 0)
        for m in obj["materials"]
        if m["type"] != "LineBasicMaterial"
    )
    assert offsets == [0, 1, 2, 3, 4]


@pytest.mark.slow
def test_mesh_robots_embed_each_mesh_file_once(panda_run, ur5_run, tmp_path):
    from hoctl.viz.meshcat.geometry import SIMPLIFY_TRIANGLES

    for name, run, n_files, moving in (("ur5", ur5_run, 7, 6), ("panda", panda_run, 10, 10)):
        one = export_html(run, tmp_path / f"{name}.html")
        info, cmds = read_scene(one)
        obj = _object(cmds)
        nodes = list(_walk(obj["object"]))
        # a single untinted arm keeps the Collada materials: the file is in the arm's mesh
        embedded = [n for n in nodes if n["type"] == "_meshfile_object"]
        assert len(embedded) == n_files and all(e["format"] == "dae" for e in embedded)
        # the ghost's meshes take those geometries in the page
        names = {n["name"] for n in nodes if "name" in n}
        shared = [n for n in nodes if "userData" in n]
        assert shared and all(n["userData"]["hoctl_geometry"] in names for n in shared)
        assert not _light_uuids(obj)
        # tinted arms take the meshes' light form: Pinocchio's triangles, decimated
        tinted = export_html(run, tmp_path / f"{name}t.html", colors=["orange"])
        obj_t = _object(read_scene(tinted)[1])
        light = [g for g in obj_t["geometries"] if g["uuid"] in _light_uuids(obj_t)]
        assert len(light) == n_files
        kept = [len(g["data"]["index"]["array"].data) // 12 for g in light]  # uint32 × 3
        shipped = [o.geometry.num_tris for o in run_robot(name).visual_model()[1].geometryObjects]
        assert all(k > 0 for k in kept) and max(kept) <= 3 * SIMPLIFY_TRIANGLES
        assert sum(kept) < 0.4 * sum(shipped)  # UR5: 27 700 of 95 700 triangles
        assert info["animated_links"] == 2 * moving  # arm and ghost; the base link is static
        four = export_html([run] * 4, tmp_path / f"{name}4.html", labels=list("abcd"))
        _, cmds4 = read_scene(four)
        obj4 = _object(cmds4)
        files = [g for g in obj4["geometries"] if g["type"] == "_meshfile_geometry"]
        assert not files  # four tinted arms and four ghosts: no Collada file to parse
        assert len([g for g in obj4["geometries"] if g["uuid"] in _light_uuids(obj4)]) == n_files
        assert four.stat().st_size < one.stat().st_size  # and one shared light copy of each
        assert one.stat().st_size < 8_000_000  # measured: UR5 3.7 MB, Panda 6.0 MB


def run_robot(name):
    import hoctl

    return hoctl.load_robot(name)


def _light_uuids(obj) -> set:
    """The uuids of the meshes' light forms (indexed BufferGeometry of a mesh object)."""
    used = {n["geometry"] for n in _walk(obj["object"]) if n["type"] == "Mesh" and "geometry" in n}
    return {
        g["uuid"]
        for g in obj["geometries"]
        if g["uuid"] in used and g["type"] == "BufferGeometry" and "index" in g.get("data", {})
    }


def test_results_of_different_robots_in_one_scene(paper_runs, ur5_run, tmp_path):
    info, cmds = read_scene(export_html([ur5_run, paper_runs["pd"]], tmp_path / "mix.html"))
    assert info["robots"] == ["three_joint_arm", "ur5"]
    assert [a["robot"] for a in info["arms"][:2]] == ["ur5", "three_joint_arm"]
    obj = _object(cmds)
    formats = sorted(g["type"] for g in obj["geometries"])
    assert len(_light_uuids(obj)) == 7 and formats.count("BoxGeometry") == 2


def test_failed_write_leaves_the_previous_file(paper_runs, tmp_path, monkeypatch):
    import hoctl._io as io_module

    out = tmp_path / "play.html"
    out.write_text("previous")

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(io_module.os, "replace", full_disk)
    with pytest.raises(HoctlError, match="No space left"):
        export_html(paper_runs["pd"], out)
    assert out.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["play.html"]


# ------------------------------------------------------------------------------ the CLI
def test_cli_writes_the_page(paper_runs, tmp_path, capsys):
    out = tmp_path / "sub" / "p.html"
    args = ["play", str(paper_runs["hosmc"]), str(paper_runs["pd"]), "--html", str(out)]
    assert main([*args, "--fps", "20", "--labels", "A", "B", "--layout", "overlay"]) == 0
    assert re.match(
        r"wrote .*p\.html \(0\.\d\d MB\): 2 result\(s\), 1\.5 s at 20 fps", capsys.readouterr().out
    )
    info, _ = read_scene(out, commands=False)
    assert [a["label"] for a in info["arms"]][:2] == ["A", "B"] and info["layout"] == "overlay"


def test_cli_help_ends_with_an_example(capsys):
    assert main(["play", "--help"]) == 0
    text = capsys.readouterr().out
    assert "example:" in text and "hoctl play" in text.split("example:")[1]


def _bad_inputs(tmp_path: Path, good: str) -> dict:
    notes = tmp_path / "notes.txt"
    notes.write_text("x")
    not_a_result = tmp_path / "other.npz"
    np.savez(not_a_result, a=np.zeros(3))
    empty = tmp_path / "empty.npz"
    r = SimResult.load(good)
    SimResult(**{k: getattr(r, k)[:0] for k in ARRAYS}, meta=r.meta).save(empty)
    batch = tmp_path / "batch.npz"
    SimResult(
        **{k: getattr(r, k) for k in ARRAYS if k not in ("q", "dq", "tau", "tau_cmd")},
        **{k: np.stack([getattr(r, k)] * 2, axis=1) for k in ("q", "dq", "tau", "tau_cmd")},
        meta=r.meta,
    ).save(batch)
    out = str(tmp_path / "out.html")
    return {
        "missing result": ([str(tmp_path / "missing.npz"), "--html", out], "does not exist"),
        "not a result": (
            [str(not_a_result), "--html", out],
            "not a readable hoctl simulation result",
        ),
        "empty result": ([str(empty), "--html", out], "empty"),
        "batched result": ([str(batch), "--html", out], "batch of 2 runs"),
        "folder is a file": ([good, "--html", str(notes / "out.html")], "not a folder"),
        "output is a folder": ([good, "--html", str(tmp_path)], "is a folder"),
        "labels": ([good, "--html", out, "--labels", "a", "b"], "2 labels for 1 results"),
        "fps": ([good, "--html", out, "--fps", "0"], "argument --fps: must be"),
        "colour": ([good, "--html", out, "--colors", "mauve-ish"], "is not '#rrggbb'"),
        "wrong robot": ([good, "--html", out, "--robot", "ur5"], "has 3 joint positions"),
        "no target": ([good], "--html FILE"),
    }


@pytest.mark.parametrize(
    "case",
    [
        "missing result",
        "not a result",
        "empty result",
        "batched result",
        "folder is a file",
        "output is a folder",
        "labels",
        "fps",
        "colour",
        "wrong robot",
        "no target",
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_file(case, paper_runs, tmp_path, capsys):
    work = tmp_path / "work"
    work.mkdir()
    args, message = _bad_inputs(work, str(paper_runs["pd"]))[case]
    before = sorted(p.name for p in work.rglob("*"))
    assert main(["play", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hoctl play: error: ") and message in err[0], err
    assert sorted(p.name for p in work.rglob("*")) == before  # nothing written, no temp files


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_unwritable_output_folder(paper_runs, capsys):
    # /proc accepts no new files, even from root
    assert main(["play", str(paper_runs["pd"]), "--html", "/proc/hoctl-play/out.html"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot write '/proc/hoctl-play/out.html'" in err[0]
    assert not Path("/proc/hoctl-play").exists()


def test_importing_the_cli_and_module_stays_light():
    code = (
        "import sys, hoctl.cli.play, hoctl.viz.meshcat\n"
        "print(','.join(m for m in ('meshcat', 'pinocchio', 'umsgpack', 'zmq', 'tornado') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_parse_color():
    assert parse_color("#ff8000") == (1.0, 128 / 255, 0.0)
    assert parse_color("0072b2") == parse_color("blue") == parse_color(0x0072B2)
    assert parse_color((0.1, 0.2, 0.3)) == (0.1, 0.2, 0.3)
    assert parse_color("own") is None
    for bad in ("#12345", "nope", (1.5, 0, 0), -1, True):
        with pytest.raises(HoctlError):
            parse_color(bad)


# ------------------------------------------------------------------------------ live viewer
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> list[str]:
    """Local addresses listening on ``port`` (from /proc/net/tcp*, hex as the kernel writes)."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, hexport = local.rsplit(":", 1)
            if state == "0A" and int(hexport, 16) == port:
                out.append(addr)
    return out


def test_live_port_in_use_is_a_clear_error(paper_runs, capsys):
    port = _free_port()
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", port))
        busy.listen()
        with pytest.raises(
            HoctlError, match=rf"port {port} on 127.0.0.1 is already in use.*--port"
        ):
            play_live(paper_runs["pd"], port=port, timeout=1, log=None)
        assert main(["play", str(paper_runs["pd"]), "--live", "--port", str(port)]) == 2
    assert "already in use" in capsys.readouterr().err


@pytest.mark.skipif(not Path("/proc/net/tcp").is_file(), reason="needs Linux /proc/net/tcp")
def test_live_server_listens_on_loopback_only_and_stops_after_a_timeout(paper_runs):
    port = _free_port()
    errors: list[BaseException] = []
    lines: list[str] = []

    def run():
        try:
            play_live(paper_runs["pd"], port=port, timeout=1.5, log=lines.append)
        except BaseException as exc:
            errors.append(exc)

    thread = threading.Thread(target=run)
    thread.start()
    deadline = time.monotonic() + 20
    while not _listening(port) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _listening(port) == ["0100007F"]  # 127.0.0.1, and nothing else
    thread.join(30)
    assert not thread.is_alive()
    assert len(errors) == 1 and "no browser connected" in str(errors[0])
    assert lines and f"http://127.0.0.1:{port}/static/" in lines[0]
    assert _listening(port) == []  # the server is gone
    with socket.socket() as s:
        s.bind(("127.0.0.1", port))


def test_gltf_visuals_are_drawn_and_a_broken_one_falls_back_to_its_collision(tmp_path):
    """glTF meshes (Drake's format) become the triangles Pinocchio read; a glTF whose buffer is
    missing is drawn with its link's collision box, with a warning saying so."""
    from conftest import gltf_arm

    import hoctl
    from hoctl.viz.meshcat.geometry import load_visual

    robot = hoctl.load_robot(gltf_arm(tmp_path))
    with pytest.warns(hoctl.errors.HoctlWarning, match="broken.gltf.*collision geometry"):
        visual = load_visual(robot, {}, "test", None)
    kinds = [[p.geometry["type"] for p in parts] for parts in visual.parts]
    assert kinds == [["BufferGeometry"], ["BufferGeometry"], ["BoxGeometry"]]
    box = visual.parts[0][0]
    assert box.mesh is not None and int(box.mesh.num_tris) == 12  # a box: 12 triangles
    extent = np.ptp(np.asarray(box.mesh.vertices()), axis=0)
    np.testing.assert_allclose(extent, [0.06, 0.06, 0.3], atol=1e-6)
    assert int(visual.parts[1][0].mesh.num_tris) > 100  # the 48-sided cylinder


def test_gltf_files_are_checked(tmp_path):
    from hoctl.robot.meshes import mesh_problem

    (tmp_path / "ok.gltf").write_text('{"asset": {"version": "2.0"}}')
    assert mesh_problem(tmp_path / "ok.gltf") is None
    (tmp_path / "a.gltf").write_text('{"asset": {}, "buffers": [{"uri": "../../etc/passwd"}]}')
    assert "outside its folder" in mesh_problem(tmp_path / "a.gltf")
    (tmp_path / "b.gltf").write_text('{"buffers": []}')
    assert "not glTF" in mesh_problem(tmp_path / "b.gltf")
    (tmp_path / "c.glb").write_bytes(b"glTF\x02\x00\x00\x00\xff\x00\x00\x00")
    assert "binary glTF" in mesh_problem(tmp_path / "c.glb")
    (tmp_path / "d.gltf").write_text("{not json")
    assert "not a readable glTF" in mesh_problem(tmp_path / "d.gltf")


def test_the_page_says_which_links_are_drawn_instead(tmp_path):
    """A link drawn with its collision geometry, and links whose meshes are missing (drawn as
    their inertia boxes), are named in the page's legend."""
    import warnings

    from conftest import gltf_arm

    import hoctl
    from hoctl.scenario import Scenario
    from hoctl.viz.meshcat import export_html
    from hoctl.viz.meshcat.html import read_scene

    robot = hoctl.load_robot(gltf_arm(tmp_path))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        page = export_html(Scenario.for_robot(robot, T=0.2).run("pd", robot), tmp_path / "a.html")
    assert read_scene(page, commands=False)[0]["notes"] == [
        f"{robot.name}: l3 drawn with their collision geometry (visual unreadable)"
    ]
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "arm.urdf").write_text((tmp_path / "gltf_arm.urdf").read_text())  # no meshes
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = hoctl.load_robot(bare / "arm.urdf")
        page = export_html(Scenario.for_robot(robot, T=0.2).run("pd", robot), bare / "b.html")
    notes = read_scene(page, commands=False)[0]["notes"]
    assert notes == [f"{robot.name}: l1, l2, l3 drawn as boxes of their inertia (meshes not found)"]
