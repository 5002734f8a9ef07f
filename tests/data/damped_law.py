"""A user's law with its own compiled kernel, in its own file (nothing of hoctl changed): a
damped computed-torque law ``a = q̈_d − kd ė − kp e − kv q̇`` whose kernel reads its gains from
a named record."""

from dataclasses import dataclass

import numpy as np

from hoctl._jit import njit
from hoctl.controllers import Controller, ControllerParams, LawKernel, gain_field
from hoctl.controllers.kernels import DQ, OUT, Q, per_run, record


@njit
def damped_kernel(k, t, w, ref, G, log, rec):
    g = G[0]
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            e = w[Q, b, i] - ref[0, k, i]
            de = w[DQ, b, i] - ref[1, k, i]
            a = ref[2, k, i] - g.kd[b, i] * de - g.kp[b, i] * e - g.kv[b, i] * w[DQ, b, i]
            w[OUT, b, i] = a
            if rec:
                log[k, b, i] = a


@dataclass(frozen=True, eq=False)
class DampedParams(ControllerParams):
    kp: float = gain_field(400.0)
    kd: float = gain_field(40.0)
    kv: float = gain_field(0.5)


class Damped(Controller):
    name = "damped-ct"
    Params = DampedParams

    def compute(self, t, q, dq, ref):
        p = self.params
        self._a = ref.ddq - p.kd * (dq - ref.dq) - p.kp * (q - ref.q) - p.kv * dq
        return self.knowledge.torque(q, dq, self._a)

    def signals(self):
        return {"a": self._a}

    def kernel(self, steps, record_signals):
        p = self.params
        shape = (1 if self.batch is None else self.batch, self.n)
        gains = per_run(shape, kp=p.kp, kd=p.kd, kv=p.kv)
        log = np.zeros((steps if record_signals else 1, *shape))
        logs = {"a": log if self.batch else log[:, 0]} if record_signals else {}
        return LawKernel(damped_kernel, (record(gains), log), "accel", logs)
