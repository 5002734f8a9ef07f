"""High-order sliding-mode control: homogeneous finite-time term + adaptive super-twisting
(paper §4, spec §2)."""

from __future__ import annotations

import numpy as np

from hoctl.controllers.base import Controller, gain, sig
from hoctl.errors import InvalidParameterError

__all__ = ["ADAPTATION_LAWS", "HOSMC", "VARIANTS", "super_twisting_lyapunov"]

#: Sliding-variable constructions (spec §2).
VARIANTS = ("ism", "sigma", "literal")
#: Gain adaptation laws of the super-twisting term.
ADAPTATION_LAWS = ("moreno", "shtessel", "none")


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


class HOSMC(Controller):
    """High-order sliding-mode control of every joint as a perturbed double integrator.

    With ``S = q − q_d`` the controller commands ``τ = M̂(q) (u − f̂ + q̈_d) (+ Ĉ q̇ + Ĝ)`` with
    ``u = u_nom + u_vst``:

    - ``u_nom = −a1 sig(S)^k1 − a2 sig(Ṡ)^k2``, ``k2 = 2 k1 / (1 + k1)``: the homogeneous
      finite-time law of the nominal double integrator;
    - ``u_vst = −α̂ sig(σ)^½ + u_ast``, ``u̇_ast = −β̂ sign(σ)``: super-twisting on a sliding variable
      σ of relative degree one, which rejects the lumped uncertainty.

    ``variant`` chooses σ (spec §2): ``"ism"`` (default) the integral sliding variable
    ``σ = Ṡ − Ṡ(0) − ∫ u_nom dt``; ``"sigma"`` ``σ = Ṡ + λ S`` with ``u = −λ Ṡ + u_vst``
    (plus ``u_nom`` if ``sigma_nominal``); ``"literal"`` σ = S as printed in the paper (relative
    degree two: practical convergence only).

    ``adapt`` chooses the gain adaptation: ``"shtessel"`` (default; Shtessel–Taleb–Plestan 2012:
    ``α̂' = ω √(γ/2) sign(|σ| − μ)``, ``β̂ = 2 ε α̂``: the gains grow off the sliding set and shrink
    on it, which keeps the residual chattering low); ``"moreno"`` (from the paper's Lyapunov proof,
    typo fixed): ``α̂' = γα (a|σ|^½ + c sign(σ) u_ast)``, ``β̂' = 2 γβ (c|σ|^½ + b sign(σ) u_ast)``
    with ``[[a, c], [c, b]]`` solving the super-twisting Lyapunov equation at the gain upper bounds
    (in practice it drives β̂ to its lower bound and α̂ to its upper bound, see
    docs/paper-mapping.md); ``"none"`` (fixed gains). Both adaptive laws are frozen inside the
    dead zone ``|σ| < μ`` and
    projected onto ``[α_min, α_max] × [β_min, β_max]``.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        a1: Homogeneous position gain [rad^(1−k1)/s²], > 0 (default 40: from the paper's initial
            error it converges as fast as the SMC baseline's surface c = 10).
        a2: Homogeneous velocity gain, > 0 (default 15).
        k1: Homogeneity exponent, in (0, 1).
        variant: ``"ism"``, ``"sigma"`` or ``"literal"``.
        lam: Slope λ of the ``"sigma"`` variant [1/s], > 0.
        sigma_nominal: Add ``u_nom`` in the ``"sigma"`` variant.
        adapt: ``"shtessel"`` (default), ``"moreno"`` or ``"none"``.
        lipschitz: Bound L of the derivative of the lumped uncertainty [rad/s³]; sets the
            initial gains ``α̂(0) = 1.5 √L``, ``β̂(0) = 1.1 L`` (Levant) unless given.
        alpha0: Initial α̂ (default ``1.5 √L``).
        beta0: Initial β̂ (default ``1.1 L``).
        alpha_bounds: ``(α_min, α_max)`` projection bounds.
        beta_bounds: ``(β_min, β_max)`` projection bounds.
        gamma_alpha: Adaptation rate ω ("shtessel", default 10: the gains can grow by
            ≈ 7 per second off the sliding set) or γα ("moreno"), ≥ 0.
        gamma_beta: Adaptation rate γβ ("moreno"), ≥ 0.
        lyapunov_q: Scale of Q = q I in the adaptation's Lyapunov equation, > 0.
        dead_zone: μ: adaptation frozen while ``|σ| < μ`` [σ's unit], ≥ 0.
        shtessel_gamma: γ of the "shtessel" law.
        shtessel_eps: ε of the "shtessel" law (``β̂ = 2 ε α̂``).
        uncertainty: Uncertainty mode.
    """

    name = "hosmc"

    def __init__(
        self,
        model,
        *,
        a1=40.0,
        a2=15.0,
        k1=0.5,
        variant: str = "ism",
        lam=5.0,
        sigma_nominal: bool = False,
        adapt: str = "shtessel",
        lipschitz=1.0,
        alpha0=None,
        beta0=None,
        alpha_bounds=(0.1, 10.0),
        beta_bounds=(0.1, 20.0),
        gamma_alpha=10.0,
        gamma_beta=1.0,
        lyapunov_q=1.0,
        dead_zone=1e-5,
        shtessel_gamma=1.0,
        shtessel_eps=0.5,
        uncertainty=None,
    ) -> None:
        super().__init__(model, uncertainty=uncertainty)
        n = self.n
        if variant not in VARIANTS:
            raise InvalidParameterError(
                f"unknown variant {variant!r}; choose one of {list(VARIANTS)}."
            )
        if adapt not in ADAPTATION_LAWS:
            raise InvalidParameterError(
                f"unknown adaptation law {adapt!r}; choose one of {list(ADAPTATION_LAWS)}."
            )
        if not isinstance(sigma_nominal, (bool, np.bool_)):
            raise InvalidParameterError(
                f"sigma_nominal must be true or false, got {sigma_nominal!r}."
            )
        self.variant, self.adapt, self.sigma_nominal = variant, adapt, bool(sigma_nominal)
        self.a1 = gain(a1, "a1", n)
        self.a2 = gain(a2, "a2", n)
        self.k1 = gain(k1, "k1", n, low=0.0, high=1.0)
        self.k2 = 2.0 * self.k1 / (1.0 + self.k1)
        self.lam = gain(lam, "lam", n)
        L = gain(lipschitz, "lipschitz", n)
        self.alpha0 = gain(1.5 * np.sqrt(L) if alpha0 is None else alpha0, "alpha0", n)
        self.beta0 = gain(1.1 * L if beta0 is None else beta0, "beta0", n)
        for what, bounds in (("alpha_bounds", alpha_bounds), ("beta_bounds", beta_bounds)):
            if np.shape(bounds) != (2,):
                raise InvalidParameterError(f"{what} must be a pair (low, high), got {bounds!r}.")
        (amin, amax), (bmin, bmax) = (
            tuple(float(v) for v in alpha_bounds),
            tuple(float(v) for v in beta_bounds),
        )
        for lo, hi, what in ((amin, amax, "alpha_bounds"), (bmin, bmax, "beta_bounds")):
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
                raise InvalidParameterError(
                    f"{what} must be (low, high) with 0 < low < high, got {(lo, hi)}."
                )
        self.alpha_bounds = (float(amin), float(amax))
        self.beta_bounds = (float(bmin), float(bmax))
        self.gamma_alpha = gain(gamma_alpha, "gamma_alpha", n, low_inclusive=True)
        self.gamma_beta = gain(gamma_beta, "gamma_beta", n, low_inclusive=True)
        self.dead_zone = gain(dead_zone, "dead_zone", n, low_inclusive=True)
        self.shtessel_gamma = gain(shtessel_gamma, "shtessel_gamma", n)
        self.shtessel_eps = gain(shtessel_eps, "shtessel_eps", n)
        self.lyapunov_P = super_twisting_lyapunov(
            amax, bmax, float(gain(lyapunov_q, "lyapunov_q", 1))
        )
        self._signals: dict[str, np.ndarray] = {}

    # -------------------------------------------------------------- states
    def _reset(self, t, q, dq, ref):
        shape = self._state_shape()
        self._ds0 = np.broadcast_to(dq - ref.dq, shape).copy()
        self._z = np.zeros(shape)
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
        e = q - ref.q
        de = dq - ref.dq
        u_nom = -self.a1 * sig(e, self.k1) - self.a2 * sig(de, self.k2)
        if self.variant == "ism":
            sigma = de - self._ds0 - self._z
        elif self.variant == "sigma":
            sigma = de + self.lam * e
        else:
            sigma = e
        abs_sigma = np.abs(sigma)
        sign_sigma = np.sign(sigma)
        root = np.sqrt(abs_sigma)
        alpha, beta, u_ast = self._alpha, self._beta, self._u_ast
        u_vst = u_ast - alpha * sign_sigma * root
        if self.variant == "sigma":
            u = u_vst - self.lam * de + (u_nom if self.sigma_nominal else 0.0)
        else:
            u = u_nom + u_vst
        self._sigma = sigma
        fhat = self._compensation(e, de)
        tau = self.knowledge.torque(q, dq, ref.ddq + u - fhat)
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
        if self.variant == "ism":
            self._z = self._z + dt * u_nom
        self._u_ast = u_ast - (dt * beta) * sign_sigma
        self._adapt(abs_sigma, sign_sigma, root, u_ast, dt)
        self._update_compensation(e, de, dt)
        return tau

    def _adapt(self, abs_sigma, sign_sigma, root, u_ast, dt) -> None:
        if self.adapt == "none":
            return
        active = abs_sigma >= self.dead_zone
        amin, amax = self.alpha_bounds
        bmin, bmax = self.beta_bounds
        if self.adapt == "moreno":
            (pa, pc), (_, pb) = self.lyapunov_P
            s_u = sign_sigma * u_ast
            dalpha = self.gamma_alpha * (pa * root + pc * s_u)
            dbeta = 2.0 * self.gamma_beta * (pc * root + pb * s_u)
            alpha = self._alpha + dt * (dalpha * active)
            beta = self._beta + dt * (dbeta * active)
        else:  # shtessel: sign(|σ| − μ) = 2·active − 1
            rate = dt * self.gamma_alpha * np.sqrt(self.shtessel_gamma / 2.0)
            alpha = self._alpha + rate * (2.0 * active - 1.0)
            beta = (2.0 * self.shtessel_eps) * np.minimum(np.maximum(alpha, amin), amax)
        self._alpha = np.minimum(np.maximum(alpha, amin), amax)
        self._beta = np.minimum(np.maximum(beta, bmin), bmax)

    def signals(self):
        return self._signals

    def params(self):
        return {
            "a1": self.a1,
            "a2": self.a2,
            "k1": self.k1,
            "variant": self.variant,
            "adapt": self.adapt,
            "alpha0": self.alpha0,
            "beta0": self.beta0,
            "alpha_bounds": self.alpha_bounds,
            "beta_bounds": self.beta_bounds,
            "dead_zone": self.dead_zone,
        }
