"""A controller one control period at a time, for a loop hoctl does not own: a real arm's
fixed-rate loop, another simulator's step loop, a ROS node.

:class:`ControllerStep` wraps a built-in, tuned or user-written
:class:`~hoctl.controllers.Controller` and a reference. After :meth:`~ControllerStep.reset`,
each :meth:`~ControllerStep.step` takes the measured ``(t, q, q̇)`` and returns the torque, clipped
at the effort limits as hoctl's simulator clips it. A controller with a compiled law (every
built-in one) runs that law's kernel and the Pinocchio call of its model in place: no array is
allocated per call, and the torque is one buffer the step rewrites (copy it to keep it). The
numbers are those of :func:`hoctl.simulate`'s loops — a MuJoCo loop driven by it equals
``simulate`` on :class:`~hoctl.sim.mujoco.MujocoPlant` (``examples/mujoco_own_loop.py``).
"""

from __future__ import annotations

import math

import numpy as np

from hoctl.controllers.base import Controller, RefSample
from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["ControllerStep"]

#: Reference samples evaluated at a time (the reference is sampled on the loop's time grid).
CHUNK = 4096


class ControllerStep:
    """Call ``controller`` once per control period of ``dt`` in your own loop.

    Args:
        controller: The controller (its gains, its model).
        reference: The :class:`~hoctl.trajectories.Reference` ``q_d(t)`` to track; it is sampled
            on the loop's grid ``t0 + k dt`` (the control instant nearest the ``t`` given).
        dt: The control period [s] (the controller's internal states advance by it each step).
        saturate: Clip the torque at the effort limits (default, as the simulator does).
        effort_limits: ``(n,)`` limits [N·m or N]; default: the controller's robot's.
        compiled: Run the compiled law when the controller has one (``None``: yes unless
            ``HOCTL_COMPILED=0``; ``False``: always ``compute``).

    Example:
        >>> step = ControllerStep(controller, reference, dt=1e-3)  # doctest: +SKIP
        >>> step.reset(q0, dq0)  # doctest: +SKIP
        >>> while running:  # doctest: +SKIP
        ...     tau = step.step(t, q_measured, dq_measured)  # [N·m], (n,)
    """

    def __init__(
        self,
        controller: Controller,
        reference,
        *,
        dt: float,
        saturate: bool = True,
        effort_limits=None,
        compiled: bool | None = None,
    ) -> None:
        from hoctl.trajectories.base import Reference

        if not isinstance(controller, Controller):
            raise InvalidParameterError(
                f"ControllerStep needs a hoctl Controller, got {type(controller).__name__}."
            )
        if not isinstance(reference, Reference):
            raise InvalidParameterError(
                f"reference must be a hoctl Reference, got {type(reference).__name__}."
            )
        reference.check_size(controller.n)
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"dt must be a number [s], got {dt!r}.") from None
        if not (math.isfinite(dt) and dt > 0):
            raise InvalidParameterError(f"dt must be > 0 [s], got {dt!r}.")
        n = controller.n
        limits = (
            controller.knowledge.model.effort_limits if effort_limits is None else effort_limits
        )
        limits = np.asarray(limits, dtype=float)
        if limits.shape != (n,) or np.any(limits <= 0):
            raise ShapeError(f"effort_limits must be ({n},) positive values, got {limits!r}.")
        self.controller, self.reference, self.dt = controller, reference, dt
        self.n, self.saturate, self._compiled = n, bool(saturate), compiled
        self._limits, self._neg = limits, -limits
        self._tau = np.zeros(n)
        self._ref = np.zeros((3, 1, n))  # the sample the law reads (ref[:, 0])
        self._chunk = np.zeros((3, 0, n))
        self._k0 = 0
        self._t0 = 0.0
        self._law = None
        self.steps = 0

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs the controller's compiled law."""
        return self._law is not None

    # -------------------------------------------------------------- the reference
    def _sample(self, t: float) -> None:
        """Put ``q_d``, ``q̇_d``, ``q̈_d`` at the grid instant nearest ``t`` into ``_ref``."""
        k = round((t - self._t0) / self.dt)
        if k < 0:
            raise InvalidParameterError(f"t = {t:g} s is before the reset's t0 = {self._t0:g} s.")
        i = k - self._k0
        if not 0 <= i < self._chunk.shape[1]:
            self._k0 = k
            times = self._t0 + (k + np.arange(CHUNK)) * self.dt
            if self._t0 == 0.0:  # the simulator's grid exactly: (k + i) dt
                times = (k + np.arange(CHUNK)) * self.dt
            self._chunk = np.ascontiguousarray(np.stack(self.reference.evaluate(times)))
            i = 0
        self._ref[:, 0, :] = self._chunk[:, i, :]

    # -------------------------------------------------------------- the loop
    def reset(self, q0, dq0, t0: float = 0.0) -> None:
        """Start at ``t0`` [s] in the state ``q0`` [rad or m], ``dq0`` [rad/s or m/s] (``(n,)``):
        the controller's states are reset, as the simulator resets them."""
        q0 = np.array(q0, dtype=float)
        dq0 = np.array(dq0, dtype=float)
        if q0.shape != (self.n,) or dq0.shape != (self.n,):
            raise ShapeError(f"q0 and dq0 must be ({self.n},), got {q0.shape} and {dq0.shape}.")
        if not (np.isfinite(q0).all() and np.isfinite(dq0).all()):
            raise ShapeError("q0 and dq0 must be finite.")
        self._t0, self._chunk, self._k0, self.steps = float(t0), np.zeros((3, 0, self.n)), 0, 0
        self._sample(self._t0)
        r = self._ref[:, 0]
        self.controller.reset(
            t=self._t0, q=q0, dq=dq0, ref=RefSample(r[0].copy(), r[1].copy(), r[2].copy()),
            dt=self.dt,
        )  # fmt: skip
        self._law = None
        if self._wants_compiled():
            self._bind()

    def _wants_compiled(self) -> bool:
        from hoctl.controllers.compiled_law import has_own_kernel

        if self._compiled is False or not has_own_kernel(self.controller):
            return False
        if self._compiled is None:
            from hoctl._engine import compiled_enabled

            return compiled_enabled()
        return True

    def _bind(self) -> None:
        """The compiled law's kernel and the torque call, on this step's own arrays."""
        from hoctl._jit import bound
        from hoctl.controllers.compiled_law import law_calls
        from hoctl.controllers.kernels import DQ, MOTION, OUT, Q

        law = self.controller.kernel(1, False)
        if law is None:  # parameters the kernel cannot take
            return
        self._w = w = np.zeros((4, 1, self.n))
        fn, args, pre, pre_args, calls, operands = law_calls(law, False)
        torque, view = self.controller.knowledge.kernel_torque(
            w[Q, 0], w[DQ, 0], w[OUT, 0], law.output, batched=False, h=self.dt,
            motion=w[MOTION, 0] if law.motion else None,
        )  # fmt: skip
        t0 = float(self._t0)
        self._fn = bound(fn, 0, t0, w, self._ref, *args)
        self._args = args
        self._pre = pre and bound(pre, 0, t0, w, self._ref, *pre_args)
        self._pre_args, self._calls, self._operands = pre_args, calls, operands
        self._torque, self._view = torque, view
        self._q, self._dq = w[Q, 0], w[DQ, 0]
        self._law = law

    def step(self, t: float, q, dq) -> np.ndarray:
        """The torque [N·m or N] ``(n,)`` for the measured ``q``, ``q̇`` at ``t`` [s] (the next
        control instant after the last call); the controller's states advance by ``dt``.

        The returned array is this object's buffer, rewritten by the next call.
        """
        self._sample(t)
        if self._law is not None:
            self._q[:] = q
            self._dq[:] = dq
            w, ref = self._w, self._ref
            if self._pre:
                self._pre(0, t, w, ref, *self._pre_args)
                for ufunc, ufunc_args in self._calls:
                    ufunc(*ufunc_args)
            self._fn(0, t, w, ref, *self._args)
            tau = self._torque()[0]
        else:
            r = self._ref[:, 0]
            tau = self.controller.compute(t, np.asarray(q, dtype=float),
                                          np.asarray(dq, dtype=float), RefSample(*r))  # fmt: skip
            if np.shape(tau) != (self.n,):
                raise ShapeError(
                    f"controller {self.controller.name!r} returned torques of shape "
                    f"{np.shape(tau)}, not ({self.n},)."
                )
        if self.saturate:
            np.minimum(np.maximum(tau, self._neg, out=self._tau), self._limits, out=self._tau)
        else:
            self._tau[:] = tau
        self.steps += 1
        return self._tau

    def __repr__(self) -> str:
        return (
            f"ControllerStep({self.controller.name!r}, n={self.n}, dt={self.dt:g}, "
            f"compiled={self.compiled})"
        )
