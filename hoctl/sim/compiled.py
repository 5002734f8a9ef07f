"""The compiled stepping loop: the NumPy loop of :mod:`hoctl.sim.loop` with its arithmetic in
Numba kernels.

Per control period the Python loop makes the Pinocchio calls only — the controller's ``M̂(q) a``
or ``Ĝ(q)`` and four ABA calls per RK4 step (one for semi-implicit Euler) — and between them calls
kernels that do exactly what the NumPy loop does, in the same order: the control law
(:mod:`hoctl.controllers.kernels`), saturation, logging and the divergence test
(:func:`~hoctl.sim.kernels.record_step`), the stage arithmetic of the integrator. The two loops
therefore give the same numbers. It serves single runs without sensor noise of a controller that
has a kernel (:meth:`~hoctl.controllers.Controller.kernel`) — not overridden by a subclass's own
``compute`` — and everything else runs the NumPy loop. A step that ends a run (a divergence) is
finished by the NumPy loop's own bookkeeping, so the message and the logged step are the same.
"""

from __future__ import annotations

import importlib
from typing import Any, NamedTuple

import numpy as np

from hoctl.controllers.base import Controller, RefSample
from hoctl.sim.integrators import RK4, SemiImplicitEuler
from hoctl.sim.loop import _Log, _mark, _what, _zero_dead, run_loop

__all__ = ["CompiledPlan", "compiled_plan", "has_own_kernel", "run_compiled"]


class CompiledPlan(NamedTuple):
    """What the compiled loop runs: the integrator's kind (the law kernel is asked for after
    the controller's reset, when its states exist)."""

    integrator: str


def has_own_kernel(controller: Controller) -> bool:
    """Whether the controller's class provides a kernel for the ``compute`` in use (a subclass
    that overrides ``compute`` runs its own law, on the NumPy path)."""
    cls = type(controller)
    owner = next((c for c in cls.__mro__ if "kernel" in vars(c)), None)
    if owner is None or owner is Controller:
        return False
    return cls.compute is owner.compute


def compiled_plan(s: Any) -> CompiledPlan | None:
    """The plan for the setup ``s``, or ``None`` when the compiled loop does not serve it."""
    if s.batch is not None or s.noise[0] is not None:
        return None
    if not isinstance(s.integrator, (RK4, SemiImplicitEuler)):
        return None
    if not has_own_kernel(s.controller):
        return None
    return CompiledPlan("rk4" if isinstance(s.integrator, RK4) else "euler")


def run_compiled(s: Any, plan: CompiledPlan) -> _Log:
    """Step the closed loop of a single run (the compiled counterpart of ``run_loop``)."""
    import pinocchio as pin

    from hoctl.sim import kernels as kn

    robot, controller, integ = s.robot, s.controller, s.integrator
    qr, dqr, ddqr, td, sub = s.qr, s.dqr, s.ddqr, s.tau_d_half, s.sub
    q, dq = np.array(s.q0, dtype=float), np.array(s.dq0, dtype=float)
    n = q.size
    K = s.t.size
    controller.reset(t=0.0, q=q, dq=dq, ref=RefSample(qr[0], dqr[0], ddqr[0]), dt=s.control_dt)
    law = controller.kernel(K, bool(s.record_signals))
    if law is None:  # e.g. per-batch-element gains: the NumPy loop serves it
        return run_loop(s)
    from hoctl._jit import announce_compilation

    announce_compilation("simulation")
    kernels = importlib.import_module("hoctl.controllers.kernels")
    fn = getattr(kernels, law.name)
    pre = getattr(kernels, law.pre) if law.pre else None
    pre_args, ufuncs = law.pre_args, law.ufuncs
    log = _Log(
        Q=np.empty((K, n)),
        DQ=np.empty((K, n)),
        TAU=np.zeros((K, n)),
        TAU_CMD=np.zeros((K, n)),
        signals={},
        sat_count=np.zeros(n),
        alive=np.ones(1, dtype=bool),
        n_alive=1,
        died_at=np.full(1, np.nan),
        reasons=[],
        last=K,
    )
    record = bool(s.record_signals)
    log.signals.update(law.logs or {})
    args = law.args
    knowledge = controller.knowledge
    torque = knowledge.torque if law.output == "accel" else knowledge.gravity
    add_gravity = law.output != "accel"
    limits = np.ascontiguousarray(robot.effort_limits, dtype=float)
    bound = np.ascontiguousarray(np.broadcast_to(s.bound, (n,)), dtype=float)
    saturate = bool(s.saturate)
    t_all = s.t
    out = np.zeros(n)
    tau = np.zeros(n)
    teff = np.zeros(n)
    qs, v2, v3, v4 = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    a1, a2, a3, a4 = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    q_next, dq_next = np.zeros(n), np.zeros(n)
    model, data = robot.model, robot.data
    aba = pin.aba
    h = integ.h
    rk4 = plan.integrator == "rk4"
    hh, h6 = 0.5 * h, h / 6.0
    record_step, shift, stage = kn.record_step, kn.shift, kn.rk4_stage
    final, euler, finite = kn.rk4_final, kn.euler_step, kn.state_finite

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k in range(K):
            t = t_all[k]
            if pre is not None:
                pre(k, t, q, dq, qr, dqr, ddqr, *pre_args)
                for ufunc, inputs, result in ufuncs:
                    ufunc(*inputs, out=result)  # NumPy's own values (see LawKernel.ufuncs)
            fn(k, t, q, dq, qr, dqr, ddqr, *args, out, record)
            if add_gravity:
                tau_cmd = out + torque(q)
            else:
                tau_cmd = torque(q, dq, out)
            if not record_step(
                k, q, dq, tau_cmd, limits, saturate, qr, bound, log.Q, log.DQ, log.TAU,
                log.TAU_CMD, log.sat_count, tau,
            ):  # fmt: skip
                err = np.abs(q - qr[k])
                ok = bool(np.isfinite(tau).all() and (err <= bound).all())
                if not ok:
                    _mark(log, np.ones(1, dtype=bool), float(t), _what(robot, tau, err, s.bound))
                    newly = np.ones(1, dtype=bool)
                    log.TAU[k] = _zero_dead(tau, np.zeros(1, dtype=bool), newly)
                    log.TAU_CMD[k] = _zero_dead(tau_cmd, np.zeros(1, dtype=bool), newly)
                    log.last = k + 1
                    break
            if k == K - 1:
                break
            base = 2 * k * sub
            for j in range(sub):
                i0 = base + 2 * j
                if rk4:
                    shift(tau, td[i0], teff)
                    a1[:] = aba(model, data, q, dq, teff)
                    stage(q, dq, a1, hh, tau, td[i0 + 1], dq, qs, v2, teff)
                    a2[:] = aba(model, data, qs, v2, teff)
                    stage(q, dq, a2, hh, tau, td[i0 + 1], v2, qs, v3, teff)
                    a3[:] = aba(model, data, qs, v3, teff)
                    stage(q, dq, a3, h, tau, td[i0 + 2], v3, qs, v4, teff)
                    a4[:] = aba(model, data, qs, v4, teff)
                    final(q, dq, h6, v2, v3, v4, a1, a2, a3, a4, q_next, dq_next)
                else:
                    shift(tau, td[i0], teff)
                    euler(q, dq, h, aba(model, data, q, dq, teff), q_next, dq_next)
                q, q_next = q_next, q
                dq, dq_next = dq_next, dq
            if not finite(q, dq):
                _mark(log, np.ones(1, dtype=bool), float(t_all[k + 1]), "non-finite state")
                log.last = k + 1
                break
    return log
