"""The paper's claims and how hoctl measures each one.

Every function takes what a step of :func:`hoctl.paper.reproduce` computed and returns the
:class:`~hoctl.paper.report.Claim` rows (and, where the report shows a table, its Markdown). The
readings of vague claims are stated in docs/paper-mapping.md.
"""

from __future__ import annotations

from itertools import pairwise
from typing import Any

import numpy as np

from hoctl.paper.report import Claim

__all__ = [
    "OVERSHOOT_A2",
    "OVERSHOOT_TOL",
    "TUNED_ORDER",
    "comparison_claims",
    "convergence_claims",
    "dynamics_claim",
    "dynamics_errors",
    "overshoot_alternative",
    "robustness_claim",
    "table2_claims",
    "table2_markdown",
    "tuner_claim",
    "tuning_claim",
]

#: The paper's ranking, best first.
TUNED_ORDER = ("hosmc-nn-ipso", "hosmc-nn-pso", "hosmc-nna", "smc")


def _fmt(a) -> str:
    return "/".join(f"{float(x):.3g}" for x in np.atleast_1d(a))


# ---------------------------------------------------------------- §2 dynamics
def dynamics_errors(robot, samples: int, seed: int = 0) -> np.ndarray:
    """``(3,)`` largest ``|hoctl − closed form|`` of M, C q̇ and G over random states.

    Args:
        robot: The loaded paper arm.
        samples: Number of random states ``q ∈ [−π, π]³``, ``q̇ ∈ [−3, 3]³``.
        seed: Seed of the states.
    """
    from hoctl.paper.arm import closed_form

    rng = np.random.default_rng(seed)
    err = np.zeros(3)
    for _ in range(samples):
        q, dq = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-3, 3, 3)
        M, cdq, G = closed_form(q, dq)
        err = np.maximum(
            err,
            [
                np.abs(robot.mass_matrix(q) - M).max(),
                np.abs(robot.nonlinear_effects(q, dq) - robot.gravity(q) - cdq).max(),
                np.abs(robot.gravity(q) - G).max(),
            ],
        )
    return err


def dynamics_claim(err: np.ndarray, samples: int) -> Claim:
    """The arm's dynamics equal the closed form to 1e-9."""
    return Claim(
        "§2",
        "The arm's dynamics are the closed-form model M(q), C(q, q̇)q̇, G(q) (typos fixed)",
        f"max |hoctl − closed form| over {samples} random states: M {err[0]:.1e}, "
        f"Cq̇ {err[1]:.1e}, G {err[2]:.1e} (Pinocchio CRBA/RNEA on urdf/three_joint_arm.urdf)",
        bool(err.max() <= 1e-9),
    )


# ---------------------------------------------------------------- §6 Table 2
def table2_markdown(res, paper_values, reliable) -> str:
    """The Table 2 section: hoctl's best/mean/std beside the paper's means."""
    lines = [
        f"{res.protocol.runs} runs × {res.protocol.iters} iterations × {res.protocol.pop} "
        f"particles, D = {res.protocol.dim}, seed {res.protocol.seed} ({res.wall_s:.1f} s). "
        "The paper's f4/f5 rows are internally inconsistent (not reliable).\n",
        "| f | PSO best / mean / std | IPSO best / mean / std | IPSO (paper preset) mean "
        "| paper PSO mean | paper IPSO mean |",
        "|---|---|---|---|---|---|",
    ]
    for f in res.protocol.functions:
        p, i, s = res.stats(f, "pso"), res.stats(f, "ipso"), res.stats(f, "ipso-paper")
        tag = "" if reliable[f] else " (unreliable)"
        lines.append(
            f"| {f} | {p.best:.3g} / {p.mean:.3g} / {p.std:.3g} | {i.best:.3g} / {i.mean:.3g} / "
            f"{i.std:.3g} | {s.mean:.3g} | {paper_values[f]['pso']['mean']:.4g} | "
            f"{paper_values[f]['ipso']['mean']:.4g}{tag} |"
        )
    return "\n".join(lines)


def table2_claims(res) -> list[Claim]:
    """One row per benchmark function: IPSO's mean below standard PSO's (with the paired
    runs — the same seed for both — counted); and the paper's order of magnitude on f1 and f3."""
    out = []
    runs = res.protocol.runs
    for f in res.protocol.functions:
        ip, ps, pp = (res.stats(f, m) for m in ("ipso", "pso", "ipso-paper"))
        paired = int(np.sum(res.finals[f]["ipso"] < res.finals[f]["pso"]))
        ties = int(np.sum(res.finals[f]["ipso"] == res.finals[f]["pso"]))
        out.append(
            Claim(
                "§6, Table 2",
                f"IPSO's mean is better than standard PSO's on {f}",
                f"{runs} runs: IPSO mean {ip.mean:.3g} (std {ip.std:.2g}), PSO {ps.mean:.3g} "
                f"(std {ps.std:.2g}); IPSO better in {paired} of {runs} paired runs (same seed)"
                + (f", {ties} ties" if ties else "")
                + f"; the paper preset (IPSOOptions.paper()): mean {pp.mean:.3g}",
                bool(ip.mean < ps.mean),
                f"PSO's mean is lower by {100 * (1 - ps.mean / ip.mean):.2g} %"
                if ip.mean > 0 and ps.mean < ip.mean
                else "the two means are equal",
                {"ipso": ip.mean, "pso": ps.mean, "ipso-paper": pp.mean},
            )
        )
    f1, f3 = res.stats("f1", "ipso").mean, res.stats("f3", "ipso").mean
    out.append(
        Claim(
            "§6, Table 2",
            "IPSO reaches the paper's order of magnitude on f1 (mean 1.1e-17) and f3 (1.5e-9)",
            f"f1 mean {f1:.2g} (target ≤ 1e-12), f3 mean {f3:.2g} (target ≤ 1e-6)",
            bool(f1 <= 1e-12 and f3 <= 1e-6),
        )
    )
    return out


# ---------------------------------------------------------------- §6 tuning
def tuning_claim(
    optimizer: str, name: str, best: float, base: float, seeds: dict[int, float] | None = None
) -> Claim:
    """The tuned initial weights score better than the untuned network: the run used for the
    figures (``best``) and, given, every tuning seed's (``{seed: fitness}``)."""
    rel = "<" if best < base else "≥"
    measured = f"{name}: J = {best:.4f} {rel} J⁰ = {base:.4f}"
    ok = best < base
    if seeds:
        wins = sum(v < base for v in seeds.values())
        measured += (
            f"; the {len(seeds)} tuning seeds' weights: J {min(seeds.values()):.4f}–"
            f"{max(seeds.values()):.4f}, below J⁰ in {wins} of {len(seeds)}"
        )
        ok = ok and wins == len(seeds)
    return Claim(
        "§6",
        f"{optimizer.upper()}-tuned initial weights improve on the untuned network (fitness)",
        measured,
        bool(ok),
        "" if ok else f"{name}'s tuned fitness is not below the untuned network's {base:.4f}",
    )


def tuner_claim(ipso: dict[int, float], pso: dict[int, float]) -> Claim:
    """§6's argument for IPSO over PSO in the tuning: at the same budget, IPSO's tuned initial
    weights score a lower fitness, on every tuning seed (``{seed: fitness}`` of each)."""
    seeds = sorted(ipso)
    wins = [s for s in seeds if ipso[s] < pso[s]]
    mi, mp = float(np.mean([ipso[s] for s in seeds])), float(np.mean([pso[s] for s in seeds]))
    si, sp = float(np.std([ipso[s] for s in seeds])), float(np.std([pso[s] for s in seeds]))
    return Claim(
        "§6",
        "IPSO tunes the network's initial weights better than PSO (lower fitness, same budget)",
        f"{len(seeds)} tuning seeds, 50 particles × 200 iterations each: IPSO better on "
        f"{len(wins)} of {len(seeds)}; fitness IPSO {mi:.4f} ± {si:.4f}, PSO {mp:.4f} ± {sp:.4f} "
        "(mean ± std over the seeds)",
        len(wins) == len(seeds),
        f"PSO is better on seeds {', '.join(str(s) for s in seeds if s not in wins)}; the "
        f"difference of the means ({abs(mi - mp):.4f}) is below the spread between seeds "
        f"({max(si, sp):.4f})"
        if abs(mi - mp) < max(si, sp)
        else f"PSO is better on seeds {', '.join(str(s) for s in seeds if s not in wins)}",
        {"ipso": mi, "pso": mp},
    )


# ---------------------------------------------------------------- §7 comparison
def comparison_claims(results: dict[str, Any], late_start: float = 2.0) -> list[Claim]:
    """The claims of §7 on the four controllers' results (keys: :data:`TUNED_ORDER`)."""
    from hoctl import metrics

    order = list(TUNED_ORDER)
    late = {k: metrics.max_abs_error(v, late_start) for k, v in results.items()}
    rmse = {k: metrics.rmse(v) for k, v in results.items()}
    tv = {k: metrics.tv_rate(v, late_start) for k, v in results.items()}
    settle = {k: metrics.settling_time(v, 1e-3) for k, v in results.items()}
    itae = {k: metrics.itae(v) for k, v in results.items()}
    mx = [float(np.max(late[k])) for k in order]
    worst = min(float(np.min(tv["smc"] / np.maximum(tv[k], 1e-300))) for k in order[:3])
    st = {k: float(np.max(settle[k])) for k in order}
    return [
        Claim(
            "§7, Fig. 5",
            "Late-stage tracking error: HOSMC-NN-IPSO ≤ HOSMC-NN-PSO ≤ HOSMC-NNA ≤ SMC",
            f"max |e| for t ≥ {late_start:g} s (max over joints): "
            + ", ".join(f"{k} {v:.2g}" for k, v in zip(order, mx, strict=True)),
            bool(mx[0] <= mx[1] <= mx[2] <= mx[3]),
            _order_why(dict(zip(order, mx, strict=True)), "late max |e|"),
            dict(zip(order, mx, strict=True)),
            "rad",
        ),
        Claim(
            "§7, Fig. 5",
            "Whole-run tracking (ITAE, every joint): "
            "HOSMC-NN-IPSO ≤ HOSMC-NN-PSO ≤ HOSMC-NNA ≤ SMC",
            "ITAE [rad·s²]: " + ", ".join(f"{k} {_fmt(itae[k])}" for k in order),
            all(bool(np.all(itae[a] <= itae[b])) for a, b in pairwise(order)),
            _joint_order_why(itae, "ITAE"),
            {k: float(np.sum(itae[k])) for k in order},
            "rad·s²",
        ),
        Claim(
            "§7, Fig. 7",
            "The HOSMC controllers' control input is smooth after 2 s, unlike SMC's",
            f"TV rate of τ for t ≥ {late_start:g} s: SMC {_fmt(tv['smc'])} N·m/s; "
            f"HOSMC-NNA {_fmt(tv['hosmc-nna'])}, HOSMC-NN-PSO {_fmt(tv['hosmc-nn-pso'])}, "
            f"HOSMC-NN-IPSO {_fmt(tv['hosmc-nn-ipso'])}: at least {worst:.0f}× smoother "
            "(criterion ≥ 100×)",
            bool(worst >= 100),
            f"the least smooth HOSMC variant is only {worst:.0f}× smoother than SMC",
            {k: float(np.max(tv[k])) for k in order},
            "N·m/s",
        ),
        Claim(
            "§7, Fig. 5",
            "HOSMC-NNA and the tuned variants track better than SMC (smaller error)",
            "RMSE: " + ", ".join(f"{k} {_fmt(rmse[k])}" for k in order),
            all(bool(np.all(rmse[k] <= rmse["smc"])) for k in order[:3]),
            next(
                (
                    f"{k}'s RMSE on joint {j + 1} ({float(np.max(rmse[k][..., j])):.3g} rad) "
                    f"exceeds SMC's ({float(np.max(rmse['smc'][..., j])):.3g} rad)"
                    for k in order[:3]
                    for j in range(np.shape(rmse[k])[-1])
                    if np.any(rmse[k][..., j] > rmse["smc"][..., j])
                ),
                "",
            ),
            {k: float(np.max(rmse[k])) for k in order},
            "rad",
        ),
        Claim(
            "§7, Fig. 4",
            "The HOSMC controllers complete tracking within 2 s",
            "settling time (|e| ≤ 1e-3 rad for good, max over joints): "
            + ", ".join(f"{k} {v:.2f} s" for k, v in st.items()),
            all(st[k] <= 2.0 for k in order[:3]),
            "a HOSMC variant settles after 2 s",
            dict(st),
            "s",
        ),
    ]


def convergence_claims(results: dict[str, Any], robot, band: float = 0.05) -> list[Claim]:
    """§7's claims on how fast each controller converges, on the four controllers' results
    (keys: :data:`TUNED_ORDER`) and the plant ``robot``: joint 1's settling time and overshoot
    (Figs. 4a, 5a), the PSO-vs-IPSO error on joint 2 (Fig. 5b), the control input's
    convergence (Fig. 7). One run each; the readings are in docs/paper-mapping.md."""
    from hoctl import metrics

    order = list(TUNED_ORDER)
    best = order[0]
    settle = {k: metrics.settling_time(results[k], 1e-3) for k in order}
    over = {k: metrics.overshoot(results[k]) for k in order}
    rmse = {k: metrics.rmse(results[k]) for k in order}
    # the four runs share the reference torque (same reference, disturbance and plant), unless
    # one stopped early (a divergence)
    tau_ref = metrics.reference_torque(results[best], robot)

    def shared(k):
        return tau_ref if results[k].tau.shape == tau_ref.shape else None

    conv = {
        k: float(np.max(metrics.input_convergence_time(results[k], robot, band, shared(k))))
        for k in order
    }
    s1 = {k: float(settle[k][0]) for k in order}
    o1 = {k: float(over[k][0]) for k in order}
    first = min(order, key=lambda k: s1[k])
    least = min(order, key=lambda k: o1[k])
    ratio = float(rmse["hosmc-nn-pso"][1] / rmse[best][1])
    quickest = min(order, key=lambda k: conv[k])

    def listing(values, unit, fmt=".3g"):
        return ", ".join(f"{k} {values[k]:{fmt}}{unit}" for k in order)

    return [
        Claim(
            "§7, Fig. 5a",
            "HOSMC-NN-IPSO's error of q1 converges to zero faster than the other controllers'",
            "joint 1's settling time (|e1| ≤ 1e-3 rad for good): " + listing(s1, " s", ".3f"),
            first == best,
            f"{first} settles joint 1 first ({s1[first]:.3f} s against {s1[best]:.3f} s)",
            s1,
            "s",
        ),
        Claim(
            "§7, Figs. 4a, 5a",
            "HOSMC-NN-IPSO reduces the maximum overshoot (joint 1)",
            "joint 1's overshoot (largest excursion of e1 past zero; equal within "
            f"{OVERSHOOT_TOL:g} rad) [rad]: " + listing(o1, ""),
            o1[best] <= o1[least] + OVERSHOOT_TOL,
            f"{least} overshoots least ({o1[least]:.2g} rad against {o1[best]:.2g} rad): "
            + (
                "its switching term brings e1 to the surface without crossing zero"
                if least == "smc"
                else "a smaller overshoot than the tuned network's"
            ),
            o1,
            "rad",
        ),
        Claim(
            "§7, Fig. 5b",
            'HOSMC-NN-PSO\'s tracking error is significantly larger ("by 0.45") than '
            "HOSMC-NN-IPSO's (joint 2)",
            f"joint 2's RMSE: hosmc-nn-pso {rmse['hosmc-nn-pso'][1]:.4g} rad, hosmc-nn-ipso "
            f"{rmse[best][1]:.4g} rad: ratio {ratio:.4f} (read as 45 % larger: ≥ 1.45)",
            ratio >= 1.45,
            _pso_why(ratio),
            {k: float(rmse[k][1]) for k in order},
            "rad",
        ),
        Claim(
            "§7, Fig. 7",
            "HOSMC-NN-IPSO's control input converges faster than the others' and settles within "
            "2 s",
            f"the time after which |τ − τ_ref| stays within {100 * band:g} % of max |τ_ref| "
            "(τ_ref: the torque that holds the arm on the reference; max over joints): "
            + listing(conv, " s", ".3f"),
            quickest == best and conv[best] <= 2.0,
            f"{quickest} settles first ({conv[quickest]:.3f} s against {conv[best]:.3f} s)"
            if quickest != best
            else f"it settles only after {conv[best]:.3f} s",
            conv,
            "s",
        ),
    ]


#: Overshoots closer than this are equal [rad] (a run that does not cross zero leaves round-off).
OVERSHOOT_TOL = 1e-6
#: The homogeneous law's damping gain a2 of the documented change for the overshoot claim (the
#: paper scenario's: 15): more damping of the error's approach, at the cost of a slower approach.
OVERSHOOT_A2 = 25.0


def overshoot_alternative(scenario, robot, smc_result) -> str:
    """The paper scenario with the HOSMC controllers' ``a2`` raised to :data:`OVERSHOOT_A2`:
    their joint 1's overshoot and settling time beside SMC's (the run that makes "reduces the
    maximum overshoot" hold, and what it costs)."""
    from hoctl import metrics

    params = {k: {**scenario.controller_params.get(k, {}), "a2": OVERSHOOT_A2}
              for k in TUNED_ORDER[:3]}  # fmt: skip
    sc = scenario.replace(controller_params={**scenario.controller_params, **params})
    runs = {k: sc.run(k, robot) for k in TUNED_ORDER[:3]}
    runs["smc"] = smc_result
    over = {k: float(metrics.overshoot(v)[0]) for k, v in runs.items()}
    settle = {k: float(metrics.settling_time(v, 1e-3)[0]) for k, v in runs.items()}
    holds = over[TUNED_ORDER[0]] <= min(over.values()) + OVERSHOOT_TOL
    return (
        f"with a2 = {OVERSHOOT_A2:g} (paper: 15) for the three HOSMC controllers, joint 1's "
        "overshoot is "
        + ", ".join(f"{k} {over[k]:.2g} rad" for k in TUNED_ORDER)
        + (" — the claim holds" if holds else " — it still does not hold")
        + "; joint 1 then settles in "
        + ", ".join(f"{k} {settle[k]:.3f} s" for k in TUNED_ORDER)
    )


def _order_why(values: dict[str, float], what: str) -> str:
    """Where the paper's order (:data:`TUNED_ORDER`, smallest first) breaks."""
    for a, b in pairwise(TUNED_ORDER):
        if not values[a] <= values[b]:
            return f"{b}'s {what} ({values[b]:.3g}) is below {a}'s ({values[a]:.3g})"
    return ""


def _joint_order_why(per_joint: dict[str, np.ndarray], what: str) -> str:
    """Where the paper's order breaks on the first joint that breaks it."""
    for j in range(np.shape(per_joint[TUNED_ORDER[0]])[-1]):
        why = _order_why({k: float(np.max(per_joint[k][..., j])) for k in TUNED_ORDER},
                         f"joint {j + 1} {what}")  # fmt: skip
        if why:
            return why
    return ""


def _pso_why(ratio: float) -> str:
    """Why HOSMC-NN-PSO's error is not 45 % above HOSMC-NN-IPSO's (``ratio``: PSO / IPSO)."""
    if abs(ratio - 1.0) < 0.02:
        return (
            f"the two tuned initial weights give errors within {abs(ratio - 1) * 100:.2g} % of "
            "each other: the online weight law, the same for both, soon forgets where it started"
        )
    if ratio < 1.0:
        return f"HOSMC-NN-PSO's error is the smaller one ({ratio:.3g} × HOSMC-NN-IPSO's)"
    return f"HOSMC-NN-PSO's error is larger by {100 * (ratio - 1):.2g} % only"


# ---------------------------------------------------------------- §8 robustness
def robustness_claim(result, best: str = "hosmc-nn-ipso", baseline: str = "smc") -> Claim:
    """§8's "the system is more robust than other controllers", read (docs/paper-mapping.md) as
    the comparison the paper's argument rests on, against SMC, over a study's sampled plants:
    ``best`` succeeds at least as often as ``baseline`` and its median late error is smaller.
    The other controllers' values are shown beside it."""
    summ = result.summary()
    b, s = summ[best], summ[baseline]
    n = len(result.samples)
    rows = "; ".join(
        f"{c} {summ[c]['success']}/{n}, median {summ[c]['median_max_error_late']:.2g} rad, "
        f"95th pct {summ[c]['p95_max_error_late']:.2g} rad"
        for c in result.controllers
    )
    return Claim(
        "§8",
        "HOSMC-NN-IPSO holds its tracking under model error and disturbance better than SMC "
        '("the system is more robust than other controllers")',
        f"{n} sampled plants (seed {result.seed}; masses, payload, disturbance, friction, rotor "
        f"inertias, initial error): success (no divergence, late max |e| ≤ "
        f"{result.success_bound:g} rad) and late max |e|: {rows}",
        bool(
            b["success"] >= s["success"] and b["median_max_error_late"] < s["median_max_error_late"]
        ),
    )
