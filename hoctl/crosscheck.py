"""Sim-to-sim crosscheck: the same controllers, designed on the robot's URDF, run on hoctl's
Pinocchio plant and on a MuJoCo plant (MuJoCo's model of the same URDF, or somebody else's MJCF
of the arm), side by side, with a verdict per claim.

:func:`crosscheck` runs the scenario's controllers on both plants and checks, each as a verdict
that holds or not with what was measured:

- each controller stays within its tracking bound on both plants (late max error; the any-arm
  bounds: 1e-3 rad for the HOSMC family, 1e-2 for the others, or one given bound);
- no run diverges or meets a joint limit, on either plant;
- the ranking of the controllers by late error, and by chattering (late torque variation), is
  the same on both plants (values within a factor 2 of each other count as a tie);
- hosmc-nna chatters less than smc on both plants (when both run).

With ``out`` it writes ``crosscheck.md``, a self-contained ``crosscheck.html``,
``crosscheck.json``, the figures (``crosscheck_error.png``: each controller's error on both
plants; ``crosscheck_difference.png``: ``max_j |q_pinocchio − q_mujoco|`` over time) and every
result (``results/pinocchio/NAME.npz``, ``results/mujoco/NAME.npz``).
"""

from __future__ import annotations

import base64
import html
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError

__all__ = ["CrossCheck", "Verdict", "crosscheck", "tracking_bound"]

#: The ranking is compared only between values more than this factor apart.
TIE_FACTOR = 2.0


@dataclass(frozen=True)
class Verdict:
    """One claim checked on both plants: the claim, whether it holds, what was measured."""

    claim: str
    holds: bool
    measured: str


@dataclass
class CrossCheck:
    """What :func:`crosscheck` measured.

    Attributes:
        scenario: The scenario's description.
        plants: The two plants' labels (hoctl's first).
        results: Per controller, ``(result on hoctl's plant, result on MuJoCo)``.
        metrics: Per controller, the two results' :func:`hoctl.metrics.summary`.
        difference: Per controller, ``(n,)`` the largest ``|q_pinocchio − q_mujoco|`` [rad or m]
            over the run (over the shorter of the two when one diverged).
        verdicts: The claims.
        notes: What the MuJoCo plant said about its model (mapping, offsets, inertia).
        files: The files written, by kind.
    """

    scenario: dict[str, Any]
    plants: tuple[str, str]
    results: dict[str, tuple[Any, Any]]
    metrics: dict[str, tuple[dict, dict]]
    difference: dict[str, np.ndarray]
    verdicts: list[Verdict]
    notes: list[str] = field(default_factory=list)
    files: dict[str, str] = field(default_factory=dict)

    @property
    def n_holding(self) -> int:
        """How many verdicts hold."""
        return sum(v.holds for v in self.verdicts)


def tracking_bound(controller: str) -> float:
    """The late-error bound of the any-arm test [rad or m]: 1e-3 for the HOSMC family, 1e-2
    for the others."""
    return 1e-3 if controller.startswith("hosmc") else 1e-2


def _late(metrics: dict) -> float:
    return float(np.max(np.asarray(metrics["max_error_late"])))


def _tv(metrics: dict) -> float:
    return float(np.max(np.asarray(metrics["tv_rate_late"])))


def _same_order(values_a: dict[str, float], values_b: dict[str, float]) -> tuple[bool, list]:
    """Whether every pair ordered clearly (over :data:`TIE_FACTOR`) on both plants is ordered
    the same way; the pairs that flip."""
    names = list(values_a)
    flips = []
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            pa, pb = values_a[a], values_a[b]
            ma, mb = values_b[a], values_b[b]
            clear = max(pa, pb) > TIE_FACTOR * min(pa, pb) and max(ma, mb) > TIE_FACTOR * min(
                ma, mb
            )
            if clear and (pa < pb) != (ma < mb):
                flips.append((a, b))
    return not flips, flips


def _ranking(values: dict[str, float]) -> str:
    return " < ".join(sorted(values, key=values.get))


def _verdicts(names, metrics, results, bound, unit: str = "rad") -> list[Verdict]:
    out = []
    for name in names:
        b = tracking_bound(name) if bound is None else bound
        pin, mj = (_late(m) for m in metrics[name])
        out.append(
            Verdict(
                f"{name} stays within {b:g} {unit} on both plants",
                pin <= b and mj <= b,
                f"late max error {pin:.3g} (hoctl) and {mj:.3g} (MuJoCo)",
            )
        )
    bad = [
        f"{name} on {'hoctl' if k == 0 else 'MuJoCo'}"
        for name in names
        for k, r in enumerate(results[name])
        if np.any(r.diverged) or np.any(r.limits_violated)
    ]
    out.append(
        Verdict(
            "no run diverges or meets a joint limit on either plant",
            not bad,
            "none" if not bad else ", ".join(bad),
        )
    )
    if len(names) > 1:
        for what, key in (("late error", _late), ("chattering (late torque variation)", _tv)):
            a = {n: key(metrics[n][0]) for n in names}
            b = {n: key(metrics[n][1]) for n in names}
            same, flips = _same_order(a, b)
            measured = f"hoctl: {_ranking(a)}; MuJoCo: {_ranking(b)}"
            if flips:
                measured += "; flipped: " + ", ".join(f"{x}/{y}" for x, y in flips)
            out.append(
                Verdict(f"the ranking of the controllers by {what} is the same", same, measured)
            )
    if "smc" in names and "hosmc-nna" in names:
        ratios = [_tv(metrics["smc"][k]) / max(_tv(metrics["hosmc-nna"][k]), 1e-300)
                  for k in (0, 1)]  # fmt: skip
        out.append(
            Verdict(
                "hosmc-nna chatters less than smc on both plants",
                min(ratios) > 1.0,
                f"smc's late torque variation is {ratios[0]:.3g}× hosmc-nna's (hoctl), "
                f"{ratios[1]:.3g}× (MuJoCo)",
            )
        )
    return out


def crosscheck(
    scenario,
    *,
    controllers=None,
    plant=None,
    out: str | os.PathLike | None = None,
    bound: float | None = None,
    progress=None,
) -> CrossCheck:
    """Run ``controllers`` (default: the scenario's) of ``scenario`` on hoctl's Pinocchio plant
    and on a MuJoCo plant; with ``out``, write the report (see the module's description).

    Args:
        scenario: The :class:`~hoctl.Scenario` (its plant choice is the MuJoCo side when it is a
            MuJoCo plant).
        controllers: Controller names.
        plant: The MuJoCo side, a :class:`~hoctl.scenario.PlantChoice` (default: the scenario's
            if it is MuJoCo's, else MuJoCo's model of the robot's URDF).
        out: Output folder, or ``None`` (nothing written).
        bound: One late-error bound [rad or m] for every controller (default: per controller,
            :func:`tracking_bound`).
        progress: Called with a line of progress.

    Raises:
        HoctlError: The MuJoCo side is not a MuJoCo plant; an unwritable output folder.
    """
    from hoctl.scenario import PlantChoice

    names = list(controllers or scenario.controllers)
    if not names:
        raise HoctlError("no controllers to crosscheck.")
    from hoctl.controllers.registry import check_known

    check_known(names)  # before the first progress line
    mj_choice = plant or (scenario.plant if scenario.plant.kind == "mujoco" else None)
    mj_choice = mj_choice or PlantChoice(kind="mujoco")
    if not isinstance(mj_choice, PlantChoice) or mj_choice.kind != "mujoco":
        raise InvalidParameterError(
            "a crosscheck compares hoctl's plant with a MuJoCo plant: give --plant mujoco or "
            "mujoco:FILE.xml."
        )
    if bound is not None and not (np.isfinite(bound) and bound > 0):
        raise InvalidParameterError(f"the bound must be > 0 [rad or m], got {bound!r}.")
    out_dir = Path(out) if out is not None else None
    if out_dir is None:
        return _crosscheck(scenario, names, mj_choice, None, bound, progress)
    from hoctl._io import output_folder, output_lock

    output_folder(out_dir)
    with output_lock(out_dir, "hoctl crosscheck (--out)"):
        return _crosscheck(scenario, names, mj_choice, out_dir, bound, progress)


def _crosscheck(scenario, names, mj_choice, out_dir, bound, progress) -> CrossCheck:
    """:func:`crosscheck` with its arguments checked (``out_dir`` locked, or ``None``)."""
    from hoctl import metrics as m
    from hoctl.scenario import PlantChoice

    robot = scenario.load_robot()
    theirs = scenario.replace(plant=mj_choice)
    same = None
    if scenario.friction_compensation == "auto":
        # one controller on both plants: the compensation MuJoCo's friction admits
        same = "on" if theirs.compensates_friction(robot) else "off"
        theirs = theirs.replace(friction_compensation=same)
    ours = theirs.replace(plant=PlantChoice())
    mujoco_plant = theirs.make_plant(robot)
    notes = list(mujoco_plant.notes)
    if same == "off" and scenario.replace(plant=PlantChoice()).compensates_friction(robot):
        notes.append(
            "friction compensation: off on both plants (auto: MuJoCo's frictionloss is a "
            "constraint, against which the smooth compensation's slope at rest is a negative "
            "damping; the same controllers run on both sides)"
        )
    results, summaries, difference = {}, {}, {}
    for name in names:
        pair = []
        for label, sc in (("hoctl's plant", ours), ("MuJoCo", theirs)):
            if progress is not None:
                progress(f"simulating {name} on {label}")
            pair.append(sc.run(name, robot=robot))
        results[name] = tuple(pair)
        # each run's own late window (a run that diverged ends early: half of what it ran)
        summaries[name] = tuple(
            m.summary(r, late_start=scenario.late_window(float(r.t[-1]))) for r in pair
        )
        k = min(pair[0].t.size, pair[1].t.size)
        difference[name] = np.abs(pair[0].q[:k] - pair[1].q[:k]).max(axis=0)
    check = CrossCheck(
        scenario=scenario.describe(),
        plants=("pinocchio", mj_choice.label),
        results=results,
        metrics=summaries,
        difference=difference,
        verdicts=_verdicts(
            names, summaries, results, bound, m.unit_label("max_error_late", robot.joint_types)
        ),
        notes=notes,
    )
    if out_dir is not None:
        _write(check, out_dir, robot, mujoco_plant, progress)
    return check


# ---------------------------------------------------------------- the report
def _table_md(check: CrossCheck) -> str:
    head = (
        "| controller | late max error, hoctl | late max error, MuJoCo | rmse, hoctl | rmse, "
        "MuJoCo | late torque variation, hoctl [N·m/s] | late torque variation, MuJoCo [N·m/s] "
        "| max \\|q_hoctl − q_MuJoCo\\| |\n|---|" + "---:|" * 7 + "\n"
    )
    rows = ""
    for name, (a, b) in check.metrics.items():
        cells = [
            _late(a), _late(b), float(np.max(a["rmse"])), float(np.max(b["rmse"])), _tv(a),
            _tv(b), float(np.max(check.difference[name])),
        ]  # fmt: skip
        rows += f"| {name} | " + " | ".join(f"{c:.3g}" for c in cells) + " |\n"
    return head + rows


def _markdown(check: CrossCheck, plant_line: str) -> str:
    lines = [
        "# Crosscheck: hoctl's Pinocchio plant against MuJoCo",
        "",
        f"Scenario: {check.scenario.get('name')} on {check.scenario.get('robot')}, "
        f"uncertainty {check.scenario.get('uncertainty')}, T = {check.scenario.get('T')} s. "
        "The controllers are designed on the robot's URDF; only the plant differs.",
        "",
        f"- hoctl: {check.results[next(iter(check.results))][0].meta['integrator']} on "
        "Pinocchio's dynamics of the URDF",
        f"- MuJoCo: {plant_line}",
        "",
        f"## Verdicts ({check.n_holding} of {len(check.verdicts)} hold)",
        "",
        "| | claim | measured |",
        "|---|---|---|",
    ]
    for v in check.verdicts:
        mark = "holds" if v.holds else "does not hold"
        measured = v.measured.replace("|", "\\|")
        claim = v.claim.replace("|", "\\|")
        lines.append(f"| {mark} | {claim} | {measured} |")
    lines += ["", "## Metrics (largest over the joints, units of the joints)", "", _table_md(check)]
    if check.notes:
        lines += ["## The MuJoCo model", ""] + [f"- {n}" for n in check.notes] + [""]
    lines += [
        "## Figures",
        "",
        "![errors](crosscheck_error.png)",
        "",
        "![difference](crosscheck_difference.png)",
        "",
    ]
    return "\n".join(lines)


def _html(md: str, figures: list[tuple[str, Path]]) -> str:
    from hoctl._markdown import STYLE, markdown_html

    body = []
    for block in md.split("\n## "):
        title, _, rest = block.partition("\n")
        if title.startswith("# "):
            body.append(f"<h1>{html.escape(title[2:])}</h1>{markdown_html(rest)}")
        elif title != "Figures":
            body.append(f"<h2>{html.escape(title)}</h2>{markdown_html(rest)}")
    figs = "".join(
        f"<figure><img alt='{html.escape(cap)}' src='data:image/png;base64,"
        f"{base64.b64encode(p.read_bytes()).decode()}'><figcaption>{html.escape(cap)}"
        "</figcaption></figure>"
        for cap, p in figures
    )
    style = STYLE + "td:first-child{white-space:nowrap}"
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>hoctl crosscheck</title>"
        f"<style>{style}</style></head><body>{''.join(body)}<h2>Figures</h2>{figs}</body></html>"
    )


def _figures(check: CrossCheck, plt, unit: str = "rad"):
    from hoctl.viz.colors import assign_colors

    names = list(check.results)
    colors = dict(zip(names, assign_colors(names), strict=True))
    fig1, ax1 = plt.subplots(figsize=(9, 4.5))
    fig2, ax2 = plt.subplots(figsize=(9, 4.5))
    for name in names:
        a, b = check.results[name]
        for r, style, where in ((a, "-", "hoctl"), (b, "--", "MuJoCo")):
            err = np.abs(r.q - r.q_ref).max(axis=1)
            ax1.semilogy(r.t, np.maximum(err, 1e-12), style, color=colors[name], lw=1.2,
                         label=f"{name} ({where})")  # fmt: skip
        k = min(a.t.size, b.t.size)
        diff = np.abs(a.q[:k] - b.q[:k]).max(axis=1)
        ax2.semilogy(a.t[:k], np.maximum(diff, 1e-16), color=colors[name], lw=1.2, label=name)
    ax1.set(xlabel="t [s]", ylabel=f"max_j |q_j − q_d,j| [{unit}]",
            title="Tracking error: hoctl's plant (solid) and MuJoCo (dashed)")  # fmt: skip
    ax2.set(xlabel="t [s]", ylabel=f"max_j |q_hoctl − q_MuJoCo| [{unit}]",
            title="Difference of the joint trajectories between the two plants")  # fmt: skip
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, ncol=2)
    fig1.tight_layout()
    fig2.tight_layout()
    return [("crosscheck_error", fig1), ("crosscheck_difference", fig2)]


def _write(check: CrossCheck, out: Path, robot, mujoco_plant, progress) -> None:
    """Every artefact built in memory, then each file written atomically."""
    from hoctl._io import jsonable, write_text
    from hoctl.sim.plant import plant_summary
    from hoctl.viz import plots

    if progress is not None:
        progress("plotting the figures")
    plt = plots._pyplot()
    from hoctl.metrics import unit_label

    figures = _figures(check, plt, unit_label("max_error_late", robot.joint_types))
    md = _markdown(check, plant_summary(mujoco_plant.describe()))
    data = {
        "scenario": check.scenario,
        "plants": list(check.plants),
        "mujoco_plant": mujoco_plant.describe(),
        "verdicts": [vars(v) for v in check.verdicts],
        "metrics": {n: {"hoctl": a, "mujoco": b} for n, (a, b) in check.metrics.items()},
        "difference": {n: d.tolist() for n, d in check.difference.items()},
    }
    js = json.dumps(jsonable(data), indent=2, allow_nan=False)
    files = check.files
    for name, (a, b) in check.results.items():
        files[f"result:pinocchio:{name}"] = str(
            a.save(out / "results" / "pinocchio" / f"{name}.npz")
        )
        files[f"result:mujoco:{name}"] = str(b.save(out / "results" / "mujoco" / f"{name}.npz"))
    written = []
    for stem, fig in figures:
        path = plots.save_figure(fig, out / f"{stem}.png")
        files[f"{stem}.png"] = str(path)
        written.append((stem.replace("_", " "), Path(path)))
        plt.close(fig)
    files["crosscheck.md"] = str(write_text(out / "crosscheck.md", md))
    files["crosscheck.html"] = str(write_text(out / "crosscheck.html", _html(md, written)))
    files["crosscheck.json"] = str(write_text(out / "crosscheck.json", js))
