"""A result's summary as an HTML table: what Jupyter shows for a :class:`~hoctl.sim.SimResult`
(``_repr_html_``)."""

from __future__ import annotations

import html

import numpy as np

__all__ = ["result_html"]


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
