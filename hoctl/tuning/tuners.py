"""IPSO against the optimisers people already use: every registered method on the controller-
tuning problem at equal budgets of closed-loop evaluations, and on the Table 2 benchmark
functions (``hoctl bench-tuners``; the reproduction report's section "Beyond the paper").

Tuning: for each arm (the paper's, UR5, a friction arm by default), method and seed, the
method runs on HOSMC-NNA's Ŵ(0) problem (:class:`~hoctl.tuning.TuningProblem`, batched
simulation in this process) with the design as its first evaluation, until ``budget``
evaluations are spent; a swarm plans the iterations that budget allows (its schedules depend on
them). Recorded per run: the best fitness within the budget, the evaluations until the best
reached 0.95 × the design's fitness, the wall time and the time in the simulations.

Functions: the Table 2 protocol (D = 10, 50 rows per iteration, 200 iterations, independent
seeded runs) for every method through :func:`hoctl.optim.minimize`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = [
    "DEFAULT_ARMS",
    "DEFAULT_METHODS",
    "FunctionRun",
    "TunerComparison",
    "TunerRun",
    "compare_tuners",
]

#: The arms compared by default: the paper's, UR5, and xArm7 (joint friction in its URDF).
DEFAULT_ARMS = ("three_joint_arm", "ur5", "xarm7")
#: The methods compared by default.
DEFAULT_METHODS = ("ipso", "ipso-paper", "pso", "cma", "de")
#: The swarms' and DE's population in the tuning comparison (CMA-ES takes its own λ).
TUNING_POPSIZE = 20
#: The target: the evaluations until the best reaches this fraction of the design's fitness.
TARGET = 0.95


@dataclass(frozen=True)
class TunerRun:
    """One method, seed and arm of the tuning comparison.

    Attributes:
        arm: The robot.
        method: The optimiser.
        seed: Its seed.
        best: Best fitness within the budget.
        design: The design's fitness (Ŵ(0) = 0), evaluated in the same batch form.
        evaluations: Closed-loop evaluations spent (≤ the budget).
        to_target: Evaluations until the best reached ``TARGET`` × ``design`` (``None``: never).
        wall_s: Wall time [s].
        sim_s: Of which in the closed-loop simulations [s].
    """

    arm: str
    method: str
    seed: int
    best: float
    design: float
    evaluations: int
    to_target: int | None
    wall_s: float
    sim_s: float


@dataclass(frozen=True)
class FunctionRun:
    """One method and seed on one benchmark function (Table 2 protocol)."""

    function: str
    method: str
    seed: int
    best: float
    nfev: int
    wall_s: float


@dataclass
class TunerComparison:
    """The outcome of :func:`compare_tuners` (tables, the verdict, JSON)."""

    budget: int
    horizon: float
    seeds: int
    arms: list[str]
    methods: list[str]
    runs: list[TunerRun] = field(default_factory=list)
    functions: list[FunctionRun] = field(default_factory=list)
    function_runs: int = 0

    # ------------------------------------------------------------ aggregates
    def _cell(self, arm: str, method: str) -> list[TunerRun]:
        return [r for r in self.runs if r.arm == arm and r.method == method]

    def tuning_table(self) -> str:
        """Markdown: per arm and method, best fitness mean ± std (relative to the design),
        evaluations to ``TARGET`` × the design, wall time."""
        lines = [
            f"| arm | method | best fitness (mean ± std over {_seeds(self.seeds)}) | "
            f"best / design | evaluations to {TARGET:g} × design (median; reached) | "
            "wall time per run [s] | of which simulating |",
            "|---|---|---|---|---|---|---|",
        ]
        for arm in self.arms:
            for method in self.methods:
                cell = self._cell(arm, method)
                if not cell:
                    continue
                best = np.array([r.best for r in cell])
                design = float(np.mean([r.design for r in cell]))
                reached = [r.to_target for r in cell if r.to_target is not None]
                med = f"{np.median(reached):.0f}" if reached else "—"
                wall = np.mean([r.wall_s for r in cell])
                sim = np.sum([r.sim_s for r in cell]) / max(np.sum([r.wall_s for r in cell]), 1e-12)
                lines.append(
                    f"| {arm} | {method} | {best.mean():.4f} ± {best.std():.4f} | "
                    f"{best.mean() / design:.3f} | {med} ({len(reached)}/{len(cell)}) | "
                    f"{wall:.1f} | {100 * sim:.0f} % |"
                )
        return "\n".join(lines)

    def functions_table(self) -> str:
        """Markdown: per function and method, the best value's mean ± std and best."""
        if not self.functions:
            return ""
        names = list(dict.fromkeys(r.function for r in self.functions))
        lines = [
            f"| function | method | mean ± std over {self.function_runs} runs | best | "
            "evaluations per run | wall time per run [s] |",
            "|---|---|---|---|---|---|",
        ]
        for name in names:
            for method in self.methods:
                cell = [r for r in self.functions if r.function == name and r.method == method]
                if not cell:
                    continue
                v = np.array([r.best for r in cell])
                lines.append(
                    f"| {name} | {method} | {v.mean():.3e} ± {v.std():.1e} | {v.min():.3e} | "
                    f"{int(np.mean([r.nfev for r in cell]))} | "
                    f"{np.mean([r.wall_s for r in cell]):.3f} |"
                )
        return "\n".join(lines)

    def verdict(self) -> str:
        """What the numbers say, in sentences, whichever way they fall."""
        out = []
        for arm in self.arms:
            means = {m: np.mean([r.best for r in self._cell(arm, m)]) for m in self.methods
                     if self._cell(arm, m)}  # fmt: skip
            if not means:
                continue
            design = np.mean([r.design for r in self.runs if r.arm == arm])
            if min(means.values()) >= design * (1 - 1e-9):
                out.append(f"On {arm}, no method beat the design within {self.budget} evaluations.")
                continue
            stds = {m: np.std([r.best for r in self._cell(arm, m)]) for m in means}
            order = sorted(means, key=means.get)
            first, second = order[0], order[1] if len(order) > 1 else None
            clear = second is not None and means[second] - means[first] > stds[first] + stds[second]
            ipso_rank = order.index("ipso") + 1 if "ipso" in order else None
            if second is None:
                gap = ""
            elif self.seeds < 2:  # no spread to judge a gap by: say so, never "clearly"
                gap = f", ahead of {second} ({means[second]:.4f}) in one seed, too few to judge by"
            else:
                gap = (
                    f", {'clearly' if clear else 'within the seeds’ spread of'} "
                    f"{'ahead of ' if clear else ''}{second} ({means[second]:.4f})"
                )
            text = (
                f"On {arm}, {first} tuned best ({means[first]:.4f})"
                + gap
                + (f"; hoctl's IPSO ranked {ipso_rank} of {len(order)}" if ipso_rank else "")
                + "."
            )
            out.append(text)
        if {"ipso", "pso"} <= set(self.methods):
            ahead = [
                arm for arm in self.arms
                if self._cell(arm, "ipso") and np.mean([r.best for r in self._cell(arm, "ipso")])
                < np.mean([r.best for r in self._cell(arm, "pso")])
            ]  # fmt: skip
            listed = f" ({', '.join(ahead)})" if ahead else ""
            out.append(
                "Against standard PSO (the paper's comparison), hoctl's IPSO tuned better on "
                f"{len(ahead)} of {len(self.arms)} arms{listed}."
            )
        if self.functions:
            names = list(dict.fromkeys(r.function for r in self.functions))
            wins: dict[str, int] = {}
            for name in names:
                means = {
                    m: np.mean([r.best for r in self.functions if r.function == name
                                and r.method == m])
                    for m in self.methods
                    if any(r.function == name and r.method == m for r in self.functions)
                }  # fmt: skip
                wins[min(means, key=means.get)] = wins.get(min(means, key=means.get), 0) + 1
            ranked = sorted(wins.items(), key=lambda kv: -kv[1])
            listed = ", ".join(f"{m} {k} of {len(names)}" for m, k in ranked)
            out.append(f"On the benchmark functions (lowest mean): {listed}.")
        return " ".join(out)

    def markdown(self) -> str:
        """The report section's body."""
        parts = [
            f"Every method on HOSMC-NNA's Ŵ(0) tuning problem ({self.horizon:g} s horizon), "
            f"{self.budget} closed-loop evaluations each, {_seeds(self.seeds)}, the design as the "
            f"first evaluation; swarms and DE with {TUNING_POPSIZE} rows per iteration, CMA-ES "
            "with its default λ. The fitness is Σ ITAE_i/ITAE_i⁰ + 0.2 Σ TV_i/TV_i⁰ (lower is "
            "better): the untuned design scores n (1 + 0.2), 3.6 on the paper's arm.",
            "",
            self.tuning_table(),
        ]
        if self.functions:
            parts += [
                "",
                f"The Table 2 protocol (D = 10, 50 rows per iteration, 200 iterations, "
                f"{self.function_runs} runs) for every method:",
                "",
                self.functions_table(),
            ]
        parts += ["", "**What the numbers say.** " + self.verdict()]
        return "\n".join(parts)

    def to_json(self) -> dict[str, Any]:
        return {
            "budget": self.budget,
            "horizon": self.horizon,
            "seeds": self.seeds,
            "arms": self.arms,
            "methods": self.methods,
            "function_runs": self.function_runs,
            "runs": [asdict(r) for r in self.runs],
            "functions": [asdict(r) for r in self.functions],
            "verdict": self.verdict(),
        }

    def write(self, folder: str | Path) -> dict[str, Path]:
        """``tuners.json`` and ``tuners.md`` in ``folder`` (atomically)."""
        import json

        from hoctl._io import jsonable, output_folder, write_text

        folder = output_folder(folder)
        files = {"json": folder / "tuners.json", "markdown": folder / "tuners.md"}
        write_text(files["json"], json.dumps(jsonable(self.to_json()), indent=2) + "\n")
        write_text(files["markdown"], "# IPSO against CMA-ES and DE\n\n" + self.markdown()
                          + "\n")  # fmt: skip
        return files


# ---------------------------------------------------------------- the runs
def _problem(arm: str, horizon: float):
    from hoctl.scenario import Scenario
    from hoctl.tuning import TuningProblem

    if arm == "three_joint_arm":  # hoctl's reference scenario: the paper's setting
        scenario = Scenario(T=horizon)
    else:
        scenario = Scenario.for_robot(arm, T=horizon)
    return TuningProblem(scenario=scenario, late_start=scenario.late_window())


def _seeds(n: int) -> str:
    return f"{n} seed" if n == 1 else f"{n} seeds"


def _iterations(method: str, budget: int, popsize: int | None, dim: int) -> int:
    """The iterations ``budget`` evaluations allow ``method`` (probed on a cheap objective:
    the first population and the rows per iteration)."""
    from hoctl.optim import make_optimizer

    box = np.tile([-1.0, 1.0], (dim, 1))
    opt = make_optimizer(method, box, rng=0, max_iter=4, popsize=popsize,
                         x0=np.zeros((1, dim)))  # fmt: skip
    try:
        sizes = []
        for _ in range(2):
            rows = opt.ask()
            sizes.append(rows.shape[0])
            opt.tell(np.sum(rows**2, axis=1))
    finally:
        opt.close()
    first, per = sizes
    return max(1, (budget - first) // per)


def _tune_once(problem, method: str, seed: int, budget: int, popsize, max_iter: int):
    from hoctl.optim import make_optimizer

    x0 = problem.default_vector()[None, :]
    opt = make_optimizer(method, problem.bounds, rng=seed, max_iter=max_iter, popsize=popsize,
                         x0=x0)  # fmt: skip
    spent, best, to_target, sim = 0, math.inf, None, 0.0
    design = None
    t0 = time.perf_counter()
    try:
        while not opt.done and spent < budget:
            rows = opt.ask()
            if spent + rows.shape[0] > budget:
                break
            s0 = time.perf_counter()
            fit = problem.evaluate(rows).fitness
            sim += time.perf_counter() - s0
            if design is None:
                design = float(fit[0])  # the design is the first row of the first population
            opt.tell(fit)
            spent += rows.shape[0]
            best = min(best, float(np.min(np.where(np.isfinite(fit), fit, np.inf))))
            if to_target is None and best <= TARGET * design:
                to_target = spent
    finally:
        opt.close()
    return best, design, spent, to_target, time.perf_counter() - t0, sim


def compare_tuners(
    *,
    arms: Sequence[str] = DEFAULT_ARMS,
    methods: Sequence[str] = DEFAULT_METHODS,
    seeds: int = 5,
    budget: int = 600,
    horizon: float = 2.0,
    function_runs: int = 10,
    functions: Sequence[str] = ("f1", "f2", "f3", "f4", "f5"),
    progress: Callable[[str], Any] | None = None,
) -> TunerComparison:
    """Compare optimisers on the tuning problem and the benchmark functions.

    Args:
        arms: Robots (names or URDF paths) whose HOSMC-NNA Ŵ(0) is tuned.
        methods: Registered methods (:data:`hoctl.optim.METHODS`).
        seeds: Seeds per arm and method (0 … seeds − 1).
        budget: Closed-loop evaluations per run.
        horizon: The tuning scenario's length [s].
        function_runs: Runs per function and method of the Table 2 protocol (0: none).
        functions: The benchmark functions.
        progress: Called with a line before each arm and method.

    Returns:
        The :class:`TunerComparison`.
    """
    from hoctl.optim import METHODS, get_benchmark, minimize

    for m in methods:
        if m not in METHODS:
            raise InvalidParameterError(
                f"unknown method {m!r}; choose from {', '.join(sorted(METHODS))}, or register "
                "your own (hoctl.optim.register_method; on the command line, --import FILE)."
            )
    if int(seeds) < 1 or int(budget) < 10:
        raise InvalidParameterError("seeds must be >= 1 and budget >= 10 evaluations.")
    say = progress or (lambda msg: None)
    res = TunerComparison(budget=int(budget), horizon=float(horizon), seeds=int(seeds),
                          arms=list(arms), methods=list(methods),
                          function_runs=int(function_runs))  # fmt: skip
    problems = {arm: _problem(arm, horizon) for arm in arms}  # a bad arm refused up front
    for arm, problem in problems.items():
        # one untimed batch first: the arm's kernels bound, its design's baseline computed
        problem.evaluate(np.repeat(problem.default_vector()[None, :], TUNING_POPSIZE, axis=0))
        for method in methods:
            popsize = None if method == "cma" else TUNING_POPSIZE
            iters = _iterations(method, int(budget), popsize, problem.dim)
            say(f"tuners: {arm} {method} ({_seeds(int(seeds))} × {budget} evaluations)")
            for seed in range(int(seeds)):
                best, design, spent, hit, wall, sim = _tune_once(
                    problem, method, seed, int(budget), popsize, iters
                )
                res.runs.append(TunerRun(arm, method, seed, best, design, spent, hit, wall, sim))
    for name in functions if function_runs else ():
        b = get_benchmark(name)
        say(f"tuners: {b.name} ({function_runs} runs per method)")
        for method in methods:
            for r in range(int(function_runs)):
                t0 = time.perf_counter()
                out = minimize(b.fun, b.bounds(10), method=method, rng=r, maxiter=200,
                               popsize=50)  # fmt: skip
                res.functions.append(FunctionRun(b.name, method, r, float(out.fun), out.nfev,
                                                 time.perf_counter() - t0))  # fmt: skip
    return res
