"""``hoctl reproduce``: the whole paper in one command, with a report that puts hoctl's measured
values beside the paper's claims."""

from __future__ import annotations

import base64
import html
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Claim", "Report", "reproduce"]


@dataclass
class Claim:
    """One claim of the paper and what hoctl measured."""

    section: str
    text: str
    measured: str
    reproduced: bool


@dataclass
class Report:
    """Outcome of :func:`reproduce`."""

    claims: list[Claim] = field(default_factory=list)
    sections: list[tuple[str, str]] = field(default_factory=list)  # (title, markdown)
    figures: list[tuple[str, str]] = field(default_factory=list)  # (caption, path)
    files: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def n_reproduced(self) -> int:
        return sum(c.reproduced for c in self.claims)


def _fmt(a) -> str:
    return "/".join(f"{float(x):.3g}" for x in np.atleast_1d(a))


# ---------------------------------------------------------------- 1. dynamics
def _paper_closed_form(q, dq):
    m2, m3, l2, r2, r3, g = 10.764, 10.386, 0.29, 0.145, 0.0605, 9.8
    i1, i2, i3 = 5.04, 10.99, 10.54
    a1, a2, a3 = m2 * r2**2 + m3 * l2**2, m3 * r3**2, m3 * r3 * l2
    b1, b2 = (m2 * r2 + m3 * l2) * g, m3 * r3 * g
    _, q2, q3 = q
    c2, c23, c3 = np.cos(q2), np.cos(q2 + q3), np.cos(q3)
    s2, s23, s3 = np.sin(q2), np.sin(q2 + q3), np.sin(q3)
    M = np.array(
        [
            [i1 + a1 * c2**2 + a2 * c23**2 + 2 * a3 * c2 * c23, 0, 0],
            [0, i2 + a1 + a2 + 2 * a3 * c3, a2 + a3 * c3],
            [0, a2 + a3 * c3, i3 + a2],
        ]
    )
    dM = np.zeros((3, 3, 3))  # dM[k] = ∂M/∂q_k
    dM[1, 0, 0] = -2 * a1 * c2 * s2 - 2 * a2 * c23 * s23 - 2 * a3 * (s2 * c23 + c2 * s23)
    dM[2, 0, 0] = -2 * a2 * c23 * s23 - 2 * a3 * c2 * s23
    dM[2, 1, 1] = -2 * a3 * s3
    dM[2, 1, 2] = dM[2, 2, 1] = -a3 * s3
    cdq = np.einsum("kij,j,k->i", dM, dq, dq) - 0.5 * np.einsum("ijk,j,k->i", dM, dq, dq)
    G = np.array([0.0, b1 * c2 + b2 * c23, b2 * c23])
    return M, cdq, G


def _dynamics_check(report: Report, samples: int) -> None:
    from hoctl.robot import load_robot

    arm = load_robot("three_joint_arm")
    rng = np.random.default_rng(0)
    err = np.zeros(3)
    for _ in range(samples):
        q, dq = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-3, 3, 3)
        M, cdq, G = _paper_closed_form(q, dq)
        err = np.maximum(
            err,
            [
                np.abs(arm.mass_matrix(q) - M).max(),
                np.abs(arm.nonlinear_effects(q, dq) - arm.gravity(q) - cdq).max(),
                np.abs(arm.gravity(q) - G).max(),
            ],
        )
    ok = bool(err.max() <= 1e-9)
    report.claims.append(
        Claim(
            "§2",
            "The arm's dynamics are the closed-form model M(q), C(q, q̇)q̇, G(q) (typos fixed)",
            f"max |hoctl − closed form| over {samples} random states: M {err[0]:.1e}, "
            f"Cq̇ {err[1]:.1e}, G {err[2]:.1e} (Pinocchio CRBA/RNEA on urdf/three_joint_arm.urdf)",
            ok,
        )
    )


# ---------------------------------------------------------------- 2. Table 2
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
    lines = [
        f"{runs} runs × 200 iterations × 50 particles, D = 10, seed 0 "
        f"({res.wall_s:.1f} s). The paper's f4/f5 rows are internally inconsistent "
        "(not reliable).\n",
        "| f | PSO best / mean / std | IPSO best / mean / std | IPSO (paper preset) mean | paper PSO mean | paper IPSO mean |",
        "|---|---|---|---|---|---|",
    ]
    beats, paper_beats = [], []
    for f in res.protocol.functions:
        p, i, s = res.stats(f, "pso"), res.stats(f, "ipso"), res.stats(f, "ipso-paper")
        beats.append(i.mean < p.mean)
        paper_beats.append(s.mean < p.mean)
        tag = "" if PAPER_RELIABLE[f] else " (unreliable)"
        lines.append(
            f"| {f} | {p.best:.3g} / {p.mean:.3g} / {p.std:.3g} | {i.best:.3g} / {i.mean:.3g} / "
            f"{i.std:.3g} | {s.mean:.3g} | {PAPER_TABLE2[f]['pso']['mean']:.4g} | "
            f"{PAPER_TABLE2[f]['ipso']['mean']:.4g}{tag} |"
        )
    report.sections.append(("Table 2: PSO vs IPSO", "\n".join(lines)))
    report.claims.append(
        Claim(
            "§6, Table 2",
            "IPSO's mean is better than standard PSO's on all five benchmark functions",
            "IPSO better on "
            + ", ".join(f for f, b in zip(res.protocol.functions, beats, strict=True) if b)
            + f" ({sum(beats)}/5) with hoctl's default IPSO; the paper preset "
            f"(IPSOOptions.paper()) is better on {sum(paper_beats)}/5 (see docs/optim.md)",
            all(beats),
        )
    )
    f1, f3 = res.stats("f1", "ipso").mean, res.stats("f3", "ipso").mean
    report.claims.append(
        Claim(
            "§6, Table 2",
            "IPSO reaches the paper's order of magnitude on f1 (mean 1.1e-17) and f3 (1.5e-9)",
            f"f1 mean {f1:.2g} (target ≤ 1e-12), f3 mean {f3:.2g} (target ≤ 1e-6)",
            bool(f1 <= 1e-12 and f3 <= 1e-6),
        )
    )
    fig = plot_convergence(res)
    path = out / "table2_convergence.png"
    save_figure(fig, path, dpi=120)
    report.figures.append(
        ("PSO vs IPSO convergence (mean best-so-far, Table 2 protocol)", str(path))
    )
    report.files["table2_convergence.png"] = str(path)


# ---------------------------------------------------------------- 3. tuning
def _tuning(report: Report, out: Path, retune: bool, budget: tuple[int, int], progress) -> dict:
    from hoctl.controllers import shipped_params_file
    from hoctl.tuning import TuningProblem, load_params, tune

    problem = TuningProblem()
    files = {}
    lines = []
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
            how = f"tuned now: {budget[0]} particles × {budget[1]} iterations, seed 0, {res.wall_s:.0f} s"
        else:
            path = shipped_params_file(name)
            data = load_params(path)
            x = np.asarray(data["params"]["W0"], dtype=float).ravel()
            best = float(problem.evaluate(x[None, :]).fitness[0])
            base = float(problem.baseline.fitness[0])
            how = f"shipped parameters ({data.get('n_particles')} particles × {data.get('nit')} iterations)"
        files[name] = str(path)
        lines.append(f"- **{name}**: fitness {best:.4f} vs untuned {base:.4f} — {how}")
        report.claims.append(
            Claim(
                "§6",
                f"{opt.upper()}-tuned initial weights improve on the untuned network (fitness)",
                f"{name}: J = {best:.4f} < J⁰ = {base:.4f}"
                if best < base
                else f"{name}: J = {best:.4f} ≥ J⁰ = {base:.4f}",
                bool(best < base),
            )
        )
    report.sections.append(
        (
            "Tuning the network's initial weights",
            "Fitness J = Σ ITAE_i/ITAE_i⁰ + 0.2 Σ TV_i/TV_i⁰ on the paper scenario (5 s horizon); "
            "the untuned network scores 3.6.\n\n" + "\n".join(lines),
        )
    )
    return files


# ---------------------------------------------------------------- 4. comparison
def _comparison(report: Report, out: Path, params_files: dict, progress) -> None:
    from hoctl import metrics
    from hoctl.compare import compare, metrics_table
    from hoctl.scenario import paper_scenario

    scenario = paper_scenario()
    params = {name: {"params_file": path} for name, path in params_files.items()}
    scenario = scenario.replace(controller_params={**scenario.controller_params, **params})
    comp = compare(scenario, out=out / "comparison", progress=progress)
    report.files.update({k: v for k, v in comp.files.items() if not k.startswith("result:")})
    for number, caption in (
        (4, "position tracking"),
        (5, "tracking error"),
        (6, "velocity tracking"),
        (7, "control input"),
    ):
        p = comp.files.get(f"figure{number}.png")
        if p:
            report.figures.append(
                (f"Figure {number}: {caption} (SMC, HOSMC-NNA, HOSMC-NN-PSO, HOSMC-NN-IPSO)", p)
            )
    r = comp.results
    late = {k: metrics.max_abs_error(v, 2.0) for k, v in r.items()}
    rmse = {k: metrics.rmse(v) for k, v in r.items()}
    tv = {k: metrics.tv_rate(v, 2.0) for k, v in r.items()}
    settle = {k: metrics.settling_time(v, 1e-3) for k, v in r.items()}
    report.sections.append(
        ("Four controllers on the paper scenario (T = 10 s, dt = 1 ms)", metrics_table(comp, "md"))
    )
    order = ["hosmc-nn-ipso", "hosmc-nn-pso", "hosmc-nna", "smc"]
    mx = [float(np.max(late[k])) for k in order]
    report.claims.append(
        Claim(
            "§7, Fig. 5",
            "Late-stage tracking error: HOSMC-NN-IPSO ≤ HOSMC-NN-PSO ≤ HOSMC-NNA ≤ SMC",
            "max |e| for t ≥ 2 s (max over joints): "
            + ", ".join(f"{k} {v:.2g}" for k, v in zip(order, mx, strict=True)),
            bool(mx[0] <= mx[1] <= mx[2] <= mx[3]),
        )
    )
    itae = {k: metrics.itae(v) for k, v in r.items()}
    report.claims.append(
        Claim(
            "§7, Fig. 5",
            "Whole-run tracking (ITAE, every joint): HOSMC-NN-IPSO ≤ HOSMC-NN-PSO ≤ HOSMC-NNA ≤ SMC",
            "ITAE [rad·s²]: " + ", ".join(f"{k} {_fmt(itae[k])}" for k in order),
            all(bool(np.all(itae[a] <= itae[b])) for a, b in pairwise(order)),
        )
    )
    smooth = {k: float(np.max(tv["smc"] / np.maximum(tv[k], 1e-300))) for k in order[:3]}
    worst = min(float(np.min(tv["smc"] / np.maximum(tv[k], 1e-300))) for k in order[:3])
    report.claims.append(
        Claim(
            "§7, Fig. 7",
            "The HOSMC controllers' control input is smooth after 2 s, unlike SMC's",
            f"TV rate of τ for t ≥ 2 s: SMC {_fmt(tv['smc'])} N·m/s; HOSMC-NNA {_fmt(tv['hosmc-nna'])}, "
            f"HOSMC-NN-PSO {_fmt(tv['hosmc-nn-pso'])}, HOSMC-NN-IPSO {_fmt(tv['hosmc-nn-ipso'])}: "
            f"at least {worst:.0f}× smoother (criterion ≥ 100×)",
            bool(worst >= 100) and bool(smooth),
        )
    )
    report.claims.append(
        Claim(
            "§7, Fig. 5",
            "HOSMC-NNA and the tuned variants track better than SMC (smaller error)",
            "RMSE: " + ", ".join(f"{k} {_fmt(rmse[k])}" for k in order),
            all(bool(np.all(rmse[k] <= rmse["smc"])) for k in order[:3]),
        )
    )
    st = {k: float(np.max(settle[k])) for k in order}
    report.claims.append(
        Claim(
            "§7, Fig. 4",
            "The HOSMC controllers complete tracking within 2 s",
            "settling time (|e| ≤ 1e-3 rad for good, max over joints): "
            + ", ".join(f"{k} {v:.2f} s" for k, v in st.items()),
            all(st[k] <= 2.0 for k in order[:3]),
        )
    )


# ---------------------------------------------------------------- report files
def _markdown_html(text: str) -> str:
    """The small Markdown subset of the report sections as HTML: pipe tables, bullets, paragraphs."""
    out, table, items = [], [], []

    def flush():
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= set("-: ")]
            cells = [[c.strip() for c in r.strip().strip("|").split("|")] for r in rows]
            head = "".join(f"<th>{html.escape(c)}</th>" for c in cells[0])
            body = "".join(
                "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                for r in cells[1:]
            )
            out.append(f"<table><tr>{head}</tr>{body}</table>")
            table.clear()
        if items:
            out.append("<ul>" + "".join(f"<li>{html.escape(i)}</li>" for i in items) + "</ul>")
            items.clear()

    for line in text.splitlines():
        if line.startswith("|"):
            table.append(line)
        elif line.startswith("- "):
            items.append(line[2:].replace("**", ""))
        else:
            flush()
            if line.strip():
                out.append(f"<p>{html.escape(line)}</p>")
    flush()
    return "".join(out)


def _write_report(report: Report, out: Path, quick: bool) -> None:
    from hoctl import __version__
    from hoctl._io import write_text

    n, k = len(report.claims), report.n_reproduced
    md = [
        "# hoctl reproduction of Zhang et al. 2022",
        "",
        f"*High-Order Sliding Mode Control for Three-Joint Rigid Manipulators Based on an Improved "
        f"Particle Swarm Optimization Neural Network*, Mathematics 10(19) 3418. hoctl {__version__}"
        f"{', quick mode' if quick else ''}. **{k} of {n} claims reproduced.**",
        "",
        "## Claims",
        "",
        "| | paper | claim | measured by hoctl |",
        "|---|---|---|---|",
    ]
    for c in report.claims:
        mark = "reproduced" if c.reproduced else "**not reproduced**"
        md.append(f"| {mark} | {c.section} | {c.text} | {c.measured} |")
    for title, body in report.sections:
        md += ["", f"## {title}", "", body]
    md += ["", "## Figures", ""]
    for caption, path in report.figures:
        md.append(f"![{caption}]({os.path.relpath(path, out)})")
        md.append("")
    if "playback.html" in report.files:
        md.append(
            f"Meshcat playback of the four controllers: [{os.path.relpath(report.files['playback.html'], out)}]"
            f"({os.path.relpath(report.files['playback.html'], out)})"
        )
    md += ["", "## Timings", ""] + [f"- {k}: {v:.1f} s" for k, v in report.timings.items()]
    text_md = "\n".join(md) + "\n"
    write_text(out / "report.md", text_md)

    rows = "".join(
        f"<tr class='{'ok' if c.reproduced else 'no'}'><td>{'reproduced' if c.reproduced else 'not reproduced'}</td>"
        f"<td>{html.escape(c.section)}</td><td>{html.escape(c.text)}</td><td>{html.escape(c.measured)}</td></tr>"
        for c in report.claims
    )
    figs = ""
    for caption, path in report.figures:
        data = base64.b64encode(Path(path).read_bytes()).decode()
        figs += f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'><figcaption>{html.escape(caption)}</figcaption></figure>"
    sections = "".join(f"<h2>{html.escape(t)}</h2>{_markdown_html(b)}" for t, b in report.sections)
    play = ""
    if "playback.html" in report.files:
        rel = html.escape(os.path.relpath(report.files["playback.html"], out))
        play = (
            f"<h2>Playback</h2><p><a href='{rel}'>open the playback</a></p>"
            f"<iframe src='{rel}' width='100%' height='600' title='Meshcat playback'></iframe>"
        )
    page = (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>hoctl reproduction</title><style>"
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto}td,th{border:1px solid #ccc;"
        "padding:4px;vertical-align:top}table{border-collapse:collapse}tr.ok td:first-child{color:#080}"
        "tr.no td:first-child{color:#b00;font-weight:bold}img{max-width:100%}pre{white-space:pre-wrap}"
        f"</style></head><body><h1>hoctl reproduction of Zhang et al. 2022</h1><p>{k} of {n} claims "
        f"reproduced{' (quick mode)' if quick else ''}.</p><table><tr><th></th><th>paper</th><th>claim</th>"
        f"<th>measured</th></tr>{rows}</table>{sections}<h2>Figures</h2>{figs}{play}</body></html>"
    )
    write_text(out / "report.html", page)
    report.files["report.md"] = str(out / "report.md")
    report.files["report.html"] = str(out / "report.html")
    summary = json.dumps(
        {
            "claims": [c.__dict__ for c in report.claims],
            "files": report.files,
            "timings": report.timings,
        },
        indent=2,
    )
    write_text(out / "report.json", summary)
    report.files["report.json"] = str(out / "report.json")


def reproduce(
    out: str | os.PathLike = "hoctl-paper",
    *,
    quick: bool = False,
    retune: bool = False,
    progress: Callable[[str], Any] | None = None,
) -> Report:
    """Reproduce the paper: dynamics check, Table 2, the IPSO tuning (shipped parameters unless
    ``retune``), the four-controller comparison, figures, playback, and ``report.md``/``.html``.

    Args:
        out: Output folder.
        quick: Smaller protocols (Table 2 with 10 runs; a 20 × 20 retune) — a few minutes at most.
        retune: Re-run the PSO and IPSO tuning instead of using the shipped parameters.
        progress: Called with a message before each long step.

    Raises:
        HoctlError: An unwritable output folder.
    """
    progress = progress or (lambda msg: None)
    from hoctl._io import output_folder

    out = output_folder(out)
    report = Report()
    steps = [
        ("dynamics check", lambda: _dynamics_check(report, 50 if quick else 500)),
        ("Table 2 (PSO vs IPSO)", lambda: _table2(report, out, 10 if quick else 50)),
    ]
    tuned: dict = {}

    def tuning():
        tuned.update(_tuning(report, out, retune, (20, 20) if quick else (50, 200), progress))

    steps.append(("IPSO/PSO tuning", tuning))
    steps.append(("four-controller comparison", lambda: _comparison(report, out, tuned, progress)))
    for i, (name, fn) in enumerate(steps, 1):
        progress(f"[{i}/{len(steps)}] {name}")
        t0 = time.perf_counter()
        fn()
        report.timings[name] = time.perf_counter() - t0
    progress(f"[{len(steps)}/{len(steps)}] writing the report")
    _write_report(report, out, quick)
    return report
