"""Task-space paths of a robot's tool: a straight line, a circle, via poses, each a smooth
function of time giving the tool's position, velocity and acceleration (and, where the path
prescribes it, its orientation). :class:`~hoctl.trajectories.CartesianReference` turns one into a
joint reference by inverse kinematics.

A path may leave its start undetermined (``start=None``, ``centre=None``): it is then anchored at
the tool's pose in the start posture (:meth:`TaskPath.anchored`), so "a 10 cm circle" needs no
coordinates. Timing is smooth: a line moves with a quintic time scaling (rest to rest), a circle's
angular speed rises smoothly from zero over ``ramp`` seconds, via poses are joined by rest-to-rest
quintic segments.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["PLANES", "Circle", "Line", "TaskPath", "TaskSample", "ViaPoses", "plane_axes"]

#: Named planes of a circle: its two in-plane axes (the normal is their cross product).
PLANES = {"xy": ((1, 0, 0), (0, 1, 0)), "xz": ((1, 0, 0), (0, 0, 1)), "yz": ((0, 1, 0), (0, 0, 1))}


class TaskSample(NamedTuple):
    """A path at times ``t`` ``(K,)``: position ``p``, velocity ``v``, acceleration ``a``
    ``(K, 3)`` [m, m/s, m/s²] in the world; ``R`` ``(K, 3, 3)`` the orientation, or ``None`` when
    the path leaves it free."""

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    R: np.ndarray | None


def _vec3(value, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise ShapeError(f"{what} must be 3 numbers (x, y, z) [m], got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{what} must be finite, got {arr.tolist()}.")
    return arr


def _rotation(value, what: str) -> np.ndarray:
    R = np.asarray(value, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ShapeError(f"{what} must be a finite 3 × 3 rotation matrix, got shape {R.shape}.")
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0):
        raise InvalidParameterError(f"{what} is not a rotation matrix (RᵀR = I, det R = 1).")
    return R


def _positive(value, what: str) -> float:
    x = float(value)
    if not (math.isfinite(x) and x > 0):
        raise InvalidParameterError(f"{what} must be a positive number, got {value!r}.")
    return x


def plane_axes(plane) -> tuple[np.ndarray, np.ndarray]:
    """Two orthonormal in-plane axes ``(u, v)`` of ``plane``: a name of :data:`PLANES` or a
    normal vector ``(3,)`` (u, v, normal right-handed)."""
    if isinstance(plane, str):
        if plane not in PLANES:
            raise InvalidParameterError(
                f"plane must be one of {', '.join(PLANES)} or a normal vector, got {plane!r}."
            )
        u, v = PLANES[plane]
        return np.array(u, dtype=float), np.array(v, dtype=float)
    n = _vec3(plane, "plane (a normal vector)")
    norm = np.linalg.norm(n)
    if norm == 0:
        raise InvalidParameterError("plane's normal vector must not be zero.")
    n = n / norm
    helper = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(helper, n)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _quintic(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest time scaling on ``tau`` ∈ [0, 1] (clipped): ``s = 10τ³ − 15τ⁴ + 6τ⁵`` and
    its first two derivatives with respect to τ."""
    x = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0.0) & (tau < 1.0)
    s = x**3 * (10 - 15 * x + 6 * x * x)
    ds = np.where(inside, 30 * x * x * (1 - x) ** 2, 0.0)
    dds = np.where(inside, 60 * x * (1 - x) * (1 - 2 * x), 0.0)
    return s, ds, dds


class TaskPath(ABC):
    """A path of the tool. ``orientation``: ``None`` (free), ``"initial"`` (held at the start
    pose's), ``"auto"`` (``"initial"`` on arms of six joints or more, else free) or a rotation
    matrix ``(3, 3)`` held throughout."""

    orientation: Any

    @abstractmethod
    def evaluate(self, t: np.ndarray) -> TaskSample:
        """The path at times ``t`` ``(K,)`` [s] (anchored: every field determined)."""

    @abstractmethod
    def anchored(self, p0: np.ndarray, R0: np.ndarray, n_joints: int) -> TaskPath:
        """The path with what it left undetermined taken from the tool's start pose: position
        ``p0`` [m], orientation ``R0``, on an arm of ``n_joints`` joints."""

    @abstractmethod
    def describe(self) -> str:
        """A one-line description (units included)."""

    def _held(self, R0, n_joints):
        o = self.orientation
        if o is None:
            return None
        if isinstance(o, str):
            if o == "auto":
                return R0.copy() if n_joints >= 6 else None
            if o == "initial":
                return R0.copy()
            raise InvalidParameterError(
                f"orientation must be None, 'initial', 'auto' or a 3 × 3 rotation, got {o!r}."
            )
        return _rotation(o, "orientation")

    def _orientations(self, K: int):
        R = self.orientation
        return None if R is None else np.broadcast_to(R, (K, 3, 3)).copy()


@dataclass(frozen=True)
class Line(TaskPath):
    """A straight line from ``start`` to ``end`` [m], rest to rest (quintic time scaling) between
    ``t_start`` and ``t_start + duration`` [s], held outside.

    Attributes:
        end: ``(3,)`` end position in the world [m].
        start: ``(3,)`` start position; ``None``: the tool's start position.
        duration: Motion time [s].
        t_start: When the motion begins [s].
        orientation: See :class:`TaskPath` (default ``"auto"``).
    """

    end: Any
    start: Any = None
    duration: float = 2.0
    t_start: float = 0.0
    orientation: Any = "auto"

    def anchored(self, p0, R0, n_joints):
        start = p0 if self.start is None else self.start
        return replace(
            self,
            start=_vec3(start, "start"),
            end=_vec3(self.end, "end"),
            duration=_positive(self.duration, "duration"),
            orientation=self._held(R0, n_joints),
        )

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        d = self.end - self.start
        s, ds, dds = _quintic((t - self.t_start) / self.duration)
        T = self.duration
        return TaskSample(
            self.start + s[:, None] * d,
            (ds / T)[:, None] * d,
            (dds / T**2)[:, None] * d,
            self._orientations(t.size),
        )

    def describe(self):
        end = np.round(np.asarray(self.end, float), 4).tolist()
        return f"line to {end} m in {self.duration:g} s"


@dataclass(frozen=True)
class Circle(TaskPath):
    """A circle of ``radius`` [m] in ``plane``, one turn per ``period`` [s], counter-clockwise
    about the plane's normal; its angular speed rises smoothly from zero over ``ramp`` [s].

    Attributes:
        radius: [m], > 0.
        centre: ``(3,)`` [m]; ``None``: the circle through the tool's start position, which
            is at angle ``start_angle`` on it.
        plane: ``"xy"``, ``"xz"``, ``"yz"`` or a normal vector ``(3,)``.
        period: Time of one turn at full speed [s].
        ramp: Duration of the smooth start [s] (0: full speed from t = 0).
        start_angle: The start's angle on the circle from the plane's first axis [rad].
        orientation: See :class:`TaskPath` (default ``"auto"``).
    """

    radius: float = 0.1
    centre: Any = None
    plane: Any = "xy"
    period: float = 4.0
    ramp: float = 0.5
    start_angle: float = 0.0
    orientation: Any = "auto"

    def anchored(self, p0, R0, n_joints):
        r = _positive(self.radius, "radius")
        u, v = plane_axes(self.plane)
        if float(self.ramp) < 0 or not math.isfinite(float(self.ramp)):
            raise InvalidParameterError(f"ramp must be >= 0 [s], got {self.ramp!r}.")
        th = float(self.start_angle)
        centre = p0 - r * (math.cos(th) * u + math.sin(th) * v) if self.centre is None else None
        return replace(
            self,
            radius=r,
            centre=_vec3(self.centre if centre is None else centre, "centre"),
            plane=(u, v),
            period=_positive(self.period, "period"),
            ramp=float(self.ramp),
            orientation=self._held(R0, n_joints),
        )

    def angle(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The angle θ(t) on the circle [rad] and its first two time derivatives."""
        w = 2 * math.pi / self.period
        ramp = self.ramp
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        if ramp == 0.0:
            return self.start_angle + w * t, np.full(t.shape, w), np.zeros(t.shape)
        x = np.minimum(t / ramp, 1.0)
        on = t < ramp
        # θ̇ = w σ(t/ramp), σ the quintic smoothstep; θ its integral
        S = np.where(on, x**4 * (2.5 - 3 * x + x * x), 0.5 + (t - ramp) / ramp)
        sigma = np.where(on, x**3 * (10 - 15 * x + 6 * x * x), 1.0)
        dsigma = np.where(on, 30 * x * x * (1 - x) ** 2 / ramp, 0.0)
        return self.start_angle + w * ramp * S, w * sigma, w * dsigma

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        u, v = self.plane
        th, dth, ddth = self.angle(t)
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        r = self.radius
        radial = c * u + s * v  # unit vector from the centre
        tangent = -s * u + c * v
        p = self.centre + r * radial
        vel = r * dth[:, None] * tangent
        acc = r * ddth[:, None] * tangent - r * (dth**2)[:, None] * radial
        return TaskSample(p, vel, acc, self._orientations(t.size))

    def describe(self):
        return f"circle r = {self.radius:g} m, one turn per {self.period:g} s"


@dataclass(frozen=True)
class ViaPoses(TaskPath):
    """Rest-to-rest quintic segments through ``positions[k]`` at ``times[k]`` (and, when given,
    ``orientations[k]``, interpolated along the geodesic between consecutive ones); the first
    pose before ``times[0]``, the last after ``times[-1]``.

    Attributes:
        times: ``(K,)`` strictly increasing times [s], K ≥ 2.
        positions: ``(K, 3)`` positions in the world [m].
        orientations: ``(K, 3, 3)`` rotations, or ``None``: ``orientation`` applies.
        orientation: See :class:`TaskPath` (default ``"auto"``), when ``orientations`` is None.
    """

    times: Any
    positions: Any
    orientations: Any = None
    orientation: Any = "auto"

    def anchored(self, p0, R0, n_joints):
        times = np.asarray(self.times, dtype=float)
        P = np.asarray(self.positions, dtype=float)
        if times.ndim != 1 or times.size < 2 or P.shape != (times.size, 3):
            raise ShapeError(
                f"via poses need K >= 2 times and K × 3 positions, got times {times.shape} and "
                f"positions {P.shape}."
            )
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(P))):
            raise InvalidParameterError("via poses' times and positions must be finite.")
        if np.any(np.diff(times) <= 0):
            raise InvalidParameterError("via poses' times must be strictly increasing.")
        Rs = None
        if self.orientations is not None:
            Rs = np.asarray(self.orientations, dtype=float)
            if Rs.shape != (times.size, 3, 3):
                raise ShapeError(f"orientations must be K × 3 × 3, got {Rs.shape}.")
            for k, R in enumerate(Rs):
                _rotation(R, f"orientations[{k}]")
        held = None if Rs is not None else self._held(R0, n_joints)
        return replace(self, times=times, positions=P, orientations=Rs, orientation=held)

    def evaluate(self, t):
        import pinocchio as pin

        t = np.asarray(t, dtype=float)
        times, P = self.times, self.positions
        seg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
        dur = np.diff(times)[seg]
        s, ds, dds = _quintic((t - times[seg]) / dur)
        d = P[seg + 1] - P[seg]
        p = P[seg] + s[:, None] * d
        vel = (ds / dur)[:, None] * d
        acc = (dds / dur**2)[:, None] * d
        if self.orientations is None:
            return TaskSample(p, vel, acc, self._orientations(t.size))
        Rs = self.orientations
        R = np.empty((t.size, 3, 3))
        for k in range(t.size):
            i = seg[k]
            w = pin.log3(Rs[i].T @ Rs[i + 1])
            R[k] = Rs[i] @ pin.exp3(s[k] * w)
        return TaskSample(p, vel, acc, R)

    def describe(self):
        return f"{len(self.times)} via poses, t = {np.asarray(self.times, float).tolist()} s"
