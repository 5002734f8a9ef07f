"""A study's figures and its HTML report: per controller, the distribution over the sampled
plants of the late error, the RMS error, the torque's variation rate and its peak, as box plots
(median, quartiles, whiskers at the 5th and 95th percentiles, the other plants as points; a
diverged plant, whose late error is infinite, is drawn at the top and counted in the title)."""

from __future__ import annotations

import base64
import html
import os
from pathlib import Path

import numpy as np

__all__ = ["plot_study", "study_html"]

#: The panels of :func:`plot_study`: outcome, label, log scale.
PANELS = (
    ("max_error_late", "late max |e| [rad]", True),
    ("rmse", "RMSE [rad]", True),
    ("tv_rate_late", "late torque variation rate [N·m/s]", True),
    ("peak_torque", "peak |τ| [N·m]", False),
)


def plot_study(result, path: str | os.PathLike | None = None):
    """Box plots of a :class:`~hoctl.robustness.StudyResult`, one panel per outcome.

    Args:
        result: The study.
        path: Where to save the figure (``.png``, ``.svg``, ``.pdf``; written atomically), or
            ``None``.

    Returns:
        The matplotlib figure.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from hoctl.viz.colors import assign_colors
    from hoctl.viz.plots import save_figure

    names = list(result.controllers)
    colors = assign_colors(names)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(3.6 * len(PANELS), 3.8))
    for ax, (key, label, log) in zip(axes, PANELS, strict=True):
        data, failed = [], []
        for name in names:
            v = np.array([r[key] for r in result.outcomes[name]], dtype=float)
            failed.append(int(np.sum(~np.isfinite(v))))
            finite = v[np.isfinite(v)]
            data.append(finite if finite.size else np.array([np.nan]))
        box = ax.boxplot(
            data, whis=(5, 95), patch_artist=True, widths=0.6, flierprops={"markersize": 3}
        )
        for patch, c in zip(box["boxes"], colors, strict=True):
            patch.set_facecolor(c)
            patch.set_alpha(0.55)
        for med in box["medians"]:
            med.set_color("black")
        if key == "max_error_late":
            ax.axhline(result.success_bound, color="0.3", ls="--", lw=0.8)
        if log and all(np.nanmin(d) > 0 for d in data if np.isfinite(d).any()):
            ax.set_yscale("log")
        ax.set_xticks(range(1, len(names) + 1), names, rotation=30, ha="right", fontsize=8)
        n_failed = sum(failed)
        ax.set_title(label + (f"\n({n_failed} diverged runs not drawn)" if n_failed else ""),
                     fontsize=9)  # fmt: skip
        ax.grid(alpha=0.3, which="both", axis="y")
    fig.suptitle(
        f"{len(result.samples)} sampled plants, seed {result.seed} (dashed: the success bound)",
        fontsize=10,
    )
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def study_html(result, markdown: str, figure: str | os.PathLike | None = None) -> str:
    """The HTML report: the Markdown report's ranking table and commands as HTML, and the figure
    (a PNG file) embedded, so the page stands alone."""
    lines = markdown.splitlines()
    body: list[str] = []
    table: list[list[str]] = []

    def flush() -> None:
        if not table:
            return
        head, rows = table[0], [r for r in table[2:]]
        body.append("<table><thead><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head)
                    + "</tr></thead><tbody>")  # fmt: skip
        for r in rows:
            body.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>")
        body.append("</tbody></table>")
        table.clear()

    items: list[str] = []
    for line in lines:
        if line.startswith("|"):
            table.append([c.strip() for c in line.strip().strip("|").split("|")])
            continue
        flush()
        if line.startswith("- "):
            items.append(f"<li>{_inline(line[2:])}</li>")
            continue
        if items:
            body.append("<ul>" + "".join(items) + "</ul>")
            items = []
        if line.startswith("# "):
            body.append(f"<h1>{_inline(line[2:])}</h1>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    flush()
    if items:
        body.append("<ul>" + "".join(items) + "</ul>")
    if figure is not None:
        data = base64.b64encode(Path(figure).read_bytes()).decode("ascii")
        body.insert(2, f'<img alt="box plots of the study" src="data:image/png;base64,{data}">')
    style = (
        "body{font-family:system-ui,sans-serif;max-width:1400px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #ccc;padding:4px 8px;"
        "text-align:right}th:first-child,td:first-child{text-align:left}img{max-width:100%}"
        "code{background:#f3f3f3;padding:1px 3px;font-size:90%}"
    )
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>Robustness study: {len(result.samples)} plants</title><style>{style}</style>"
        "</head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )


def _inline(text: str) -> str:
    """Markdown's inline code spans as ``<code>``, everything else escaped."""
    parts = text.split("`")
    return "".join(
        f"<code>{html.escape(p)}</code>" if k % 2 else html.escape(p) for k, p in enumerate(parts)
    )
