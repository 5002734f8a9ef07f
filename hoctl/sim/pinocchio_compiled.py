"""The compiled step of :class:`~hoctl.sim.plant.PinocchioPlant`: its ABA (and CRBA) calls with
the integrators' stage arithmetic in the kernels of :mod:`hoctl.sim.kernels` and
:mod:`hoctl.sim.friction_kernels`, bound once per run.

A single run reads Pinocchio's results through views of its ``Data`` where they are views (one
reshape less per call); a batch calls ``abaInParallel`` on column-major views of the work rows.
Each step does the operations of the integrator's NumPy
:meth:`~hoctl.sim.integrators.Integrator.step` in its order, so the compiled and NumPy loops give
the same numbers. An integrator without a compiled form here (one a user registered) has no
compiled step: the NumPy loop runs it.
"""

from __future__ import annotations

import numpy as np

from hoctl.robot.views import live_view
from hoctl.sim.integrators import IMEXARS222, RK4, SemiImplicitEuler, TimeStepping

__all__ = ["batch_step", "single_step"]

_KINDS = {RK4: "rk4", SemiImplicitEuler: "euler", IMEXARS222: "imex", TimeStepping: "ts"}


def single_step(plant, integ, w, td, alive):
    """The compiled plant step of a single run (``w`` ``(ROWS, 1, n)``), or ``None``."""
    import pinocchio as pin

    from hoctl._jit import bound
    from hoctl.sim import kernels as kn

    kind = _KINDS.get(type(integ))
    if kind is None:
        return None
    robot, fr, h = plant.current_robot, plant._fstep, integ.h
    n = w.shape[2]
    Q, DQ = kn.Q, kn.DQ
    q, dq, qs, teff = (w[r, 0] for r in (Q, DQ, kn.QS, kn.TEFF))
    v2, v3, v4 = w[kn.V2, 0], w[kn.V3, 0], w[kn.V4, 0]
    model, data, aba = robot.model, robot.data, pin.aba
    acc = live_view(lambda: aba(model, data, q, dq, teff), data.ddq.reshape(1, n))
    h6 = h / 6.0
    if fr is not None and kind in ("imex", "ts"):
        if acc is None:
            return _generic(plant, integ, w, td, alive, batched=False)
        fric = _SingleFriction(fr, w, acc, h, td, alive, kind == "imex")
        crba, fmodel, fdata = fric.crba, fric.model, fric.data
        first, last, last_args = fric.first, fric.last, fric.last_args
        if kind == "imex":
            second, second_args, third = fric.second, fric.second_args, fric.third
            hg, c2, fb, d, c = fric.hg, fric.c2, fric.fb, fric.d, fric.c
            q2, v2f, tmid, q3 = fric.q2, fric.v2, fric.tmid, fric.q3

            def imex(i0, everyone):
                aba(model, data, q, dq, teff)
                first(w, acc, hg, fb)
                second(crba(fmodel, fdata, q2), *second_args, i0, c2)
                aba(model, data, q2, v2f, tmid)
                third(w, acc, fb, h, d, c)
                return last(crba(fmodel, fdata, q3), *last_args)

            return imex

        fb = fric.fb

        def time_stepping(i0, everyone):
            aba(model, data, q, dq, teff)
            first(w, acc, h, fb)
            return last(crba(fmodel, fdata, q), *last_args)

        return time_stepping
    if kind in ("imex", "ts"):  # a friction integrator on a frictionless plant
        return _generic(plant, integ, w, td, alive, batched=False)
    stage, rk4_end, euler_end = kn.rk4_stage, kn.rk4_end, kn.euler_end
    if acc is None:  # Pinocchio returns copies: the results reshaped at every call
        if kind == "rk4":

            def rk4_copies(i0, everyone):
                stage(w, aba(model, data, q, dq, teff)[None, :], 1, h, td, i0 + 1)
                stage(w, aba(model, data, qs, v2, teff)[None, :], 2, h, td, i0 + 1)
                stage(w, aba(model, data, qs, v3, teff)[None, :], 3, h, td, i0 + 2)
                return rk4_end(w, aba(model, data, qs, v4, teff)[None, :], h6, alive, True)

            return rk4_copies

        def euler_copies(i0, everyone):
            return euler_end(w, aba(model, data, q, dq, teff)[None, :], h, alive, True)

        return euler_copies
    # every argument keeps its type: the kernels, called without dispatch
    if kind == "rk4":
        stage = bound(stage, w, acc, 1, h, td, 0)
        rk4_end = bound(rk4_end, w, acc, h6, alive, True)

        def rk4(i0, everyone):
            aba(model, data, q, dq, teff)
            stage(w, acc, 1, h, td, i0 + 1)
            aba(model, data, qs, v2, teff)
            stage(w, acc, 2, h, td, i0 + 1)
            aba(model, data, qs, v3, teff)
            stage(w, acc, 3, h, td, i0 + 2)
            aba(model, data, qs, v4, teff)
            return rk4_end(w, acc, h6, alive, True)

        return rk4
    euler_end = bound(euler_end, w, acc, h, alive, True)

    def euler(i0, everyone):
        aba(model, data, q, dq, teff)
        return euler_end(w, acc, h, alive, True)

    return euler


def batch_step(plant, integ, w, td, alive):
    """The compiled plant step of a batch (``w`` ``(ROWS, B, n)``): Pinocchio's batched ABA
    made directly on ``(n, B)`` column-major views of the work rows and of a preallocated
    result (what Robot's batched calls do, without their copies and frames), or ``None``."""
    import pinocchio as pin

    from hoctl.sim import kernels as kn

    kind = _KINDS.get(type(integ))
    if kind is None:
        return None
    if kind in ("imex", "ts"):
        return _generic(plant, integ, w, td, alive, batched=True)
    robot, h = plant.current_robot, integ.h
    B, n = w.shape[1], w.shape[2]
    qT, dqT, qsT, teffT = (w[r].T for r in (kn.Q, kn.DQ, kn.QS, kn.TEFF))
    v2T, v3T, v4T = w[kn.V2].T, w[kn.V3].T, w[kn.V4].T
    acc = np.empty((B, n))
    accT = acc.T
    aba_all, threads, pool = pin.abaInParallel, robot.n_threads, robot.pool()
    stage, rk4_end, euler_end = kn.rk4_stage, kn.rk4_end, kn.euler_end
    h6 = h / 6.0
    if kind == "rk4":

        def rk4(i0, everyone):
            aba_all(threads, pool, qT, dqT, teffT, accT)
            stage(w, acc, 1, h, td, i0 + 1)
            aba_all(threads, pool, qsT, v2T, teffT, accT)
            stage(w, acc, 2, h, td, i0 + 1)
            aba_all(threads, pool, qsT, v3T, teffT, accT)
            stage(w, acc, 3, h, td, i0 + 2)
            aba_all(threads, pool, qsT, v4T, teffT, accT)
            return rk4_end(w, acc, h6, alive, everyone)

        return rk4

    def euler(i0, everyone):
        aba_all(threads, pool, qT, dqT, teffT, accT)
        return euler_end(w, acc, h, alive, everyone)

    return euler


def _generic(plant, integ, w, td, alive, batched):
    """The integrator's own NumPy step on the work rows (the NumPy loop's numbers), for the
    friction integrators of a batch or of a run whose ABA result is not a view."""
    import pinocchio as pin

    from hoctl.sim import kernels as kn

    dyn = plant.dynamics(batched)
    B, n = w.shape[1], w.shape[2]
    if batched:  # abaInParallel into one preallocated result, as the frictionless batch
        robot = plant.current_robot
        aba_all, threads, pool = pin.abaInParallel, robot.n_threads, robot.pool()
        acc = np.empty((B, n))
        accT = acc.T

        def aba(qa, va, ta):
            aba_all(threads, pool, qa.T, va.T, ta.T, accT)
            return acc

        dyn.aba = aba
    else:
        single = dyn.aba

        def aba(qa, va, ta):  # on (1, n) rows, as the NumPy loop's friction step
            return single(qa[0], va[0], ta[0])[None, :]

        dyn.aba = aba
    dyn.n = n
    step = integ.step

    def generic(i0, everyone):
        dyn.active = None if everyone else alive
        q, dq = step(dyn, w[kn.Q], w[kn.DQ], w[kn.TAU], td[i0], td[i0 + 1], td[i0 + 2])
        w[kn.Q], w[kn.DQ] = q, dq
        return kn.state_finite(w, alive, everyone)

    return generic


class _SingleFriction:
    """The plant step with friction of a single run, as kernels bound once
    (:mod:`hoctl.sim.friction_kernels`): the operations of the IMEX or time-stepping
    integrator's step, in its order, with only the ABA and CRBA calls left in the loop."""

    def __init__(self, fr, w, acc, h, td, alive, imex: bool) -> None:
        from hoctl._jit import bound
        from hoctl.sim import friction_kernels as fk

        n = w.shape[2]
        self.fb = fb = np.zeros((fk.FROWS, 1, n))
        Mb = np.zeros((1, n, n))
        self.crba, self.model, self.data = fr.crba, fr.model, fr.data
        Mq = self.crba(self.model, self.data, w[0, 0])
        self.q2, self.v2, self.tmid, self.q3 = fb[fk.FQ2, 0], fb[fk.FV2, 0], fb[fk.FTMID, 0], \
            fb[fk.FQ3, 0]  # fmt: skip
        friction = (fr.D, fr.F, float(fr.f.velocity_scale), bool(fr.stick), alive)
        if imex:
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
