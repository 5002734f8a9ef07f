"""hoctl play --gif / --mp4: frames rendered in headless Chromium, encoded; without a renderer, one
clear line and no file. (The renderer is the system's Chromium: .ci/run installs it.)"""

from __future__ import annotations

import shutil
import sys

import numpy as np
import pytest

import hoctl
from hoctl.cli import main

pytestmark = pytest.mark.slow  # a real browser records the frames

HAVE_CHROMIUM = shutil.which("chromium") is not None and shutil.which("chromedriver") is not None
needs_chromium = pytest.mark.skipif(
    not HAVE_CHROMIUM,
    reason="needs chromium and chromedriver (apt-get install chromium chromium-driver)",
)


@pytest.fixture(scope="module")
def result_files(tmp_path_factory):
    from hoctl.paper import paper_scenario

    folder = tmp_path_factory.mktemp("results")
    sc = paper_scenario(T=1.0)
    robot = sc.load_robot()
    return [str(sc.run(c, robot).save(folder / f"{c}.npz")) for c in ("smc", "hosmc-nna")]


@needs_chromium
def test_gif_has_several_distinct_frames(result_files, tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "play.gif"
    assert main(["play", *result_files, "--gif", str(out), "--video-fps", "5"]) == 0
    assert "wrote" in capsys.readouterr().out
    gif = Image.open(out)
    assert gif.format == "GIF" and gif.n_frames == 6  # 1 s at 5 fps, both ends
    assert gif.size == (960, 600)
    frames = []
    for k in range(gif.n_frames):
        gif.seek(k)
        frames.append(np.asarray(gif.convert("RGB"), dtype=int))
    distinct = {f.tobytes() for f in frames}
    assert len(distinct) >= 4
    assert np.abs(frames[0] - frames[-1]).sum(axis=2).astype(bool).sum() > 2000  # the arms moved
    assert not list(tmp_path.glob(".*.tmp"))


@needs_chromium
def test_mp4_holds_every_frame(result_files, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "play.mp4"
    assert main(["play", result_files[1], "--mp4", str(out), "--video-fps", "10"]) == 0
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["size"] == (960, 600) and meta["fps"] == pytest.approx(10.0)
    assert sum(1 for _ in reader) == 11


def test_without_a_renderer_one_clear_line(result_files, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("HOCTL_CHROMIUM", str(tmp_path / "no-such-chromium"))
    out = tmp_path / "play.gif"
    assert main(["play", result_files[0], "--gif", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    # Chromium alone missing, or (a machine without chromedriver either) both named at once
    missing = "lacks Chromium (" in err or "lacks Chromium and chromedriver (" in err
    assert missing and "apt-get install chromium chromium-driver" in err, err
    assert not out.exists() and not list(tmp_path.iterdir())


def test_without_selenium_says_what_to_install(result_files, tmp_path, monkeypatch):
    from hoctl.viz.meshcat import video

    monkeypatch.setattr(video, "_renderer", lambda: ("/bin/true", "/bin/true", []))
    monkeypatch.setitem(sys.modules, "selenium", None)
    with pytest.raises(hoctl.HoctlError, match=r"pip install 'hoctl\[video\]'"):
        video.export_gif(result_files[0], tmp_path / "x.gif")
    assert not list(tmp_path.iterdir())


def test_bad_video_options(result_files, tmp_path):
    from hoctl.viz.meshcat import video

    with pytest.raises(hoctl.InvalidParameterError, match="fps must be in"):
        next(video.render_frames(result_files[0], fps=0))
    with pytest.raises(hoctl.InvalidParameterError, match="size must be within"):
        next(video.render_frames(result_files[0], size=(10, 10)))
