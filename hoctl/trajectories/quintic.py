"""Quintic point-to-point motion (zero velocity and acceleration at both ends)."""

from __future__ import annotations

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.trajectories.base import Reference, as_joint_array

__all__ = ["Quintic"]


class Quintic(Reference):
    """Move from ``q_start`` to ``q_goal`` between ``t_start`` and ``t_end`` along the quintic
    ``10 s³ − 15 s⁴ + 6 s⁵`` (rest-to-rest, continuous acceleration); hold outside.

    Args:
        q_start: ``(n,)`` start positions [rad or m].
        q_goal: ``(n,)`` goal positions [rad or m].
        t_end: End of the motion [s].
        t_start: Start of the motion [s].
    """

    def __init__(self, q_start, q_goal, t_end: float, t_start: float = 0.0) -> None:
        self.q0 = as_joint_array(q_start, None, "q_start")
        self.n = self.q0.size
        self.q1 = as_joint_array(q_goal, self.n, "q_goal")
        if not (np.isfinite(t_start) and np.isfinite(t_end)) or t_end <= t_start:
            raise InvalidParameterError(
                f"Quintic needs t_end > t_start, got t_start={t_start}, t_end={t_end} [s]."
            )
        self.t0, self.t1 = float(t_start), float(t_end)

    def evaluate(self, t):
        d = self.t1 - self.t0
        s = np.clip((t - self.t0) / d, 0.0, 1.0)[:, None]
        inside = ((t > self.t0) & (t < self.t1))[:, None]
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / d
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / d**2
        delta = self.q1 - self.q0
        return (
            self.q0 + p * delta,
            np.where(inside, dp * delta, 0.0),
            np.where(inside, ddp * delta, 0.0),
        )
