"""The plant: what the simulation loops step, behind one small interface.

A :class:`Plant` holds the arm's state ``(q, q̇)`` and advances it by one plant step ``dt``
under a torque held over the step and the loop's disturbance samples. The loops of
:func:`hoctl.simulate` speak to a plant and a controller only; everything between them — the
zero-order hold, the saturation, the sensors and actuators, the measurement noise, the logging
and the divergence test — is the loop's.

:class:`PinocchioPlant` is hoctl's own plant: the rigid-body dynamics of a
:class:`~hoctl.Robot` by Pinocchio's ABA (its batched ``abaInParallel`` for a batch), the URDF's
joint friction integrated implicitly, a payload picked up during the run, an integrator of
:mod:`hoctl.sim.integrators`, and a compiled step the compiled loop uses. A plant written in plain
Python (a closed-form pendulum, an arm with backlash, another physics engine) subclasses
:class:`Plant` and runs in the NumPy loop (docs/simulator.md, ``examples/own_plant.py``).
"""

from __future__ import annotations

import dataclasses
import os
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.robot import Robot

__all__ = ["PinocchioPlant", "Plant", "RobotPlant", "plant_summary"]


class Plant(ABC):
    """A simulated arm, stepped by :func:`hoctl.simulate`.

    A subclass gives :attr:`joint_names`, :meth:`reset`, :attr:`state` and :meth:`step`; the
    rest has defaults (revolute joints, no position or effort limits). States are ``(n,)`` —
    or ``(B, n)`` for a plant with :attr:`batched` true, which ``simulate(..., batch=B)`` needs.

    The loop calls :meth:`reset` once, then per control period :meth:`before_period` and
    ``control_dt / dt`` times :meth:`step`, reading :attr:`state` after each control period.
    """

    #: True if the plant steps ``(B, n)`` states (a batch of independent runs).
    batched: ClassVar[bool] = False

    # -------------------------------------------------------------- description
    @property
    @abstractmethod
    def joint_names(self) -> tuple[str, ...]:
        """The joints' names, in the order of ``q``."""

    @property
    def nv(self) -> int:
        """Number of joints n."""
        return len(self.joint_names)

    @property
    def name(self) -> str:
        """A label for results and reports (default: the class name)."""
        return type(self).__name__

    @property
    def joint_types(self) -> tuple[str, ...]:
        """``"revolute"`` or ``"prismatic"`` per joint (units, divergence bounds); default all
        revolute."""
        return ("revolute",) * self.nv

    @property
    def position_limits(self) -> np.ndarray:
        """``(2, n)`` lower and upper position limits [rad or m] (default: none, ∓inf)."""
        return np.array([[-np.inf] * self.nv, [np.inf] * self.nv])

    @property
    def effort_limits(self) -> np.ndarray:
        """``(n,)`` torque limits [N·m or N] the loop saturates at (default: none, inf)."""
        return np.full(self.nv, np.inf)

    @property
    def integrator(self) -> str:
        """The name of the step the plant takes (a result's ``meta["integrator"]``)."""
        return "custom"

    def describe(self) -> dict[str, Any]:
        """The plant as plain data (a result's ``meta["plant"]``)."""
        return {"type": type(self).__name__, "name": self.name, "integrator": self.integrator}

    # -------------------------------------------------------------- stepping
    @abstractmethod
    def reset(self, q0: np.ndarray, dq0: np.ndarray) -> None:
        """Start a run at ``q0`` [rad or m], ``dq0`` [rad/s or m/s], each ``(n,)`` (or
        ``(B, n)``)."""

    @property
    @abstractmethod
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The current ``(q, q̇)`` (the loop copies what it keeps)."""

    @abstractmethod
    def step(
        self, dt: float, tau: np.ndarray, td: np.ndarray, active: np.ndarray | None = None
    ) -> bool:
        """Advance the state by ``dt`` [s] under the torque ``tau`` [N·m], held over the step.

        Args:
            dt: The plant step [s].
            tau: ``(n,)`` (or ``(B, n)``) torque applied [N·m].
            td: ``(3, n)`` external disturbance τ_d [N·m] at the start, the middle and the end
                of the step (it enters as ``τ − τ_d``).
            active: For a batch, ``(B,)`` the runs still going (the others may be left as they
                are: the loop freezes them); ``None``: all.

        Returns:
            False if the step failed (a non-finite state, a solver that did not converge);
            the loop then ends the run as diverged. Never raises for that.
        """

    def set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Overwrite the state (a batched plant: the loop freezes its diverged runs so)."""
        raise HoctlError(
            f"{type(self).__name__} cannot set its state: a plant with batched = True must "
            "define set_state(q, dq) (the loop freezes a diverged run of a batch with it)."
        )

    def before_period(self, t: float) -> bool:
        """Called at every control instant ``t`` [s] before the period is integrated; True
        if the plant changed (its compiled step must be made again). Default: nothing."""
        return False

    def compiled_step(self, w, td, alive, dt: float, batched: bool):
        """The plant step for the compiled loop, or ``None`` (default: the NumPy loop runs).

        A plant that offers one returns ``step(i, all_alive) -> bool``, which advances the
        state held in the work array ``w`` (rows ``Q``, ``DQ`` of :mod:`hoctl.sim.kernels`, the
        torque in ``w[TAU]`` and ``w[TEFF] = τ − τ_d(start)`` set by the loop) by one step of
        ``dt`` with the disturbance samples ``td[i : i + 3]``, and returns whether every live
        run's state is finite.
        """
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.nv}, integrator={self.integrator!r})"


class RobotPlant(Plant):
    """A plant of a :class:`~hoctl.Robot` (``self.robot``): its joints, joint types, position
    and effort limits and name are the robot's (hoctl's plants; a subclass may override any)."""

    robot: Robot

    @property
    def joint_names(self):
        return self.robot.joint_names

    @property
    def nv(self):
        return self.robot.nv

    @property
    def name(self):
        """The robot's name (a result names the arm; ``meta["plant"]`` names the plant)."""
        return self.robot.name

    @property
    def joint_types(self):
        return self.robot.joint_types

    @property
    def position_limits(self):
        return self.robot.position_limits

    @property
    def effort_limits(self):
        return self.robot.effort_limits


class PinocchioPlant(RobotPlant):
    """A :class:`~hoctl.Robot`'s rigid-body dynamics by Pinocchio, with joint friction and a
    payload change: what ``simulate(robot, ...)`` steps.

    Args:
        robot: The arm (its mass matrix, armature included; its joint limits).
        integrator: The step's name (:data:`hoctl.sim.integrators.INTEGRATORS`): ``"rk4"``
            (default) or ``"euler"``; with friction these become ``"imex-ars222"`` and
            ``"time-stepping"`` (:attr:`integrator` names the step taken).
        friction: The joint friction (:func:`hoctl.sim.friction.as_friction`): ``"urdf"``
            (default), ``"smooth"``, ``"stick-slip"``, a :class:`~hoctl.sim.Friction`, or
            ``None``/``"none"``.
        payload_change: A :class:`~hoctl.sim.PayloadChange` (the last body picks up a point
            mass at a given time), or ``None``.
    """

    batched = True

    def __init__(
        self,
        robot: Robot,
        *,
        integrator: str = "rk4",
        friction: Any = "urdf",
        payload_change: Any = None,
    ) -> None:
        from hoctl.sim.effects import PayloadChange
        from hoctl.sim.friction import as_friction
        from hoctl.sim.integrators import resolve_integrator

        if not isinstance(robot, Robot):
            raise InvalidParameterError(
                f"PinocchioPlant needs a hoctl.Robot, got {type(robot).__name__}; load one with "
                "hoctl.load_robot(...)."
            )
        if payload_change is not None and not isinstance(payload_change, PayloadChange):
            raise InvalidParameterError(
                "payload_change must be a hoctl.sim.PayloadChange or None, got "
                f"{type(payload_change).__name__}."
            )
        self.robot = robot
        self.friction = as_friction(friction, robot)
        self.integrator_class = resolve_integrator(integrator, self.friction is not None)
        self.payload_change = payload_change
        self._after = None if payload_change is None else payload_change.plant(robot)
        self._fstep = None
        if self.friction is not None:
            from hoctl.sim.friction import FrictionStep

            self._fstep = FrictionStep(self.friction, robot)
        self._integrators: dict[float, Any] = {}
        self._q = self._dq = None
        self._current = robot

    # -------------------------------------------------------------- description
    @property
    def integrator(self) -> str:
        return self.integrator_class.name

    @property
    def current_robot(self) -> Robot:
        """The robot being stepped (after a payload change: the heavier one)."""
        return self._current

    def describe(self) -> dict[str, Any]:
        out = {
            "type": "pinocchio",
            "name": self.robot.name,
            "integrator": self.integrator,
            "friction": None if self.friction is None else self.friction.describe(),
        }
        if self.payload_change is not None:
            out["payload_change"] = dataclasses.asdict(self.payload_change)
        return out

    # -------------------------------------------------------------- stepping (NumPy loop)
    def reset(self, q0, dq0) -> None:
        q0, dq0 = np.array(q0, dtype=float), np.array(dq0, dtype=float)
        if q0.shape[-1] != self.nv or q0.ndim > 2 or dq0.shape != q0.shape:
            raise ShapeError(
                f"the plant has {self.nv} joints: q0 and dq0 must be ({self.nv},) or "
                f"(B, {self.nv}), got {q0.shape} and {dq0.shape}."
            )
        self._q, self._dq = q0, dq0
        self._switch(self.robot)

    @property
    def state(self):
        return self._q, self._dq

    def set_state(self, q, dq) -> None:
        self._q, self._dq = q, dq

    def before_period(self, t: float) -> bool:
        if self._after is None or self._current is self._after:
            return False
        if t < self.payload_change.t - 1e-12:
            return False
        self._switch(self._after)  # the payload is picked up
        return True

    def _switch(self, robot: Robot) -> None:
        self._current = robot
        if self._fstep is not None:
            self._fstep.set_plant(robot)
        self._dyn = None

    def _integrator(self, dt: float):
        integ = self._integrators.get(dt)
        if integ is None:
            integ = self._integrators[dt] = self.integrator_class(dt)
        return integ

    def dynamics(self, batched: bool, alive=None) -> _Dynamics:
        """The :class:`~hoctl.sim.integrators.Dynamics` of the robot being stepped (its ABA,
        its friction solve) on single or batched states."""
        return _Dynamics(self._current, self._fstep, batched, alive)

    def step(self, dt, tau, td, active=None) -> bool:
        dyn = self._dyn
        batched = self._q.ndim == 2
        if dyn is None or dyn.batched != batched:
            dyn = self._dyn = self.dynamics(batched)
        dyn.active = active
        q, dq = self._integrator(dt).step(dyn, self._q, self._dq, tau, td[0], td[1], td[2])
        self._q, self._dq = q, dq
        return True  # the loop tests the state's finiteness itself

    # -------------------------------------------------------------- compiled loop
    def compiled_step(self, w, td, alive, dt, batched):
        from hoctl.sim.pinocchio_compiled import batch_step, single_step

        make = batch_step if batched else single_step
        return make(self, self._integrator(dt), w, td, alive)


def plant_summary(plant: dict | None) -> str:
    """A result's ``meta["plant"]`` (:meth:`Plant.describe`) in one line."""
    if not plant:
        return "unknown"
    if plant.get("type") == "mujoco":
        src = "its URDF" if plant.get("source") == "urdf" else os.path.basename(plant["file"])
        step = plant.get("timestep")
        at = f", timestep {step:g} s" if step else ""
        return (
            f"MuJoCo {plant.get('mujoco_version')} ({plant['integrator'].removeprefix('mujoco-')}"
            f"{at}), the model of {src}; joint limits enforced, contacts "
            f"{'on' if plant.get('contacts') else 'off'}"
        )
    if plant.get("type") == "pinocchio":
        return f"hoctl's Pinocchio plant ({plant.get('integrator')})"
    return f"{plant.get('name')} ({plant.get('type')}, {plant.get('integrator')})"


class _Dynamics:
    """A robot's ABA and friction solve as an integrator calls them (one state or a batch;
    the runs not ``active`` are skipped by the friction solve)."""

    def __init__(self, robot: Robot, fstep, batched: bool, active=None) -> None:
        self.batched, self.fstep, self.active = batched, fstep, active
        self.n = robot.nv
        if batched:
            self.aba = robot.aba_unchecked
        else:
            import pinocchio as pin

            aba, model, data = pin.aba, robot.model, robot.data

            def single(q, v, tau):
                return aba(model, data, q, v, tau)

            self.aba = single
        self._all = np.ones(1, dtype=bool)

    def solve_friction(self, q, v, s) -> None:
        if self.fstep is None:
            return
        rows_q, rows_v = np.reshape(q, (-1, self.n)), np.reshape(v, (-1, self.n))
        if not np.shares_memory(rows_v, v):
            raise ShapeError("solve_friction works in place: pass a contiguous velocity array.")
        active = self.active
        if active is None:
            self.fstep.solve(rows_q, rows_v, s, self._all, True)
        else:
            self.fstep.solve(rows_q, rows_v, s, active, bool(active.all()))
