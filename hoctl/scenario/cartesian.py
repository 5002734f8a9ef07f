"""Cartesian reference sections of a scenario: the tool draws a circle or a straight line, solved
into a joint reference by inverse kinematics (:class:`~hoctl.trajectories.CartesianReference`).

The IK starts from the section's ``offset`` posture (``"home"`` by default); when the tool's
Jacobian is (near) singular there — a UR arm's zero posture is stretched out — from a nearby
well-conditioned posture (:func:`~hoctl.trajectories.ready_posture`; the scenario's description
names it). A path left undetermined is anchored at the tool's pose in that posture, so the default
circle passes through the tool's start. The solved reference is kept per robot and horizon (the
IK runs once, not once per controller).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
import weakref
from abc import abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, HoctlWarning, InvalidParameterError
from hoctl.scenario.references import REFERENCE_SECTIONS, ReferenceSection, _numbers

__all__ = ["ORIENTATIONS", "CartesianSection", "CircleSection", "LineSection"]

#: The ``orientation`` choices of a Cartesian section: hold the tool's start orientation on arms
#: of six joints or more (``"auto"``), always (``"initial"``), or leave it free (``"free"``).
ORIENTATIONS = ("auto", "initial", "free")


@dataclass(frozen=True, eq=False, kw_only=True)
class CartesianSection(ReferenceSection):
    """A task-space reference of the tool.

    Attributes:
        frame: The tool frame (default: the robot's tool frame, ``hoctl info`` names it).
        orientation: ``"auto"``, ``"initial"`` or ``"free"`` (:data:`ORIENTATIONS`).
    """

    frame: str | None = None
    orientation: str = "auto"

    def __post_init__(self) -> None:
        if self.orientation not in ORIENTATIONS:
            raise InvalidParameterError(
                f"reference.orientation must be one of {', '.join(ORIENTATIONS)}, got "
                f"{self.orientation!r}."
            )
        object.__setattr__(self, "_built", weakref.WeakKeyDictionary())

    def __getstate__(self):  # the solved references stay behind (a worker solves its own)
        return {k: v for k, v in self.__dict__.items() if k != "_built"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        object.__setattr__(self, "_built", weakref.WeakKeyDictionary())

    @abstractmethod
    def _path(self, p0: np.ndarray):
        """The task path, given the tool's start position ``p0`` [m]."""

    def start_posture(self, robot) -> np.ndarray:
        """Where the IK starts: the offset posture, or a well-conditioned one near it."""
        from hoctl.trajectories import ready_posture

        rows = 3 if self._orientation(robot) is None else 6
        return ready_posture(robot, self.home(robot), frame=self.frame, rows=rows)

    def _orientation(self, robot):
        if self.orientation == "free" or (self.orientation == "auto" and robot.nv < 6):
            return None
        return "initial"

    def build(self, robot, T):
        from hoctl.trajectories import CartesianReference

        cache = self._built.setdefault(robot, {})
        if float(T) not in cache:
            q0 = self.start_posture(robot)
            p0 = robot.frame_position(q0, self.frame)
            try:
                ref = CartesianReference(robot, self._path(p0), T, q_start=q0, frame=self.frame)
            except HoctlError as exc:
                other = self._inward(p0)
                if other is None:
                    raise
                section, why = other
                try:
                    ref = CartesianReference(
                        robot, section._path(p0), T, q_start=q0, frame=self.frame
                    )
                except HoctlError:
                    raise exc from None
                warnings.warn(HoctlWarning(f"{why}."), stacklevel=2)
            cache[float(T)] = ref
        return cache[float(T)]

    def _inward(self, p0: np.ndarray):
        """Another path of this default kind when the default leaves the workspace, and why:
        ``None`` (a path given in full is the user's; only a circle's default side can move)."""
        return None


@dataclass(frozen=True, eq=False, kw_only=True)
class CircleSection(CartesianSection):
    """The tool draws a circle (:class:`~hoctl.trajectories.Circle`).

    Attributes:
        radius: [m]. centre: ``(3,)`` [m] in the world, or ``None``: through the tool's start.
        plane: ``"xy"``, ``"xz"``, ``"yz"`` or a normal vector. period: One turn [s].
        ramp: The smooth start [s]. start_angle: The start's angle on the circle [rad].
    """

    kind = "circle"

    radius: float = 0.1
    centre: Any = None
    plane: Any = "xy"
    period: float = 4.0
    ramp: float = 0.5
    start_angle: float = 0.0

    def _inward(self, p0: np.ndarray):
        """The default circle on the side of the tool's start that faces the robot's base axis
        (a stretched arm cannot reach the outer side), when the centre is not given."""
        if self.centre is not None:
            return None
        from hoctl.trajectories.task_paths import plane_axes

        plane = self.plane if isinstance(self.plane, str) else _numbers(self.plane, "plane")
        u, v = plane_axes(plane)
        du, dv = float(np.dot(p0, u)), float(np.dot(p0, v))
        if math.hypot(du, dv) < 1e-9:  # the start on the base axis: no inward side
            return None
        angle = math.atan2(dv, du)
        if abs(math.remainder(angle - float(self.start_angle), 2 * math.pi)) < 1e-9:
            return None
        why = (
            f"the default circle through the tool's start leaves the workspace; it is drawn on "
            f"the side facing the base instead (start_angle = {angle:.4g} rad; give "
            "reference.centre or start_angle to choose)"
        )
        return dataclasses.replace(self, start_angle=angle), why

    def _path(self, p0):
        from hoctl.trajectories import Circle

        centre = None if self.centre is None else _numbers(self.centre, "reference.centre")
        plane = self.plane
        if not isinstance(plane, str):
            plane = _numbers(plane, "reference.plane")
        held = None if self.orientation == "free" else self.orientation
        return Circle(
            radius=self.radius, centre=centre, plane=plane, period=self.period, ramp=self.ramp,
            start_angle=self.start_angle, orientation=held,
        )  # fmt: skip

    def describe(self):
        where = "through the tool's start" if self.centre is None else f"centre {self.centre} m"
        plane = self.plane if isinstance(self.plane, str) else f"normal {self.plane}"
        return (
            f"tool circle r = {self.radius:g} m in {plane}, {where}, one turn per "
            f"{self.period:g} s (IK from the {self.offset} posture or a well-conditioned one "
            "near it)"
        )


@dataclass(frozen=True, eq=False, kw_only=True)
class LineSection(CartesianSection):
    """The tool moves along a straight line by ``displacement`` [m] (world axes), rest to rest
    (:class:`~hoctl.trajectories.Line`).

    Attributes:
        displacement: ``(3,)`` [m] from the tool's start. duration: Motion time [s].
        t_start: When the motion begins [s].
    """

    kind = "line"

    displacement: Any = (0.1, 0.0, 0.0)
    duration: float = 2.0
    t_start: float = 0.0

    def _path(self, p0):
        from hoctl.trajectories import Line

        d = _numbers(self.displacement, "reference.displacement")
        if d.shape != (3,):
            raise InvalidParameterError(
                f"reference.displacement must be 3 numbers (x, y, z) [m], got {d.size}."
            )
        held = None if self.orientation == "free" else self.orientation
        return Line(end=p0 + d, start=p0, duration=self.duration, t_start=self.t_start,
                    orientation=held)  # fmt: skip

    def describe(self):
        return (
            f"tool line by {list(np.asarray(self.displacement, float))} m in "
            f"{self.duration:g} s (IK from the {self.offset} posture or a well-conditioned one "
            "near it)"
        )


REFERENCE_SECTIONS.update({cls.kind: cls for cls in (CircleSection, LineSection)})
