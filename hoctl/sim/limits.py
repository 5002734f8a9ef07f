"""Joint limits in the simulator: the divergence bound by joint type, the refusal of a reference
that leaves the position limits, and the flags of a run that leaves them."""

from __future__ import annotations

from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.robot import Robot
from hoctl.robot.limits import divergence_bound, position_unit

__all__ = ["check_reference_limits", "divergence_bound", "limit_violations", "position_unit"]


def check_reference_limits(robot: Robot, t: np.ndarray, qr: np.ndarray) -> None:
    """Refuse a reference that leaves a joint's position limits (before any step is run)."""
    lo, hi = robot.position_limits
    tol = 1e-9 * np.maximum(
        1.0,
        np.maximum(
            np.abs(np.where(np.isfinite(lo), lo, 0.0)), np.abs(np.where(np.isfinite(hi), hi, 0.0))
        ),
    )
    out = (qr < lo - tol) | (qr > hi + tol)
    if not out.any():
        return
    k, j = np.argwhere(out)[0]
    u = position_unit(robot, int(j))
    raise InvalidParameterError(
        f"the reference leaves the limits of joint {robot.joint_names[j]}: q_d = "
        f"{qr[k, j]:.4g} {u} at t = {t[k]:.4g} s, limits [{lo[j]:.4g}, {hi[j]:.4g}] {u}; "
        "choose a reference inside every joint's range (or pass check_limits=False)."
    )


def limit_violations(robot: Robot, t: np.ndarray, Q: np.ndarray) -> tuple[Any, list[dict]]:
    """Which runs left the position limits, and the first exit of each joint.

    Returns:
        ``(violated, events)``: a bool (single run) or ``(B,)`` bools, and one
        ``{"joint", "t", "q", "lower", "upper"}`` per joint (and run, for a batch) that left them.
    """
    lo, hi = robot.position_limits
    out = (Q < lo) | (Q > hi)  # (K, n) or (K, B, n)
    events = []
    if out.any():
        first = np.argmax(out, axis=0)  # (n,) or (B, n)
        for idx in np.argwhere(out.any(axis=0)):
            k = int(first[tuple(idx)])
            j = int(idx[-1])
            ev = {
                "joint": robot.joint_names[j],
                "t": float(t[k]),
                "q": float(Q[(k, *tuple(idx))]),
                "lower": float(lo[j]),
                "upper": float(hi[j]),
            }
            if Q.ndim == 3:
                ev["run"] = int(idx[0])
            events.append(ev)
    violated = out.any(axis=(0, 2)) if Q.ndim == 3 else bool(out.any())
    return violated, events
