"""Closed-loop simulation of a controller on a Pinocchio plant (single runs and batches)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hoctl.controllers.base import Controller, RefSample
from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.robot import Robot
from hoctl.sim.disturbance import as_disturbance
from hoctl.sim.result import SimResult
from hoctl.trajectories.base import Reference

__all__ = ["INTEGRATORS", "DivergenceError", "simulate"]

#: Plant integrators.
INTEGRATORS = ("rk4", "euler")


class DivergenceError(HoctlError, RuntimeError):
    """A run diverged (non-finite state or torque, or tracking error over the bound)."""

    def __init__(self, message: str, result: SimResult | None = None) -> None:
        super().__init__(message)
        self.result = result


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


def _aba_kernel(robot: Robot, batched: bool):
    """ABA on validated arrays with the least call overhead (a closure over model and data)."""
    if batched:
        return robot.aba_unchecked
    import pinocchio as pin

    aba, model, data = pin.aba, robot.model, robot.data

    def kernel(q, v, tau):
        return aba(model, data, q, v, tau)

    return kernel


def simulate(
    robot: Robot,
    controller: Controller,
    reference: Reference,
    *,
    T: float,
    dt: float = 1e-3,
    control_dt: float | None = None,
    integrator: str = "rk4",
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
) -> SimResult:
    """Simulate ``controller`` on the plant ``robot`` tracking ``reference``.

    The plant ``M q̈ + C q̇ + G + τ_d = τ`` (Pinocchio ABA on ``robot``, which may differ from the
    controller's model) is integrated with fixed steps ``dt``; the controller runs every
    ``control_dt`` (a multiple of ``dt``) and its torque is held in between (zero-order hold).

    Args:
        robot: The plant.
        controller: The controller (its own model may be a perturbed copy of the plant).
        reference: The reference trajectory (``reference.n == robot.nv``).
        T: Duration [s], > 0.
        dt: Plant integration step [s], > 0.
        control_dt: Controller period [s]; default ``dt``. Must be a multiple of ``dt``.
        integrator: ``"rk4"`` (default) or ``"euler"`` (semi-implicit Euler).
        disturbance: External torque τ_d: ``None``, ``"paper"`` (0.5 sin t), a callable
            ``f(t) -> (n,)``, a constant ``(n,)`` or a :class:`~hoctl.sim.Disturbance`.
        q0: Initial positions ``(n,)`` or ``(B, n)`` [rad]; default ``q_d(0)``.
        dq0: Initial velocities [rad/s]; default ``q̇_d(0)``.
        batch: Number B of independent closed loops simulated at once (batched Pinocchio calls).
        saturate: Clip the torque at the URDF effort limits (reported in the result).
        noise: ``(q_std, dq_std)`` Gaussian measurement noise [rad, rad/s]; needs ``rng``.
        rng: Seed or generator for the noise.
        max_error: Divergence bound on ``|q − q_d|`` [rad]; default ``1 + max |e(0)|``.
        on_divergence: ``"flag"`` (default: mark the result, stop that run) or ``"raise"``
            (:class:`DivergenceError` carrying the partial result).
        record_signals: Log the controller's internal signals.
        meta: Extra metadata stored in the result.

    Returns:
        The :class:`~hoctl.sim.SimResult`.

    Raises:
        InvalidParameterError: Bad T, dt, control_dt, integrator, noise without rng, ...
        ShapeError: Reference or initial state of the wrong size.
        DivergenceError: With ``on_divergence="raise"``.
    """
    if not isinstance(robot, Robot):
        raise InvalidParameterError(f"robot must be a hoctl.Robot, got {type(robot).__name__}.")
    if not isinstance(controller, Controller):
        raise InvalidParameterError(
            f"controller must be a hoctl Controller, got {type(controller).__name__}; "
            "build one with hoctl.controllers.make_controller(name, robot)."
        )
    if not isinstance(reference, Reference):
        raise InvalidParameterError(
            f"reference must be a hoctl Reference, got {type(reference).__name__} "
            "(see hoctl.trajectories)."
        )
    n = robot.nv
    reference.check_size(n)
    if controller.n != n:
        raise ShapeError(f"the controller is built for {controller.n} joints, the plant has {n}.")
    T = _positive(T, "T")
    dt = _positive(dt, "dt")
    control_dt = dt if control_dt is None else _positive(control_dt, "control_dt")
    sub = round(control_dt / dt)
    if sub < 1 or abs(sub * dt - control_dt) > 1e-9 * control_dt:
        raise InvalidParameterError(
            f"control_dt = {control_dt} s must be a multiple of dt = {dt} s."
        )
    if integrator not in INTEGRATORS:
        raise InvalidParameterError(
            f"unknown integrator {integrator!r}; choose one of {list(INTEGRATORS)}."
        )
    rk4 = integrator == "rk4"
    if on_divergence not in ("flag", "raise"):
        raise InvalidParameterError("on_divergence must be 'flag' or 'raise'.")
    if batch is not None and (int(batch) != batch or batch < 1):
        raise InvalidParameterError(f"batch must be a positive integer, got {batch!r}.")
    steps = round(T / control_dt)
    if steps < 1:
        raise InvalidParameterError(f"T = {T} s is shorter than one control period {control_dt} s.")
    if abs(steps * control_dt - T) > 1e-9 * max(T, control_dt):
        raise InvalidParameterError(
            f"T = {T} s is not a whole number of control periods ({control_dt} s); "
            f"use T = {steps * control_dt:g} s or another control_dt."
        )
    gen = None
    if noise is not None:
        q_std, dq_std = (float(x) for x in noise)
        if q_std < 0 or dq_std < 0 or not (math.isfinite(q_std) and math.isfinite(dq_std)):
            raise InvalidParameterError(f"noise standard deviations must be >= 0, got {noise}.")
        if rng is None:
            raise InvalidParameterError(
                "measurement noise needs an explicit rng (seed or Generator)."
            )
        gen = np.random.default_rng(rng)
    dist = as_disturbance(disturbance)

    K = steps + 1
    t_ctrl = np.arange(K) * control_dt
    qr, dqr, ddqr = reference.evaluate(t_ctrl)
    h = dt
    # disturbance at every half plant step
    t_half = np.arange(2 * steps * sub + 1) * (0.5 * h)
    tau_d_half = dist.evaluate(t_half, n)

    q = _initial_state(q0, qr[0], batch, n, "q0")
    dq = _initial_state(dq0, dqr[0], batch, n, "dq0")
    shape = q.shape
    e0 = np.abs(q - qr[0]).max()
    bound = (1.0 + e0) if max_error is None else _positive(max_error, "max_error")
    limits = robot.effort_limits
    ref0 = RefSample(qr[0], dqr[0], ddqr[0])
    controller.reset(t=0.0, q=q, dq=dq, ref=ref0, dt=control_dt)

    # logs
    Q = np.empty((K, *shape))
    DQ = np.empty((K, *shape))
    TAU = np.zeros((K, *shape))
    TAU_CMD = np.zeros((K, *shape))
    signals: dict[str, np.ndarray] = {}
    sat_count = np.zeros(shape)
    alive = np.ones(shape[:-1], dtype=bool) if batch is not None else None
    died_at = np.full(shape[:-1], np.nan) if batch is not None else float("nan")
    reasons: list[str] = []
    aba = _aba_kernel(robot, batch is not None)
    neg_limits = -limits
    zeros_n = np.zeros(n)
    last = K
    hh, h6 = 0.5 * h, h / 6.0
    # τ − τ_d at the RK4 stages is formed per step; the disturbance is precomputed
    td = tau_d_half

    # a diverging run may overflow before it is detected and stopped: no floating-point warnings
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k in range(K):
            t = t_ctrl[k]
            Q[k] = q
            DQ[k] = dq
            if gen is not None:
                qm = q + gen.normal(0.0, q_std, shape)
                dqm = dq + gen.normal(0.0, dq_std, shape)
            else:
                qm, dqm = q, dq
            try:
                tau_cmd = controller.compute(t, qm, dqm, RefSample(qr[k], dqr[k], ddqr[k]))
            except (ValueError, TypeError) as exc:  # typically (B, n) gains, another batch size
                detail = " ".join(str(exc).split())
                detail = detail if len(detail) < 160 else detail[:157] + "..."
                raise ShapeError(
                    f"controller {controller.name!r} failed on states of shape {shape} at "
                    f"t = {t:g} s ({type(exc).__name__}: {detail}); per-batch-element gains of "
                    "shape (B, n) need simulate(..., batch=B)."
                ) from exc
            if np.shape(tau_cmd) != shape:
                raise ShapeError(
                    f"controller {controller.name!r} returned torques of shape "
                    f"{np.shape(tau_cmd)} for states of shape {shape}; per-batch gains (B, n) "
                    "need batch=B."
                )
            if saturate:
                tau = np.minimum(np.maximum(tau_cmd, neg_limits), limits)
                sat_count += tau != tau_cmd
            else:
                tau = tau_cmd
            if record_signals:
                for name, value in controller.signals().items():
                    buf = signals.get(name)
                    if buf is None:
                        buf = signals[name] = np.zeros((K, *np.shape(value)))
                    buf[k] = value
            # divergence checks
            err = np.abs(q - qr[k])
            if batch is None:
                if not (tau.dot(zeros_n) == 0.0 and err.max() <= bound):
                    finite = bool(np.isfinite(tau).all())
                    what = (
                        "non-finite torque"
                        if not finite
                        else (
                            f"|e| = {err.max():.3g} rad > {bound:.3g} rad on joint "
                            f"{robot.joint_names[int(np.argmax(err))]}"
                        )
                    )
                    reasons.append(f"diverged at t = {t:.4g} s: {what}")
                    died_at = float(t)
                    TAU[k] = np.where(np.isfinite(tau), tau, 0.0)
                    TAU_CMD[k] = np.where(np.isfinite(tau_cmd), tau_cmd, 0.0)
                    last = k + 1
                    break
            else:
                newly = alive & ~(np.isfinite(tau).all(axis=-1) & (err.max(axis=-1) <= bound))
                if newly.any():
                    died_at[newly] = t
                    alive &= ~newly
                    reasons.append(f"{int(newly.sum())} run(s) diverged at t = {t:.4g} s")
                if not alive.all():
                    tau = np.where(alive[..., None], tau, 0.0)
                    tau_cmd = np.where(alive[..., None], tau_cmd, 0.0)
            TAU[k] = tau
            TAU_CMD[k] = tau_cmd
            if k == K - 1:
                break
            # integrate the plant over one control period with tau held
            q_prev = q
            base = 2 * k * sub
            for j in range(sub):
                i0 = base + 2 * j
                if rk4:
                    a1 = aba(q, dq, tau - td[i0])
                    v2 = dq + hh * a1
                    tm = tau - td[i0 + 1]
                    a2 = aba(q + hh * dq, v2, tm)
                    v3 = dq + hh * a2
                    a3 = aba(q + hh * v2, v3, tm)
                    v4 = dq + h * a3
                    a4 = aba(q + h * v3, v4, tau - td[i0 + 2])
                    q = q + h6 * (dq + 2.0 * (v2 + v3) + v4)
                    dq = dq + h6 * (a1 + 2.0 * (a2 + a3) + a4)
                else:
                    dq = dq + h * aba(q, dq, tau - td[i0])
                    q = q + h * dq
            if batch is None:
                if not (q.dot(zeros_n) == 0.0 and dq.dot(zeros_n) == 0.0):
                    reasons.append(f"diverged at t = {t_ctrl[k + 1]:.4g} s: non-finite state")
                    died_at = float(t_ctrl[k + 1])
                    last = k + 1
                    break
            else:
                finite = np.isfinite(q).all(axis=-1) & np.isfinite(dq).all(axis=-1)
                newly = alive & ~finite
                if newly.any():
                    died_at[newly] = t_ctrl[k + 1]
                    alive &= ~newly
                    reasons.append(
                        f"{int(newly.sum())} run(s) diverged at t = {t_ctrl[k + 1]:.4g} s"
                    )
                if not alive.all():  # frozen runs keep their last finite state
                    q = np.where(alive[..., None], q, q_prev)
                    dq = np.where(alive[..., None], dq, 0.0)

    diverged = (~alive) if batch is not None else bool(np.isfinite(died_at))
    sat_fraction = sat_count / max(1, last)
    messages = list(reasons)
    if saturate and np.any(sat_fraction > 0):
        joints = [
            f"{robot.joint_names[j]} {100 * float(np.max(sat_fraction[..., j])):.1f}%"
            for j in range(n)
            if np.any(sat_fraction[..., j] > 0)
        ]
        messages.append("torque saturated at the effort limits: " + ", ".join(joints))
    info = {
        "robot": robot.name,
        "joint_names": list(robot.joint_names),
        "controller": controller.name,
        "controller_class": type(controller).__name__,
        "params": controller.params(),
        "uncertainty": controller.knowledge.mode,
        "T": T,
        "dt": dt,
        "control_dt": control_dt,
        "integrator": integrator,
        "disturbance": dist.description,
        "saturate": saturate,
        "noise": list(noise) if noise is not None else None,
        "max_error": bound,
        "batch": batch,
    }
    info.update(meta or {})
    result = SimResult(
        t=t_ctrl[:last],
        q=Q[:last],
        dq=DQ[:last],
        q_ref=qr[:last],
        dq_ref=dqr[:last],
        ddq_ref=ddqr[:last],
        tau=TAU[:last],
        tau_cmd=TAU_CMD[:last],
        tau_d=tau_d_half[: 2 * sub * (last - 1) + 1 : 2 * sub],
        signals={k: v[:last] for k, v in signals.items()},
        diverged=diverged,
        diverged_at=died_at,
        saturated_fraction=sat_fraction,
        message="; ".join(messages),
        meta=info,
    )
    if on_divergence == "raise" and np.any(diverged):
        raise DivergenceError(
            f"simulation of {controller.name} on {robot.name}: {result.message}", result
        )
    return result
