"""The reproduction report: the claims with their verdicts, the sections, the figures, written as
``report.md``, ``report.html`` (self-contained: figures inlined) and ``report.json``."""

from __future__ import annotations

import base64
import html
import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hoctl._io import write_text
from hoctl._markdown import STYLE as _STYLE
from hoctl._markdown import markdown_html

__all__ = ["Claim", "Report", "write_report"]


@dataclass
class Claim:
    """One claim of the paper and what hoctl measured.

    Attributes:
        section: Where the paper makes it (``"§7, Fig. 5"``).
        text: The claim, in a sentence.
        measured: What hoctl measured, with the numbers.
        reproduced: The verdict.
        why: For a claim not reproduced, the measured reason (empty otherwise).
        values: The number per controller the verdict rests on (a study prints their spread).
        unit: Their unit.
        alternative: For a claim not reproduced, the run with a documented change that makes it
            hold, shown beside the verdict (never replacing it); empty if none is known.
        mujoco: The same verdict recomputed on MuJoCo's model of the arm (``None``: not
            recomputed, the claim is not one of §7's comparisons or MuJoCo is not installed).
        mujoco_measured: In how many cases it holds there (``"25 of 25 cases"``).
    """

    section: str
    text: str
    measured: str
    reproduced: bool
    why: str = ""
    values: dict = field(default_factory=dict)
    unit: str = ""
    alternative: str = ""
    mujoco: bool | None = None
    mujoco_measured: str = ""


@dataclass
class Report:
    """Outcome of :func:`hoctl.paper.reproduce`.

    Attributes:
        claims: The claims in the paper's order.
        sections: ``(title, markdown)`` of the report's sections.
        figures: ``(caption, path)`` of the figures.
        files: What was written (kind → path).
        timings: Wall time of every step [s].
    """

    claims: list[Claim] = field(default_factory=list)
    sections: list[tuple[str, str]] = field(default_factory=list)
    figures: list[tuple[str, str]] = field(default_factory=list)
    files: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def n_reproduced(self) -> int:
        """Number of claims reproduced."""
        return sum(c.reproduced for c in self.claims)


_TITLE = "hoctl reproduction of Zhang et al. 2022"
_PAPER = (
    "*High-Order Sliding Mode Control for Three-Joint Rigid Manipulators Based on an Improved "
    "Particle Swarm Optimization Neural Network*, Mathematics 10(19) 3418"
)


def _notes_html(c: Claim) -> str:
    """A claim not reproduced: its reason and the documented change that would make it hold."""
    if c.reproduced:
        return ""
    out = f"<br><b>why:</b> {html.escape(c.why)}" if c.why else ""
    if c.alternative:
        out += f"<br><b>with a documented change:</b> {html.escape(c.alternative)}"
    return out


def _verdict(c: Claim) -> str:
    return "reproduced" if c.reproduced else "not reproduced"


def _markdown(report: Report, out: Path, quick: bool) -> str:
    from hoctl import __version__

    n, k = len(report.claims), report.n_reproduced
    md = [
        f"# {_TITLE}",
        "",
        f"{_PAPER}. hoctl {__version__}{', quick mode' if quick else ''}. "
        f"**{k} of {n} claims reproduced.**",
        "",
        "## Claims",
        "",
    ]
    column = any(c.mujoco is not None for c in report.claims)
    if column:
        md += [
            "| | paper | claim | measured by hoctl | on MuJoCo |",
            "|---|---|---|---|---|",
        ]
    else:
        md += ["| | paper | claim | measured by hoctl |", "|---|---|---|---|"]
    for c in report.claims:
        mark = "reproduced" if c.reproduced else "**not reproduced**"
        why = f" — **why:** {c.why}" if c.why and not c.reproduced else ""
        if c.alternative and not c.reproduced:
            why += f" — **with a documented change:** {c.alternative}"
        row = f"| {mark} | {c.section} | {_cell(c.text)} | {_cell(c.measured + why)} |"
        if column:
            row += f" {_cell(_mujoco_text(c))} |"
        md.append(row)
    for title, body in report.sections:
        md += ["", f"## {title}", "", body]
    md += ["", "## Figures", ""]
    for caption, path in report.figures:
        md += [f"![{caption}]({os.path.relpath(path, out)})", ""]
    if "playback.html" in report.files:
        rel = os.path.relpath(report.files["playback.html"], out)
        md.append(f"Meshcat playback of the four controllers: [{rel}]({rel})")
    md += ["", "## Timings", ""] + [f"- {k}: {v:.1f} s" for k, v in report.timings.items()]
    return "\n".join(md) + "\n"


def _cell(text: str) -> str:
    """Text for a Markdown table cell: a pipe escaped (it would end the cell)."""
    return text.replace("|", "\\|")


def _mujoco_text(c: Claim) -> str:
    if c.mujoco is None:
        return "—"
    return f"{'holds' if c.mujoco else 'does not hold'}: {c.mujoco_measured}"


def _html(report: Report, out: Path, quick: bool) -> str:
    n, k = len(report.claims), report.n_reproduced
    column = any(c.mujoco is not None for c in report.claims)

    def mujoco_cell(c: Claim) -> str:
        if not column:
            return ""
        cls = "" if c.mujoco is None else (" class='mj-ok'" if c.mujoco else " class='mj-no'")
        return f"<td{cls}>{html.escape(_mujoco_text(c))}</td>"

    rows = "".join(
        f"<tr class='{'ok' if c.reproduced else 'no'}'><td>{_verdict(c)}</td>"
        f"<td>{html.escape(c.section)}</td><td>{html.escape(c.text)}</td>"
        f"<td>{html.escape(c.measured)}{_notes_html(c)}</td>{mujoco_cell(c)}</tr>"
        for c in report.claims
    )
    figs = ""
    for caption, path in report.figures:
        data = base64.b64encode(Path(path).read_bytes()).decode()
        cap = html.escape(caption)
        figs += (
            f"<figure><img alt='{cap}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{cap}</figcaption></figure>"
        )
    sections = "".join(f"<h2>{html.escape(t)}</h2>{markdown_html(b)}" for t, b in report.sections)
    play = ""
    if "playback.html" in report.files:
        rel = html.escape(os.path.relpath(report.files["playback.html"], out))
        play = (
            f"<h2>Playback</h2><p><a href='{rel}'>open the playback</a></p>"
            f"<iframe src='{rel}' width='100%' height='600' title='Meshcat playback'></iframe>"
        )
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>hoctl reproduction</title>"
        f"<style>{_STYLE}</style></head><body><h1>{_TITLE}</h1><p>{k} of {n} claims "
        f"reproduced{' (quick mode)' if quick else ''}.</p><table><tr><th></th><th>paper</th>"
        f"<th>claim</th><th>measured</th>{'<th>on MuJoCo</th>' if column else ''}</tr>{rows}"
        f"</table>{sections}<h2>Figures</h2>{figs}"
        f"{play}</body></html>"
    )


def write_report(report: Report, out: Path, *, quick: bool = False) -> None:
    """Write ``report.md``, ``report.html`` and ``report.json`` into ``out`` (each atomically)
    and list them in ``report.files``."""
    out = Path(out)
    files = {
        "report.md": _markdown(report, out, quick),
        "report.html": _html(report, out, quick),
    }
    for name, text in files.items():
        report.files[name] = str(write_text(out / name, text))
    report.files["report.json"] = str(out / "report.json")
    summary = {
        "claims": [asdict(c) for c in report.claims],
        "files": report.files,
        "timings": report.timings,
    }
    write_text(out / "report.json", json.dumps(summary, indent=2))
