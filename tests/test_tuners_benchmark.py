"""hoctl.tuning.tuners and hoctl bench-tuners: every method at an equal budget of closed-loop
evaluations with the design first, tables that render on GitHub, a verdict that follows the
numbers, and bad input refused before any simulation."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hoctl
from hoctl.tuning.tuners import TunerComparison, TunerRun, _iterations, compare_tuners

pytest.importorskip("cma")


@pytest.fixture(scope="module")
def small():
    return compare_tuners(arms=["three_joint_arm"], methods=["ipso", "cma", "de"], seeds=2,
                          budget=45, horizon=0.6, function_runs=2, functions=["f1"])  # fmt: skip


def test_equal_budgets_and_the_design_first(small):
    assert len(small.runs) == 3 * 2
    for r in small.runs:
        assert 30 <= r.evaluations <= 45, r  # within one population of the budget
        assert r.best <= r.design and r.design == pytest.approx(3.6, rel=1e-12)
        assert 0 < r.sim_s <= r.wall_s
    a = [r for r in small.runs if r.method == "cma"]
    assert a[0].best != a[1].best or a[0].seed != a[1].seed


@pytest.mark.parametrize(("method", "popsize"), [("ipso", 20), ("pso", 20), ("cma", None),
                                                 ("de", 20)])  # fmt: skip
def test_the_planned_iterations_fill_the_budget(method, popsize):
    n = _iterations(method, 600, popsize, 21)
    per = {"ipso": 21, "pso": 20, "cma": 4 + int(3 * np.log(21)), "de": 20}[method]
    first = {"cma": 1}.get(method, 20)
    assert first + n * per <= 600 < first + (n + 1) * per


def test_tables_verdict_and_files(small, tmp_path):
    from tests.test_compare_reproduce import gfm_table_problems

    md = small.markdown()
    assert gfm_table_problems(md) == []
    assert "| three_joint_arm | cma |" in md and "| sphere | de |" in md
    assert "**What the numbers say.**" in md
    files = small.write(tmp_path)
    data = json.loads(files["json"].read_text())
    assert data["budget"] == 45 and len(data["runs"]) == 6 and data["verdict"] == small.verdict()
    assert files["markdown"].read_text().startswith("# IPSO against CMA-ES and DE")


def _fake(bests: dict[str, list[float]], design=3.6) -> TunerComparison:
    res = TunerComparison(budget=100, horizon=2.0, seeds=2, arms=["a"], methods=list(bests))
    for m, values in bests.items():
        for k, v in enumerate(values):
            res.runs.append(TunerRun("a", m, k, v, design, 100, None, 1.0, 0.9))
    return res


def test_the_verdict_follows_the_numbers():
    clear = _fake({"ipso": [3.0, 3.01], "cma": [3.3, 3.31]}).verdict()
    assert "ipso tuned best (3.0050), clearly ahead of cma" in clear
    assert "IPSO ranked 1 of 2" in clear
    close = _fake({"ipso": [3.0, 3.4], "cma": [3.1, 3.2]}).verdict()
    assert "cma tuned best" in close and "within the seeds’ spread of ipso" in close
    assert "IPSO ranked 2 of 2" in close
    vs = _fake({"ipso": [3.0, 3.01], "pso": [3.3, 3.31]}).verdict()
    assert "hoctl's IPSO tuned better on 1 of 1 arms (a)." in vs
    none = _fake({"ipso": [3.6, 3.6], "cma": [3.6, 3.6]}).verdict()
    assert "no method beat the design within 100 evaluations" in none
    one = _fake({"ipso": [3.0], "cma": [3.3]})
    one.seeds = 1  # no spread: a gap is never called clear
    assert "ahead of cma (3.3000) in one seed, too few to judge by" in one.verdict()
    assert "clearly" not in one.verdict() and "over 1 seed)" in one.tuning_table()


def test_bad_input_is_refused_before_any_simulation():
    with pytest.raises(hoctl.InvalidParameterError, match="unknown method"):
        compare_tuners(methods=["nelder-mead"])
    with pytest.raises(hoctl.HoctlError):
        compare_tuners(arms=["three_joint_arm", "no_such_robot_xyz"], methods=["ipso"],
                       seeds=1, budget=20)  # fmt: skip
    with pytest.raises(hoctl.InvalidParameterError):
        compare_tuners(seeds=0)


def test_the_command(tmp_path, capsys):
    from hoctl.cli import main

    assert main(["bench-tuners", "--robots", "three_joint_arm", "--methods", "pso", "de",
                 "--seeds", "1", "--budget", "30", "--horizon", "0.6", "--function-runs", "0",
                 "--out", str(tmp_path), "--json"]) == 0  # fmt: skip
    data = json.loads(capsys.readouterr().out)
    assert {r["method"] for r in data["runs"]} == {"pso", "de"} and data["functions"] == []
    assert (tmp_path / "tuners.md").is_file()
    assert main(["bench-tuners", "--methods", "nope"]) == 2


def test_an_optimiser_of_ones_own_is_compared_beside_the_built_in_ones(tmp_path, capsys):
    """--import examples/own_optimizer.py: its method runs at the same budget, with the design
    first, and appears in the table and the JSON."""
    from pathlib import Path

    from hoctl.cli import main

    example = str(Path(__file__).resolve().parents[1] / "examples" / "own_optimizer.py")
    assert main(["bench-tuners", "--import", example, "--robots", "three_joint_arm",
                 "--methods", "pso", "local-random", "--seeds", "1", "--budget", "30",
                 "--horizon", "0.6", "--function-runs", "1", "--out", str(tmp_path),
                 "--json"]) == 0  # fmt: skip
    data = json.loads(capsys.readouterr().out)
    own = [r for r in data["runs"] if r["method"] == "local-random"]
    assert len(own) == 1 and 20 <= own[0]["evaluations"] <= 30
    assert own[0]["best"] <= own[0]["design"]
    assert {r["method"] for r in data["functions"]} == {"pso", "local-random"}
    assert "| three_joint_arm | local-random |" in (tmp_path / "tuners.md").read_text()
