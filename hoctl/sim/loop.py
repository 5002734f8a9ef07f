"""The stepping loop of :func:`hoctl.simulate`: the NumPy reference loop, and the helpers the
compiled loop (:mod:`hoctl.sim.compiled`) shares with it. It speaks to a
:class:`~hoctl.sim.plant.Plant` and a :class:`~hoctl.controllers.Controller` only."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hoctl.controllers.base import Controller, RefSample
from hoctl.errors import ShapeError
from hoctl.sim.limits import position_unit

__all__ = ["run_loop"]


# ---------------------------------------------------------------- the stepping loop
@dataclass
class _Log:
    """What the loop records: ``(K, *shape)`` arrays and the per-run divergence state."""

    Q: np.ndarray
    DQ: np.ndarray
    TAU: np.ndarray
    TAU_CMD: np.ndarray
    signals: dict[str, np.ndarray]
    sat_count: np.ndarray
    alive: np.ndarray  # (B,) with B = 1 for a single run
    n_alive: int  # alive.sum(), kept as a Python int: the loop tests it every step
    died_at: np.ndarray  # (B,) [s], NaN while alive
    reasons: list[str]
    last: int  # number of samples recorded


def _command(controller: Controller, t: float, q, dq, ref: RefSample, shape) -> np.ndarray:
    """The controller's torque, with a clear error for a shape mismatch."""
    try:
        tau = controller.compute(t, q, dq, ref)
    except (ValueError, TypeError) as exc:  # typically (B, n) gains, another batch size
        detail = " ".join(str(exc).split())
        detail = detail if len(detail) < 160 else detail[:157] + "..."
        raise ShapeError(
            f"controller {controller.name!r} failed on states of shape {shape} at "
            f"t = {t:g} s ({type(exc).__name__}: {detail}); per-batch-element gains of "
            "shape (B, n) need simulate(..., batch=B)."
        ) from exc
    if np.shape(tau) != shape:
        raise ShapeError(
            f"controller {controller.name!r} returned torques of shape {np.shape(tau)} for "
            f"states of shape {shape}; per-batch gains (B, n) need batch=B."
        )
    return tau


def _mark(log: _Log, newly: np.ndarray, t: float, what: str | None) -> None:
    """Record the runs ``newly`` (``(B,)`` mask) as diverged at ``t`` [s] (``what``: why, for a
    single run; a batch counts its runs)."""
    log.died_at[newly] = t
    log.alive &= ~newly
    log.n_alive = int(log.alive.sum())
    if what is None:
        log.reasons.append(f"{int(newly.sum())} run(s) diverged at t = {t:.4g} s")
    else:
        log.reasons.append(f"diverged at t = {t:.4g} s: {what}")


def run_loop(s: Any) -> _Log:
    """Step the closed loop; a single run stops at its divergence, a batch freezes its diverged
    runs (last finite state, zero torque) and goes on."""
    plant, controller, bound, dt = s.plant, s.controller, s.bound, s.dt
    qr, dqr, ddqr, td, sub = s.qr, s.dqr, s.ddqr, s.tau_d_half, s.sub
    q, dq = s.q0, s.dq0
    shape = q.shape
    n = shape[-1]
    B = 1 if s.batch is None else s.batch
    batched = s.batch is not None
    K = s.t.size
    plant.reset(q, dq)
    controller.reset(t=0.0, q=q, dq=dq, ref=RefSample(qr[0], dqr[0], ddqr[0]), dt=s.control_dt)
    log = _Log(
        Q=np.empty((K, *shape)),
        DQ=np.empty((K, *shape)),
        TAU=np.zeros((K, *shape)),
        TAU_CMD=np.zeros((K, *shape)),
        signals={},
        sat_count=np.zeros(shape),
        alive=np.ones(B, dtype=bool),
        n_alive=B,
        died_at=np.full(B, np.nan),
        reasons=[],
        last=K,
    )
    limits = np.asarray(plant.effort_limits, dtype=float)
    neg_limits = -limits
    # x·0 == 0 only for finite x: the fastest all-finite test (vdot flattens a batch)
    if batched:
        zeros_b = np.zeros(shape)

        def dot0(x):
            return np.vdot(x, zeros_b)

    else:
        dot0 = np.zeros(n).dot
    gen, q_std, dq_std = s.noise
    sensor = getattr(s, "sensor", None)
    sens = None if sensor is None else sensor.start(q, dq, s.control_dt)
    actuator = getattr(s, "actuator", None)
    act = None if actuator is None else actuator.start(shape, s.control_dt)
    alive = log.alive
    uniform = np.ndim(bound) == 0  # one bound for every joint: the max is the cheaper test

    # a diverging run may overflow before it is detected and stopped: no floating-point warnings
    prog = getattr(s, "progress", None)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k in range(K):
            if prog is not None:
                prog(k)
            t = s.t[k]
            log.Q[k] = q
            log.DQ[k] = dq
            if gen is not None:
                qm = q + gen.normal(0.0, q_std, shape)
                dqm = dq + gen.normal(0.0, dq_std, shape)
            else:
                qm, dqm = q, dq
            if sens is not None:
                qm, dqm = sens(qm, dqm)
            tau_cmd = _command(controller, t, qm, dqm, RefSample(qr[k], dqr[k], ddqr[k]), shape)
            if s.saturate:
                tau = np.minimum(np.maximum(tau_cmd, neg_limits), limits)
                log.sat_count += tau != tau_cmd
            else:
                tau = tau_cmd
            if act is not None:  # the actuators' delay and lag: the torque applied
                tau = act(tau)
            if s.record_signals:
                for name, value in controller.signals().items():
                    buf = log.signals.get(name)
                    if buf is None:
                        buf = log.signals[name] = np.zeros((K, *np.shape(value)))
                    buf[k] = value
            # divergence: non-finite torque or |e| over the bound
            err = np.abs(q - qr[k])
            newly = None
            if not (dot0(tau) == 0.0 and (err.max() <= bound if uniform else (err <= bound).all())):
                rows_ok = np.isfinite(tau.reshape(B, n)).all(axis=1) & (
                    (err <= bound).reshape(B, n).all(axis=1)
                )
                newly = alive & ~rows_ok
                if newly.any():
                    what = None if batched else _what(plant, tau, err, bound)
                    _mark(log, newly, float(t), what)
                else:
                    newly = None
            if log.n_alive < B:
                tau = _zero_dead(tau, alive, newly)
                tau_cmd = _zero_dead(tau_cmd, alive, newly)
            log.TAU[k] = tau
            log.TAU_CMD[k] = tau_cmd
            if log.n_alive == 0 and not batched:
                log.last = k + 1
                break
            if k == K - 1:
                break
            # integrate the plant over one control period with tau held
            plant.before_period(float(t))  # e.g. the payload is picked up
            q_prev = q.copy() if batched else q
            base = 2 * k * sub
            active = None if log.n_alive == B else alive
            failed = False
            for j in range(sub):
                i0 = base + 2 * j
                if plant.step(dt, tau, td[i0 : i0 + 3], active) is False:
                    failed = True
            q, dq = plant.state
            if failed or not (dot0(q) == 0.0 and dot0(dq) == 0.0):
                finite = np.isfinite(q.reshape(B, n)).all(axis=1) & np.isfinite(
                    dq.reshape(B, n)
                ).all(axis=1)
                if failed and not batched:
                    finite[:] = False
                newly = alive & ~finite
                if newly.any():
                    why = "non-finite state" if not failed or not np.isfinite(q).all() else (
                        "the plant's step failed"
                    )  # fmt: skip
                    _mark(log, newly, float(s.t[k + 1]), None if batched else why)
                if log.n_alive == 0 and not batched:
                    log.last = k + 1
                    break
            if log.n_alive < B:  # frozen runs keep their last finite state
                keep = alive[:, None]
                q = np.where(keep, q.reshape(B, n), q_prev.reshape(B, n)).reshape(shape)
                dq = np.where(keep, dq.reshape(B, n), 0.0).reshape(shape)
                plant.set_state(q, dq)
    return log


def _what(plant, tau: np.ndarray, err: np.ndarray, bound) -> str:
    """Why a single run diverged."""
    if not np.isfinite(tau).all():
        return "non-finite torque"
    over = err / np.broadcast_to(bound, err.shape)
    j = int(np.argmax(over))
    u = position_unit(plant, j)
    b = float(np.broadcast_to(bound, err.shape)[j])
    e = float(err[j])
    digits = next((d for d in range(3, 17) if f"{e:.{d}g}" != f"{b:.{d}g}"), 17)
    return f"|e| = {e:.{digits}g} {u} > {b:.{digits}g} {u} on joint {plant.joint_names[j]}"


def _zero_dead(x: np.ndarray, alive: np.ndarray, newly: np.ndarray | None) -> np.ndarray:
    """``x`` ``(n,)`` or ``(B, n)`` with the rows of runs dead before this step zeroed; the rows
    that die now (``newly``) keep what they commanded, non-finite entries zeroed."""
    x2 = x.reshape(alive.size, -1)
    out = np.where(alive[:, None], x2, 0.0)
    if newly is not None:
        out = np.where(newly[:, None], np.where(np.isfinite(x2), x2, 0.0), out)
    return out.reshape(x.shape)
