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
    if s.noise[0] is not None:
        return None
    if not isinstance(s.integrator, (RK4, SemiImplicitEuler)):
        return None
    if not has_own_kernel(s.controller):
        return None
    return CompiledPlan("rk4" if isinstance(s.integrator, RK4) else "euler")


def run_compiled(s: Any, plan: CompiledPlan) -> _Log:
    """Step the closed loop (the compiled counterpart of ``run_loop``): a single run stops at
    its divergence, a batch freezes its diverged runs (last finite state, zero torque)."""
    import pinocchio as pin

    from hoctl.controllers.kernels import DQ, OUT, Q
    from hoctl.sim import kernels as kn

    robot, controller, integ = s.robot, s.controller, s.integrator
    td, sub = s.tau_d_half, s.sub
    shape = np.shape(s.q0)
    n = shape[-1]
    batched = s.batch is not None
    B = s.batch if batched else 1
    K = s.t.size
    ref = np.ascontiguousarray(np.stack([s.qr, s.dqr, s.ddqr]), dtype=float)
    w = np.zeros((kn.ROWS, B, n))
    w[Q], w[DQ] = np.reshape(s.q0, (B, n)), np.reshape(s.dq0, (B, n))
    controller.reset(
        t=0.0, q=np.array(s.q0, dtype=float), dq=np.array(s.dq0, dtype=float),
        ref=RefSample(s.qr[0], s.dqr[0], s.ddqr[0]), dt=s.control_dt,
    )  # fmt: skip
    law = controller.kernel(K, bool(s.record_signals))
    if law is None:  # parameters the kernel cannot take: the NumPy loop serves them
        return run_loop(s)
    from hoctl._jit import announce_compilation

    announce_compilation("simulation")
    kernels = importlib.import_module("hoctl.controllers.kernels")
    fn = getattr(kernels, law.name)
    pre = getattr(kernels, law.pre) if law.pre else None
    pre_args, ufuncs, args = law.pre_args, law.ufuncs, law.args
    logs = np.zeros((4, K, B, n))
    view = (lambda a: a.reshape(K, *shape)) if batched else (lambda a: a[:, 0])
    log = _Log(
        Q=view(logs[0]),
        DQ=view(logs[1]),
        TAU=view(logs[2]),
        TAU_CMD=view(logs[3]),
        signals=dict(law.logs or {}),
        sat_count=w[kn.SAT].reshape(shape),
        alive=np.ones(B, dtype=bool),
        n_alive=B,
        died_at=np.full(B, np.nan),
        reasons=[],
        last=K,
    )
    alive = log.alive
    record = bool(s.record_signals)
    knowledge = controller.knowledge
    add_gravity = law.output != "accel"
    w[kn.LIMIT] = robot.effort_limits
    w[kn.BOUND] = np.broadcast_to(s.bound, (n,))
    saturate = bool(s.saturate)
    t_all = s.t
    h = integ.h
    rk4 = plan.integrator == "rk4"
    h6 = h / 6.0
    # the Pinocchio calls, with the least overhead: one state, or the batch (InParallel)
    if batched:
        q, dq, out, qs, teff = w[Q], w[DQ], w[OUT], w[kn.QS], w[kn.TEFF]
        v2, v3, v4 = w[kn.V2], w[kn.V3], w[kn.V4]
        aba = robot.aba_unchecked

        def dynamics(qa, va, ta):
            return aba(qa, va, ta)

        def command():
            return out + knowledge.gravity(q) if add_gravity else knowledge.torque(q, dq, out)

    else:
        q, dq, out, qs, teff = (w[r, 0] for r in (Q, DQ, OUT, kn.QS, kn.TEFF))
        v2, v3, v4 = w[kn.V2, 0], w[kn.V3, 0], w[kn.V4, 0]
        model, data, pin_aba = robot.model, robot.data, pin.aba

        def dynamics(qa, va, ta):
            return pin_aba(model, data, qa, va, ta)

        # Knowledge.torque for one state, without its two Python frames
        inertial = knowledge._inertial
        rnea, r_model, r_data = pin.rnea, inertial.model, inertial.data
        bias_v = dq if knowledge.knows_bias else np.zeros(n)
        gravity = knowledge.gravity

        def command():
            return out + gravity(q) if add_gravity else rnea(r_model, r_data, q, bias_v, out)

    record_step, stage_torque, stage = kn.record_step, kn.stage_torque, kn.rk4_stage
    rk4_end, euler_end, finite, freeze = kn.rk4_end, kn.euler_end, kn.state_finite, kn.freeze
    one = (lambda a: a) if batched else (lambda a: a[None, :])

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k in range(K):
            t = t_all[k]
            if pre is not None:
                pre(k, t, w, ref, *pre_args)
                for ufunc, inputs, result in ufuncs:
                    ufunc(*inputs, out=result)  # NumPy's own values (see LawKernel.ufuncs)
            fn(k, t, w, ref, *args, record)
            tau_cmd = command()
            base = 2 * k * sub
            everyone = log.n_alive == B
            if not record_step(
                k, w, one(tau_cmd), ref, logs, saturate, td, base, alive, everyone
            ):  # fmt: skip
                if _diverged(s, robot, log, k, float(t), w, tau_cmd, logs, batched, B, n, kn):
                    break
                stage_torque(w, td, base)
            if k == K - 1:
                break
            for j in range(sub):
                i0 = base + 2 * j
                if j:  # the first plant step's torque is set by record_step
                    stage_torque(w, td, i0)
                if rk4:
                    stage(w, one(dynamics(q, dq, teff)), 1, h, td, i0 + 1)
                    stage(w, one(dynamics(qs, v2, teff)), 2, h, td, i0 + 1)
                    stage(w, one(dynamics(qs, v3, teff)), 3, h, td, i0 + 2)
                    rk4_end(w, one(dynamics(qs, v4, teff)), h6)
                else:
                    euler_end(w, one(dynamics(q, dq, teff)), h)
            if not finite(w, alive, log.n_alive == B):
                finite_rows = np.isfinite(w[Q]).all(axis=1) & np.isfinite(w[DQ]).all(axis=1)
                newly = alive & ~finite_rows
                _mark(log, newly, float(t_all[k + 1]), None if batched else "non-finite state")
                if log.n_alive == 0 and not batched:
                    log.last = k + 1
                    break
            if log.n_alive < B:  # frozen runs keep their last finite state
                freeze(w, alive)
    return log


def _diverged(s, robot, log, k, t, w, tau_cmd, logs, batched, B, n, kn) -> bool:
    """The NumPy loop's bookkeeping of a step where a live run diverged (rare): mark it, log
    the finite part of what it commanded; True if the run (a single one) ends here."""
    from hoctl.controllers.kernels import Q

    tau = w[kn.TAU].reshape(B, n)
    err = np.abs(w[Q] - s.qr[k])
    rows_ok = np.isfinite(tau).all(axis=1) & (err <= w[kn.BOUND]).all(axis=1)
    before = log.alive.copy()
    newly = before & ~rows_ok
    if not newly.any():
        return False
    what = None if batched else _what(robot, tau[0], err[0], s.bound)
    _mark(log, newly, t, what)
    tau_z = _zero_dead(tau, log.alive, newly)
    logs[2, k] = tau_z
    logs[3, k] = _zero_dead(np.reshape(tau_cmd, (B, n)), log.alive, newly)
    w[kn.TAU] = tau_z
    if log.n_alive == 0 and not batched:
        log.last = k + 1
        return True
    return False
