"""Results in Jupyter: a result's summary as an HTML table (``SimResult._repr_html_``) and the
playback as an inline frame (:func:`show`). Plain HTML strings, no IPython needed: a notebook
displays any object with ``_repr_html_``.
"""

from __future__ import annotations

import html
from typing import Any

import numpy as np

__all__ = ["Playback", "result_html", "show"]


def _fmt(x: float) -> str:
    x = float(x)
    if not np.isfinite(x):
        return str(x)
    return f"{x:.3g}"


def result_html(result) -> str:
    """A result's summary: what ran, and per joint the tracking metrics with their units."""
    from hoctl import metrics

    meta = result.meta
    title = f"{meta.get('controller', 'result')} on {meta.get('robot', 'a robot')}"
    t_end = float(result.t[-1]) if result.t.size else 0.0
    late = metrics.late_start_for(t_end)
    head = (
        f"<b>{html.escape(title)}</b>: T = {_fmt(t_end)} s, dt = {_fmt(result.dt)} s, "
        f"uncertainty {html.escape(str(meta.get('uncertainty', '?')))}"
    )
    if result.batch is not None:
        return f"<div>{head}; a batch of {result.batch} runs (result.select(b) for one)</div>"
    status = "diverged: " + html.escape(result.message) if result.diverged else "stable"
    rows = [
        ("RMS error [rad]", metrics.rmse(result)),
        (f"max |e| for t ≥ {_fmt(late)} s [rad]", metrics.max_abs_error(result, late)),
        ("settling time (|e| ≤ 1e-3) [s]", metrics.settling_time(result)),
        (f"torque variation for t ≥ {_fmt(late)} s [N·m/s]", metrics.tv_rate(result, late)),
    ]
    joints = meta.get("joint_names") or [f"joint {j + 1}" for j in range(result.n)]
    cells = "".join(f"<th>{html.escape(str(j))}</th>" for j in joints)
    body = "".join(
        f"<tr><td>{html.escape(name)}</td>{''.join(f'<td>{_fmt(v)}</td>' for v in values)}</tr>"
        for name, values in rows
    )
    return f"<div>{head}; {status}<table><tr><th>metric</th>{cells}</tr>{body}</table></div>"


class Playback:
    """The playback page of some results, shown inline in a notebook (an ``<iframe>`` holding
    the self-contained page of :func:`~hoctl.viz.meshcat.render_html`).

    Attributes:
        page: The HTML page. height: The frame's height [px].
    """

    def __init__(self, page: str, height: int = 520) -> None:
        self.page, self.height = page, int(height)

    def _repr_html_(self) -> str:
        return (
            f'<iframe srcdoc="{html.escape(self.page, quote=True)}" '
            f'style="width: 100%; height: {self.height}px; border: 0" '
            'sandbox="allow-scripts" title="hoctl playback"></iframe>'
        )


def show(results: Any, *, height: int = 520, **options: Any) -> Playback:
    """The playback of ``results`` for a notebook cell: the page of
    :func:`~hoctl.viz.meshcat.render_html` (``options`` as there) in an inline frame.

    Returns:
        A :class:`Playback`, displayed by Jupyter when it ends a cell.
    """
    from hoctl.viz.meshcat import render_html

    return Playback(render_html(results, **options), height=height)
