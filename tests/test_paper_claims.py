"""The paper scenario's claims (T = 10 s, dt = 1 ms, the same uncertainty for every controller),
and the same controllers on UR5 and Panda."""

from __future__ import annotations

import numpy as np
import pytest

import hoctl
from hoctl import metrics
from hoctl.paper import paper_scenario

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


@pytest.fixture(scope="module")
def paper_runs():
    scenario = paper_scenario()
    robot = scenario.load_robot()
    return {name: scenario.run(name, robot=robot) for name in ("smc", "hosmc", "hosmc-nna")}


def test_same_scenario_for_all(paper_runs):
    metas = [r.meta for r in paper_runs.values()]
    for key in ("T", "dt", "control_dt", "uncertainty", "disturbance", "robot"):
        assert len({str(m[key]) for m in metas}) == 1, key
    assert metas[0]["T"] == 10.0 and metas[0]["dt"] == 1e-3 and metas[0]["uncertainty"] == "paper"


def test_hosmc_nna_late_error_below_1e_3(paper_runs):
    late = metrics.max_abs_error(paper_runs["hosmc-nna"], 2.0)
    assert np.all(late <= 1e-3), late


def test_hosmc_nna_rmse_no_worse_than_smc(paper_runs):
    nna, smc = metrics.rmse(paper_runs["hosmc-nna"]), metrics.rmse(paper_runs["smc"])
    assert np.all(nna <= smc), (nna, smc)


def test_hosmc_nna_chatters_100x_less_than_smc(paper_runs):
    nna = metrics.tv_rate(paper_runs["hosmc-nna"], 2.0)
    smc = metrics.tv_rate(paper_runs["smc"], 2.0)
    assert np.all(smc >= 100 * nna), (smc, nna)
    assert paper_runs["smc"].dt == paper_runs["hosmc-nna"].dt


def test_no_divergence(paper_runs):
    assert not any(r.diverged for r in paper_runs.values())


CASES = {
    "ur5": {"robot": "ur5", "joints": None},
    "panda": {"robot": "panda", "joints": PANDA_ARM},
}


@pytest.mark.parametrize("robot_case", CASES)
@pytest.mark.parametrize(
    ("controller", "uncertainty"),
    [
        ("hosmc", "exact"),
        ("hosmc", "nominal"),
        ("hosmc-nna", "exact"),
        ("hosmc-nna", "nominal"),
        ("smc", "exact"),
    ],
)
def test_other_arms_track_with_default_gains(robot_case, controller, uncertainty):
    """0.1 rad sinusoid on every joint around the robot's home posture, x(0) = q_d(0) + 0.09."""
    scenario = paper_scenario(
        **CASES[robot_case], uncertainty=uncertainty, disturbance="none", controller_params={}
    )
    result = scenario.run(controller)
    assert not result.diverged, result.message
    late = metrics.max_abs_error(result, 2.0)
    assert np.all(late <= 1e-2), late


def test_convergence_verdicts_are_computed_and_flip_with_the_gains(tmp_path):
    """§7's convergence claims follow the runs: slowing HOSMC-NN-IPSO's homogeneous law
    (a1 = 40 → 10) flips "converges to zero faster" to not reproduced (with the controller
    that is faster named), and "reduces the overshoot" to reproduced (a slow law does not
    overshoot)."""
    from hoctl.paper import claims
    from hoctl.paper.claims import TUNED_ORDER

    sc = hoctl.paper_scenario(T=3.0)
    robot = sc.load_robot()
    base = {k: sc.run(k, robot) for k in TUNED_ORDER}
    before = {c.text: c for c in claims.convergence_claims(base, robot)}
    slow = sc.replace(controller_params={**sc.controller_params, "hosmc-nn-ipso": {"a1": 10.0}})
    changed = {**base, "hosmc-nn-ipso": slow.run("hosmc-nn-ipso", robot)}
    after = {c.text: c for c in claims.convergence_claims(changed, robot)}
    faster = next(t for t in before if "converges to zero faster" in t)
    overshoot = next(t for t in before if "overshoot" in t)
    assert before[faster].reproduced and not after[faster].reproduced
    assert after[faster].why.startswith("hosmc-nn-pso settles joint 1 first")
    assert not before[overshoot].reproduced and after[overshoot].reproduced
    assert before[overshoot].why.startswith("smc overshoots least")
    pso = next(t for t in before if "by 0.45" in t)
    assert not after[pso].reproduced
    assert after[pso].why.startswith("HOSMC-NN-PSO's error is the smaller one")
    # the report shows the flip
    from hoctl.paper.report import Report, write_report

    for label, rows in (("before", before), ("after", after)):
        write_report(Report(claims=list(rows.values())), tmp_path / label)
    md_before = (tmp_path / "before" / "report.md").read_text()
    md_after = (tmp_path / "after" / "report.md").read_text()
    assert f"| reproduced | §7, Fig. 5a | {faster} |" in md_before
    assert f"| **not reproduced** | §7, Fig. 5a | {faster} |" in md_after
    assert "**why:** hosmc-nn-pso settles joint 1 first" in md_after
    assert (
        "<b>why:</b> hosmc-nn-pso settles joint 1 first"
        in (tmp_path / "after" / "report.html").read_text()
    )
    # the documented change beside the overshoot verdict: more damping (a2) makes it hold
    alt = claims.overshoot_alternative(sc, robot, base["smc"])
    assert "a2 = 25" in alt and "the claim holds" in alt and "settles in" in alt


def test_verdicts_over_a_study_count_the_cases():
    """A comparative verdict over a study: k of n cases, reproduced only when k = n, the
    spread over the cases, the first failing case named."""
    from hoctl.paper import claims, verdicts

    study = verdicts.VerdictStudy(seeds=(0, 1), initial_errors=(0.04, 0.14), T=3.0)
    for seed in study.seeds:
        for name in verdicts.TUNED:
            assert verdicts.seed_params_file(name, seed).is_file()
    cases = verdicts.run_cases(study)
    assert [(c.seed, c.initial_error) for c in cases] == [(0, 0.04), (1, 0.04), (0, 0.14),
                                                          (1, 0.14)]  # fmt: skip
    sc = hoctl.paper_scenario(T=3.0)
    robot = sc.load_robot()
    figures = verdicts.case_claims(cases[0], robot, sc.late_start)
    rows = verdicts.study_claims(cases, robot, figures, study, sc.late_start)
    assert len(rows) == len(figures) == 9
    per_case = [verdicts.case_claims(c, robot, sc.late_start) for c in cases]
    for i, row in enumerate(rows):
        k = sum(pc[i].reproduced for pc in per_case)
        assert f"holds in {k} of 4 cases" in row.measured
        assert row.reproduced is (k == 4)
        if k < 4:
            assert row.why.startswith(f"fails in {4 - k} of 4 cases; e.g. tuning seed")
    # the initial error changes the runs; SMC and HOSMC-NNA are run once per initial error
    assert cases[0].results["smc"] is cases[1].results["smc"]
    assert not np.array_equal(cases[0].results["smc"].q, cases[2].results["smc"].q)
    table = verdicts.case_table(cases, per_case).splitlines()
    assert table[0] == "| claim | s0 e0.04 | s1 e0.04 | s0 e0.14 | s1 e0.14 |"
    assert len(table) == 2 + 9
    for i, line in enumerate(table[2:]):
        assert line.count("✓") == sum(pc[i].reproduced for pc in per_case)
    smooth = next(r for r in rows if "smooth after 2 s" in r.text)
    assert "smc " in smooth.measured and "N·m/s" in smooth.measured  # the spread, with its unit
    assert claims.TUNED_ORDER == ("hosmc-nn-ipso", "hosmc-nn-pso", "hosmc-nna", "smc")


def test_tuning_claims_count_the_seeds():
    from hoctl.paper.claims import tuner_claim, tuning_claim

    seeds = {0: 3.33, 1: 3.32, 2: 3.61}
    c = tuning_claim("pso", "hosmc-nn-pso", 3.35, 3.6, seeds)
    assert not c.reproduced and "below J⁰ in 2 of 3" in c.measured
    assert tuning_claim("pso", "hosmc-nn-pso", 3.35, 3.6, {0: 3.3, 1: 3.4}).reproduced
    t = tuner_claim({0: 3.30, 1: 3.35}, {0: 3.31, 1: 3.32})
    assert not t.reproduced and "IPSO better on 1 of 2" in t.measured
    assert t.why.startswith("PSO is better on seeds 1")
    assert tuner_claim({0: 3.30, 1: 3.31}, {0: 3.31, 1: 3.32}).reproduced
