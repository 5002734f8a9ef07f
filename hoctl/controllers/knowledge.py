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

**Joint friction.** In every mode the controller also knows the joint friction the URDF states
(``<dynamics damping="b" friction="f_c"/>``, constants of the arm as M(q)'s are; the paper's
``f`` has no friction term) and compensates it with the plant's smooth law: the torque adds

    τ_f = b ∘ v + f_c ∘ tanh(v / v_s),    v = q̇ + θ h a,

the friction at a velocity inside the control period ``h`` (``a`` the acceleration the law
expects the joints to take — its output less the terms that reject the unknown, ``motion=`` of
:meth:`Knowledge.torque`; ``v = q̇`` for a torque-output law such as PD). With the torque
held over the period, a joint of inertia ``m`` whose friction has the slope
``c = b + f_c/v_s · sech²(q̇/v_s)`` changes its velocity by ``h a`` exactly (for the linearised
friction) when

    θ = (x / (1 − e^{−x}) − 1) / x,    x = c h / m,

from ``θ = ½`` (the friction at the period's mean velocity, a joint its inertia moves) to
``θ → 1`` (at its final velocity, a joint its friction holds: the light wrist whose friction
time constant ``m / b`` is below ``h``, which ``M a`` alone would move ``b h / m`` times less than
asked). ``m`` is ``1 / (M̂⁻¹)_jj`` at the zero configuration, the inertia joint ``j`` moves
under its own torque while the others move too. Timed with the expected motion rather than the
whole output, the terms that reject a torque the model leaves out are applied through M̂ alone
(a joint its friction holds would otherwise get ``b h / m`` times the torque they stand for).
``friction="none"`` gives a controller blind to the friction.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError, UnknownModelError
from hoctl.robot import Robot

__all__ = ["UNCERTAINTY_MODES", "Knowledge", "KnownFriction", "as_knowledge"]

#: The uncertainty modes, by name.
UNCERTAINTY_MODES = ("exact", "paper", "nominal")
#: The smooth Coulomb law's velocity scale v_s [rad/s or m/s] (the plant's default too).
VELOCITY_SCALE = 0.01


@dataclass(frozen=True)
class KnownFriction:
    """The joint friction a controller knows: ``(n,)`` viscous ``damping`` b [N·m·s/rad or
    N·s/m] and Coulomb ``coulomb`` f_c [N·m or N], smooth law of scale ``velocity_scale`` v_s;
    ``inertia`` ``(n,)`` the joints' inertias m [kg·m² or kg] the compensation is timed with."""

    damping: np.ndarray
    coulomb: np.ndarray
    velocity_scale: float
    inertia: np.ndarray

    @classmethod
    def of(cls, value: Any, model: Robot) -> KnownFriction | None:
        """``value`` on ``model``: ``None``/``False``/``"none"`` (none), ``"urdf"`` (the
        model's URDF coefficients), a mapping or any object with ``damping``, ``coulomb`` and
        ``velocity_scale`` (a plant's resolved friction); ``None`` when all zero."""
        if value is None or value is False or (isinstance(value, str) and value == "none"):
            return None
        if isinstance(value, KnownFriction):
            return value
        n = model.nv
        if isinstance(value, str):
            if value != "urdf":
                raise InvalidParameterError(
                    f"a controller's known friction must be 'urdf', 'none' or the plant's "
                    f"friction, got {value!r}."
                )
            b, f, vs = model.model.damping[:n], model.model.friction[:n], VELOCITY_SCALE
        elif isinstance(value, dict):  # as describe() writes it (a result's metadata)
            try:
                b, f = value["damping"], value["coulomb"]
                vs = value.get("velocity_scale", VELOCITY_SCALE)
            except KeyError as exc:
                raise InvalidParameterError(
                    f"a known friction table needs 'damping' and 'coulomb', missing {exc}."
                ) from None
        else:
            try:
                b, f, vs = value.damping, value.coulomb, value.velocity_scale
            except AttributeError:
                raise InvalidParameterError(
                    "a controller's known friction must be 'urdf', 'none' or an object with "
                    f"damping, coulomb and velocity_scale, got {type(value).__name__}."
                ) from None
        b = np.array(b, dtype=float).reshape(-1)
        f = np.array(f, dtype=float).reshape(-1)
        if b.shape != (n,) or f.shape != (n,):
            raise InvalidParameterError(
                f"the known friction needs {n} damping and Coulomb values, got {b.size} and "
                f"{f.size}."
            )
        ok = np.all(np.isfinite(b)) and np.all(np.isfinite(f)) and np.all(b >= 0)
        if not (ok and np.all(f >= 0) and np.isfinite(vs) and vs > 0):
            raise InvalidParameterError(
                "the known friction's coefficients must be finite and >= 0 (v_s > 0)."
            )
        if not (b.any() or f.any()):
            return None
        inertia = 1.0 / np.diag(np.linalg.inv(model.mass_matrix(np.zeros(n))))
        return cls(b, f, float(vs), inertia)

    def torque(self, dq: np.ndarray, a: np.ndarray | None = None, h: float = 0.0) -> np.ndarray:
        """The compensation ``b ∘ v + f_c ∘ tanh(v / v_s)`` [N·m], ``v = q̇ + θ h a`` (the
        module's description), for ``(n,)`` or ``(B, n)`` arrays."""
        vs = self.velocity_scale
        if a is None or h == 0.0:
            v = dq
        elif self._viscous:  # no Coulomb part: θ does not depend on q̇ (computed once per h)
            theta = self._thetas.get(h)
            if theta is None:
                theta = self._thetas[h] = self._theta(self.damping * (h / self.inertia))
            return self.damping * (dq + theta * (h * a))
        else:
            sech = 1.0 / np.cosh(np.minimum(np.abs(dq) / vs, 350.0))
            slope = self.damping + (self.coulomb / vs) * sech**2
            v = dq + self._theta(slope * (h / self.inertia)) * (h * a)
        return self.damping * v + self.coulomb * np.tanh(v / vs)

    @staticmethod
    def _theta(x: np.ndarray) -> np.ndarray:
        """θ(x) = (x / (1 − e^{−x}) − 1) / x, 1/2 at x → 0."""
        return np.where(
            x > 1e-6, (x / -np.expm1(-np.maximum(x, 1e-6)) - 1.0) / np.maximum(x, 1e-6), 0.5
        )

    @cached_property
    def _viscous(self) -> bool:
        return not self.coulomb.any()

    @cached_property
    def _thetas(self) -> dict[float, np.ndarray]:
        return {}

    def describe(self) -> dict[str, Any]:
        """Plain data."""
        return {
            "damping": self.damping.tolist(),
            "coulomb": self.coulomb.tolist(),
            "velocity_scale": self.velocity_scale,
        }


class Knowledge:
    """The model a controller uses, and whether it may use its ``C q̇ + G`` part.

    Args:
        model: The robot model the controller believes in.
        knows_bias: If true, the controller knows ``C q̇ + G`` of ``model``; if false, only M(q).
        mode: A label (``"exact"``, ``"paper"``, ``"nominal"``, or ``"custom"``).
        model_error: The declared relative error of the model's masses and inertias (the plant's
            may be ``1 ± model_error`` times the model's); the controller design bounds what it
            does not know with it.
        friction: The joint friction the controller knows and compensates (see the module's
            description): ``None`` (none), ``"urdf"`` (the URDF's coefficients) or a plant's
            resolved friction (:class:`KnownFriction` or any object with ``damping``,
            ``coulomb``, ``velocity_scale``).
    """

    def __init__(
        self,
        model: Robot,
        *,
        knows_bias: bool,
        mode: str = "custom",
        model_error: float = 0.0,
        friction: Any = None,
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
        self.friction = KnownFriction.of(friction, model)
        #: How the friction was given: "urdf", "none", or "given" (coefficients).
        if isinstance(friction, str):
            self.friction_spec = friction
        else:
            self.friction_spec = "none" if friction is None or friction is False else "given"
        # M(q) a = RNEA(q, 0, a) without gravity
        self._inertial = model if knows_bias else model.with_gravity(0.0)
        self._zeros = np.zeros(self.n)

    @classmethod
    def exact(cls, robot: Robot, *, friction: Any = "urdf") -> Knowledge:
        """The controller's model is the plant itself, its joint friction included (only τ_d
        is unknown)."""
        return cls(robot, knows_bias=True, mode="exact", friction=friction)

    @classmethod
    def paper(cls, robot: Robot, *, friction: Any = "urdf") -> Knowledge:
        """M(q) and the URDF's joint friction known, ``f = −M⁻¹(C q̇ + G)`` unknown (the
        paper's setting)."""
        return cls(robot, knows_bias=False, mode="paper", friction=friction)

    @classmethod
    def nominal(
        cls,
        robot: Robot,
        *,
        mass_scale: float = 0.8,
        payload: float = 0.0,
        friction: Any = "urdf",
        **perturbation,
    ) -> Knowledge:
        """A nominal model: ``robot.perturbed(mass_scale=..., payload=..., ...)``.

        The plant is ``robot``; the controller believes in the perturbed copy, and in the joint
        friction ``robot``'s URDF states. Any other keyword of :meth:`hoctl.Robot.perturbed` may
        be given; a perturbation other than the default is labelled ``"custom"`` (the name
        ``"nominal"`` rebuilds only the default).
        """
        model = robot.perturbed(mass_scale=mass_scale, payload=payload, **perturbation)
        default = mass_scale == 0.8 and payload == 0.0 and not perturbation
        scale = float(np.min(mass_scale)) if np.ndim(mass_scale) else float(mass_scale)
        error = min(0.99, abs(1.0 / scale - 1.0)) if scale > 0 else 0.99  # plant / model - 1
        known = KnownFriction.of(friction, robot)  # the plant's URDF, not the perturbed copy
        out = cls(
            model,
            knows_bias=True,
            mode="nominal" if default else "custom",
            model_error=error,
            friction=known,
        )
        if isinstance(friction, str):
            out.friction_spec = friction
        return out

    def rebuild_friction(self) -> Any:
        """``known_friction=`` of :func:`~hoctl.controllers.make_controller` that rebuilds this
        knowledge's friction, or ``None`` when it is the default (the URDF's)."""
        if self.friction_spec == "urdf":
            return None
        if self.friction_spec in ("urdf", "none"):
            return self.friction_spec
        return "none" if self.friction is None else self.friction.describe()

    def torque(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        a: np.ndarray,
        h: float = 0.0,
        motion: np.ndarray | None = None,
    ) -> np.ndarray:
        """``τ = M̂(q) a (+ Ĉ q̇ + Ĝ) (+ τ_f)`` [N·m] for ``(n,)`` or ``(B, n)`` arrays; ``h``
        the control period [s] the known friction ``τ_f`` is taken over, at the acceleration
        ``motion`` the law expects the joints to take (default ``a``; see the module's
        description)."""
        if self.knows_bias:
            tau = self._inertial.rnea_unchecked(q, dq, a)
        else:
            z = self._zeros if q.ndim == 1 else np.zeros_like(q)
            tau = self._inertial.rnea_unchecked(q, z, a)
        if self.friction is not None:
            tau = tau + self.friction.torque(dq, a if motion is None else motion, h)
        return tau

    def holding_torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """What the model knows of the torque that holds the arm [N·m] (PD's model part): ``Ĝ(q)``
        when the mode knows the bias, else nothing, plus the known friction ``τ_f(q̇)``.
        Unlike :meth:`gravity`, it never raises: it is the model part a law adds *if known*."""
        g = self.model.gravity(q) if self.knows_bias else np.zeros(np.shape(q))
        if self.friction is not None:
            g = g + self.friction.torque(dq)
        return g

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The known ``Ĉ q̇ + Ĝ`` [N·m].

        Raises:
            UnknownModelError: The mode does not know it (``"paper"``: M(q) only).
        """
        self._require_bias("bias(q, dq), the Coriolis and gravity torque C q̇ + G")
        return self.model.nonlinear_effects(q, dq)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """The known gravity torque Ĝ(q) [N·m].

        Raises:
            UnknownModelError: The mode does not know it (``"paper"``: M(q) only). A law that
                adds gravity only where it is known uses :meth:`holding_torque`, or checks
                :attr:`knows_bias` first.
        """
        self._require_bias("gravity(q)")
        return self.model.gravity(q)

    def _require_bias(self, what: str) -> None:
        if not self.knows_bias:
            raise UnknownModelError(
                f"knowledge.{what} is unknown in the {self.mode!r} uncertainty mode, which knows "
                "the inertia M(q) only (the paper's assumption); run with uncertainty 'nominal' "
                "or 'exact' (--uncertainty nominal) for a model that knows it, or test "
                "knowledge.knows_bias and leave the term out."
            )

    def kernel_torque(self, q, dq, out, output: str, *, batched: bool, h: float = 0.0, motion=None):
        """The torque of a compiled law (:class:`~hoctl.controllers.LawKernel`) as a call made
        once per control period: ``torque() -> (B, n)`` [N·m] from the arrays the law reads
        and writes — ``q``, ``dq`` (the measured state) and ``out`` (its output), ``(n,)`` for
        one run or ``(B, n)`` — by ``output``: ``"accel"``, ``τ = M̂(q) out (+ Ĉ q̇ + Ĝ)`` (RNEA),
        or ``"torque+gravity"``, ``τ = out + Ĝ(q)``; the known friction added as
        :meth:`torque` and :meth:`holding_torque` add it (``h``: the control period [s];
        ``motion``: the array of the acceleration the law expects, default ``out``).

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
        holding, fr = self.holding_torque, self.friction
        motion = out if motion is None else motion
        if output != "accel":
            if batched:
                return (lambda: out + holding(q, dq)), None
            return (lambda: (out + holding(q, dq))[None, :]), None
        if batched:
            rnea_all, threads, pool = pin.rneaInParallel, inertial.n_threads, inertial.pool()
            qT, outT = q.T, out.T
            biasT = dq.T if self.knows_bias else np.zeros((n, q.shape[0]), order="F")
            tau = np.empty(q.shape)
            tauT = tau.T

            def batch():
                rnea_all(threads, pool, qT, biasT, outT, tauT)
                return tau

            if fr is None:
                return batch, None
            return (lambda: batch() + fr.torque(dq, motion, h)), None
        rnea, model, data = pin.rnea, inertial.model, inertial.data
        bias = dq if self.knows_bias else np.zeros(n)
        if fr is not None:

            def compensated():
                return (rnea(model, data, q, bias, out) + fr.torque(dq, motion, h))[None, :]

            return compensated, None
        view = live_view(lambda: rnea(model, data, q, bias, out), data.tau.reshape(1, n))
        if view is None:
            return (lambda: rnea(model, data, q, bias, out)[None, :]), None

        def single():
            rnea(model, data, q, bias, out)
            return view

        single.call = (rnea, model, data, q, bias, out)  # the call itself, for a caller's loop
        return single, view

    def __repr__(self) -> str:
        known = "" if self.friction is None else ", friction known"
        return f"Knowledge(mode={self.mode!r}, model={self.model.name!r}{known})"


def as_knowledge(
    model: Robot | Knowledge, uncertainty: str | Knowledge | None, *, friction: Any = "auto"
) -> Knowledge:
    """Build the :class:`Knowledge` from a robot and an uncertainty mode name.

    Args:
        model: The robot (or a :class:`Knowledge`, returned as it is).
        uncertainty: The mode name (default ``"paper"``) or a :class:`Knowledge`.
        friction: The joint friction the controller knows: ``"auto"`` (the default: the
            URDF's), ``"urdf"``, ``"none"``, or a plant's resolved friction (see
            :class:`Knowledge`).
    """
    if isinstance(model, Knowledge) or isinstance(uncertainty, Knowledge):
        given = model if isinstance(model, Knowledge) else uncertainty
        if (
            isinstance(model, Knowledge)
            and uncertainty not in (None, model.mode)
            and not (isinstance(uncertainty, Knowledge))
        ):
            raise InvalidParameterError(
                "pass either a Knowledge object or a robot with uncertainty=..., not both."
            )
        if not (isinstance(friction, str) and friction == "auto"):
            raise InvalidParameterError(
                "a Knowledge object carries its own known friction; give friction= to "
                "Knowledge(...) instead."
            )
        return given
    mode = "paper" if uncertainty is None else uncertainty
    extra = {} if isinstance(friction, str) and friction == "auto" else {"friction": friction}
    if mode == "exact":
        return Knowledge.exact(model, **extra)
    if mode == "paper":
        return Knowledge.paper(model, **extra)
    if mode == "nominal":
        return Knowledge.nominal(model, **extra)
    if mode == "custom":
        raise InvalidParameterError(
            "uncertainty 'custom' names a hand-made Knowledge object, which a name cannot "
            "rebuild; pass the Knowledge object itself (uncertainty=Knowledge(...))."
        )
    raise InvalidParameterError(
        f"unknown uncertainty mode {mode!r}; choose one of {list(UNCERTAINTY_MODES)} "
        "or pass a hoctl.controllers.Knowledge."
    )
