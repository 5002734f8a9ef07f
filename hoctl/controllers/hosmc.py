"""High-order sliding-mode control: homogeneous finite-time term + adaptive super-twisting
(paper §4; the equations are in docs/controllers.md, the deviations in docs/paper-mapping.md).

The two choices of the law are small strategy objects: the sliding variable σ
(:class:`SlidingVariable`: ``"ism"``, ``"sigma"``, ``"literal"``) and the adaptation of the
super-twisting gains (:class:`GainAdaptation`: ``"shtessel"``, ``"moreno"``, ``"none"``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hoctl.controllers.base import Controller, sig
from hoctl.controllers.params import (
    ControllerParams,
    Gain,
    _as_float_array,
    check_choice,
    gain,
    gain_field,
    scalar_field,
)
from hoctl.errors import InvalidParameterError, ShapeError

__all__ = [
    "ADAPTATION_LAWS",
    "HOSMC",
    "VARIANTS",
    "FixedGains",
    "GainAdaptation",
    "HOSMCParams",
    "IntegralSliding",
    "LinearSurface",
    "MorenoAdaptation",
    "PositionSurface",
    "ShtesselAdaptation",
    "SlidingVariable",
    "super_twisting_lyapunov",
]


def super_twisting_lyapunov(alpha: float, beta: float, q: float = 1.0) -> np.ndarray:
    """``P ≻ 0`` with ``AᵀP + PA = −Q``, ``A = [[−α/2, ½], [−β, 0]]``, ``Q = q I`` (scipy).

    Args:
        alpha: Super-twisting proportional gain bound α (> 0).
        beta: Super-twisting integral gain bound β (> 0).
        q: Scale of ``Q = q I`` (> 0).

    Returns:
        ``(2, 2)`` symmetric positive-definite P = [[a, c], [c, b]].
    """
    from scipy.linalg import solve_continuous_lyapunov

    A = np.array([[-alpha / 2.0, 0.5], [-beta, 0.0]])
    P = solve_continuous_lyapunov(A.T, -q * np.eye(2))
    P = 0.5 * (P + P.T)
    if np.linalg.eigvalsh(P).min() <= 0:
        raise InvalidParameterError(f"no positive-definite P for alpha={alpha}, beta={beta}.")
    return P


# ---------------------------------------------------------------- sliding variables
class SlidingVariable(ABC):
    """How σ (relative degree one for the super-twisting term) is built from ``e``, ``ė``.

    One object per controller; it may hold states (reset at the start of every run).
    """

    #: The ``variant`` name.
    name: ClassVar[str]
    #: Its switches in the compiled law's scalars (:mod:`hoctl.controllers.hosmc_kernel`:
    #: ``ism``, ``linear_surface``; none set: σ = S).
    kernel_flags: ClassVar[dict[str, bool]] = {}

    def __init__(self, params: HOSMCParams) -> None:
        self.params = params

    def reset(self, shape: tuple[int, ...], de0: np.ndarray) -> None:  # noqa: B027
        """Start a run with velocity error ``de0`` [rad/s] (default: no state)."""

    def kernel_states(self) -> dict[str, np.ndarray]:
        """The states the compiled law starts from, by its field names (default: none)."""
        return {}

    @abstractmethod
    def sigma(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        """σ ``(n,)`` or ``(B, n)`` from the errors [rad, rad/s]."""

    def command(self, u_nom: np.ndarray, u_vst: np.ndarray, de: np.ndarray) -> np.ndarray:
        """The commanded error acceleration u [rad/s²] (default ``u_nom + u_vst``)."""
        return u_nom + u_vst

    def advance(self, u_nom: np.ndarray, dt: float) -> None:  # noqa: B027
        """Advance the states by one control period ``dt`` [s] (default: none)."""


class IntegralSliding(SlidingVariable):
    """``σ = Ṡ − Ṡ(0) − ∫ u_nom dt``: zero at the start, the nominal motion in its integral."""

    name = "ism"
    kernel_flags: ClassVar[dict[str, bool]] = {"ism": True}

    def reset(self, shape, de0):
        self._ds0 = np.broadcast_to(de0, shape).copy()
        self._z = np.zeros(shape)

    def kernel_states(self):
        return {"ds0": self._ds0, "z": self._z}

    def sigma(self, e, de):
        return de - self._ds0 - self._z

    def advance(self, u_nom, dt):
        self._z = self._z + dt * u_nom


class LinearSurface(SlidingVariable):
    """``σ = Ṡ + λ S`` with ``u = −λ Ṡ + u_vst`` (plus ``u_nom`` if ``sigma_nominal``)."""

    name = "sigma"
    kernel_flags: ClassVar[dict[str, bool]] = {"linear_surface": True}

    def sigma(self, e, de):
        return de + self.params.lam * e

    def command(self, u_nom, u_vst, de):
        p = self.params
        return u_vst - p.lam * de + (u_nom if p.sigma_nominal else 0.0)


class PositionSurface(SlidingVariable):
    """``σ = S`` as printed in the paper (relative degree two: practical convergence only)."""

    name = "literal"

    def sigma(self, e, de):
        return e


#: Sliding-variable constructions by ``variant`` name.
VARIANTS: dict[str, type[SlidingVariable]] = {
    cls.name: cls for cls in (IntegralSliding, LinearSurface, PositionSurface)
}


# ---------------------------------------------------------------- gain adaptation
class GainAdaptation(ABC):
    """How the super-twisting gains α̂, β̂ evolve (then projected onto their bounds)."""

    #: The ``adapt`` name.
    name: ClassVar[str]
    #: Its switches in the compiled law's scalars (:mod:`hoctl.controllers.hosmc_kernel`:
    #: ``shtessel``, ``moreno``; none set: fixed gains).
    kernel_flags: ClassVar[dict[str, bool]] = {}

    def __init__(self, params: HOSMCParams) -> None:
        self.params = params

    @abstractmethod
    def rates(self, alpha, beta, abs_sigma, sign_sigma, root, u_ast, dt):
        """Unprojected ``(α̂, β̂)`` after one control period ``dt`` [s], or ``None`` for fixed
        gains.

        Args:
            alpha, beta: Current gains ``(n,)`` or ``(B, n)``.
            abs_sigma, sign_sigma, root: ``|σ|``, ``sign σ``, ``|σ|^½``.
            u_ast: The super-twisting integral term.
            dt: Control period [s].
        """

    def update(self, alpha, beta, abs_sigma, sign_sigma, root, u_ast, dt):
        """The gains after one control period, projected onto the bounds."""
        new = self.rates(alpha, beta, abs_sigma, sign_sigma, root, u_ast, dt)
        if new is None:
            return alpha, beta
        (amin, amax), (bmin, bmax) = self.params.alpha_bounds, self.params.beta_bounds
        a, b = new
        return np.minimum(np.maximum(a, amin), amax), np.minimum(np.maximum(b, bmin), bmax)


class FixedGains(GainAdaptation):
    """No adaptation: α̂ = α̂(0), β̂ = β̂(0)."""

    name = "none"

    def rates(self, alpha, beta, abs_sigma, sign_sigma, root, u_ast, dt):
        return None


class ShtesselAdaptation(GainAdaptation):
    """Shtessel–Taleb–Plestan (2012): ``α̂' = ω √(γ/2) sign(|σ| − μ)``, ``β̂ = 2 ε α̂``.

    The gains grow off the sliding set and shrink on it (``|σ| < μ``), which keeps the residual
    chattering low.
    """

    name = "shtessel"
    kernel_flags: ClassVar[dict[str, bool]] = {"shtessel": True}

    def rates(self, alpha, beta, abs_sigma, sign_sigma, root, u_ast, dt):
        p = self.params
        amin, amax = p.alpha_bounds
        active = abs_sigma >= p.dead_zone
        rate = dt * p.gamma_alpha * np.sqrt(p.shtessel_gamma / 2.0)
        a = alpha + rate * (2.0 * active - 1.0)  # sign(|σ| − μ) = 2·active − 1
        b = (2.0 * p.shtessel_eps) * np.minimum(np.maximum(a, amin), amax)
        return a, b


class MorenoAdaptation(GainAdaptation):
    """The law of the paper's Lyapunov proof (typo fixed):
    ``α̂' = γα (a|σ|^½ + c sign(σ) u_ast)``, ``β̂' = 2 γβ (c|σ|^½ + b sign(σ) u_ast)`` with
    ``[[a, c], [c, b]]`` solving the super-twisting Lyapunov equation at the gain upper bounds;
    frozen inside the dead zone ``|σ| < μ``."""

    name = "moreno"
    kernel_flags: ClassVar[dict[str, bool]] = {"moreno": True}

    def __init__(self, params: HOSMCParams) -> None:
        super().__init__(params)
        self.P = super_twisting_lyapunov(
            params.alpha_bounds[1], params.beta_bounds[1], params.lyapunov_q
        )

    def rates(self, alpha, beta, abs_sigma, sign_sigma, root, u_ast, dt):
        p = self.params
        active = abs_sigma >= p.dead_zone
        (pa, pc), (_, pb) = self.P
        s_u = sign_sigma * u_ast
        dalpha = p.gamma_alpha * (pa * root + pc * s_u)
        dbeta = 2.0 * p.gamma_beta * (pc * root + pb * s_u)
        return alpha + dt * (dalpha * active), beta + dt * (dbeta * active)


#: Gain adaptation laws by ``adapt`` name.
ADAPTATION_LAWS: dict[str, type[GainAdaptation]] = {
    cls.name: cls for cls in (ShtesselAdaptation, MorenoAdaptation, FixedGains)
}


# ---------------------------------------------------------------- parameters
def _bounds_pair(value, what: str) -> tuple[Any, float]:
    """``(low, high)``: ``low`` a number or one per joint ``(n,)``, ``high`` a number."""
    try:
        lo_raw, hi_raw = value
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{what} must be a pair (low, high), got {value!r}.") from None
    lo = _as_float_array(lo_raw, what)
    hi = _as_float_array(hi_raw, what)
    if lo.ndim > 1 or hi.ndim != 0:
        raise InvalidParameterError(
            f"{what} must be (low, high): low a number or one per joint, high a number; got "
            f"{value!r}."
        )
    if not (np.all(np.isfinite(lo)) and np.isfinite(hi) and np.all(lo > 0) and np.all(lo < hi)):
        raise InvalidParameterError(
            f"{what} must be (low, high) with 0 < low < high, got {value!r}."
        )
    return (float(lo) if lo.ndim == 0 else lo), float(hi)


@dataclass(frozen=True, eq=False)
class HOSMCParams(ControllerParams):
    """Parameters of :class:`HOSMC`.

    Attributes:
        a1: Homogeneous position gain [rad^(1−k1)/s²], > 0 (default 40: from the paper's initial
            error it converges as fast as the SMC baseline's surface c = 10).
        a2: Homogeneous velocity gain, > 0 (default 15).
        k1: Homogeneity exponent, in (0, 1); ``k2 = 2 k1 / (1 + k1)``.
        variant: The sliding variable: ``"ism"`` (default), ``"sigma"`` or ``"literal"``.
        lam: Slope λ of the ``"sigma"`` variant [1/s], > 0.
        sigma_nominal: Add ``u_nom`` in the ``"sigma"`` variant.
        adapt: ``"shtessel"`` (default), ``"moreno"`` or ``"none"``.
        lipschitz: Bound L of the derivative of the lumped uncertainty [rad/s³]; sets the
            initial gains ``α̂(0) = 1.5 √L``, ``β̂(0) = 1.1 L`` (Levant) unless given.
        alpha0: Initial α̂ (``None``: ``1.5 √L``).
        beta0: Initial β̂ (``None``: ``1.1 L``).
        alpha_bounds: ``(α_min, α_max)`` projection bounds, ``0 < α_min < α_max``; ``α_min``
            a number or one per joint ``(n,)``.
        beta_bounds: ``(β_min, β_max)`` projection bounds (as ``alpha_bounds``).
        gamma_alpha: Adaptation rate ω ("shtessel", default 10: the gains can grow by
            ≈ 7 per second off the sliding set) or γα ("moreno"), ≥ 0.
        gamma_beta: Adaptation rate γβ ("moreno"), ≥ 0.
        lyapunov_q: Scale of Q = q I in the adaptation's Lyapunov equation ("moreno"), > 0.
        dead_zone: μ: adaptation frozen while ``|σ| < μ`` [σ's unit], ≥ 0.
        shtessel_gamma: γ of the "shtessel" law, > 0.
        shtessel_eps: ε of the "shtessel" law (``β̂ = 2 ε α̂``), > 0.
    """

    a1: Gain = gain_field(40.0)
    a2: Gain = gain_field(15.0)
    k1: Gain = gain_field(0.5, high=1.0)
    variant: str = "ism"
    lam: Gain = gain_field(5.0)
    sigma_nominal: bool = False
    adapt: str = "shtessel"
    lipschitz: Gain = gain_field(1.0)
    alpha0: Gain | None = gain_field(None, optional=True)
    beta0: Gain | None = gain_field(None, optional=True)
    alpha_bounds: tuple[Any, float] = (0.1, 10.0)
    beta_bounds: tuple[Any, float] = (0.1, 20.0)
    gamma_alpha: Gain = gain_field(10.0, low_inclusive=True)
    gamma_beta: Gain = gain_field(1.0, low_inclusive=True)
    lyapunov_q: float = scalar_field(1.0)
    dead_zone: Gain = gain_field(1e-5, low_inclusive=True)
    shtessel_gamma: Gain = gain_field(1.0)
    shtessel_eps: Gain = gain_field(0.5)

    def _validate(self) -> None:
        check_choice("variant", self.variant, VARIANTS)
        check_choice("adapt", self.adapt, ADAPTATION_LAWS, "adaptation law")
        if not isinstance(self.sigma_nominal, (bool, np.bool_)):
            raise InvalidParameterError(
                f"sigma_nominal must be true or false, got {self.sigma_nominal!r}."
            )
        object.__setattr__(self, "sigma_nominal", bool(self.sigma_nominal))
        for what in ("alpha_bounds", "beta_bounds"):
            object.__setattr__(self, what, _bounds_pair(getattr(self, what), what))

    def check(self, n: int) -> None:
        super().check(n)
        for what in ("alpha_bounds", "beta_bounds"):
            low = np.asarray(getattr(self, what)[0])
            if low.ndim and low.shape != (n,):
                raise ShapeError(
                    f"{what}: the lower bound has {low.size} values for {n} joints; give one "
                    "number or one per joint."
                )


# ---------------------------------------------------------------- controller
class HOSMC(Controller):
    """High-order sliding-mode control of every joint as a perturbed double integrator.

    With ``S = q − q_d`` the controller commands ``τ = M̂(q) (u − f̂ + q̈_d) (+ Ĉ q̇ + Ĝ)`` with
    ``u = u_nom + u_vst``:

    - ``u_nom = −a1 sig(S)^k1 − a2 sig(Ṡ)^k2``, ``k2 = 2 k1 / (1 + k1)``: the homogeneous
      finite-time law of the nominal double integrator;
    - ``u_vst = −α̂ sig(σ)^½ + u_ast``, ``u̇_ast = −β̂ sign(σ)``: super-twisting on a sliding variable
      σ of relative degree one, which rejects the lumped uncertainty.

    ``variant`` chooses σ (:data:`VARIANTS`): ``"ism"`` (default) the integral sliding variable
    ``σ = Ṡ − Ṡ(0) − ∫ u_nom dt``; ``"sigma"`` ``σ = Ṡ + λ S`` with ``u = −λ Ṡ + u_vst``
    (plus ``u_nom`` if ``sigma_nominal``); ``"literal"`` σ = S as printed in the paper (relative
    degree two: practical convergence only).

    ``adapt`` chooses the gain adaptation (:data:`ADAPTATION_LAWS`): ``"shtessel"`` (default),
    ``"moreno"`` (the paper's Lyapunov proof; in practice it drives β̂ to its lower bound and α̂ to
    its upper bound, see docs/paper-mapping.md) or ``"none"``. Both adaptive laws are projected
    onto ``[α_min, α_max] × [β_min, β_max]``.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        params: :class:`HOSMCParams`; keyword arguments override its fields.
        uncertainty: Uncertainty mode.
    """

    name = "hosmc"
    Params = HOSMCParams

    def __init__(self, model, params=None, *, uncertainty=None, **overrides) -> None:
        super().__init__(model, params, uncertainty=uncertainty, **overrides)
        p, n = self.params, self.n
        self.k2 = 2.0 * p.k1 / (1.0 + p.k1)
        L = p.lipschitz
        self.alpha0 = gain(1.5 * np.sqrt(L) if p.alpha0 is None else p.alpha0, "alpha0", n)
        self.beta0 = gain(1.1 * L if p.beta0 is None else p.beta0, "beta0", n)
        self.surface = VARIANTS[p.variant](p)
        self.adaptation = ADAPTATION_LAWS[p.adapt](p)
        self._signals: dict[str, np.ndarray] = {}

    # -------------------------------------------------------------- states
    def _reset(self, t, q, dq, ref):
        shape = self._state_shape()
        self.surface.reset(shape, dq - ref.dq)
        self._u_ast = np.zeros(shape)
        self._alpha = np.broadcast_to(self.alpha0, shape).copy()
        self._beta = np.broadcast_to(self.beta0, shape).copy()
        self._signals = {}
        self._reset_compensation(t, q, dq, ref)

    def _reset_compensation(self, t, q, dq, ref) -> None:
        """Subclass hook (model-error compensation)."""

    def _compensation(self, e: np.ndarray, de: np.ndarray) -> np.ndarray | float:
        """Estimate f̂ of the unknown part of the acceleration (none in plain HOSMC)."""
        return 0.0

    def _update_compensation(self, e: np.ndarray, de: np.ndarray, dt: float) -> None:
        """Subclass hook: advance the compensator by dt."""

    # -------------------------------------------------------------- control law
    def compute(self, t, q, dq, ref):
        p = self.params
        e = q - ref.q
        de = dq - ref.dq
        u_nom = -p.a1 * sig(e, p.k1) - p.a2 * sig(de, self.k2)
        sigma = self.surface.sigma(e, de)
        abs_sigma = np.abs(sigma)
        sign_sigma = np.sign(sigma)
        root = np.sqrt(abs_sigma)
        alpha, beta, u_ast = self._alpha, self._beta, self._u_ast
        u_vst = u_ast - alpha * sign_sigma * root
        u = self.surface.command(u_nom, u_vst, de)
        self._sigma = sigma
        fhat = self._compensation(e, de)
        # the joints are to move by q̈_d + the nominal law; u_vst and f̂ reject the unknown
        motion = ref.ddq + (u - u_vst)
        tau = self.knowledge.torque(q, dq, ref.ddq + u - fhat, self.dt or 0.0, motion)
        # the states are replaced, not updated in place: the signals below stay valid
        self._signals = {
            "sigma": sigma,
            "alpha": alpha,
            "beta": beta,
            "u_ast": u_ast,
            "u_nom": u_nom,
        }
        if type(fhat) is np.ndarray:
            self._signals["fhat"] = fhat

        dt = self.dt
        self.surface.advance(u_nom, dt)
        self._u_ast = u_ast - (dt * beta) * sign_sigma
        self._alpha, self._beta = self.adaptation.update(
            alpha, beta, abs_sigma, sign_sigma, root, u_ast, dt
        )
        self._update_compensation(e, de, dt)
        return tau

    def signals(self):
        return self._signals

    # -------------------------------------------------------------- compiled form
    def kernel(self, steps, record):
        from hoctl.controllers.hosmc_kernel import hosmc_kernel

        return hosmc_kernel(self, steps, record)

    def kernel_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The states the compiled law starts from (after :meth:`reset`): ``u_ast``, α̂, β̂."""
        return self._u_ast, self._alpha, self._beta

    def _network_kernel(self, steps, record):
        """The network's part of the compiled law
        (:class:`~hoctl.controllers.hosmc_kernel.NetworkKernel`; none in plain HOSMC)."""
        return None
