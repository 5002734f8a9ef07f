"""The playback page's pieces: render_html and export_html, the package files page.html and
player.js, the template's fields, the subpackage's exports, and compare's playback.html.

The page's contents (scene, animation, sizes) are checked in tests/test_playback.py, its
rendering in tests/test_browser.py.
"""

from __future__ import annotations

import importlib
import inspect
import re
from importlib import resources

import pytest

from hoctl.viz import meshcat
from hoctl.viz.meshcat import export_html, read_scene, render_html
from hoctl.viz.meshcat import html as page_module

MODULES = ("geometry", "scene", "commands", "html", "live")
FIELDS = {"CSP", "VERSION", "TITLE", "MESHCAT_VERSION", "INFO", "SCENE", "MESHCAT", "PLAYER"}


@pytest.fixture(scope="module")
def runs():
    from hoctl.paper import paper_scenario

    scenario = paper_scenario(T=0.5)
    return [scenario.run(c) for c in ("hosmc", "pd")]


def _template() -> str:
    return (resources.files("hoctl.viz.meshcat") / "page.html").read_text(encoding="utf-8")


def _player() -> str:
    return (resources.files("hoctl.viz.meshcat") / "player.js").read_text(encoding="utf-8")


# ------------------------------------------------------------------------------ render_html
@pytest.mark.parametrize(
    "options",
    [{}, {"compress": False, "layout": "overlay", "title": "<b>two</b> & more", "fps": 12}],
)
def test_render_html_is_the_page_export_html_writes(runs, tmp_path, options):
    page = render_html(runs, **options)
    written = export_html(runs, tmp_path / "page.html", **options)
    assert isinstance(page, str) and page.startswith("<!DOCTYPE html>")
    assert written.read_bytes() == page.encode("utf-8")
    assert render_html(runs, **options) == page  # equal inputs, the same page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html"]


def test_render_html_writes_nothing(runs, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    render_html(runs[0])
    assert list(tmp_path.iterdir()) == []


def test_export_html_takes_only_render_html_options(runs, tmp_path):
    with pytest.raises(TypeError, match="fsp"):
        export_html(runs, tmp_path / "p.html", fsp=10)
    assert list(tmp_path.iterdir()) == []


def test_render_html_and_the_scene_share_their_defaults():
    from hoctl.viz.meshcat.scene import prepare_scene

    page = inspect.signature(render_html).parameters
    scene = inspect.signature(prepare_scene).parameters
    shared = [name for name in scene if name != "results"]
    assert len(shared) == 9 and set(shared) <= set(page)
    assert [page[n].default for n in shared] == [scene[n].default for n in shared]


# ------------------------------------------------------------------------------ package files
def test_package_files_are_found_and_read_once():
    assert (resources.files("hoctl.viz.meshcat") / "page.html").is_file()
    assert (resources.files("hoctl.viz.meshcat") / "player.js").is_file()
    assert page_module._resource("page.html") == _template()
    assert page_module._resource("player.js") == _player()
    assert page_module._resource("player.js") is page_module._resource("player.js")  # cached


def test_package_files_are_package_data():
    from pathlib import Path

    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib

    config = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    setuptools = config["tool"]["setuptools"]
    assert "hoctl.viz.meshcat" in setuptools["packages"]
    assert {"page.html", "player.js"} <= set(setuptools["package-data"]["hoctl.viz.meshcat"])


def test_page_template_has_every_field_once():
    template = _template()
    assert template.startswith("<!DOCTYPE html>") and template.rstrip().endswith("</html>")
    fields = page_module._FIELD.findall(template)
    assert sorted(fields) == sorted(FIELDS)  # each once, nothing else
    assert 'http-equiv="Content-Security-Policy" content="@CSP@"' in template
    assert "<title>@TITLE@</title>" in template
    assert re.search(r"<script>\s*@PLAYER@\s*</script>", template)
    assert re.search(r"<script>\s*@MESHCAT@\s*</script>", template)
    # the markup loads nothing: no script or style sheet by URL
    assert not re.search(r"\b(src|href)\s*=", template, re.I)


def test_player_is_inlined_and_cannot_close_its_script(runs):
    player = _player()
    assert len(player) > 1000 and player.lstrip().startswith("(function () {")
    assert "</script" not in player.lower() and not page_module._FIELD.search(player)
    # the player reads the elements the template has
    for element in re.findall(r'getElementById\("([\w-]+)"\)', player):
        assert f'id="{element}"' in _template(), element
    page = render_html(runs[0])
    assert player.strip() in page
    assert page_module.CSP in page
    assert not page_module._FIELD.search(page)  # every field filled


def test_field_markers_in_labels_and_titles_stay_text(runs, tmp_path):
    labels = ["@SCENE@", "@PLAYER@ <i>"]
    title = "@MESHCAT@ & @TITLE@"
    page = export_html(runs, tmp_path / "p.html", labels=labels, title=title)
    info, cmds = read_scene(page)
    assert [a["label"] for a in info["arms"][:2]] == labels
    assert info["title"] == title and info["commands"] == len(cmds)
    text = page.read_text(encoding="utf-8")
    assert "<title>@MESHCAT@ &amp; @TITLE@</title>" in text
    assert text.count(_player().strip()) == 1


def _scene_bytes(text: str) -> bytes:
    import base64
    import gzip

    b64 = re.search(r'id="hoctl-scene">(.*?)</script>', text, re.S).group(1)
    return gzip.decompress(base64.b64decode("".join(b64.split())))


def test_scene_is_one_msgpack_array_of_commands(runs, tmp_path):
    import umsgpack

    page = export_html(runs[0], tmp_path / "p.html")
    info, cmds = read_scene(page)
    raw = _scene_bytes(page.read_text(encoding="utf-8"))
    assert len(raw) == info["scene_bytes"]
    assert umsgpack.unpackb(raw) == cmds and len(cmds) == info["commands"]
    assert [c["type"] for c in cmds][-2:] == ["set_object", "set_animation"]


def test_read_scene_refuses_a_scene_that_is_not_a_list_of_commands(runs, tmp_path):
    import base64
    import gzip

    import umsgpack

    from hoctl.errors import HoctlError

    text = render_html(runs[0])
    b64 = re.search(r'id="hoctl-scene">(.*?)</script>', text, re.S).group(1)
    for scene, message in ((b"\xc1", "not valid msgpack"), (umsgpack.packb({}), "not a list")):
        bad = base64.b64encode(gzip.compress(scene)).decode()
        path = tmp_path / "bad.html"
        path.write_text(text.replace(b64, bad), encoding="utf-8")
        with pytest.raises(HoctlError, match=message):
            read_scene(path)


# ------------------------------------------------------------------------------ the subpackage
@pytest.mark.parametrize("name", ["", *MODULES])
def test_every_module_lists_its_exports(name):
    module = importlib.import_module("hoctl.viz.meshcat" + (f".{name}" if name else ""))
    assert "__all__" in vars(module) and len(set(module.__all__)) == len(module.__all__)
    for export in module.__all__:
        assert getattr(module, export) is not None, export


def test_public_api():
    assert set(meshcat.__all__) == {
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
    }
    assert meshcat.NAMED_COLORS["blue"] == meshcat.PALETTE[1]
    with pytest.raises(TypeError):
        meshcat.NAMED_COLORS["blue"] = "#000000"  # read-only


# ------------------------------------------------------------------------------ compare
def test_compare_writes_the_playback_page(tmp_path):
    from hoctl.compare import compare
    from hoctl.paper import paper_scenario

    comp = compare(paper_scenario(T=0.5), controllers=["smc", "pd"], out=tmp_path)
    page = tmp_path / "playback.html"
    assert comp.files["playback.html"] == str(page)
    info, cmds = read_scene(page)
    assert [a["label"] for a in info["arms"][:2]] == ["smc", "pd"]
    assert info["duration"] == pytest.approx(0.5) and info["commands"] == len(cmds)
    runs = [comp.results[name] for name in ("smc", "pd")]
    assert page.read_bytes() == render_html(runs, labels=["smc", "pd"]).encode("utf-8")
    assert not [p for p in tmp_path.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]


@pytest.mark.parametrize("damage", ["base64", "gzip"])
def test_damaged_scene_data_is_a_clear_error(tmp_path, damage):
    """A page whose scene text is not base64, or not gzip, is refused with a HoctlError."""
    import re

    from hoctl.errors import HoctlError
    from hoctl.viz.meshcat import read_scene

    info = '{"compressed": true, "frames": 1}'
    scene = "@@not base64@@" if damage == "base64" else "aGVsbG8gd29ybGQ="  # 'hello world'
    page = tmp_path / "p.html"
    page.write_text(
        f'<script type="application/json" id="hoctl-info">{info}</script>'
        f'<script type="text/plain" id="hoctl-scene">{scene}</script>'
    )
    with pytest.raises(HoctlError, match=re.escape("damaged hoctl playback file")):
        read_scene(page)
