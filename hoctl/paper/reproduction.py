"""``hoctl reproduce``: the whole paper in one command, with a report that puts hoctl's measured
values beside the paper's claims."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.paper import claims
from hoctl.paper.report import Report, write_report
from hoctl.paper.scenario import paper_scenario

__all__ = ["reproduce"]

_FIGURES = (
    (4, "position tracking"),
    (5, "tracking error"),
    (6, "velocity tracking"),
    (7, "control input"),
)


def _dynamics(report: Report, samples: int) -> None:
    from hoctl.robot import load_robot

    err = claims.dynamics_errors(load_robot("three_joint_arm"), samples)
    report.claims.append(claims.dynamics_claim(err, samples))


def _table2(report: Report, out: Path, runs: int) -> None:
    from hoctl.paper.table2 import (
        PAPER_RELIABLE,
        PAPER_TABLE2,
        Table2Protocol,
        plot_convergence,
        run_table2,
    )
    from hoctl.viz.plots import save_figure

    res = run_table2(Table2Protocol(runs=runs))
    report.sections.append(
        ("Table 2: PSO vs IPSO", claims.table2_markdown(res, PAPER_TABLE2, PAPER_RELIABLE))
    )
    report.claims.extend(claims.table2_claims(res))
    path = save_figure(plot_convergence(res), out / "table2_convergence.png", dpi=120)
    report.figures.append(
        ("PSO vs IPSO convergence (mean best-so-far, Table 2 protocol)", str(path))
    )
    report.files["table2_convergence.png"] = str(path)


def _seed_fitness(optimizer: str) -> dict[int, float]:
    """The tuner's best fitness recorded in each shipped per-seed file of ``optimizer``."""
    from hoctl.controllers import load_params
    from hoctl.paper.verdicts import FULL_STUDY, seed_params_file

    name = f"hosmc-nn-{optimizer}"
    return {
        k: float(load_params(seed_params_file(name, k))["best_fitness"]) for k in FULL_STUDY.seeds
    }


def _tuning(report: Report, out: Path, retune: bool, budget: tuple[int, int], progress) -> dict:
    from hoctl.controllers import load_params, shipped_params_file
    from hoctl.tuning import TuningProblem, tune

    problem = TuningProblem(scenario=paper_scenario(T=5.0))
    files, lines = {}, []
    for opt in ("pso", "ipso"):
        name = f"hosmc-nn-{opt}"
        if retune:
            progress(
                f"tuning {name} with {opt.upper()} ({budget[0]} particles × {budget[1]} iterations)"
            )
            res = tune(problem, optimizer=opt, n_particles=budget[0], max_iter=budget[1], seed=0)
            path = res.save_params(
                out / f"{name}.json", command=f"hoctl reproduce --retune ({opt})"
            )
            best, base = res.best_fitness, res.baseline_fitness
            how = (
                f"tuned now: {budget[0]} particles × {budget[1]} iterations, seed 0, "
                f"{res.wall_s:.0f} s"
            )
        else:
            path = shipped_params_file(name)
            data = load_params(path)
            x = np.asarray(data["params"]["W0"], dtype=float).ravel()
            best = float(problem.evaluate(x[None, :]).fitness[0])
            base = float(problem.baseline.fitness[0])
            how = (
                f"shipped parameters ({data.get('n_particles')} particles × {data.get('nit')} "
                "iterations)"
            )
        files[name] = str(path)
        lines.append(f"- **{name}**: fitness {best:.4f} vs untuned {base:.4f} — {how}")
        report.claims.append(claims.tuning_claim(opt, name, best, base, _seed_fitness(opt)))
    report.claims.append(claims.tuner_claim(_seed_fitness("ipso"), _seed_fitness("pso")))
    report.sections.append(
        (
            "Tuning the network's initial weights",
            "Fitness J = Σ ITAE_i/ITAE_i⁰ + 0.2 Σ TV_i/TV_i⁰ on the paper scenario (5 s horizon); "
            "the untuned network scores 3.6.\n\n" + "\n".join(lines),
        )
    )
    return files


def _comparison(report: Report, out: Path, params_files: dict, progress, study) -> None:
    from hoctl.compare import compare, metrics_table

    scenario = paper_scenario()
    params = {name: {"params_file": path} for name, path in params_files.items()}
    scenario = scenario.replace(controller_params={**scenario.controller_params, **params})
    comp = compare(scenario, out=out / "comparison", progress=progress, paper_figures=True)
    report.files.update({k: v for k, v in comp.files.items() if not k.startswith("result:")})
    for number, caption in _FIGURES:
        p = comp.files.get(f"figure{number}.png")
        if p:
            report.figures.append(
                (f"Figure {number}: {caption} (SMC, HOSMC-NNA, HOSMC-NN-PSO, HOSMC-NN-IPSO)", p)
            )
    report.sections.append(
        ("Four controllers on the paper scenario (T = 10 s, dt = 1 ms)", metrics_table(comp, "md"))
    )
    from hoctl.paper import verdicts

    robot = scenario.load_robot()
    figures_run = claims.comparison_claims(comp.results, scenario.late_start)
    figures_run += claims.convergence_claims(comp.results, robot)
    cases = verdicts.run_cases(study, progress)
    per_case = [verdicts.case_claims(c, robot, scenario.late_start) for c in cases]
    rows = verdicts.study_claims(
        cases, robot, figures_run, study, scenario.late_start, per_case=per_case
    )
    for row in rows:  # the documented change beside the verdict it would change
        if "overshoot" in row.text and not row.reproduced:
            row.alternative = claims.overshoot_alternative(scenario, robot, comp.results["smc"])
    _on_mujoco(report, rows, scenario, robot, study, progress)
    report.claims.extend(rows)
    report.sections.append(
        (
            "How the comparative verdicts are reached",
            f"Each comparative claim of §7 is checked in {study.n_cases} cases "
            f"({study.describe()}; the tuned controllers' initial weights from the shipped "
            "per-seed files, tuned at the paper's budget) and is reproduced only when it holds "
            "in every case; the row shows k of n, the spread of its numbers over the cases and "
            "the values of the run the figures show."
            + (" Quick mode: a reduced study." if study is not verdicts.FULL_STUDY else "")
            + "\n\nEvery case's verdicts (s: tuning seed, e: initial error [rad]):\n\n"
            + verdicts.case_table(cases, per_case),
        )
    )


def _on_mujoco(report: Report, rows, scenario, robot, study, progress) -> None:
    """Each §7 verdict recomputed on MuJoCo's model of the paper's arm (the same URDF, the same
    study): ``row.mujoco`` and a section saying which verdicts survive the other simulator."""
    from hoctl.errors import HoctlError
    from hoctl.paper import verdicts
    from hoctl.scenario import PlantChoice
    from hoctl.sim.mujoco import require_mujoco

    try:
        mujoco = require_mujoco()
    except HoctlError as exc:
        report.sections.append(("The verdicts on MuJoCo", f"Not recomputed: {exc}"))
        return
    plant = PlantChoice(kind="mujoco")
    on_mj = scenario.replace(plant=plant)
    figures_run = {name: on_mj.run(name, robot) for name in scenario.controllers}
    ref = claims.comparison_claims(figures_run, scenario.late_start)
    ref += claims.convergence_claims(figures_run, robot)
    cases = verdicts.run_cases(study, progress, plant=plant)
    per_case = [verdicts.case_claims(c, robot, scenario.late_start) for c in cases]
    mj_rows = verdicts.study_claims(
        cases, robot, ref, study, scenario.late_start, per_case=per_case
    )
    same = []
    for i, (row, mj) in enumerate(zip(rows, mj_rows, strict=True)):
        k = sum(pc[i].reproduced for pc in per_case)
        row.mujoco = mj.reproduced
        row.mujoco_measured = f"{k} of {len(per_case)} cases"
        same.append(mj.reproduced == row.reproduced)
    changed = [r.text for r, s in zip(rows, same, strict=True) if not s]
    built = on_mj.make_plant(robot)
    report.sections.append(
        (
            "The verdicts on MuJoCo",
            f"Each comparative verdict of §7 recomputed with the same controllers and study on "
            f"MuJoCo {mujoco.__version__}'s model of the paper's arm, read by MuJoCo from the "
            f"same URDF (RK4 at the scenario's 1 ms step, joint limits enforced, contacts off; "
            f"{built.notes[-1]}). {sum(same)} of {len(rows)} verdicts are the same on both "
            "simulators."
            + ("" if not changed else " Different on MuJoCo: " + "; ".join(changed) + "."),
        )
    )


def _robustness(report: Report, out: Path, params_files: dict, plants: int, progress) -> None:
    """The §8 robustness claim: the four controllers on ``plants`` sampled plants of the
    robustness scenario (process workers on a multi-core machine, the same numbers)."""
    from hoctl.errors import HoctlError
    from hoctl.paper.scenario import robustness_scenario
    from hoctl.robustness import study

    scenario = robustness_scenario()
    params = {name: {"params_file": path} for name, path in params_files.items()}
    scenario = scenario.replace(controller_params={**scenario.controller_params, **params})
    backend = "process" if (os.cpu_count() or 1) > 1 else "serial"

    def said(msg: str) -> None:  # the study's own lines ("3/8 jobs"), named as this step's
        progress(f"robustness: {msg}")

    try:
        res = study(scenario, n=plants, seed=0, backend=backend, progress=said)
    except HoctlError as exc:  # a pool that cannot start (e.g. called from an unguarded script)
        progress(f"robustness: {exc}; running on this process")
        res = study(scenario, n=plants, seed=0, progress=said)
    files = res.write(out / "robustness", "--scenario scenarios/robustness.toml")
    report.files["robustness study"] = str(files["study"])
    report.files["robustness report"] = str(files["report"])
    if "figure" in files:
        report.figures.append(
            (f"Robustness: the four controllers on {plants} sampled plants", str(files["figure"]))
        )
    table = res.ranking_table()
    report.sections.append(
        (f"Robustness: {plants} plants (masses ±20 %, payload 0–2 kg, disturbance ×0.5–1.5, "
         "friction, 16-bit encoders)", table),
    )  # fmt: skip
    report.claims.append(claims.robustness_claim(res))


#: The optimiser comparison of :func:`reproduce`, on the paper's arm: (seeds, budget, runs per
#: function). The three-arm comparison is ``hoctl bench-tuners``.
TUNERS_FULL, TUNERS_QUICK = (5, 300, 10), (2, 150, 3)


def _tuners(report: Report, out: Path, quick: bool, progress) -> None:
    """Beyond the paper: IPSO against PSO, CMA-ES and DE (:mod:`hoctl.tuning.tuners`)."""
    import importlib.util

    from hoctl.tuning.tuners import DEFAULT_METHODS, compare_tuners

    seeds, budget, runs = TUNERS_QUICK if quick else TUNERS_FULL
    methods = list(DEFAULT_METHODS)
    note = ""
    if importlib.util.find_spec("cma") is None:
        methods.remove("cma")
        note = " CMA-ES is left out: pycma is not installed (`pip install 'hoctl[cma]'`)."
        progress("optimisers: pycma is not installed; CMA-ES left out")
    res = compare_tuners(arms=("three_joint_arm",), methods=methods, seeds=seeds, budget=budget,
                         function_runs=runs, progress=progress)  # fmt: skip
    files = res.write(out / "tuners")
    report.files["optimiser comparison"] = str(files["markdown"])
    report.sections.append(
        (
            "Beyond the paper: IPSO against CMA-ES and differential evolution",
            res.markdown()
            + "\n\nThe same on UR5 and a friction arm (xArm7), with more seeds: `hoctl "
            "bench-tuners` (its last measurement is in docs/performance.md)." + note,
        )
    )


def reproduce(
    out: str | os.PathLike = "hoctl-paper",
    *,
    quick: bool = False,
    retune: bool = False,
    progress: Callable[[str], Any] | None = None,
) -> Report:
    """Reproduce the paper: dynamics check, Table 2, the IPSO tuning (shipped parameters unless
    ``retune``), the four-controller comparison, figures, playback, a robustness study over
    sampled plants, IPSO against PSO, CMA-ES and differential evolution (tuning at equal
    budgets on the paper's arm — the three-arm comparison is ``hoctl bench-tuners`` — and the
    benchmark functions), and ``report.md``/``.html``.

    Args:
        out: Output folder.
        quick: Smaller protocols (Table 2 with 10 runs; a 20 × 20 retune; 3 tuning seeds × 3
            initial errors for the comparative verdicts instead of 5 × 5; 12 plants in the
            robustness study instead of 40; the optimiser comparison on the paper's arm with
            2 seeds × 150 evaluations and 3 runs per function instead of 5 × 300 and 10) — a
            few minutes at most.
        retune: Re-run the PSO and IPSO tuning instead of using the shipped parameters.
        progress: Called with a message before each long step.

    Returns:
        The :class:`~hoctl.paper.Report` (claims, sections, figures, files, timings).

    Raises:
        HoctlError: An unwritable output folder.
    """
    from hoctl._io import output_folder, output_lock
    from hoctl.paper.verdicts import FULL_STUDY, QUICK_STUDY

    progress = progress or (lambda msg: None)
    study = QUICK_STUDY if quick else FULL_STUDY
    out = output_folder(out)
    report = Report()
    tuned: dict = {}
    steps = [
        ("dynamics check", lambda: _dynamics(report, 50 if quick else 500)),
        ("Table 2 (PSO vs IPSO)", lambda: _table2(report, out, 10 if quick else 50)),
        (
            "IPSO/PSO tuning",
            lambda: tuned.update(
                _tuning(report, out, retune, (20, 20) if quick else (50, 200), progress)
            ),
        ),
        (
            "four-controller comparison and verdict study",
            lambda: _comparison(report, out, tuned, progress, study),
        ),
        (
            "robustness study",
            lambda: _robustness(report, out, tuned, 12 if quick else 40, progress),
        ),
        ("optimisers beyond the paper", lambda: _tuners(report, out, quick, progress)),
        ("report", lambda: write_report(report, out, quick=quick)),
    ]
    with output_lock(out, "hoctl reproduce (--out)"):
        for i, (name, fn) in enumerate(steps, 1):
            progress(f"[{i}/{len(steps)}] {name}")
            t0 = time.perf_counter()
            fn()
            if name != "report":
                report.timings[name] = time.perf_counter() - t0
    return report
