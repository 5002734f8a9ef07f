"""Compare controllers on one scenario: results, the paper's figures, a metrics table, playback."""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError

__all__ = ["FIGURE_NAMES", "Comparison", "compare", "metrics_table"]

#: Metrics of the comparison table (per joint).
TABLE_METRICS = (
    "rmse",
    "max_error_late",
    "itae",
    "settling_time",
    "tv_rate_late",
    "hf_ratio_late",
    "effort",
)


@dataclass
class Comparison:
    """Results of several controllers on one scenario.

    Attributes:
        scenario: The scenario's description.
        results: Controller name → :class:`~hoctl.sim.SimResult`.
        metrics: Controller name → :func:`hoctl.metrics.summary`.
        files: What was written (kind → path).
    """

    scenario: dict[str, Any]
    results: dict[str, Any]
    metrics: dict[str, dict[str, Any]]
    files: dict[str, str] = field(default_factory=dict)


#: The file names of :func:`compare`'s joint figures (without ``paper_figures``), by kind.
FIGURE_NAMES = {"position": "joint_positions", "error": "joint_errors",
                "velocity": "joint_velocities", "torque": "joint_torques"}  # fmt: skip


def metrics_table(comparison: Comparison, fmt: str = "md") -> str:
    """The metrics with their units: Markdown (``fmt="md"``) one row per controller and one
    column per metric, the largest value over the joints (the per-joint values are in the CSV and
    the JSON) — over the revolute and the prismatic joints separately, each in its unit, for an
    arm that has both; CSV one row per controller and metric, with its unit (``rad;rad;m`` one
    per joint when the joints' types give different ones) and a column per joint."""
    from hoctl.metrics import joint_units, result_joint_types

    names = list(comparison.results)
    first = next(iter(comparison.results.values()))
    joints = first.meta.get("joint_names") or [f"joint{j + 1}" for j in range(first.n)]
    types = result_joint_types(first)
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["controller", "metric", "unit", *joints])
        for name in names:
            m = comparison.metrics[name]
            for key in TABLE_METRICS:
                values = [float(v) for v in np.asarray(m[key]).ravel()]
                units = list(dict.fromkeys(joint_units(key, types)))
                unit = units[0] if len(units) == 1 else ";".join(joint_units(key, types))
                w.writerow([name, key, unit, *values])
        return buf.getvalue()
    groups = {}  # joint kind -> the joints' indices
    for j, jt in enumerate(types):
        groups.setdefault("prismatic" if jt == "prismatic" else "revolute", []).append(j)
    cols = [
        (key, idx, joint_units(key, [kind])[0])
        for key in TABLE_METRICS
        for kind, idx in groups.items()
    ]
    merged = {}  # a metric whose unit is the same on every kind (s, 1): one column
    for key, idx, unit in cols:
        merged.setdefault((key, unit), []).extend(idx)
    cols = [(key, idx, unit) for (key, unit), idx in merged.items()]

    def label(name: str) -> str:
        r = comparison.results[name]
        if r.diverged:
            return f"{name} **(diverged at t = {float(np.nanmin(r.diverged_at)):.4g} s)**"
        return f"{name} **(left its joint limits)**" if r.limits_violated else name

    # a path of the tool (circle, line): its error leads the table, in mm and degrees
    cartesian = (comparison.scenario or {}).get("reference_kind") in ("circle", "line")
    tool = [("tool rmse [mm]", "ee_rmse", 1e3), ("tool late max [mm]", "ee_max_error_late", 1e3),
            ("tool orientation late max [deg]", "ee_orientation_max_error_late",
             180.0 / np.pi)] if cartesian else []  # fmt: skip
    head = (
        "| controller | "
        + " | ".join([t for t, _, _ in tool] + [f"{k} [{u}]" for k, _, u in cols])
        + " |\n"
    )
    head += "|---|" + "---:|" * (len(tool) + len(cols)) + "\n"
    rows = "".join(
        f"| {label(name)} | "
        + " | ".join(
            [f"{float(np.max(comparison.metrics[name][k])) * f:.4g}" for _, k, f in tool]
            + [
                f"{float(np.max(np.asarray(comparison.metrics[name][key])[..., idx])):.4g}"
                for key, idx, _ in cols
            ]
        )
        + " |\n"
        for name in names
    )
    from hoctl.sim.plant import plant_summary

    if len(groups) == 1:
        note = f"\nlargest over the joints ({', '.join(joints)}); per joint: metrics.csv\n"
    else:
        over = " and ".join(
            f"the {kind} joints ({', '.join(joints[j] for j in idx)}) in "
            f"{joint_units('rmse', [kind])[0]}"
            for kind, idx in groups.items()
        )
        note = f"\nlargest over {over}, each in its unit; per joint: metrics.csv\n"
    note += f"\nplant: {plant_summary(first.meta.get('plant'))}\n"
    return head + rows + note


def compare(
    scenario,
    *,
    controllers=None,
    out: str | os.PathLike | None = None,
    formats=("png",),
    playback: bool = True,
    robot=None,
    progress=None,
    paper_figures: bool = False,
) -> Comparison:
    """Run ``controllers`` (default: the scenario's) on ``scenario``; with ``out``, write the
    results (``results/NAME.npz``), the figures — ``joint_positions``, ``joint_errors``,
    ``joint_velocities``, ``joint_torques`` titled by quantity and robot (with ``paper_figures``,
    the paper's Figures 4–7 as ``figure4``–``figure7``), ``tool_error`` and ``tool_path`` (the
    tool frame's position error and path) —,
    ``metrics.md``/``.csv``/``.json`` and ``playback.html``.

    Everything is computed first and written last, each file atomically: a failure leaves no
    partial output files.

    Raises:
        HoctlError: An unwritable output folder, a controller that cannot be built.
    """
    names = list(controllers or scenario.controllers)
    if not names:
        raise HoctlError("no controllers to compare.")
    from hoctl.controllers.registry import check_known

    check_known(names)  # before the first progress line
    out_dir = Path(out) if out is not None else None
    if out_dir is None:
        return _compare(scenario, names, None, formats, playback, robot, progress, paper_figures)
    from hoctl._io import output_folder, output_lock

    output_folder(out_dir)
    with output_lock(out_dir, "hoctl compare (--out)"):
        return _compare(scenario, names, out_dir, formats, playback, robot, progress, paper_figures)


def _compare(scenario, names, out_dir, formats, playback, robot, progress, paper_figures):
    """:func:`compare` with its arguments checked (``out_dir`` locked, or ``None``)."""
    from hoctl import metrics
    from hoctl._io import jsonable, write_bytes, write_text

    robot = scenario.load_robot() if robot is None else robot
    results, summaries = {}, {}
    # every controller built first: a bad parameter is refused before the first run
    controllers = {name: scenario.controller(name, robot) for name in names}
    for name in names:
        if progress is not None:
            progress(f"simulating {name}")
        r = scenario.run(controllers[name], robot=robot)
        results[name] = r
        late = scenario.late_window(float(r.t[-1]))
        summaries[name] = metrics.summary(r, late_start=late)
        summaries[name].update(metrics.task_summary(r, robot, late_start=late))  # the tool [m, rad]
    comp = Comparison(scenario=scenario.describe(), results=results, metrics=summaries)
    if out_dir is None:
        return comp

    # build every artefact in memory (or in temporary files) before writing any
    if progress is not None:
        progress("plotting the figures")
    from hoctl.viz import plots

    plt = plots._pyplot()
    figures = []
    labels = list(results)
    runs = [results[k] for k in labels]
    late = scenario.late_window(float(runs[0].t[-1]))
    for number in sorted(plots.FIGURES):
        kind = plots.FIGURES[number][0]
        if paper_figures:
            fig, _ = plots.plot_paper_figure(runs, number, labels=labels, late_start=late)
            figures.append((f"figure{number}", fig))
        else:  # named by what they show: the paper's numbers are for the paper's figures
            fig, _ = plots.plot_results(runs, kind, labels=labels, late_start=late)
            figures.append((FIGURE_NAMES[kind], fig))
    for name, kind in (("tool_error", "ee"), ("tool_path", "ee_path")):
        fig, _ = plots.plot_results(runs, kind, labels=labels, late_start=late, robot=robot)
        figures.append((name, fig))
    html_bytes = None
    if playback:
        if progress is not None:
            progress("exporting the Meshcat playback")
        html_bytes = _playback_bytes(runs, labels, robot)
    md = metrics_table(comp, "md")
    csv_text = metrics_table(comp, "csv")
    from hoctl.metrics import UNITS, UNITS_PRISMATIC, joint_units, result_joint_types

    types = result_joint_types(runs[0])
    some = next(iter(summaries.values()))
    _S = {"late_start": "s", "dt": "s"}
    units = {  # per joint for the joint-space metrics, one for the tool's
        k: joint_units(k, types) if k in UNITS_PRISMATIC else UNITS.get(k, _S.get(k, ""))
        for k in some
    }
    units["joint_types"] = list(types)
    js = json.dumps(
        jsonable({"scenario": comp.scenario, "metrics": summaries, "units": units}),
        indent=2,
        allow_nan=False,
    )
    files = comp.files
    for name, r in results.items():
        files[f"result:{name}"] = str(r.save(out_dir / "results" / f"{name}.npz"))
    for stem, fig in figures:
        for fmt in formats:
            files[f"{stem}.{fmt}"] = str(plots.save_figure(fig, out_dir / f"{stem}.{fmt}"))
        plt.close(fig)
    for fname, text in (("metrics.md", md), ("metrics.csv", csv_text), ("metrics.json", js)):
        files[fname] = str(write_text(out_dir / fname, text))
    if html_bytes is not None:
        files["playback.html"] = str(write_bytes(out_dir / "playback.html", html_bytes))
    return comp


def _playback_bytes(runs, labels, robot=None) -> bytes:
    """The playback HTML of ``runs`` (a HoctlError naming the install command without meshcat)."""
    from hoctl.viz.meshcat import render_html

    return render_html(runs, labels=labels, robot=robot).encode("utf-8")
