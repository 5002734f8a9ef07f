"""The compiled stepping loop: the NumPy loop of :mod:`hoctl.sim.loop` with its arithmetic in
Numba kernels.

Per control period the Python loop makes the Pinocchio calls only — the controller's ``M̂(q) a``
or ``Ĝ(q)`` (:meth:`~hoctl.controllers.Knowledge.kernel_torque`) and the plant's step
(:meth:`~hoctl.sim.plant.Plant.compiled_step`: four ABA calls per RK4 step, one for semi-implicit
Euler, two ABA and two CRBA calls with friction) — and between them calls kernels that do exactly
what the NumPy loop does, in the same order: the measurement (noise, sensor,
:func:`~hoctl.sim.kernels.measure`), the control law (:mod:`hoctl.controllers.kernels`),
saturation, the actuator, logging and the divergence test (:func:`~hoctl.sim.kernels.record_step`),
the stage arithmetic of the integrator. The two loops therefore give the same numbers, single runs
and batches alike. It serves a controller that has a kernel
(:meth:`~hoctl.controllers.Controller.kernel`) — not overridden by a subclass's own ``compute`` —
on a plant that offers a compiled step; everything else runs the NumPy loop. A step that ends a
run (a divergence) is finished by the NumPy loop's own bookkeeping, so the message and the logged
step are the same.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from hoctl.controllers.base import RefSample
from hoctl.controllers.compiled_law import has_own_kernel
from hoctl.controllers.compiled_law import law_calls as _law
from hoctl.sim.loop import _Log, _mark, _what, _zero_dead, run_loop
from hoctl.sim.plant import Plant

__all__ = ["CompiledPlan", "compiled_plan", "has_own_kernel", "run_compiled"]


class CompiledPlan(NamedTuple):
    """What the compiled loop runs (the law kernel and the plant's compiled step are asked for
    after the resets, when the controller's states exist)."""

    measured: bool  # the controller sees a measured state (noise, a sensor) apart from the plant's
    actuated: bool  # an actuator between the saturation and the plant


def compiled_plan(s: Any) -> CompiledPlan | None:
    """The plan for the setup ``s``, or ``None`` when the compiled loop does not serve it."""
    if not has_own_kernel(s.controller):
        return None
    if type(s.plant).compiled_step is Plant.compiled_step:  # a plant without a compiled step
        return None
    measured = s.noise[0] is not None or getattr(s, "sensor", None) is not None
    return CompiledPlan(measured, getattr(s, "actuator", None) is not None)


def run_compiled(s: Any, plan: CompiledPlan) -> _Log:
    """Step the closed loop (the compiled counterpart of ``run_loop``): a single run stops at
    its divergence, a batch freezes its diverged runs (last finite state, zero torque)."""
    from hoctl.controllers.kernels import DQ, Q
    from hoctl.sim import kernels as kn

    plant, controller = s.plant, s.controller
    shape = np.shape(s.q0)
    n = shape[-1]
    batched = s.batch is not None
    B = s.batch if batched else 1
    K = s.t.size
    ref = np.ascontiguousarray(np.stack([s.qr, s.dqr, s.ddqr]), dtype=float)
    w = np.zeros((kn.ROWS, B, n))
    w[Q], w[DQ] = np.reshape(s.q0, (B, n)), np.reshape(s.dq0, (B, n))
    plant.reset(s.q0, s.dq0)
    controller.reset(
        t=0.0, q=np.array(s.q0, dtype=float), dq=np.array(s.dq0, dtype=float),
        ref=RefSample(s.qr[0], s.dqr[0], s.ddqr[0]), dt=s.control_dt,
    )  # fmt: skip
    law = controller.kernel(K, bool(s.record_signals))
    if law is None:  # parameters the kernel cannot take: the NumPy loop serves them
        return run_loop(s)
    alive = np.ones(B, dtype=bool)
    step = plant.compiled_step(w, s.tau_d_half, alive, s.dt, batched)
    if step is None:  # an integrator without a compiled form: the NumPy loop runs it
        return run_loop(s)
    from hoctl._jit import announce_compilation

    announce_compilation("simulation")
    logs = np.zeros((4, K, B, n))
    view = (lambda a: a.reshape(K, *shape)) if batched else (lambda a: a[:, 0])
    log = _Log(
        Q=view(logs[0]),
        DQ=view(logs[1]),
        TAU=view(logs[2]),
        TAU_CMD=view(logs[3]),
        signals=dict(law.logs or {}),
        sat_count=w[kn.SAT].reshape(shape),
        alive=alive,
        n_alive=B,
        died_at=np.full(B, np.nan),
        reasons=[],
        last=K,
    )
    w[kn.LIMIT] = np.asarray(plant.effort_limits, dtype=float)
    w[kn.BOUND] = np.broadcast_to(s.bound, (n,))
    # the controller's rows: the plant's own, or (a sensor, noise) the measured state apart
    m = np.zeros((4, B, n)) if plan.measured else w  # Q, DQ, OUT, MOTION
    env = _Effects(s, w, m, plan, B, n, kn)
    loop = _single_loop if not batched else _batch_loop
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        loop(s, law, w, m, ref, logs, log, kn, B, n, step, env)
    return log


class _Effects:
    """What lies between the controller and the plant in the compiled loop: the measurement
    (noise draws made in Python, as the NumPy loop makes them; the sensor in
    :func:`~hoctl.sim.kernels.measure`) and the actuator's ring and lag state."""

    def __init__(self, s, w, m, plan, B, n, kn) -> None:
        self.measure = None
        shape = np.shape(s.q0)
        if plan.measured:
            gen, q_std, dq_std = s.noise
            sensor = getattr(s, "sensor", None)
            Z = np.zeros((2, B, n))
            SQ = np.ones(n)
            quantize = sensor is not None and sensor.quantization is not None
            if quantize:
                SQ[:] = np.broadcast_to(np.asarray(sensor.quantization, dtype=float), (n,))
            delay = 0 if sensor is None else sensor.delay
            YB = np.zeros((2, delay + 1, B, n))
            F = np.zeros((2, B, n))
            F[1] = np.reshape(s.dq0, (B, n))
            difference = sensor is not None and sensor.velocity == "difference"
            a = 0.0 if sensor is None else 1.0 - math.exp(-2 * math.pi * sensor.cutoff *
                                                          float(s.control_dt))  # fmt: skip
            args = (Z, gen is not None, SQ, quantize, YB, F, difference, a, float(s.control_dt))
            fn = kn.measure
            if gen is None:

                def measure(k):
                    fn(k, w, m, *args)

            else:
                zq, zdq = Z[0].reshape(shape), Z[1].reshape(shape)

                def measure(k):  # the draws of the NumPy loop, in its order
                    zq[...] = gen.normal(0.0, q_std, shape)
                    zdq[...] = gen.normal(0.0, dq_std, shape)
                    fn(k, w, m, *args)

            self.measure = measure
        self.actuated = plan.actuated
        if plan.actuated:
            act = s.actuator
            self.AB = np.zeros((act.delay + 1, B, n))
            self.AT = np.zeros((B, n))
            dt = float(s.control_dt)
            self.alpha = 1.0 - math.exp(-dt / act.lag) if act.lag > 0 else 1.0

    def record(self, kn):
        """The loop's record kernel and the arguments after ``all_alive``."""
        if self.actuated:
            return kn.record_step_actuated, (self.AB, self.AT, self.alpha)
        return kn.record_step, ()


def _diverged(s, log, k, t, w, tau_cmd, logs, batched, B, n, kn) -> bool:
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
    what = None if batched else _what(s.plant, tau[0], err[0], s.bound)
    _mark(log, newly, t, what)
    tau_z = _zero_dead(tau, log.alive, newly)
    logs[2, k] = tau_z
    logs[3, k] = _zero_dead(np.reshape(tau_cmd, (B, n)), log.alive, newly)
    w[kn.TAU] = tau_z
    if log.n_alive == 0 and not batched:
        log.last = k + 1
        return True
    return False


def _switches(plant) -> bool:
    """Whether the plant may change during a run (it overrides ``before_period``)."""
    return type(plant).before_period is not Plant.before_period


def _single_loop(s, law, w, m, ref, logs, log, kn, B, n, step, env) -> None:
    """The loop of one run: the least Python per step (the kernels' arguments bound once; the
    controller's torque and the plant's step read Pinocchio's results through views of its
    ``Data`` where they are views)."""
    from hoctl._jit import bound
    from hoctl.controllers.kernels import DQ, MOTION, OUT, Q

    plant, controller = s.plant, s.controller
    fn, args, pre, pre_args, calls, _operands = _law(law, bool(s.record_signals))
    td, sub, K, t_all = s.tau_d_half, s.sub, s.t.size, s.t
    saturate, alive = bool(s.saturate), log.alive
    torque, tau_view = controller.knowledge.kernel_torque(
        m[Q, 0], m[DQ, 0], m[OUT, 0], law.output, batched=False, h=float(s.control_dt),
        motion=m[MOTION, 0] if law.motion else None,
    )  # fmt: skip
    t0 = t_all[0]  # every argument keeps its type: the kernels, called without dispatch
    fn = bound(fn, 0, t0, m, ref, *args)
    pre = pre and bound(pre, 0, t0, m, ref, *pre_args)
    record_step, extra = env.record(kn)
    if tau_view is not None:
        record_step = bound(record_step, 0, w, tau_view, ref, logs, saturate, td, 0, alive, True,
                            *extra)  # fmt: skip
    stage_torque, measure, switching = kn.stage_torque, env.measure, _switches(plant)
    # the controller's RNEA made here when its result is read in place (one frame less a step)
    direct = getattr(torque, "call", None) if tau_view is not None else None
    if direct is not None:
        rnea, r_model, r_data, r_q, r_bias, r_out = direct
    prog = getattr(s, "progress", None)
    for k in range(K):
        if prog is not None:
            prog(k)
        t = t_all[k]
        if measure is not None:
            measure(k)
        if pre is not None:
            pre(k, t, m, ref, *pre_args)
            for ufunc, ufunc_args in calls:
                ufunc(*ufunc_args)  # NumPy's own values (see LawKernel.ufuncs)
        fn(k, t, m, ref, *args)
        if direct is not None:
            rnea(r_model, r_data, r_q, r_bias, r_out)
            tau_cmd = tau_view
        else:
            tau_cmd = torque()
        base = 2 * k * sub
        if extra:
            healthy = record_step(k, w, tau_cmd, ref, logs, saturate, td, base, alive, True, *extra)
        else:
            healthy = record_step(k, w, tau_cmd, ref, logs, saturate, td, base, alive, True)
        if not healthy:
            if _diverged(s, log, k, float(t), w, tau_cmd[0], logs, False, B, n, kn):
                return
            stage_torque(w, td, base)
        if k == K - 1:
            return
        if switching and plant.before_period(float(t)):  # e.g. the payload is picked up
            step = plant.compiled_step(w, td, alive, s.dt, False)
        for j in range(sub):
            i0 = base + 2 * j
            if j:  # the first plant step's torque is set by record_step
                stage_torque(w, td, i0)
            ok = step(i0, True)
        if not ok:
            _mark(log, alive.copy(), float(t_all[k + 1]), "non-finite state")
            log.last = k + 1
            return


def _batch_loop(s, law, w, m, ref, logs, log, kn, B, n, step, env) -> None:
    """The loop of a batch: the batched Pinocchio calls (``InParallel``); a run that diverges
    is frozen (last finite state, zero torque) while the others go on."""
    from hoctl.controllers.kernels import DQ, MOTION, OUT, Q

    plant, controller = s.plant, s.controller
    fn, args, pre, pre_args, calls, _operands = _law(law, bool(s.record_signals))
    td, sub, K, t_all = s.tau_d_half, s.sub, s.t.size, s.t
    saturate, alive = bool(s.saturate), log.alive
    torque, _ = controller.knowledge.kernel_torque(
        m[Q], m[DQ], m[OUT], law.output, batched=True, h=float(s.control_dt),
        motion=m[MOTION] if law.motion else None,
    )  # fmt: skip
    record_step, extra = env.record(kn)
    stage_torque, freeze, measure = kn.stage_torque, kn.freeze, env.measure
    switching = _switches(plant)
    prog = getattr(s, "progress", None)
    for k in range(K):
        if prog is not None:
            prog(k)
        t = t_all[k]
        if measure is not None:
            measure(k)
        if pre is not None:
            pre(k, t, m, ref, *pre_args)
            for ufunc, ufunc_args in calls:
                ufunc(*ufunc_args)  # NumPy's own values (see LawKernel.ufuncs)
        fn(k, t, m, ref, *args)
        tau_cmd = torque()
        base = 2 * k * sub
        everyone = log.n_alive == B
        if not record_step(k, w, tau_cmd, ref, logs, saturate, td, base, alive, everyone, *extra):
            _diverged(s, log, k, float(t), w, tau_cmd, logs, True, B, n, kn)
            stage_torque(w, td, base)
        if k == K - 1:
            return
        if switching and plant.before_period(float(t)):
            step = plant.compiled_step(w, td, alive, s.dt, True)
        everyone = log.n_alive == B
        for j in range(sub):
            i0 = base + 2 * j
            if j:  # the first plant step's torque is set by record_step
                stage_torque(w, td, i0)
            ok = step(i0, everyone)
        if not ok:
            finite_rows = np.isfinite(w[Q]).all(axis=1) & np.isfinite(w[DQ]).all(axis=1)
            _mark(log, alive & ~finite_rows, float(t_all[k + 1]), None)
        if log.n_alive < B:  # frozen runs keep their last finite state
            freeze(w, alive)
