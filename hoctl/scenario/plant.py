"""Which plant a scenario's runs step: hoctl's Pinocchio plant of the robot (default), or MuJoCo's
model of the robot's URDF or of an MJCF file (``--plant``, ``[plant]``)."""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hoctl.errors import InvalidParameterError

__all__ = ["PLANT_KINDS", "PlantChoice"]

#: The plants a scenario can choose.
PLANT_KINDS = ("pinocchio", "mujoco")

# built MuJoCo plants per robot (building one reads and checks the model: done once per robot)
_BUILT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class PlantChoice:
    """A scenario's plant.

    Attributes:
        kind: ``"pinocchio"`` (hoctl's plant of the robot, default) or ``"mujoco"``.
        mjcf: For MuJoCo: an MJCF file of the arm [path]; ``None``: MuJoCo reads the robot's URDF.
        joint_map: ``((robot joint, MuJoCo joint), ...)``; ``None``: by name, else by order.
        joint_offset: ``"auto"`` (detected), ``"none"``, or ``((joint, offset [rad or m]), ...)``
            (``(("*", offset),)``: one offset for every joint).
        contacts: MuJoCo computes contacts (default off).
        integrator: MuJoCo's integrator (``rk4``, ``implicitfast``, ``implicit``, ``euler``).
        timestep: MuJoCo's step [s]; ``None``: the scenario's ``dt``.
    """

    kind: str = "pinocchio"
    mjcf: str | None = None
    joint_map: tuple[tuple[str, str], ...] | None = None
    joint_offset: Any = "auto"
    contacts: bool = False
    integrator: str = "rk4"
    timestep: float | None = None

    def __post_init__(self) -> None:
        from hoctl.sim.mujoco import MUJOCO_INTEGRATORS

        if self.kind not in PLANT_KINDS:
            raise InvalidParameterError(
                f"the plant must be one of {', '.join(PLANT_KINDS)} (or mujoco:FILE.xml), got "
                f"{self.kind!r}."
            )
        if self.integrator not in MUJOCO_INTEGRATORS:
            raise InvalidParameterError(
                f"MuJoCo's integrator must be one of {', '.join(MUJOCO_INTEGRATORS)}, got "
                f"{self.integrator!r}."
            )
        ts = self.timestep
        if ts is not None and not (isinstance(ts, (int, float)) and math.isfinite(ts) and ts > 0):
            raise InvalidParameterError(f"MuJoCo's timestep must be > 0 [s], got {ts!r}.")
        if self.kind == "pinocchio" and self.mujoco_options_given():
            raise InvalidParameterError(
                "the MuJoCo plant's options (an MJCF file, a joint map or offsets, contacts, "
                "MuJoCo's integrator or timestep) need the MuJoCo plant: give --plant mujoco "
                '(a scenario file: [plant] type = "mujoco").'
            )

    def mujoco_options_given(self) -> bool:
        """Whether any MuJoCo option differs from its default."""
        return (
            self.mjcf is not None
            or self.joint_map is not None
            or not (isinstance(self.joint_offset, str) and self.joint_offset == "auto")
            or self.contacts
            or self.integrator != "rk4"
            or self.timestep is not None
        )

    @classmethod
    def parse(cls, text: str, **options) -> PlantChoice:
        """``"pinocchio"``, ``"mujoco"`` or ``"mujoco:FILE.xml"`` with the MuJoCo options."""
        kind, sep, file = str(text).partition(":")
        kind = kind.strip()
        if kind not in PLANT_KINDS or (sep and kind != "mujoco") or (sep and not file.strip()):
            raise InvalidParameterError(
                f"--plant takes pinocchio, mujoco or mujoco:FILE.xml, got {text!r}."
            )
        return cls(kind=kind, mjcf=file.strip() if sep else None, **options)

    def offset_value(self):
        """:attr:`joint_offset` as :class:`~hoctl.sim.mujoco.MujocoPlant` takes it."""
        off = self.joint_offset
        if isinstance(off, str):
            return off
        off = tuple(off)
        if len(off) == 1 and off[0][0] == "*":
            return float(off[0][1])
        return {k: float(v) for k, v in off}

    @property
    def label(self) -> str:
        """``pinocchio``, ``mujoco`` or ``mujoco:FILE`` (the file's name)."""
        if self.kind == "mujoco" and self.mjcf:
            return f"mujoco:{Path(self.mjcf).name}"
        return self.kind

    def describe(self) -> dict[str, Any]:
        """As plain data (a scenario's description)."""
        out: dict[str, Any] = {"type": self.kind}
        if self.kind == "mujoco":
            out.update(
                mjcf=self.mjcf,
                joint_map=None if self.joint_map is None else dict(self.joint_map),
                joint_offset=self.offset_value(),
                contacts=self.contacts,
                integrator=self.integrator,
                timestep=self.timestep,
            )
        return out

    def build(self, robot, friction: Any = "urdf"):
        """The plant for ``robot``: ``None`` for hoctl's Pinocchio plant (the scenario's runs
        step the Robot), else the :class:`~hoctl.sim.mujoco.MujocoPlant` (built once per robot
        and choice)."""
        if self.kind == "pinocchio":
            return None
        key = (self, repr(friction))
        per_robot = _BUILT.setdefault(robot, {})
        plant = per_robot.get(key)
        if plant is None:
            from hoctl.sim.mujoco import MujocoPlant

            offset = self.offset_value()
            plant = per_robot[key] = MujocoPlant(
                robot,
                self.mjcf,
                joint_map=None if self.joint_map is None else dict(self.joint_map),
                joint_offset=offset,
                contacts=self.contacts,
                integrator=self.integrator,
                timestep=self.timestep,
                friction="urdf" if self.mjcf else friction,
            )
        return plant
