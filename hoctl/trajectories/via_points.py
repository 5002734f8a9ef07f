"""Smooth trajectories through via points (C² cubic spline, rest at both ends)."""

from __future__ import annotations

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.trajectories.base import Reference

__all__ = ["ViaPoints"]


class ViaPoints(Reference):
    """Pass through ``points[k]`` at ``times[k]`` with continuous position, velocity and
    acceleration (scipy's clamped cubic spline: zero velocity at the first and last point); hold the
    end points outside ``[times[0], times[-1]]``.

    Args:
        times: ``(K,)`` strictly increasing times [s], K ≥ 2.
        points: ``(K, n)`` joint positions [rad or m].
    """

    def __init__(self, times, points) -> None:
        from scipy.interpolate import CubicSpline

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
        self._spline = CubicSpline(self.times, pts, bc_type="clamped", axis=0)

    def evaluate(self, t):
        tc = np.clip(t, self.times[0], self.times[-1])
        inside = ((t >= self.times[0]) & (t <= self.times[-1]))[:, None]
        q = self._spline(tc)
        dq = np.where(inside, self._spline(tc, 1), 0.0)
        ddq = np.where(inside, self._spline(tc, 2), 0.0)
        return q, dq, ddq
