"""The reference sections of a scenario: one typed section (:class:`SinusoidSection`,
:class:`QuinticSection`, :class:`ViaPointsSection`, and the tool's paths of
:mod:`hoctl.scenario.cartesian`), given relative to an offset posture (``"home"``: the robot's SRDF
reference posture if it has one, else zero)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = [
    "REFERENCE_SECTIONS",
    "QuinticSection",
    "ReferenceSection",
    "SinusoidSection",
    "ViaPointsSection",
]


# ---------------------------------------------------------------- reference sections
@dataclass(frozen=True, eq=False)
class ReferenceSection(ABC):
    """The reference of a scenario, relative to an offset posture.

    Attributes:
        offset: ``"home"`` (the robot's SRDF reference posture if it has one, else zero),
            ``"zero"``, or ``(n,)`` positions [rad or m].
    """

    #: The ``type`` of the ``[reference]`` table of a scenario file.
    kind: ClassVar[str]

    offset: Any = "home"

    def home(self, robot) -> np.ndarray:
        """The offset posture ``(n,)`` [rad or m] for ``robot``."""
        if isinstance(self.offset, str):
            if self.offset == "zero":
                return np.zeros(robot.nv)
            if self.offset == "home":
                return inside_limits(robot, _home_posture(robot))
            raise InvalidParameterError(
                f"offset must be 'home', 'zero' or n positions, got {self.offset!r}."
            )
        off = _numbers(self.offset, "reference.offset")
        if off.shape != (robot.nv,):
            raise InvalidParameterError(f"offset must have {robot.nv} values, got {off.shape}.")
        return off

    @abstractmethod
    def build(self, robot, T: float):
        """The :class:`~hoctl.trajectories.Reference` for ``robot`` and horizon ``T`` [s]."""

    @abstractmethod
    def describe(self) -> str:
        """A one-line description."""


@dataclass(frozen=True, eq=False)
class SinusoidSection(ReferenceSection):
    """``q_d = offset + amplitude · sin(omega t)`` on every joint.

    Attributes:
        amplitude: [rad or m].
        omega: [rad/s].
    """

    kind = "sinusoid"

    amplitude: float = 0.1
    omega: float = 1.0

    def build(self, robot, T):
        from hoctl.trajectories import Sinusoid

        return Sinusoid(self.amplitude, self.omega, offset=self.home(robot))

    def describe(self):
        amp = np.round(np.asarray(self.amplitude, dtype=float), 6).tolist()
        amp = f"{amp:g}" if isinstance(amp, float) else str(amp)
        text = f"{amp} sin({self.omega:g} t) + offset"
        return f"{text} ({self.offset})" if isinstance(self.offset, str) else text


@dataclass(frozen=True, eq=False)
class QuinticSection(ReferenceSection):
    """A rest-to-rest quintic from ``offset + start`` to ``offset + goal``.

    Attributes:
        start: A number or ``(n,)`` [rad or m], relative to the offset.
        goal: A number or ``(n,)``, relative to the offset.
        t_start: Start of the motion [s].
        t_end: End of the motion [s] (``None``: half the horizon).
    """

    kind = "quintic"

    start: Any = 0.0
    goal: Any = 0.5
    t_start: float = 0.0
    t_end: float | None = None

    def build(self, robot, T):
        from hoctl.trajectories import Quintic

        home = self.home(robot)
        ends = {}
        for key in ("start", "goal"):
            v = _numbers(getattr(self, key), f"reference.{key}")
            if v.shape not in ((), (robot.nv,)):
                raise InvalidParameterError(
                    f"reference.{key} must be a number or {robot.nv} values (one per joint of "
                    f"{robot.name}), got {v.size}."
                )
            ends[key] = np.broadcast_to(home + v, (robot.nv,))
        t_end = 0.5 * T if self.t_end is None else float(self.t_end)
        return Quintic(ends["start"], ends["goal"], t_end=t_end, t_start=float(self.t_start))

    def describe(self):
        return f"quintic from offset + {self.start} to offset + {self.goal}"


@dataclass(frozen=True, eq=False, kw_only=True)
class ViaPointsSection(ReferenceSection):
    """A C² spline through ``offset + points[k]`` at ``times[k]``.

    Attributes:
        times: ``(K,)`` strictly increasing times [s].
        points: ``(K, n)`` positions relative to the offset [rad or m].
    """

    kind = "via_points"

    times: Any
    points: Any

    def build(self, robot, T):
        from hoctl.trajectories import ViaPoints

        points = _numbers(self.points, "reference.points")
        if points.ndim != 2 or points.shape[1] != robot.nv or points.shape[0] < 2:
            raise InvalidParameterError(
                f"reference.points must be K >= 2 rows of {robot.nv} values (one per joint of "
                f"{robot.name}), got shape {points.shape}."
            )
        return ViaPoints(_numbers(self.times, "reference.times"), self.home(robot) + points)

    def describe(self):
        return f"via points at t = {np.asarray(self.times).tolist()} + offset"


def _numbers(value, key: str) -> np.ndarray:
    """``value`` as a float array, or an error naming its key (text, ragged lists, booleans)."""
    raw = np.asarray(value, dtype=object) if not isinstance(value, np.ndarray) else value
    if raw.dtype == bool or any(isinstance(v, (bool, np.bool_)) for v in raw.reshape(-1)):
        raise InvalidParameterError(f"{key} must hold numbers, not booleans.")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        text = repr(value)
        raise InvalidParameterError(
            f"{key} must be a number or a rectangular array of numbers, got "
            f"{text if len(text) <= 60 else text[:57] + '...'}."
        ) from None
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{key} must be finite.")
    return arr


#: Reference sections by ``kind``.
REFERENCE_SECTIONS: dict[str, type[ReferenceSection]] = {
    cls.kind: cls for cls in (SinusoidSection, QuinticSection, ViaPointsSection)
}


#: How far inside its limits a joint's "home" must be, as a fraction of its range.
HOME_MARGIN = 0.05


def inside_limits(robot, q: np.ndarray) -> np.ndarray:
    """``q`` with each joint that lies outside its limits, or within :data:`HOME_MARGIN` of its
    range from one, moved to the middle of its range (a prismatic quill whose zero is its top
    stop, a Panda elbow whose zero is outside [-3.07, -0.07]); the other joints unchanged."""
    lo, hi = np.asarray(robot.position_limits, dtype=float)
    finite = np.isfinite(lo) & np.isfinite(hi)
    margin = np.where(finite, HOME_MARGIN * (hi - lo), 0.0)
    out = (q < lo + margin) | (q > hi - margin)
    return np.where(finite & out, 0.5 * (lo + hi), q)


def _home_posture(robot) -> np.ndarray:
    """SRDF reference posture of the controlled joints, if the robot came with one."""
    desc = robot.description
    if desc.source and desc.q_reference:
        import pinocchio as pin

        try:
            full = pin.buildModelFromXML(desc.xml)
            q_full = np.array(desc.q_reference)
            return np.array(
                [q_full[full.joints[full.getJointId(n)].idx_q] for n in robot.joint_names]
            )
        except (RuntimeError, ValueError, IndexError):
            pass
    return np.zeros(robot.nv)
