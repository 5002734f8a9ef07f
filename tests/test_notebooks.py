"""The notebooks of examples/notebooks/ execute without error (nbclient, a real kernel) and show a
plot, a result's summary and a playback frame; the notebook displays by themselves."""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "examples" / "notebooks").glob("*.ipynb"))


def _run(path, tmp_path):
    nbclient = pytest.importorskip("nbclient")
    nbformat = pytest.importorskip("nbformat")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    return [o for c in nb.cells for o in c.get("outputs", [])]


def test_the_notebooks_are_there():
    assert {p.name for p in NOTEBOOKS} == {"quickstart.ipynb", "own_controller.ipynb"}


@pytest.mark.slow  # a Jupyter kernel runs each notebook end to end
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_and_shows_a_plot(path, tmp_path):
    outputs = _run(path, tmp_path)
    errors = [f"{o['ename']}: {o['evalue']}" for o in outputs if o["output_type"] == "error"]
    assert not errors, errors
    data = [o.get("data", {}) for o in outputs]
    assert any("image/png" in d for d in data), "no plot"
    html = "".join(d.get("text/html", "") for d in data)
    assert "<table>" in html and "[rad]" in html  # a result's summary, with units
    if path.stem == "quickstart":
        assert "<iframe srcdoc=" in html and "hoctl-scene" in html  # the playback, inline
    assert not list(tmp_path.iterdir())  # nothing written where it runs


def test_result_summary_and_inline_playback(arm):
    from hoctl.paper import paper_scenario
    from hoctl.viz.notebook import show

    r = paper_scenario(T=1.0).run("smc", arm)
    text = r._repr_html_()
    assert "smc on three_joint_arm" in text and "max |e| for t ≥ 0.5 s [rad]" in text
    assert text.count("<th>joint") == 3
    frame = show(r, height=300)._repr_html_()
    assert frame.startswith("<iframe srcdoc=") and "height: 300px" in frame
    assert "<script" not in frame  # the page is escaped inside the attribute
