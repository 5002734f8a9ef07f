"""Robustness studies: sampled plants, per-sample results equal to single runs of the same sample,
the same seed the same study, the report, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hoctl
from hoctl import metrics
from hoctl.cli import main
from hoctl.paper import paper_scenario
from hoctl.robustness import PlantDistribution, load_study, run_sample, study

CONTROLLERS = ["smc", "hosmc", "hosmc-nna"]


@pytest.fixture(scope="module")
def short():
    return paper_scenario(T=0.4)


@pytest.fixture(scope="module")
def result(short):
    return study(short, controllers=CONTROLLERS, n=50, seed=3)


def test_a_study_of_three_controllers_on_fifty_plants(result):
    assert result.controllers == CONTROLLERS and len(result.samples) == 50
    for name in CONTROLLERS:
        assert len(result.outcomes[name]) == 50
    masses = np.array([s["mass_scale"] for s in result.samples])
    assert masses.shape == (50, 3) and masses.min() >= 0.8 and masses.max() <= 1.2
    payload = np.array([s["payload"] for s in result.samples])
    # a Latin hypercube: one sample in each of the 50 strata of every parameter
    assert sorted(np.floor(payload / 2.0 * 50).astype(int)) == list(range(50))


def test_per_sample_results_equal_single_runs(short, result):
    robot = short.load_robot()
    late = short.late_window()
    for name, k in (("smc", 7), ("hosmc-nna", 31)):
        r = run_sample(short, name, result.samples[k], robot)
        out = result.outcomes[name][k]
        assert out["rmse"] == float(np.max(metrics.rmse(r)))
        assert out["max_error_late"] == float(np.max(metrics.max_abs_error(r, late)))
        assert out["peak_torque"] == float(np.max(np.abs(r.tau)))
        assert r.meta["plant_sample"]["index"] == k


def test_the_same_seed_gives_the_same_study(short, result):
    again = study(short, controllers=["smc"], n=50, seed=3)
    assert again.samples == result.samples and again.outcomes["smc"] == result.outcomes["smc"]
    other = study(short, controllers=["smc"], n=5, seed=4)
    assert other.samples[0] != result.samples[0]


def test_report_and_reload(result, tmp_path):
    path = result.save(tmp_path / "study.json")
    back = load_study(path)
    assert back.samples == result.samples and back.outcomes == result.outcomes
    text = result.report(str(path), "--T 0.4")
    summ = result.summary()
    for name in CONTROLLERS:
        assert f"| {name} | {summ[name]['success']}/50 |" in text
        w = summ[name]["worst"]
        assert f"hoctl simulate --T 0.4 --plant-sample {path}:{w} --controller {name}" in text
    assert "median late max [rad]" in text


def test_cli_study_and_its_worst_sample(tmp_path, capsys):
    out = tmp_path / "study"
    args = ["robustness", "--T", "0.4", "--samples", "6", "--controllers", "smc", "pd",
            "--out", str(out), "--json"]  # fmt: skip
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)["summary"]
    assert set(summary) == {"smc", "pd"} and summary["smc"]["n"] == 6
    report = (out / "report.md").read_text()
    assert "--T 0.4 --plant-sample" in report
    page = (out / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and "data:image/png;base64," in page
    assert "<td>smc</td>" in page and "<code>hoctl simulate --T 0.4 --plant-sample" in page
    assert (out / "study.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    st = load_study(out / "study.json")
    k = summary["pd"]["worst"]
    assert main(["simulate", "--T", "0.4", "--plant-sample", f"{out / 'study.json'}:{k}",
                 "--controller", "pd", "--json"]) == 0  # fmt: skip
    single = json.loads(capsys.readouterr().out)
    assert max(single["metrics"]["max_error_late"]) == st.outcomes["pd"][k]["max_error_late"]


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda sc: study(sc, n=0), "n must be a whole number >= 1"),
        (lambda sc: PlantDistribution(mass=1.5), "mass spread must be in"),
        (lambda sc: PlantDistribution(payload=(-1, 1)), "payload must be >= 0"),
        (lambda sc: PlantDistribution(friction=1.0), "friction spread must be in"),
        (lambda sc: PlantDistribution(armature=-0.1), "armature spread must be in"),
        (lambda sc: study(sc, n=2, backend="gpu"), "unknown study backend 'gpu'"),
        (lambda sc: study(sc, n=2, backend="process", workers=0), "workers must be"),
    ],
)
def test_bad_studies(short, call, message):
    with pytest.raises(hoctl.InvalidParameterError, match=message):
        call(short)


def test_bad_plant_sample(tmp_path, capsys, result):
    path = result.save(tmp_path / "s.json")
    assert main(["simulate", "--plant-sample", f"{path}:99"]) == 2
    assert "has 50 samples (0 to 49), not 99" in capsys.readouterr().err
    assert main(["simulate", "--plant-sample", "nocolon"]) == 2
    assert "needs STUDY.json:INDEX" in capsys.readouterr().err


@pytest.fixture(scope="module")
def rough():
    """The paper arm with joint friction (the paper's own is frictionless) and rotor inertias."""
    from hoctl.sim import Friction

    return paper_scenario(T=0.3, friction=Friction(damping=0.2, coulomb=0.3))


def test_friction_and_rotor_inertias_are_sampled(rough):
    res = study(rough, controllers=["smc"], n=12, seed=5)
    fs = np.array([s["friction_scale"] for s in res.samples])
    assert fs.shape == (12, 3) and fs.min() >= 0.7 and fs.max() <= 1.3
    k = 4
    r = run_sample(rough, "smc", res.samples[k])
    assert r.meta["friction"]["damping"] == pytest.approx(0.2 * fs[k], rel=1e-15)
    assert r.meta["friction"]["coulomb"] == pytest.approx(0.3 * fs[k], rel=1e-15)
    robot = rough.load_robot()
    plant = robot.perturbed(armature_scale=res.samples[k]["armature_scale"])
    assert plant.armature.tolist() == pytest.approx(
        (robot.armature * np.array(res.samples[k]["armature_scale"])).tolist()
    )
    assert res.outcomes["smc"][k]["rmse"] == float(np.max(metrics.rmse(r)))


def test_the_process_backend_gives_the_same_numbers(rough):
    local = study(rough, controllers=["smc", "hosmc-nna"], n=14, seed=2)
    pool = study(rough, controllers=["smc", "hosmc-nna"], n=14, seed=2, backend="process",
                 workers=2)  # fmt: skip
    assert pool.outcomes == local.outcomes and pool.samples == local.samples


@pytest.mark.slow
def test_the_ray_backend_gives_the_same_numbers(short, result):
    pytest.importorskip("ray")
    on_ray = study(short, controllers=CONTROLLERS, n=50, seed=3, backend="ray")
    assert on_ray.samples == result.samples
    assert on_ray.outcomes == result.outcomes  # bit for bit


def test_the_robustness_verdict_is_computed(result):
    """The §8 claim's verdict follows the study's numbers (here: hosmc stands in for IPSO)."""
    from dataclasses import replace

    from hoctl.paper.claims import robustness_claim

    summ = result.summary()
    claim = robustness_claim(result, best="hosmc", baseline="smc")
    expected = (summ["hosmc"]["success"] >= summ["smc"]["success"]
                and summ["hosmc"]["median_max_error_late"] < summ["smc"]["median_max_error_late"])  # fmt: skip
    assert claim.reproduced is expected and "50 sampled plants" in claim.measured
    worse = {k: [dict(r) for r in v] for k, v in result.outcomes.items()}
    for r in worse["hosmc"]:
        r["max_error_late"], r["success"] = 1.0, False  # every plant fails
    assert robustness_claim(replace(result, outcomes=worse), best="hosmc").reproduced is False
    better = {k: [dict(r) for r in v] for k, v in result.outcomes.items()}
    for r in better["hosmc"]:
        r["max_error_late"], r["success"] = 0.0, True
    assert robustness_claim(replace(result, outcomes=better), best="hosmc").reproduced is True
