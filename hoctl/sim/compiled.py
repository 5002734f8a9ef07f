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
    effects = ("sensor", "actuator", "payload_change")
    if s.noise[0] is not None or any(getattr(s, e, None) is not None for e in effects):
        return None
    if not isinstance(s.integrator, (RK4, SemiImplicitEuler)):
        return None
    if not has_own_kernel(s.controller):
        return None
    return CompiledPlan("rk4" if isinstance(s.integrator, RK4) else "euler")


def run_compiled(s: Any, plan: CompiledPlan) -> _Log:
    """Step the closed loop (the compiled counterpart of ``run_loop``): a single run stops at
    its divergence, a batch freezes its diverged runs (last finite state, zero torque)."""
    from hoctl.controllers.kernels import DQ, Q
    from hoctl.sim import kernels as kn

    robot, controller = s.robot, s.controller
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
    w[kn.LIMIT] = robot.effort_limits
    w[kn.BOUND] = np.broadcast_to(s.bound, (n,))
    loop = _single_loop if not batched else _batch_loop
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        loop(s, plan, law, w, ref, logs, log, kn, B, n)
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


def _law(law, record: bool):
    """The law's kernels and arguments: ``(fn, args, pre, pre_args, ufunc calls, operands)``,
    each ufunc call as ``(ufunc, (*inputs, out))`` (a positional ``out``: the cheapest call).
    With a fused kernel whose ufunc calls NumPy's loops can make from inside it
    (:mod:`hoctl._numpy_loops`), ``fn`` is that kernel and there is no ``pre`` and no ufunc
    call; ``operands`` then holds the arrays the plan points into (keep it while ``fn`` runs)."""
    kernels = importlib.import_module("hoctl.controllers.kernels")
    calls = tuple((ufunc, (*inputs, out)) for ufunc, inputs, out in law.ufuncs)
    if law.fused and calls:
        from hoctl._numpy_loops import plan

        planned = plan(calls)
        if planned is not None:
            return getattr(kernels, law.fused), (*law.args, record, *planned), None, (), (), calls
    fn = getattr(kernels, law.name)
    pre = getattr(kernels, law.pre) if law.pre else None
    return fn, (*law.args, record), pre, law.pre_args, calls, calls


def _live_view(call, view):
    """``view`` if it is the memory ``call()`` writes its result to (Pinocchio exposes its
    ``Data`` vectors as views: reading one spares a reshape per call), else ``None``. Tested
    by filling it with NaN first, so a stale copy cannot pass."""
    if not view.flags.writeable:
        return None
    view[...] = np.nan
    with np.errstate(all="ignore"):
        result = call()
    return view if np.array_equal(view[0], result) else None


def _single_loop(s, plan, law, w, ref, logs, log, kn, B, n) -> None:
    """The loop of one run: the least Python per step (the Pinocchio results read through
    views of their ``Data`` where they are views, the kernels' arguments bound once)."""
    import pinocchio as pin

    from hoctl.controllers.kernels import DQ, OUT, Q

    robot, knowledge, integ = s.robot, s.controller.knowledge, s.integrator
    fn, args, pre, pre_args, calls, _operands = _law(law, bool(s.record_signals))
    td, sub, K, t_all = s.tau_d_half, s.sub, s.t.size, s.t
    h, rk4, saturate, alive = integ.h, plan.integrator == "rk4", bool(s.saturate), log.alive
    q, dq, out, qs, teff = (w[r, 0] for r in (Q, DQ, OUT, kn.QS, kn.TEFF))
    v2, v3, v4 = w[kn.V2, 0], w[kn.V3, 0], w[kn.V4, 0]
    model, data, aba = robot.model, robot.data, pin.aba
    acc = _live_view(lambda: aba(model, data, q, dq, teff), data.ddq.reshape(1, n))

    def aba_call(qa, va, ta):
        return aba(model, data, qa[0], va[0], ta[0])[None, :]

    inertial = knowledge._inertial  # Knowledge.torque for one state, without its Python frames
    rnea, r_model, r_data = pin.rnea, inertial.model, inertial.data
    bias_v = dq if knowledge.knows_bias else np.zeros(n)
    accel = law.output == "accel"
    tau_view = None
    if accel:
        tau_view = _live_view(
            lambda: rnea(r_model, r_data, q, bias_v, out), r_data.tau.reshape(1, n)
        )
    gravity = knowledge.gravity
    stage, rk4_end, euler_end = kn.rk4_stage, kn.rk4_end, kn.euler_end
    record_step, stage_torque = kn.record_step, kn.stage_torque
    h6 = h / 6.0
    if acc is not None:  # every argument keeps its type: the kernels, called without dispatch
        from hoctl._jit import bound

        t0, i0 = t_all[0], 0
        fn = bound(fn, 0, t0, w, ref, *args)
        pre = pre and bound(pre, 0, t0, w, ref, *pre_args)
        if rk4:
            stage = bound(stage, w, acc, 1, h, td, i0)
            rk4_end = bound(rk4_end, w, acc, h6, alive, True)
        else:
            euler_end = bound(euler_end, w, acc, h, alive, True)
        if tau_view is not None:
            record_step = bound(
                record_step, 0, w, tau_view, ref, logs, saturate, td, i0, alive, True
            )
    fr = _friction_step(s, robot, h)
    fric = None if fr is None or acc is None else _SingleFriction(fr, w, acc, h, td, alive)
    prog = getattr(s, "progress", None)
    for k in range(K):
        if prog is not None:
            prog(k)
        t = t_all[k]
        if pre is not None:
            pre(k, t, w, ref, *pre_args)
            for ufunc, ufunc_args in calls:
                ufunc(*ufunc_args)  # NumPy's own values (see LawKernel.ufuncs)
        fn(k, t, w, ref, *args)
        if tau_view is not None:
            rnea(r_model, r_data, q, bias_v, out)
            tau_cmd = tau_view
        elif accel:
            tau_cmd = rnea(r_model, r_data, q, bias_v, out)[None, :]
        else:
            tau_cmd = (out + gravity(q))[None, :]
        base = 2 * k * sub
        if not record_step(k, w, tau_cmd, ref, logs, saturate, td, base, alive, True):
            if _diverged(s, robot, log, k, float(t), w, tau_cmd[0], logs, False, B, n, kn):
                return
            stage_torque(w, td, base)
        if k == K - 1:
            return
        for j in range(sub):
            i0 = base + 2 * j
            if j:  # the first plant step's torque is set by record_step
                stage_torque(w, td, i0)
            if fric is not None:  # the plant step with friction, its arithmetic compiled
                aba(model, data, q, dq, teff)
                if rk4:
                    fric.first(w, acc, fric.hg, fric.fb)
                    fric.second(fric.crba(fric.model, fric.data, fric.q2), *fric.second_args, i0,
                                fric.c2)  # fmt: skip
                    aba(model, data, fric.q2, fric.v2, fric.tmid)
                    fric.third(w, acc, fric.fb, h, fric.d, fric.c)
                    ok = fric.last(fric.crba(fric.model, fric.data, fric.q3), *fric.last_args)
                else:
                    fric.first(w, acc, h, fric.fb)
                    ok = fric.last(fric.crba(fric.model, fric.data, q), *fric.last_args)
            elif fr is not None:
                ok = _friction_plant_step(fr, kn, w, aba_call, rk4, h, h6, td, i0, alive, True)
            elif acc is None:
                if rk4:
                    stage(w, aba(model, data, q, dq, teff)[None, :], 1, h, td, i0 + 1)
                    stage(w, aba(model, data, qs, v2, teff)[None, :], 2, h, td, i0 + 1)
                    stage(w, aba(model, data, qs, v3, teff)[None, :], 3, h, td, i0 + 2)
                    ok = rk4_end(w, aba(model, data, qs, v4, teff)[None, :], h6, alive, True)
                else:
                    ok = euler_end(w, aba(model, data, q, dq, teff)[None, :], h, alive, True)
            elif rk4:
                aba(model, data, q, dq, teff)
                stage(w, acc, 1, h, td, i0 + 1)
                aba(model, data, qs, v2, teff)
                stage(w, acc, 2, h, td, i0 + 1)
                aba(model, data, qs, v3, teff)
                stage(w, acc, 3, h, td, i0 + 2)
                aba(model, data, qs, v4, teff)
                ok = rk4_end(w, acc, h6, alive, True)
            else:
                aba(model, data, q, dq, teff)
                ok = euler_end(w, acc, h, alive, True)
        if not ok:
            _mark(log, alive.copy(), float(t_all[k + 1]), "non-finite state")
            log.last = k + 1
            return


def _batch_loop(s, plan, law, w, ref, logs, log, kn, B, n) -> None:
    """The loop of a batch: the batched Pinocchio calls (``InParallel``); a run that diverges
    is frozen (last finite state, zero torque) while the others go on."""
    from hoctl.controllers.kernels import DQ, OUT, Q

    robot, knowledge, integ = s.robot, s.controller.knowledge, s.integrator
    fn, args, pre, pre_args, calls, _operands = _law(law, bool(s.record_signals))
    td, sub, K, t_all = s.tau_d_half, s.sub, s.t.size, s.t
    h, rk4, saturate, alive = integ.h, plan.integrator == "rk4", bool(s.saturate), log.alive
    q, out = w[Q], w[OUT]
    # Pinocchio's batched calls made directly, on (n, B) column-major views of the work rows and
    # of preallocated results (what Robot's batched calls do, without their copies and frames)
    import pinocchio as pin

    qT, dqT, outT, qsT, teffT = (w[r].T for r in (Q, DQ, OUT, kn.QS, kn.TEFF))
    v2T, v3T, v4T = w[kn.V2].T, w[kn.V3].T, w[kn.V4].T
    acc, tau_cmd = np.empty((B, n)), np.empty((B, n))
    accT, tauT = acc.T, tau_cmd.T
    aba_all, threads, pool = pin.abaInParallel, robot.n_threads, robot._pool_get()

    def aba(qa, va, ta):
        aba_all(threads, pool, qa, va, ta, accT)
        return acc

    inertial = knowledge._inertial
    rnea_all, r_threads, r_pool = pin.rneaInParallel, inertial.n_threads, inertial._pool_get()
    biasT = dqT if knowledge.knows_bias else np.zeros((n, B), order="F")
    add_gravity = law.output != "accel"
    stage, rk4_end, euler_end = kn.rk4_stage, kn.rk4_end, kn.euler_end
    record_step, stage_torque, freeze = kn.record_step, kn.stage_torque, kn.freeze
    h6 = h / 6.0
    fr = _friction_step(s, robot, h)

    def batch_aba(qa, va, ta):
        return aba(qa.T, va.T, ta.T)

    prog = getattr(s, "progress", None)
    for k in range(K):
        if prog is not None:
            prog(k)
        t = t_all[k]
        if pre is not None:
            pre(k, t, w, ref, *pre_args)
            for ufunc, ufunc_args in calls:
                ufunc(*ufunc_args)  # NumPy's own values (see LawKernel.ufuncs)
        fn(k, t, w, ref, *args)
        if add_gravity:
            tau_cmd = out + knowledge.gravity(q)
        else:
            rnea_all(r_threads, r_pool, qT, biasT, outT, tauT)
        base = 2 * k * sub
        everyone = log.n_alive == B
        if not record_step(k, w, tau_cmd, ref, logs, saturate, td, base, alive, everyone):
            _diverged(s, robot, log, k, float(t), w, tau_cmd, logs, True, B, n, kn)
            stage_torque(w, td, base)
        if k == K - 1:
            return
        everyone = log.n_alive == B
        for j in range(sub):
            i0 = base + 2 * j
            if j:  # the first plant step's torque is set by record_step
                stage_torque(w, td, i0)
            if fr is not None:
                ok = _friction_plant_step(fr, kn, w, batch_aba, rk4, h, h6, td, i0, alive, everyone)
            elif rk4:
                stage(w, aba(qT, dqT, teffT), 1, h, td, i0 + 1)
                stage(w, aba(qsT, v2T, teffT), 2, h, td, i0 + 1)
                stage(w, aba(qsT, v3T, teffT), 3, h, td, i0 + 2)
                ok = rk4_end(w, aba(qsT, v4T, teffT), h6, alive, everyone)
            else:
                ok = euler_end(w, aba(qT, dqT, teffT), h, alive, everyone)
        if not ok:
            finite_rows = np.isfinite(w[Q]).all(axis=1) & np.isfinite(w[DQ]).all(axis=1)
            _mark(log, alive & ~finite_rows, float(t_all[k + 1]), None)
        if log.n_alive < B:  # frozen runs keep their last finite state
            freeze(w, alive)


def _friction_step(s, robot, h):
    """The plant's :class:`~hoctl.sim.friction.FrictionStep`, or ``None`` (frictionless)."""
    friction = getattr(s, "friction", None)
    if friction is None:
        return None
    from hoctl.sim.friction import FrictionStep

    return FrictionStep(friction, robot, h, "rk4" if isinstance(s.integrator, RK4) else "euler")


class _SingleFriction:
    """The plant step with friction of a single run, as kernels bound once
    (:mod:`hoctl.sim.friction_kernels`): the operations of ``FrictionStep.plant_step``, in its
    order, with only the ABA and CRBA calls left in the loop."""

    def __init__(self, fr, w, acc, h, td, alive) -> None:
        from hoctl._jit import bound
        from hoctl.sim import friction_kernels as fk

        n = w.shape[2]
        self.fb = fb = np.zeros((fk.FROWS, 1, n))
        Mb = np.zeros((1, n, n))
        self.crba, self.model, self.data = fr._crba, fr._model, fr._data
        Mq = self.crba(self.model, self.data, w[0, 0])
        self.q2, self.v2, self.tmid, self.q3 = fb[fk.FQ2, 0], fb[fk.FV2, 0], fb[fk.FTMID, 0], \
            fb[fk.FQ3, 0]  # fmt: skip
        friction = (fr.D, fr.F, float(fr.f.velocity_scale), bool(fr.stick), alive)
        if fr.imex:
            g = fk.GAMMA
            self.hg, self.c2, self.d, self.c = h * g, 2.0 * g, 1.0 - 0.5 / g, (1.0 - g) / g
            self.first = bound(fk.imex_single_first, w, acc, self.hg, fb)
            self.second_args = (Mb, fb, w, self.hg, *friction, td)
            self.second = bound(fk.imex_single_second, Mq, *self.second_args, 0, self.c2)
            self.third = bound(fk.imex_single_third, w, acc, fb, h, self.d, self.c)
            self.last_args = (Mb, fb, w, self.hg, *friction)
            self.last = bound(fk.imex_single_last, Mq, *self.last_args)
        else:
            self.first = bound(fk.euler_single_first, w, acc, h, fb)
            self.last_args = (Mb, fb, w, h, *friction)
            self.last = bound(fk.euler_single_last, Mq, *self.last_args)


def _friction_plant_step(fr, kn, w, aba, rk4, h, h6, td, i0, alive, everyone) -> bool:
    """One plant step with friction, in place on ``w``: the NumPy loop's own
    ``FrictionStep.plant_step`` (the same numbers). ``aba(q, v, τ)`` on ``(B, n)`` rows.

    Returns:
        Whether every live run's new state is finite.
    """
    from hoctl.controllers.kernels import DQ, Q

    q, dq = fr.plant_step(
        aba, w[Q], w[DQ], w[kn.TAU], td[i0], td[i0 + 1], td[i0 + 2], alive, everyone
    )
    w[Q], w[DQ] = q, dq
    return kn.state_finite(w, alive, everyone)
