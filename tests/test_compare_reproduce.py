"""``hoctl compare``, ``hoctl reproduce`` and the figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hoctl.cli import main
from hoctl.compare import compare
from hoctl.paper import paper_scenario
from hoctl.viz import plots


@pytest.fixture(scope="module")
def runs():
    s = paper_scenario(T=3.0)
    robot = s.load_robot()
    return [s.run(n, robot=robot) for n in ("smc", "hosmc-nna")]


@pytest.mark.parametrize("number", [4, 5, 6, 7])
def test_paper_figures(runs, number):
    fig, axes = plots.plot_paper_figure(runs, number)
    assert len(axes) == 3
    lines = axes[0].get_lines()
    assert len(lines) >= 2  # one per controller (+ reference)
    assert np.allclose(lines[0].get_xdata(), runs[0].t)
    assert fig._suptitle.get_text().startswith(f"Figure {number}.")
    if number == 5:  # errors falling from 1e-1 to 1e-10: a log scale, no zoom needed
        assert axes[0].get_yscale() == "log" and len(fig.axes) == 3
    else:  # a zoom panel beside each panel, not over the data: positions' and velocities'
        # on the transient (t ≤ 1 s), the torques' on the late window (t ≥ 2 s)
        start = 2.0 if number == 7 else 0.0
        assert len(fig.axes) == 6 and fig.axes[1].get_xlim()[0] == pytest.approx(start)
        assert not axes[0].child_axes


def test_save_paper_figures_png_svg(runs, tmp_path):
    paths = plots.save_paper_figures(runs, tmp_path, formats=("png", "svg"))
    assert sorted(p.name for p in paths) == sorted(
        f"figure{n}.{f}" for n in (4, 5, 6, 7) for f in ("png", "svg")
    )
    png = (tmp_path / "figure5.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert b"<svg" in (tmp_path / "figure7.svg").read_bytes()[:1000]


def test_convergence_plot():
    _, ax = plots.plot_convergence({"pso": [[1, 0.5, 0.1], [1, 0.4, 0.2]], "ipso": [1, 0.1, 0.01]})
    assert ax.get_yscale() == "log" and len(ax.get_lines()) == 2


def test_compare_writes_every_artefact(tmp_path):
    comp = compare(
        paper_scenario(T=2.0), controllers=["smc", "hosmc-nna"], out=tmp_path, playback=False
    )
    for name in (
        "joint_positions.png",
        "joint_errors.png",
        "joint_velocities.png",
        "joint_torques.png",
        "tool_error.png",
        "tool_path.png",
        "metrics.md",
        "metrics.csv",
        "metrics.json",
        "results/smc.npz",
        "results/hosmc-nna.npz",
    ):
        assert (tmp_path / name).is_file(), name
    table = (tmp_path / "metrics.md").read_text()
    assert "| controller | rmse [rad] | max_error_late [rad] |" in table
    assert "tv_rate_late [N·m/s]" in table and table.count("\n| smc |") == 1  # a row each
    assert "| hosmc-nna |" in table
    csv_text = (tmp_path / "metrics.csv").read_text()
    assert csv_text.splitlines()[0] == "controller,metric,unit,joint1,joint2,joint3"
    assert "smc,rmse,rad," in csv_text
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert set(data["metrics"]) == {"smc", "hosmc-nna"}
    assert comp.metrics["smc"]["tv_rate_late"].shape == (3,)
    assert data["metrics"]["smc"]["frame"] == "tool"  # the tool's errors too [m, rad]
    assert 0 < data["metrics"]["hosmc-nna"]["ee_max_error_late"] < data["metrics"]["smc"]["ee_rmse"]
    assert not [p for p in tmp_path.rglob(".*")]


def test_compare_cli_bad_input_leaves_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nname = 3\n")
    out = tmp_path / "out"
    assert main(["compare", "--scenario", str(bad), "--out", str(out)]) == 2
    assert "robot.name" in capsys.readouterr().err
    assert not out.exists()
    assert main(["compare", "--scenario", str(tmp_path / "none.toml"), "--out", str(out)]) == 2
    assert not out.exists()
    assert main(["compare", "--out", "/proc/hoctl-compare"]) == 2


@pytest.mark.slow
def test_reproduce_quick(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    printed = text = capsys.readouterr().out
    assert "claims reproduced" in text
    for name in (
        "report.md",
        "report.html",
        "report.json",
        "table2_convergence.png",
        "comparison/figure4.png",
        "comparison/figure7.png",
        "comparison/metrics.md",
        "robustness/study.json",
        "robustness/report.md",
        "robustness/report.html",
        "robustness/study.png",
        "tuners/tuners.md",
        "tuners/tuners.json",
    ):
        assert (out / name).is_file(), name
    report = json.loads((out / "report.json").read_text())
    claims = {c["text"]: c for c in report["claims"]}
    assert any("closed-form" in t for t in claims)
    assert all(isinstance(c["reproduced"], bool) for c in claims.values())
    dyn = next(c for t, c in claims.items() if "closed-form" in t)
    assert dyn["reproduced"]
    for text, c in claims.items():  # every comparative row of §7 rests on the quick study
        if c["section"].startswith("§7"):
            assert "of 9 cases (3 tuning seeds × 3 initial errors" in c["measured"], text
            assert c["reproduced"] == ("holds in 9 of 9" in c["measured"]), text
    assert "Quick mode: a reduced study." in (out / "report.md").read_text()
    # each §7 verdict recomputed on MuJoCo's model of the same URDF: the paper's arm is
    # frictionless and its limits are not reached, so the two simulators agree on every one
    for text, c in claims.items():
        if c["section"].startswith("§7"):
            assert c["mujoco"] is c["reproduced"], text
            assert c["mujoco_measured"].endswith("of 9 cases"), text
        else:
            assert c["mujoco"] is None, text
    md = (out / "report.md").read_text()
    assert "## Beyond the paper: IPSO against CMA-ES and differential evolution" in md
    tuners = json.loads((out / "tuners/tuners.json").read_text())
    assert tuners["seeds"] == 2 and tuners["budget"] == 150 and tuners["function_runs"] == 3
    assert {r["arm"] for r in tuners["runs"]} == {"three_joint_arm"}
    assert {r["method"] for r in tuners["runs"]} == {"ipso", "ipso-paper", "pso", "cma", "de"}
    assert all(r["evaluations"] <= 150 and r["best"] <= r["design"] for r in tuners["runs"])
    assert "**What the numbers say.**" in md
    for name in ("report.md", "comparison/metrics.md", "robustness/report.md", "tuners/tuners.md"):
        assert gfm_table_problems((out / name).read_text()) == [], name  # valid GitHub tables
    assert "| | paper | claim | measured by hoctl | on MuJoCo |" in md
    assert "9 of 9 verdicts are the same on both simulators" in md
    assert "on MuJoCo: holds (9 of 9 cases)" in printed
    rob = next(c for t, c in claims.items() if "under model error" in t)
    assert rob["section"] == "§8" and "12 sampled plants" in rob["measured"]
    assert "robustness" in " ".join(report["timings"])
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 5
    assert "reproduced" in (out / "report.md").read_text()
    assert not [p for p in Path(out).rglob(".*tmp")]


def gfm_table_problems(markdown: str) -> list[str]:
    """What would break GitHub's rendering of the Markdown's pipe tables: a row whose cell count
    (split on unescaped ``|``; a pipe inside a code span splits a cell too) differs from its
    header's, or a header without its delimiter row."""
    import re

    problems, block = [], []

    def cells(row: str) -> int:
        row = row.strip()
        row = row[1:] if row.startswith("|") else row
        row = row[:-1] if row.endswith("|") and not row.endswith("\\|") else row
        return len(re.split(r"(?<!\\)\|", row))

    def check(rows):
        if len(rows) < 2 or not re.fullmatch(r"\|?(\s*:?-+:?\s*\|)+\s*:?-*:?\s*\|?", rows[1]):
            problems.append(f"no delimiter row under {rows[0][:60]!r}")
            return
        want = cells(rows[0])
        for r in rows[1:]:
            if cells(r) != want:
                problems.append(f"{cells(r)} cells where the header has {want}: {r[:80]!r}")

    for line in [*markdown.splitlines(), ""]:
        if line.lstrip().startswith("|"):
            block.append(line)
        elif block:
            check(block)
            block = []
    return problems


def test_the_table_checker_finds_an_unescaped_pipe():
    good = "| a | b |\n|---|---:|\n| max \\|e\\| | 1 |\n"
    bad = "| a | b |\n|---|---:|\n| max |e| | 1 |\n"
    assert gfm_table_problems(good) == [] and len(gfm_table_problems(bad)) == 1


def test_every_markdown_table_hoctl_writes_renders_on_github(tmp_path):
    from hoctl.robustness import study

    comp = compare(paper_scenario(T=1.0), controllers=["smc", "pd"], out=tmp_path / "c",
                   playback=False)  # fmt: skip
    assert gfm_table_problems((tmp_path / "c" / "metrics.md").read_text()) == []
    res = study(paper_scenario(T=0.5), n=2, controllers=["smc"], seed=0)
    assert gfm_table_problems(res.report()) == []
    assert comp.files
