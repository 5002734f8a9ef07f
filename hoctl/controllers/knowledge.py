"""What a controller knows of the plant: the uncertainty modes (docs/controllers.md).

Every model-based controller in hoctl computes a desired joint acceleration ``a`` and turns it
into a torque through the same :class:`Knowledge`, so that controllers compared on one scenario
use exactly the same model information:

- ``"exact"``: the controller's model is the plant; ``τ = M(q) a + C(q, q̇) q̇ + G(q)``;
- ``"paper"``: the paper's reading — M(q) is known, ``f = −M⁻¹(C q̇ + G)`` is not: ``τ = M(q) a``
  (whatever compensates f must come from the controller itself, e.g. the RBF network);
- ``"nominal"``: a nominal model that differs from the plant (default: link masses and inertias
  × 0.8, rotor inertias exact): ``τ = M̂(q) a + Ĉ q̇ + Ĝ``.

The external disturbance τ_d is never known.
"""

from __future__ import annotations

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.robot import Robot

__all__ = ["UNCERTAINTY_MODES", "Knowledge", "as_knowledge"]

#: The uncertainty modes, by name.
UNCERTAINTY_MODES = ("exact", "paper", "nominal")


class Knowledge:
    """The model a controller uses, and whether it may use its ``C q̇ + G`` part.

    Args:
        model: The robot model the controller believes in.
        knows_bias: If true, the controller knows ``C q̇ + G`` of ``model``; if false, only M(q).
        mode: A label (``"exact"``, ``"paper"``, ``"nominal"``, or ``"custom"``).
        model_error: The declared relative error of the model's masses and inertias (the plant's
            may be ``1 ± model_error`` times the model's); the controller design bounds what it
            does not know with it.
    """

    def __init__(
        self, model: Robot, *, knows_bias: bool, mode: str = "custom", model_error: float = 0.0
    ) -> None:
        if not isinstance(model, Robot):
            raise InvalidParameterError(
                f"Knowledge needs a hoctl.Robot, got {type(model).__name__}; "
                "load one with hoctl.load_robot(...)."
            )
        self.model = model
        self.knows_bias = bool(knows_bias)
        self.mode = mode
        if not (np.isfinite(model_error) and 0.0 <= model_error < 1.0):
            raise InvalidParameterError(f"model_error must be in [0, 1), got {model_error}.")
        self.model_error = float(model_error)
        self.n = model.nv
        # M(q) a = RNEA(q, 0, a) without gravity
        self._inertial = model if knows_bias else model.with_gravity(0.0)
        self._zeros = np.zeros(self.n)

    @classmethod
    def exact(cls, robot: Robot) -> Knowledge:
        """The controller's model is the plant itself (only τ_d is unknown)."""
        return cls(robot, knows_bias=True, mode="exact")

    @classmethod
    def paper(cls, robot: Robot) -> Knowledge:
        """M(q) known, ``f = −M⁻¹(C q̇ + G)`` unknown (the paper's setting)."""
        return cls(robot, knows_bias=False, mode="paper")

    @classmethod
    def nominal(
        cls, robot: Robot, *, mass_scale: float = 0.8, payload: float = 0.0, **perturbation
    ) -> Knowledge:
        """A nominal model: ``robot.perturbed(mass_scale=..., payload=..., ...)``.

        The plant is ``robot``; the controller believes in the perturbed copy. Any other
        keyword of :meth:`hoctl.Robot.perturbed` may be given; a perturbation other than the
        default is labelled ``"custom"`` (the name ``"nominal"`` rebuilds only the default).
        """
        model = robot.perturbed(mass_scale=mass_scale, payload=payload, **perturbation)
        default = mass_scale == 0.8 and payload == 0.0 and not perturbation
        scale = float(np.min(mass_scale)) if np.ndim(mass_scale) else float(mass_scale)
        error = min(0.99, abs(1.0 / scale - 1.0)) if scale > 0 else 0.99  # plant / model - 1
        return cls(
            model, knows_bias=True, mode="nominal" if default else "custom", model_error=error
        )

    def torque(self, q: np.ndarray, dq: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``τ = M̂(q) a (+ Ĉ q̇ + Ĝ)`` [N·m] for ``(n,)`` or ``(B, n)`` arrays."""
        if self.knows_bias:
            return self._inertial.rnea_unchecked(q, dq, a)
        z = self._zeros if q.ndim == 1 else np.zeros_like(q)
        return self._inertial.rnea_unchecked(q, z, a)

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The known ``Ĉ q̇ + Ĝ`` [N·m] (zero when the bias is unknown)."""
        if self.knows_bias:
            return self.model.nonlinear_effects(q, dq)
        return np.zeros(np.shape(q))

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """The known gravity torque Ĝ(q) [N·m] (zero when the bias is unknown)."""
        if self.knows_bias:
            return self.model.gravity(q)
        return np.zeros(np.shape(q))

    def kernel_torque(self, q, dq, out, output: str, *, batched: bool):
        """The torque of a compiled law (:class:`~hoctl.controllers.LawKernel`) as a call made
        once per control period: ``torque() -> (B, n)`` [N·m] from the arrays the law reads
        and writes — ``q``, ``dq`` (the measured state) and ``out`` (its output), ``(n,)`` for
        one run or ``(B, n)`` — by ``output``: ``"accel"``, ``τ = M̂(q) out (+ Ĉ q̇ + Ĝ)`` (RNEA),
        or ``"torque+gravity"``, ``τ = out + Ĝ(q)``.

        Returns:
            ``(torque, view)``: ``view`` the ``(1, n)`` array every call returns (Pinocchio's
            own result, read in place) or ``None`` when each call returns a new one; with a
            view, ``torque.call`` is ``(rnea, model, data, q, q̇ or zeros, out)``, the Pinocchio
            call itself (a loop may make it without the closure's frame).
        """
        import pinocchio as pin

        from hoctl.robot.views import live_view

        n, inertial = self.n, self._inertial
        if output not in ("accel", "torque+gravity"):
            raise InvalidParameterError(f"unknown law output {output!r}.")
        gravity = self.gravity
        if batched:
            if output != "accel":
                return (lambda: out + gravity(q)), None
            rnea_all, threads, pool = pin.rneaInParallel, inertial.n_threads, inertial.pool()
            qT, outT = q.T, out.T
            biasT = dq.T if self.knows_bias else np.zeros((n, q.shape[0]), order="F")
            tau = np.empty(q.shape)
            tauT = tau.T

            def batch():
                rnea_all(threads, pool, qT, biasT, outT, tauT)
                return tau

            return batch, None
        if output != "accel":
            return (lambda: (out + gravity(q))[None, :]), None
        rnea, model, data = pin.rnea, inertial.model, inertial.data
        bias = dq if self.knows_bias else np.zeros(n)
        view = live_view(lambda: rnea(model, data, q, bias, out), data.tau.reshape(1, n))
        if view is None:
            return (lambda: rnea(model, data, q, bias, out)[None, :]), None

        def single():
            rnea(model, data, q, bias, out)
            return view

        single.call = (rnea, model, data, q, bias, out)  # the call itself, for a caller's loop
        return single, view

    def __repr__(self) -> str:
        return f"Knowledge(mode={self.mode!r}, model={self.model.name!r})"


def as_knowledge(model: Robot | Knowledge, uncertainty: str | Knowledge | None) -> Knowledge:
    """Build the :class:`Knowledge` from a robot and an uncertainty mode name."""
    if isinstance(model, Knowledge):
        if uncertainty not in (None, model.mode) and not isinstance(uncertainty, Knowledge):
            raise InvalidParameterError(
                "pass either a Knowledge object or a robot with uncertainty=..., not both."
            )
        return model
    if isinstance(uncertainty, Knowledge):
        return uncertainty
    mode = "paper" if uncertainty is None else uncertainty
    if mode == "exact":
        return Knowledge.exact(model)
    if mode == "paper":
        return Knowledge.paper(model)
    if mode == "nominal":
        return Knowledge.nominal(model)
    if mode == "custom":
        raise InvalidParameterError(
            "uncertainty 'custom' names a hand-made Knowledge object, which a name cannot "
            "rebuild; pass the Knowledge object itself (uncertainty=Knowledge(...))."
        )
    raise InvalidParameterError(
        f"unknown uncertainty mode {mode!r}; choose one of {list(UNCERTAINTY_MODES)} "
        "or pass a hoctl.controllers.Knowledge."
    )
