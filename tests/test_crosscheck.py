"""hoctl crosscheck: controllers designed on the URDF on hoctl's plant and on MuJoCo, the report
and its verdicts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from hoctl.cli import main
from hoctl.crosscheck import _same_order, crosscheck, tracking_bound
from hoctl.errors import InvalidParameterError
from hoctl.scenario import PlantChoice, Scenario

MJCF = Path(__file__).parent / "data" / "mujoco"


def test_rankings_compare_clear_pairs_only():
    same, flips = _same_order({"a": 1.0, "b": 10.0, "c": 1.5}, {"a": 1.4, "b": 9.0, "c": 1.0})
    assert same and not flips  # a/c within a factor 2: a tie
    same, flips = _same_order({"a": 1.0, "b": 10.0}, {"a": 10.0, "b": 1.0})
    assert not same and flips == [("a", "b")]
    assert tracking_bound("hosmc-nna") == 1e-3 and tracking_bound("pd") == 1e-2


def test_crosscheck_of_ur5_writes_its_report(tmp_path):
    sc = Scenario.for_robot("ur5", T=2.0)
    check = crosscheck(sc, controllers=["pd", "smc", "hosmc-nna"], out=tmp_path)
    assert check.plants == ("pinocchio", "mujoco")
    # the same URDF on two simulators: the trajectories agree closely
    for name, diff in check.difference.items():
        assert diff.shape == (6,) and diff.max() < 1e-5, name
    claims = {v.claim: v for v in check.verdicts}
    assert claims["no run diverges or meets a joint limit on either plant"].holds
    assert claims["hosmc-nna chatters less than smc on both plants"].holds
    assert "the ranking of the controllers by late error is the same" in claims
    for f in ("crosscheck.md", "crosscheck.html", "crosscheck.json", "crosscheck_error.png",
              "crosscheck_difference.png"):  # fmt: skip
        assert (tmp_path / f).is_file(), f
    for side in ("pinocchio", "mujoco"):
        assert (tmp_path / "results" / side / "hosmc-nna.npz").is_file()
    md = (tmp_path / "crosscheck.md").read_text()
    assert "| holds | hosmc-nna stays within 0.001 rad on both plants |" in md
    assert "max \\|q_hoctl − q_MuJoCo\\|" in md  # an escaped pipe: one cell
    page = (tmp_path / "crosscheck.html").read_text()
    assert "data:image/png;base64," in page and "http://" not in page and "https://" not in page
    assert "<th>max |q_hoctl − q_MuJoCo|</th>" in page
    data = json.loads((tmp_path / "crosscheck.json").read_text())
    assert data["mujoco_plant"]["type"] == "mujoco" and len(data["verdicts"]) == len(check.verdicts)


def test_a_failing_claim_is_reported_with_what_was_measured(tmp_path):
    sc = Scenario.for_robot("ur5", T=1.0)
    check = crosscheck(sc, controllers=["pd"], bound=1e-9)
    v = check.verdicts[0]
    assert not v.holds and v.claim == "pd stays within 1e-09 rad on both plants"
    assert "(hoctl)" in v.measured and "(MuJoCo)" in v.measured


def test_the_other_side_must_be_mujoco():
    sc = Scenario.for_robot("ur5", T=0.5)
    with pytest.raises(InvalidParameterError, match="compares hoctl's plant with a MuJoCo plant"):
        crosscheck(sc, controllers=["pd"], plant=PlantChoice())
    with pytest.raises(InvalidParameterError, match="bound must be > 0"):
        crosscheck(sc, controllers=["pd"], bound=-1.0)


def test_cli_crosscheck_with_an_mjcf(tmp_path, capsys):
    code = main([
        "crosscheck", "--robot", "ur5", "--plant", f"mujoco:{MJCF / 'ur5_offsets.xml'}",
        "--controllers", "pd", "hosmc-nna", "--T", "1", "--out", str(tmp_path / "cc"),
    ])  # fmt: skip
    out = capsys.readouterr()
    assert code == 0, out.err
    assert "claims hold on both plants" in out.out
    assert "joint zero offsets detected" in out.err
    data = json.loads((tmp_path / "cc" / "crosscheck.json").read_text())
    assert data["plants"] == ["pinocchio", "mujoco:ur5_offsets.xml"]
    assert data["mujoco_plant"]["joint_map"]["how"] == "order"
    np.testing.assert_allclose(data["mujoco_plant"]["joint_map"]["offset"][1], np.pi / 2, atol=1e-5)


def test_a_friction_arm_runs_one_controller_on_both_plants_and_a_divergence_is_a_verdict():
    """xArm7 (Coulomb friction): with the default compensation (auto), MuJoCo's frictionloss
    rules it out, and the crosscheck leaves it out on hoctl's plant too — the same controllers on
    both sides, said in a note. SMC diverges on MuJoCo within a few steps: its metrics cover
    what it ran (its own late window) and the verdict says so, instead of an error."""
    sc = Scenario.for_robot("xarm7", T=0.3)
    check = crosscheck(sc, controllers=["hosmc-nna", "smc"])
    _, theirs = check.results["smc"]
    assert theirs.diverged and theirs.t[-1] < 0.05
    for a, b in check.results.values():
        assert a.meta["params"]["known_friction"] == b.meta["params"]["known_friction"] == "none"
    assert any("off on both plants" in n for n in check.notes)
    fails = [v for v in check.verdicts if not v.holds]
    assert any("smc on MuJoCo" in v.measured for v in fails)
    assert np.isfinite(check.metrics["smc"][1]["max_error_late"]).all()


def test_a_prismatic_arm_is_crosschecked_with_its_units(tmp_path):
    """The SCARA-like RRPR arm on both plants (its quill a MuJoCo slide joint): the bound reads
    "rad | m", the report's tables stay valid GitHub tables, and the two plants agree."""
    from tests.test_compare_reproduce import gfm_table_problems

    urdf = Path(__file__).parent / "data" / "scara" / "scara_rrpr.urdf"
    check = crosscheck(Scenario.for_robot(str(urdf), T=0.5), controllers=["pd"], out=tmp_path)
    assert check.verdicts[0].claim == "pd stays within 0.01 rad | m on both plants"
    assert float(np.max(check.difference["pd"])) < 1e-6
    assert gfm_table_problems((tmp_path / "crosscheck.md").read_text()) == []
