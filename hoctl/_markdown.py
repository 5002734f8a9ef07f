"""The small Markdown subset hoctl's reports are written in, as HTML (pipe tables, bullets,
paragraphs; every text escaped), and the reports' page style."""

from __future__ import annotations

import html
import re

__all__ = ["STYLE", "markdown_html"]

#: The reports' CSS.
STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto}td,th{border:1px solid #ccc;"
    "padding:4px;vertical-align:top}table{border-collapse:collapse;display:block;max-width:100%;"
    "overflow-x:auto}"
    "tr.ok td:first-child{color:#080}tr.no td:first-child{color:#b00;font-weight:bold}"
    "img{max-width:100%}pre{white-space:pre-wrap}td.mj-ok{color:#080}td.mj-no{color:#b00}"
)


def _cells(row: str) -> list[str]:
    """The cells of a Markdown table row; a pipe escaped as ``\\|`` stays in its cell."""
    row = row.strip()
    row = row[1:] if row.startswith("|") else row
    row = row[:-1] if row.endswith("|") and not row.endswith("\\|") else row
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", row)]


def markdown_html(text: str) -> str:
    """The small Markdown subset of the report sections as HTML: pipe tables, bullets,
    paragraphs (every text escaped)."""
    out: list[str] = []
    table: list[str] = []
    items: list[str] = []

    def flush():
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= set("-: ")]
            cells = [_cells(r) for r in rows]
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
