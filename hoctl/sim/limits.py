"""Joint limits in the simulator: the divergence bound by joint type, the refusal of a reference
that leaves the position limits, and the flags of a run that leaves them."""

from __future__ import annotations

from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.robot import Robot

__all__ = ["check_reference_limits", "divergence_bound", "limit_violations", "position_unit"]


def position_unit(robot: Robot, j: int) -> str:
    """The unit of joint ``j``'s position: ``"m"`` (prismatic) or ``"rad"``."""
    return "m" if robot.joint_types[j] == "prismatic" else "rad"


def divergence_bound(robot: Robot, max_error, e0: float) -> float | np.ndarray:
    """The bound on ``|q − q_d|``: given (a number or ``(n,)`` [rad or m]), or by joint type —
    ``|e(0)|`` plus 1 rad for a revolute joint, plus its stroke (at most 1 m) for a prismatic one.
    One number when every joint has the same."""
    n = robot.nv
    if max_error is not None:
        arr = np.asarray(max_error, dtype=float)
        if arr.shape not in ((), (n,)) or not np.all(np.isfinite(arr) & (arr > 0)):
            raise InvalidParameterError(
                f"max_error must be > 0: a number or {n} values [rad or m], got {max_error!r}."
            )
        return float(arr) if arr.ndim == 0 else arr
    lo, hi = robot.position_limits
    stroke = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    unit = np.where(np.array(robot.joint_types) == "prismatic", np.minimum(stroke, 1.0), 1.0)
    bound = e0 + unit
    return float(bound[0]) if np.all(bound == bound[0]) else bound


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
