"""Verdicts that hold: the paper's comparative claims of §7 checked over a small study — the
tuned controllers' initial weights from several tuning seeds, several initial errors — instead of
on one run.

For each initial error ``e₀`` the paper scenario is run with ``x(0) = (e₀, 0)`` on every joint:
SMC and HOSMC-NNA once, HOSMC-NN-PSO and HOSMC-NN-IPSO once per tuning seed (their shipped
weights ``hoctl/data/tuned/seeds/hosmc-nn-{pso,ipso}-seed{K}.json``, each tuned on the paper
scenario at the paper's budget, 50 particles × 200 iterations, with seed K). Every case gives
every claim a verdict; a claim is reproduced only when it holds in every case, and the report
shows ``k of n`` with the spread of its numbers over the cases.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from hoctl.paper import claims
from hoctl.paper.report import Claim
from hoctl.paper.scenario import paper_scenario

__all__ = [
    "FULL_STUDY",
    "QUICK_STUDY",
    "VerdictStudy",
    "run_cases",
    "seed_params_file",
    "study_claims",
]

TUNED = ("hosmc-nn-pso", "hosmc-nn-ipso")


@dataclass(frozen=True)
class VerdictStudy:
    """The cases a verdict rests on.

    Attributes:
        seeds: Tuning seeds of the tuned controllers' initial weights.
        initial_errors: Initial errors ``e₀`` [rad] (every joint).
        T: Duration of each run [s].
    """

    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    initial_errors: tuple[float, ...] = (0.03, 0.06, 0.09, 0.12, 0.15)
    T: float = 10.0

    @property
    def n_cases(self) -> int:
        return len(self.seeds) * len(self.initial_errors)

    def describe(self) -> str:
        e = self.initial_errors
        return (
            f"{len(self.seeds)} tuning seeds × {len(e)} initial errors "
            f"({min(e):g}–{max(e):g} rad), {self.T:g} s each"
        )


#: The study of ``hoctl reproduce``.
FULL_STUDY = VerdictStudy()
#: The study of ``hoctl reproduce --quick``.
QUICK_STUDY = VerdictStudy(seeds=(0, 1, 2), initial_errors=(0.05, 0.09, 0.13))


def seed_params_file(name: str, seed: int) -> Path:
    """The shipped initial weights of ``name`` (``hosmc-nn-pso`` or ``hosmc-nn-ipso``) tuned
    with ``seed``."""
    base = resources.files("hoctl.data").joinpath("tuned", "seeds", f"{name}-seed{seed}.json")
    return Path(str(base))


@dataclass
class Case:
    """One case of a study: its tuning seed, its initial error [rad], the four runs."""

    seed: int
    initial_error: float
    results: dict[str, Any]


def run_cases(
    study: VerdictStudy, progress: Callable[[str], Any] | None = None, plant: Any = None
) -> list[Case]:
    """Run the study's cases (SMC and HOSMC-NNA once per initial error); ``plant``: a
    :class:`~hoctl.scenario.PlantChoice` (default hoctl's Pinocchio plant)."""
    cases = []
    robot = paper_scenario().load_robot()
    where = "" if plant is None else f" on {plant.label}"
    for e0 in study.initial_errors:
        scenario = paper_scenario(T=study.T, initial_error=e0)
        if plant is not None:
            scenario = scenario.replace(plant=plant)
        if progress is not None:
            progress(f"verdict study{where}: initial error {e0:g} rad")
        shared = {name: scenario.run(name, robot) for name in ("smc", "hosmc-nna")}
        for seed in study.seeds:
            params = {name: {"params_file": str(seed_params_file(name, seed))} for name in TUNED}
            sc = scenario.replace(controller_params={**scenario.controller_params, **params})
            tuned = {name: sc.run(name, robot) for name in TUNED}
            cases.append(Case(seed, float(e0), {**shared, **tuned}))
    return cases


def case_claims(case: Case, robot, late_start: float) -> list[Claim]:
    """The comparative claims on one case, in the report's order."""
    return claims.comparison_claims(case.results, late_start) + claims.convergence_claims(
        case.results, robot
    )


def _spread(rows: list[Claim]) -> str:
    names = list(rows[0].values)
    unit = rows[0].unit
    parts = []
    for name in names:
        vals = [r.values[name] for r in rows]
        lo, hi = min(vals), max(vals)
        parts.append(f"{name} {lo:.3g}" if lo == hi else f"{name} {lo:.3g}–{hi:.3g}")
    return ", ".join(parts) + (f" {unit}" if unit else "")


def case_table(cases: list[Case], per_case: list[list[Claim]]) -> str:
    """A Markdown table of every case's verdicts: a row per claim, a column per case
    (``s0 e.03``: tuning seed 0, initial error 0.03 rad), ✓ where the claim holds."""
    head = "| claim | " + " | ".join(f"s{c.seed} e{c.initial_error:g}" for c in cases) + " |"
    rule = "|---|" + "---|" * len(cases)
    rows = []
    for i, ref in enumerate(per_case[0]):
        marks = " | ".join("✓" if pc[i].reproduced else "✗" for pc in per_case)
        rows.append(f"| {ref.section}: {ref.text} | {marks} |")
    return "\n".join([head, rule, *rows])


def study_claims(
    cases: list[Case],
    robot,
    figures_run: list[Claim],
    study: VerdictStudy,
    late_start: float,
    per_case: list[list[Claim]] | None = None,
) -> list[Claim]:
    """The comparative claims with verdicts over the study: each reproduced only when it holds
    in every case; ``figures_run``: the same claims on the run the figures show (their values
    are quoted beside the study's); ``per_case``: each case's :func:`case_claims`, if already
    computed."""
    if per_case is None:
        per_case = [case_claims(c, robot, late_start) for c in cases]
    out = []
    for i, ref in enumerate(figures_run):
        rows = [pc[i] for pc in per_case]
        k, n = sum(r.reproduced for r in rows), len(rows)
        failing = [(c, r) for c, r in zip(cases, rows, strict=True) if not r.reproduced]
        measured = (
            f"holds in {k} of {n} cases ({study.describe()}); spread over the cases: "
            f"{_spread(rows)}. The figures' run: {ref.measured}"
        )
        why = ""
        if failing:
            c, r = failing[0]
            why = (
                f"fails in {n - k} of {n} cases; e.g. tuning seed {c.seed}, initial error "
                f"{c.initial_error:g} rad: {r.why or r.measured}"
            )
        out.append(Claim(ref.section, ref.text, measured, k == n, why, ref.values, ref.unit))
    return out
