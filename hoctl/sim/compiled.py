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

    from hoctl.controllers.kernels import DQ, OUT, Q
    from hoctl.sim import kernels as kn

    robot, controller, integ = s.robot, s.controller, s.integrator
    td, sub = s.tau_d_half, s.sub
    n = np.shape(s.q0)[-1]
    K = s.t.size
    ref = np.ascontiguousarray(np.stack([s.qr, s.dqr, s.ddqr]), dtype=float)
    w = np.zeros((kn.ROWS, n))
    w[Q], w[DQ] = s.q0, s.dq0
    q, dq, out, tau = w[Q], w[DQ], w[OUT], w[kn.TAU]
    qs, teff = w[kn.QS], w[kn.TEFF]
    v2, v3, v4 = w[kn.V2], w[kn.V3], w[kn.V4]
    controller.reset(
        t=0.0, q=q.copy(), dq=dq.copy(), ref=RefSample(s.qr[0], s.dqr[0], s.ddqr[0]),
        dt=s.control_dt,
    )  # fmt: skip
    law = controller.kernel(K, bool(s.record_signals))
    if law is None:  # e.g. per-batch-element gains: the NumPy loop serves it
        return run_loop(s)
    from hoctl._jit import announce_compilation

    announce_compilation("simulation")
    kernels = importlib.import_module("hoctl.controllers.kernels")
    fn = getattr(kernels, law.name)
    pre = getattr(kernels, law.pre) if law.pre else None
    pre_args, ufuncs, args = law.pre_args, law.ufuncs, law.args
    logs = np.zeros((4, K, n))
    log = _Log(
        Q=logs[0],
        DQ=logs[1],
        TAU=logs[2],
        TAU_CMD=logs[3],
        signals=dict(law.logs or {}),
        sat_count=w[kn.SAT],
        alive=np.ones(1, dtype=bool),
        n_alive=1,
        died_at=np.full(1, np.nan),
        reasons=[],
        last=K,
    )
    record = bool(s.record_signals)
    knowledge = controller.knowledge
    add_gravity = law.output != "accel"
    gravity = knowledge.gravity
    # Knowledge.torque for one state, without its two Python frames: RNEA of the controller's
    # model at (q, q̇ or 0, a)
    inertial = knowledge._inertial
    rnea, r_model, r_data = pin.rnea, inertial.model, inertial.data
    bias_v = dq if knowledge.knows_bias else np.zeros(n)
    w[kn.LIMIT] = robot.effort_limits
    w[kn.BOUND] = np.broadcast_to(s.bound, (n,))
    saturate = bool(s.saturate)
    t_all = s.t
    model, data = robot.model, robot.data
    aba = pin.aba
    h = integ.h
    rk4 = plan.integrator == "rk4"
    h6 = h / 6.0
    record_step, stage_torque, stage = kn.record_step, kn.stage_torque, kn.rk4_stage
    rk4_end, euler_end, finite = kn.rk4_end, kn.euler_end, kn.state_finite

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k in range(K):
            t = t_all[k]
            if pre is not None:
                pre(k, t, w, ref, *pre_args)
                for ufunc, inputs, result in ufuncs:
                    ufunc(*inputs, out=result)  # NumPy's own values (see LawKernel.ufuncs)
            fn(k, t, w, ref, *args, record)
            if add_gravity:
                tau_cmd = out + gravity(q)
            else:
                tau_cmd = rnea(r_model, r_data, q, bias_v, out)
            base = 2 * k * sub
            if not record_step(k, w, tau_cmd, ref, logs, saturate, td, min(base, td.shape[0] - 1)):
                err = np.abs(q - s.qr[k])
                if not (np.isfinite(tau).all() and (err <= w[kn.BOUND]).all()):
                    newly = np.ones(1, dtype=bool)
                    _mark(log, newly, float(t), _what(robot, tau, err, s.bound))
                    logs[2, k] = _zero_dead(tau, np.zeros(1, dtype=bool), newly)
                    logs[3, k] = _zero_dead(tau_cmd, np.zeros(1, dtype=bool), newly)
                    log.last = k + 1
                    break
            if k == K - 1:
                break
            for j in range(sub):
                i0 = base + 2 * j
                if j:  # the first plant step's torque is set by record_step
                    stage_torque(w, td, i0)
                if rk4:
                    stage(w, aba(model, data, q, dq, teff), 1, h, td, i0 + 1)
                    stage(w, aba(model, data, qs, v2, teff), 2, h, td, i0 + 1)
                    stage(w, aba(model, data, qs, v3, teff), 3, h, td, i0 + 2)
                    rk4_end(w, aba(model, data, qs, v4, teff), h6)
                else:
                    euler_end(w, aba(model, data, q, dq, teff), h)
            if not finite(w):
                _mark(log, np.ones(1, dtype=bool), float(t_all[k + 1]), "non-finite state")
                log.last = k + 1
                break
    return log
