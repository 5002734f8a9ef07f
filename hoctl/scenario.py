"""Scenarios: a robot, a reference, a disturbance, an uncertainty mode and a horizon, run for any
controller. :func:`paper_scenario` is the paper's (§7)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = ["PAPER_SMC_EPSILON", "Scenario", "paper_scenario"]

#: SMC switching gain of the paper scenario [rad/s²]. In the paper's uncertainty mode the SMC knows
#: M(q) but not f = −M⁻¹(C q̇ + G), so ε must dominate sup |f + d| along the scenario, which is
#: 4.09 rad/s² on joint 2 of the paper's arm (0.077 and 0.53 on joints 1 and 3): 1.2 × 4.09 → 5.
PAPER_SMC_EPSILON = 5.0


@dataclass(frozen=True)
class Scenario:
    """A closed-loop test case.

    Attributes:
        robot: Robot name or URDF path.
        joints: Joints to control (others locked), or ``None`` for all.
        amplitude: Reference amplitude [rad]: ``q_d = offset + amplitude · sin(omega t)``.
        omega: Reference angular frequency [rad/s].
        offset: ``"home"`` (the robot's SRDF reference posture if it has one, else zero),
            ``"zero"``, or ``(n,)`` positions [rad].
        initial_error: ``q(0) = q_d(0) + initial_error`` [rad] on every joint, ``q̇(0) = 0``.
        disturbance: ``"paper"`` (0.5 sin t [N·m] on every joint) or ``"none"``.
        uncertainty: ``"paper"``, ``"exact"`` or ``"nominal"`` (see
            :mod:`hoctl.controllers.knowledge`).
        T: Duration [s].
        dt: Plant step [s].
        control_dt: Controller period [s] (default ``dt``).
        integrator: ``"rk4"`` or ``"euler"``.
        controller_params: Per-controller parameter overrides of this scenario.
    """

    robot: str = "three_joint_arm"
    joints: tuple[str, ...] | None = None
    amplitude: float = 0.1
    omega: float = 1.0
    offset: Any = "home"
    initial_error: float = 0.09
    disturbance: str = "paper"
    uncertainty: str = "paper"
    T: float = 10.0
    dt: float = 1e-3
    control_dt: float | None = None
    integrator: str = "rk4"
    controller_params: dict[str, dict[str, Any]] = field(default_factory=dict)

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def load_robot(self, n_threads: int | None = None):
        """The plant of the scenario (``n_threads``: threads of its batched dynamics)."""
        from hoctl.robot import load_robot

        return load_robot(
            self.robot, joints=list(self.joints) if self.joints else None, n_threads=n_threads
        )

    def home(self, robot) -> np.ndarray:
        """The reference offset ``(n,)`` [rad] for ``robot``."""
        if isinstance(self.offset, str):
            if self.offset == "zero":
                return np.zeros(robot.nv)
            if self.offset == "home":
                return _home_posture(robot)
            raise InvalidParameterError(
                f"offset must be 'home', 'zero' or n positions, got {self.offset!r}."
            )
        off = np.asarray(self.offset, dtype=float)
        if off.shape != (robot.nv,):
            raise InvalidParameterError(f"offset must have {robot.nv} values, got {off.shape}.")
        return off

    def reference(self, robot):
        """The scenario's reference for ``robot``."""
        from hoctl.trajectories import Sinusoid

        return Sinusoid(self.amplitude, self.omega, offset=self.home(robot))

    def initial_state(self, robot, reference) -> tuple[np.ndarray, np.ndarray]:
        """``(q0, dq0)`` [rad, rad/s]."""
        q_d0 = reference(0.0)[0]
        return q_d0 + self.initial_error, np.zeros(robot.nv)

    def controller(self, name: str, robot, **params):
        """Controller ``name`` with this scenario's overrides, then ``params``."""
        from hoctl.controllers import make_controller

        merged = {**self.controller_params.get(name, {}), **params}
        merged.setdefault("uncertainty", self.uncertainty)
        return make_controller(name, robot, **merged)

    def run(self, controller, robot=None, **simulate_kwargs):
        """Simulate ``controller`` (a name or a :class:`~hoctl.controllers.Controller`)."""
        from hoctl.sim import simulate

        robot = self.load_robot() if robot is None else robot
        if isinstance(controller, str):
            controller = self.controller(controller, robot)
        ref = self.reference(robot)
        q0, dq0 = self.initial_state(robot, ref)
        kwargs = {
            "T": self.T,
            "dt": self.dt,
            "control_dt": self.control_dt,
            "integrator": self.integrator,
            "disturbance": None if self.disturbance == "none" else self.disturbance,
            "q0": q0,
            "dq0": dq0,
            "meta": {"scenario": self.describe()},
        }
        kwargs.update(simulate_kwargs)
        return simulate(robot, controller, ref, **kwargs)

    def describe(self) -> dict[str, Any]:
        """Plain-data description (for metadata and reports)."""
        return {
            "robot": self.robot,
            "joints": list(self.joints) if self.joints else None,
            "reference": f"{self.amplitude:g} sin({self.omega:g} t) + offset ({self.offset})"
            if isinstance(self.offset, str)
            else f"{self.amplitude:g} sin({self.omega:g} t) + offset",
            "initial_error": self.initial_error,
            "disturbance": self.disturbance,
            "uncertainty": self.uncertainty,
            "T": self.T,
            "dt": self.dt,
            "control_dt": self.control_dt or self.dt,
            "integrator": self.integrator,
        }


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


def paper_scenario(**changes) -> Scenario:
    """The paper's scenario (§7): the 3-joint arm, ``q_d = 0.1 sin t``, ``x(0) = (0.09, 0)``,
    ``τ_d = 0.5 sin t``, M known and f unknown, 10 s at 1 kHz; the SMC's ε sized to the unknown f
    (:data:`PAPER_SMC_EPSILON`)."""
    base = Scenario(controller_params={"smc": {"epsilon": PAPER_SMC_EPSILON}})
    return base.replace(**changes) if changes else base
