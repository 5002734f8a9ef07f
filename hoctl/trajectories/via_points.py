"""Smooth trajectories through via points (a quintic spline, at rest at both ends)."""

from __future__ import annotations

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.trajectories.base import Reference

__all__ = ["ViaPoints"]


class ViaPoints(Reference):
    """Pass through ``points[k]`` at ``times[k]`` with continuous position, velocity,
    acceleration, jerk and snap (scipy's quintic interpolating B-spline with zero velocity and
    zero acceleration at the first and last point); hold the end points outside ``[times[0],
    times[-1]]`` — so velocity and acceleration are continuous there too, and a controller sees no
    step of q̈_d when the motion ends.

    Args:
        times: ``(K,)`` strictly increasing times [s], K ≥ 2.
        points: ``(K, n)`` joint positions [rad or m].
    """

    def __init__(self, times, points) -> None:
        from scipy.interpolate import make_interp_spline

        self.times = np.asarray(times, dtype=float)
        pts = np.asarray(points, dtype=float)
        if pts.ndim == 1:
            pts = pts[:, None]
        if self.times.ndim != 1 or self.times.size < 2:
            raise ShapeError(
                f"times must be a 1-D array of at least 2 times, got {self.times.shape}."
            )
        if pts.shape[0] != self.times.size:
            raise ShapeError(
                f"points must have one row per time: {self.times.size} times, {pts.shape[0]} rows."
            )
        if not (np.all(np.isfinite(self.times)) and np.all(np.isfinite(pts))):
            raise InvalidParameterError("times and points must be finite.")
        if np.any(np.diff(self.times) <= 0):
            raise InvalidParameterError("times must be strictly increasing.")
        self.points = pts
        self.n = pts.shape[1]
        rest = [(1, np.zeros(self.n)), (2, np.zeros(self.n))]  # q̇ = q̈ = 0 at both ends
        self._spline = make_interp_spline(self.times, pts, k=5, bc_type=(rest, rest), axis=0)

    def evaluate(self, t):
        tc = np.clip(t, self.times[0], self.times[-1])
        inside = ((t >= self.times[0]) & (t <= self.times[-1]))[:, None]
        q = self._spline(tc)
        dq = np.where(inside, self._spline(tc, 1), 0.0)
        ddq = np.where(inside, self._spline(tc, 2), 0.0)
        return q, dq, ddq
