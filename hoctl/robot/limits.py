"""A joint's limits by its type: the unit of its position and the error bound past which a run
counts as diverged (the simulator checks it; the gain design warns against it)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hoctl.errors import InvalidParameterError

if TYPE_CHECKING:
    from hoctl.robot.model import Robot

__all__ = ["divergence_bound", "position_unit"]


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
