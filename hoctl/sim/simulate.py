"""Closed-loop simulation of a controller on a plant (single runs and batches).

:func:`simulate` checks its arguments into a :class:`_Setup`, runs one stepping loop — the
compiled loop (:mod:`hoctl.sim.compiled`: Numba kernels, for a controller that has a kernel on a
plant with a compiled step) or the NumPy loop (:func:`hoctl.sim.loop.run_loop`: a single run is
handled as a batch of one for the divergence bookkeeping) — and assembles the
:class:`~hoctl.sim.SimResult`. The plant is a :class:`~hoctl.sim.plant.Plant` (a
:class:`~hoctl.Robot` means :class:`~hoctl.sim.plant.PinocchioPlant`); the integrators are in
:mod:`hoctl.sim.integrators`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hoctl.controllers.base import Controller
from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.robot import Robot
from hoctl.sim.disturbance import as_disturbance
from hoctl.sim.integrators import INTEGRATORS
from hoctl.sim.limits import (
    check_reference_limits,
    divergence_bound,
    limit_violations,
    position_unit,
)
from hoctl.sim.loop import run_loop
from hoctl.sim.plant import PinocchioPlant, Plant
from hoctl.sim.result import SimResult
from hoctl.trajectories.base import Reference

__all__ = ["INTEGRATORS", "MAX_STEPS", "DivergenceError", "simulate"]


class DivergenceError(HoctlError, RuntimeError):
    """A run diverged (non-finite state or torque, or tracking error over the bound)."""

    def __init__(self, message: str, result: SimResult | None = None) -> None:
        super().__init__(message)
        self.result = result


# ---------------------------------------------------------------- argument checks
def _positive(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be a number, got {value!r}.") from None
    if not (math.isfinite(v) and v > 0):
        raise InvalidParameterError(f"{name} must be > 0, got {value!r}.")
    return v


def _initial_state(value, default: np.ndarray, batch: int | None, n: int, what: str) -> np.ndarray:
    arr = default if value is None else np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape[-1] != n or arr.ndim > 2:
        raise ShapeError(f"{what} must have shape ({n},) or (B, {n}), got {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{what} must be finite.")
    if batch is not None:
        if arr.ndim == 1:
            arr = np.broadcast_to(arr, (batch, n))
        elif arr.shape[0] != batch:
            raise ShapeError(f"{what} has {arr.shape[0]} rows for a batch of {batch}.")
    elif arr.ndim == 2:
        raise ShapeError(f"{what} is batched {arr.shape}; pass batch={arr.shape[0]}.")
    return np.array(arr, dtype=float)


#: What ``simulate`` passes on to the plant it builds from a Robot, and their defaults.
_PLANT_OPTIONS = {"integrator": "rk4", "friction": "urdf", "payload_change": None}
_UNSET: Any = type("_Unset", (), {"__repr__": lambda self: "<default>"})()


def as_plant(plant, options: dict[str, Any]) -> Plant:
    """``simulate``'s first argument as a :class:`Plant`: a Robot becomes a
    :class:`PinocchioPlant` with ``options`` (integrator, friction, payload change; unset ones
    at their defaults); a Plant is taken as it is, and refuses those options (they are its own)."""
    if isinstance(plant, Robot):
        given = {k: (_PLANT_OPTIONS[k] if v is _UNSET else v) for k, v in options.items()}
        return PinocchioPlant(plant, **given)
    if isinstance(plant, Plant):
        given = sorted(k for k, v in options.items() if v is not _UNSET)
        if given:
            raise InvalidParameterError(
                f"{', '.join(given)} belong to the plant: simulate(plant, ...) with a "
                f"{type(plant).__name__} takes none of them (build a "
                "PinocchioPlant(robot, integrator=..., friction=..., payload_change=...), or "
                "pass the Robot itself)."
            )
        return plant
    raise InvalidParameterError(
        f"the plant must be a hoctl.Robot or a hoctl.Plant, got {type(plant).__name__}; load a "
        "robot with hoctl.load_robot(...)."
    )


def _check_types(robot, controller, reference) -> None:
    if not isinstance(controller, Controller):
        raise InvalidParameterError(
            f"controller must be a hoctl Controller, got {type(controller).__name__}; "
            "build one with hoctl.make_controller(name, robot)."
        )
    if not isinstance(reference, Reference):
        raise InvalidParameterError(
            f"reference must be a hoctl Reference, got {type(reference).__name__} "
            "(see hoctl.trajectories)."
        )
    reference.check_size(robot.nv)
    if controller.n != robot.nv:
        raise ShapeError(
            f"the controller is built for {controller.n} joints, the plant has {robot.nv}."
        )


#: Most plant steps of one run (2·10⁶: 2000 s at 1 kHz; every sample is kept in memory, about
#: 0.9 GB for a 6-joint arm).
MAX_STEPS = 2_000_000


def _periods(T, dt, control_dt) -> tuple[float, float, float, int, int]:
    """``(T, dt, control_dt, plant steps per control period, control periods)``."""
    T = _positive(T, "T")
    dt = _positive(dt, "dt")
    control_dt = dt if control_dt is None else _positive(control_dt, "control_dt")
    if T / dt > MAX_STEPS:
        raise InvalidParameterError(
            f"T = {T:g} s at dt = {dt:g} s is {T / dt:.3g} plant steps; hoctl simulates at most "
            f"{MAX_STEPS:,} per run (its arrays are kept in memory): shorten T or raise dt."
        )
    sub = round(control_dt / dt)
    if sub < 1 or abs(sub * dt - control_dt) > 1e-9 * control_dt:
        raise InvalidParameterError(
            f"control_dt = {control_dt} s must be a multiple of dt = {dt} s."
        )
    steps = round(T / control_dt)
    if steps < 1:
        raise InvalidParameterError(f"T = {T} s is shorter than one control period {control_dt} s.")
    if abs(steps * control_dt - T) > 1e-9 * max(T, control_dt):
        raise InvalidParameterError(
            f"T = {T} s is not a whole number of control periods ({control_dt} s); "
            f"use T = {steps * control_dt:g} s or another control_dt."
        )
    return T, dt, control_dt, sub, steps


def _noise_generator(noise, rng):
    if noise is None:
        return None, 0.0, 0.0
    q_std, dq_std = (float(x) for x in noise)
    if q_std < 0 or dq_std < 0 or not (math.isfinite(q_std) and math.isfinite(dq_std)):
        raise InvalidParameterError(f"noise standard deviations must be >= 0, got {noise}.")
    if rng is None:
        raise InvalidParameterError("measurement noise needs an explicit rng (seed or Generator).")
    return np.random.default_rng(rng), q_std, dq_std


@dataclass
class _Setup:
    """A checked simulation: everything the stepping loop needs."""

    plant: Plant
    controller: Controller
    dt: float  # the plant step [s]
    control_dt: float  # [s]
    sub: int  # plant steps per control period
    t: np.ndarray  # (K,) control instants [s]
    qr: np.ndarray  # (K, n) reference
    dqr: np.ndarray
    ddqr: np.ndarray
    tau_d_half: np.ndarray  # (2 K' + 1, n) disturbance at every half plant step
    q0: np.ndarray  # (n,) or (B, n)
    dq0: np.ndarray
    bound: float | np.ndarray  # divergence bound on |e| [rad or m]: one value, or (n,) per joint
    batch: int | None
    saturate: bool
    record_signals: bool
    noise: tuple[Any, float, float]  # (generator or None, q_std, dq_std)
    check_limits: bool = True
    info: dict[str, Any] = field(default_factory=dict)
    progress: Any = None  # called with the step index (hoctl.sim.progress.StepProgress)
    sensor: Any = None  # hoctl.sim.effects.Sensor
    actuator: Any = None  # hoctl.sim.effects.Actuator


def _setup(
    plant,
    controller,
    reference,
    *,
    T,
    dt,
    control_dt,
    disturbance,
    q0,
    dq0,
    batch,
    saturate,
    noise,
    rng,
    max_error,
    on_divergence,
    record_signals,
    meta,
    check_limits,
) -> _Setup:
    """Check the arguments of :func:`simulate` (same names) and precompute the reference and
    the disturbance samples."""
    _check_types(plant, controller, reference)
    n = plant.nv
    T, dt, control_dt, sub, steps = _periods(T, dt, control_dt)
    if batch is not None and not plant.batched:
        raise InvalidParameterError(
            f"the plant {plant.name!r} ({type(plant).__name__}) steps one run at a time: "
            "simulate it without batch=, or give its class batched = True."
        )
    if on_divergence not in ("flag", "raise"):
        raise InvalidParameterError("on_divergence must be 'flag' or 'raise'.")
    if batch is not None and (int(batch) != batch or batch < 1):
        raise InvalidParameterError(f"batch must be a positive integer, got {batch!r}.")
    generator = _noise_generator(noise, rng)
    dist = as_disturbance(disturbance, n)

    t = np.arange(steps + 1) * control_dt
    qr, dqr, ddqr = reference.evaluate(t)
    t_half = np.arange(2 * steps * sub + 1) * (0.5 * dt)
    q0 = _initial_state(q0, qr[0], batch, n, "q0")
    dq0 = _initial_state(dq0, dqr[0], batch, n, "dq0")
    if check_limits:
        check_reference_limits(plant, t, qr)
    bound = divergence_bound(plant, max_error, np.abs(q0 - qr[0]).max())
    pinocchio = isinstance(plant, PinocchioPlant)
    robot_of = getattr(plant, "robot", None)  # the Robot a plant is of (hoctl's plants)
    described = plant.describe()
    info = {
        "robot": plant.name,
        "robot_source": robot_of.provenance() if isinstance(robot_of, Robot) else None,
        "plant": described,
        "joint_names": list(plant.joint_names),
        "joint_types": list(plant.joint_types),
        "controller": controller.name,
        "controller_class": type(controller).__name__,
        "params": controller.rebuild_kwargs(),
        "uncertainty": controller.knowledge.mode,
        "T": T,
        "dt": dt,
        "control_dt": control_dt,
        "integrator": plant.integrator,
        "disturbance": dist.description,
        "saturate": saturate,
        "noise": list(noise) if noise is not None else None,
        "max_error": bound if np.ndim(bound) == 0 else bound.tolist(),
        "batch": batch,
        "friction": described.get("friction"),
    }
    if pinocchio and plant.payload_change is not None:
        info["payload_change"] = described["payload_change"]
    info.update(meta or {})
    return _Setup(
        plant=plant,
        controller=controller,
        dt=dt,
        control_dt=control_dt,
        sub=sub,
        t=t,
        qr=qr,
        dqr=dqr,
        ddqr=ddqr,
        tau_d_half=dist.evaluate(t_half),
        q0=q0,
        dq0=dq0,
        bound=bound,
        batch=batch,
        saturate=bool(saturate),
        record_signals=bool(record_signals),
        noise=generator,
        check_limits=bool(check_limits),
        info=info,
    )


def _wants_compiled(setup: _Setup, compiled: bool | None) -> bool:
    """``compiled`` when given, else :mod:`hoctl._engine`'s rule on the run's plant steps."""
    if compiled is not None:
        return bool(compiled)
    from hoctl._engine import COMPILED_FROM_STEPS, COMPILED_FROM_STEPS_COLD, worth_compiling

    steps = (len(setup.t) - 1) * setup.sub * (1 if setup.batch is None else setup.batch)
    return worth_compiling(steps, COMPILED_FROM_STEPS, "simulation", COMPILED_FROM_STEPS_COLD)


def _loop(setup: _Setup, compiled: bool | None):
    """The compiled loop when it applies (and is wanted), else the NumPy loop."""
    if _wants_compiled(setup, compiled):
        from hoctl.sim.compiled import compiled_plan, run_compiled

        plan = compiled_plan(setup)
        if plan is not None:
            return run_compiled(setup, plan)
    return run_loop(setup)


# ---------------------------------------------------------------- the result
def _result(s: _Setup, log) -> SimResult:
    robot, last, batched = s.plant, log.last, s.batch is not None
    sat_fraction = log.sat_count / max(1, last)
    messages = list(log.reasons)
    violated, events = limit_violations(robot, s.t[:last], log.Q[:last])
    if events:
        first = min(events, key=lambda e: e["t"])
        unit = position_unit(robot, robot.joint_names.index(first["joint"]))
        runs = f"{int(np.sum(violated))} run(s): " if batched else ""
        messages.append(
            f"position limits left: {runs}joint {first['joint']} at t = {first['t']:.4g} s "
            f"(q = {first['q']:.4g} {unit}, limits [{first['lower']:.4g}, {first['upper']:.4g}])"
        )
    if s.saturate and np.any(sat_fraction > 0):
        joints = [
            f"{robot.joint_names[j]} {100 * float(np.max(sat_fraction[..., j])):.1f}%"
            for j in range(robot.nv)
            if np.any(sat_fraction[..., j] > 0)
        ]
        messages.append("torque saturated at the effort limits: " + ", ".join(joints))
    return SimResult(
        t=s.t[:last],
        q=log.Q[:last],
        dq=log.DQ[:last],
        q_ref=s.qr[:last],
        dq_ref=s.dqr[:last],
        ddq_ref=s.ddqr[:last],
        tau=log.TAU[:last],
        tau_cmd=log.TAU_CMD[:last],
        tau_d=s.tau_d_half[: 2 * s.sub * (last - 1) + 1 : 2 * s.sub],
        signals={k: v[:last] for k, v in log.signals.items()},
        diverged=~log.alive if batched else not bool(log.alive[0]),
        diverged_at=log.died_at if batched else float(log.died_at[0]),
        saturated_fraction=sat_fraction,
        limits_violated=violated,
        message="; ".join(messages),
        meta={**s.info, "limit_violations": events},
    )


def simulate(
    plant: Robot | Plant,
    controller: Controller,
    reference: Reference,
    *,
    T: float,
    dt: float = 1e-3,
    control_dt: float | None = None,
    integrator: str = _UNSET,
    disturbance: Any = None,
    q0=None,
    dq0=None,
    batch: int | None = None,
    saturate: bool = True,
    noise: tuple[float, float] | None = None,
    rng: int | np.random.Generator | None = None,
    max_error: float | None = None,
    on_divergence: str = "flag",
    record_signals: bool = True,
    meta: dict[str, Any] | None = None,
    check_limits: bool = True,
    compiled: bool | None = None,
    progress: bool = False,
    sensor: Any = None,
    actuator: Any = None,
    payload_change: Any = _UNSET,
    friction: Any = _UNSET,
) -> SimResult:
    """Simulate ``controller`` on ``plant`` tracking ``reference``.

    The plant ``M q̈ + C q̇ + G + τ_d = τ + τ_f`` (for a Robot: Pinocchio ABA on it, which may
    differ from the controller's model, with its joint friction τ_f) is integrated with fixed
    steps ``dt``; the controller runs every ``control_dt`` (a multiple of ``dt``) and its torque
    is held in between (zero-order hold).

    Args:
        plant: A :class:`~hoctl.Robot` (the plant :class:`~hoctl.sim.PinocchioPlant` of it,
            with ``integrator``, ``friction`` and ``payload_change``) or any
            :class:`~hoctl.sim.Plant` (those three are then its own, and refused here).
        controller: The controller (its own model may be a perturbed copy of the plant).
        reference: The reference trajectory (``reference.n == robot.nv``).
        T: Duration [s], > 0, a whole number of control periods.
        dt: Plant integration step [s], > 0.
        control_dt: Controller period [s]; default ``dt``. Must be a multiple of ``dt``.
        integrator: ``"rk4"`` (default) or ``"euler"`` (semi-implicit Euler), or one
            registered in :mod:`hoctl.sim.integrators`; on a plant with friction RK4 becomes the
            IMEX step ``"imex-ars222"`` and Euler ``"time-stepping"``, as
            ``meta["integrator"]`` records.
        disturbance: External torque τ_d: ``None``, ``"paper"`` (0.5 sin t), a callable
            ``f(t) -> (n,)``, a constant ``(n,)`` or a :class:`~hoctl.sim.Disturbance`.
        q0: Initial positions ``(n,)`` or ``(B, n)`` [rad]; default ``q_d(0)``.
        dq0: Initial velocities [rad/s]; default ``q̇_d(0)``.
        batch: Number B of independent closed loops simulated at once (batched Pinocchio calls).
        saturate: Clip the torque at the URDF effort limits (reported in the result).
        noise: ``(q_std, dq_std)`` Gaussian measurement noise [rad, rad/s]; needs ``rng``.
        rng: Seed or generator for the noise.
        max_error: Divergence bound on ``|q − q_d|`` [rad or m], a number or ``(n,)``; default
            per joint type: ``max |e(0)|`` plus 1 rad (revolute) or the stroke, at most 1 m
            (prismatic).
        on_divergence: ``"flag"`` (default: mark the result, stop that run) or ``"raise"``
            (:class:`DivergenceError` carrying the partial result).
        record_signals: Log the controller's internal signals.
        meta: Extra metadata stored in the result.
        check_limits: Refuse a reference that leaves the URDF position limits. Whatever it is,
            a run whose position leaves them is flagged (``result.limits_violated``, the first
            exit of each joint in ``meta["limit_violations"]``, a note in ``message``); the run
            goes on (the plant has no joint stops).

        compiled: Run the compiled loop (Numba kernels for the controller's law and the
            integrator; the same numbers as the NumPy loop) when the controller has a kernel
            (:meth:`~hoctl.controllers.Controller.kernel`) and the run allows it (a single run
            without sensor noise). ``None`` (default): when the run is long enough to repay
            Numba's start-up — 5000 plant steps over its runs — or Numba is already loaded,
            and before the kernels are first compiled, when it is long enough to repay the
            compilation (10⁵ steps); ``HOCTL_COMPILED`` overrides (``0``: never, ``1``:
            always). The numbers are the same either way. ``False``: always the NumPy loop.
        progress: Show a progress bar on stderr (a terminal only) once the run has taken 2 s.
        sensor: A :class:`~hoctl.sim.effects.Sensor` (encoder quantisation, a measurement delay,
            velocity from positions), applied after ``noise``; ``None``: the true state.
        actuator: A :class:`~hoctl.sim.effects.Actuator` (an actuation delay, a first-order
            lag) after the saturation; ``None``: the torque is applied as commanded.
        payload_change: A :class:`~hoctl.sim.effects.PayloadChange`: the plant's last body picks
            up a point mass at a given time (the controller keeps its model).
        friction: The plant's joint friction (:mod:`hoctl.sim.friction`): ``"urdf"`` (default:
            the viscous damping and Coulomb friction the URDF states, smooth law),
            ``"smooth"``/``"stick-slip"`` (the URDF's with that law), a
            :class:`~hoctl.sim.Friction` (overrides per joint), or ``None``/``False``/``"none"``:
            frictionless. Stored in ``meta["friction"]``.

    Returns:
        The :class:`~hoctl.sim.SimResult`. Its ``meta["controller"]`` and ``meta["params"]``
        rebuild the controller: ``make_controller(meta["controller"], robot, **meta["params"])``.

    Raises:
        InvalidParameterError: Bad T, dt, control_dt, integrator, noise without rng, ...
        ShapeError: Reference or initial state of the wrong size.
        DivergenceError: With ``on_divergence="raise"``.
    """
    options = {"integrator": integrator, "friction": friction, "payload_change": payload_change}
    plant = as_plant(plant, options)
    setup = _setup(
        plant,
        controller,
        reference,
        T=T,
        dt=dt,
        control_dt=control_dt,
        disturbance=disturbance,
        q0=q0,
        dq0=dq0,
        batch=batch,
        saturate=saturate,
        noise=noise,
        rng=rng,
        max_error=max_error,
        on_divergence=on_divergence,
        record_signals=record_signals,
        meta=meta,
        check_limits=check_limits,
    )
    if sensor is not None or actuator is not None:
        import dataclasses

        from hoctl.sim.effects import Actuator, Sensor

        for value, cls, what in ((sensor, Sensor, "sensor"), (actuator, Actuator, "actuator")):
            if value is not None and not isinstance(value, cls):
                raise InvalidParameterError(
                    f"{what} must be a hoctl.sim.{cls.__name__} or None, got "
                    f"{type(value).__name__}."
                )
            if value is not None:
                setup.info[what] = dataclasses.asdict(value)
        periods = setup.t.size - 1
        for value, what in ((sensor, "sensor"), (actuator, "actuator")):
            if value is not None and value.delay > periods:
                raise InvalidParameterError(
                    f"the {what} delay of {value.delay:,} control periods is longer than the run "
                    f"({periods:,} periods of {setup.control_dt:g} s): nothing would arrive."
                )
        setup.sensor, setup.actuator = sensor, actuator
    if progress:
        from hoctl.sim.progress import StepProgress

        setup.progress = StepProgress(setup.t.size, desc=f"simulating {controller.name}")
    try:
        log = _loop(setup, compiled)
    finally:
        if setup.progress is not None:
            setup.progress.close()
    result = _result(setup, log)
    if on_divergence == "raise" and np.any(result.diverged):
        raise DivergenceError(
            f"simulation of {controller.name} on {plant.name}: {result.message}", result
        )
    return result
