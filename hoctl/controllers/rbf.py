"""The RBF network that estimates the unknown acceleration f (paper §4; docs/controllers.md)."""

from __future__ import annotations

import numpy as np

from hoctl.controllers.params import _as_float_array, gain
from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["DEFAULT_CENTERS", "LIU_CENTERS", "RBFNetwork"]

#: Default centres (7, 2): ``0.1·[−1.5, −1, −0.5, 0, 0.5, 1, 1.5]`` on both inputs (e, ė).
DEFAULT_CENTERS = np.repeat(
    0.1 * np.array([-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5])[:, None], 2, axis=1
)
#: The "liu" preset (centres ±1.5, width 10): h ≈ 1, the network acts as an adaptive bias.
LIU_CENTERS = DEFAULT_CENTERS * 10.0


class RBFNetwork:
    """One 2-m-1 Gaussian network per joint: input ``x_i = [e_i, ė_i]``, output
    ``f̂_i = Ŵ_iᵀ h(x_i)``, ``h_j = exp(−‖x − c_j‖² / b_j²)`` (or ``/(2 b_j²)``).

    The weights follow ``Ŵ' = γ (Eᵀ P B) h − γ κ ‖E‖ Ŵ`` with ``E = [e, ė]``, ``B = [0, 1]ᵀ`` and P
    solving ``ΛᵀP + PΛ = −Q`` for ``Λ = [[0, 1], [−kp, −kd]]``. The sign is ``+γ`` for the error
    convention ``e = q − q_d`` and the torque ``τ = M(u − f̂ + q̈_d)``: if the true f exceeds f̂, the
    error is pushed positive, ``EᵀPB > 0``, and f̂ grows (the paper's ``−γ`` belongs to
    ``e = q_d − q``). The σ-modification κ keeps the weights bounded; ``weight_bound`` adds a norm
    projection per joint.

    Args:
        n: Number of joints.
        centers: ``(m, 2)`` centres in the (e, ė) plane [rad, rad/s]; or ``"default"``/``"liu"``.
        width: Base width b [same unit as the inputs]: a number, ``(m,)`` per centre or
            ``(B, m)`` per batch element (e.g. one per tuning particle), > 0.
        width_factor: ``"b2"`` for ``‖x − c‖²/b²`` or ``"2b2"`` for ``‖x − c‖²/(2b²)``.
        gamma: Learning rate γ, > 0 (number, ``(n,)`` or ``(B, n)``).
        leakage: σ-modification κ, ≥ 0.
        kp, kd: The error dynamics Λ of the Lyapunov equation.
        lyapunov_q: Q = q I, > 0.
        weight_bound: Optional bound on ``‖Ŵ_i‖`` (projection), > 0.
        input_scale: Optional ``(2,)`` or ``(n, 2)`` scales ``(s_e, s_ė)`` [rad, rad/s per unit]:
            joint i's features are computed at ``(e_i / s_e,i, ė_i / s_ė,i)``, so one set of
            centres serves joints whose errors differ in size (the design sets them); ``None``
            (default): the centres are in rad and rad/s.
    """

    def __init__(
        self,
        n: int,
        *,
        centers="default",
        width=0.2,
        width_factor: str = "b2",
        gamma=50.0,
        leakage=1e-3,
        kp=30.0,
        kd=50.0,
        lyapunov_q=500.0,
        weight_bound=None,
        input_scale=None,
    ) -> None:
        from scipy.linalg import solve_continuous_lyapunov

        self.n = int(n)
        if isinstance(centers, str):
            if centers == "default":
                centers = DEFAULT_CENTERS
            elif centers == "liu":
                centers = LIU_CENTERS
                width = 10.0 if np.ndim(width) == 0 and width == 0.2 else width
            else:
                raise InvalidParameterError(
                    f"unknown centres preset {centers!r}; use 'default' or 'liu'."
                )
        c = _as_float_array(centers, "centers")
        if c.ndim != 2 or c.shape[1] != 2 or c.shape[0] < 1 or not np.all(np.isfinite(c)):
            raise ShapeError(f"centers must be a finite (m, 2) array, got shape {c.shape}.")
        self.centers = c
        self.m = c.shape[0]
        try:
            w = np.asarray(width, dtype=float)
            shape = (w.shape[0], self.m) if w.ndim == 2 else (self.m,)
            b = np.broadcast_to(w, shape).copy()
        except (ValueError, TypeError, IndexError):
            raise InvalidParameterError(
                f"width must be a number, one value per centre ({self.m}) or (B, {self.m}) per "
                f"batch element, got {width!r}."
            ) from None
        if not np.all(np.isfinite(b) & (b > 0)):
            raise InvalidParameterError(f"width must be > 0, got {np.asarray(width).tolist()}.")
        if width_factor not in ("b2", "2b2"):
            raise InvalidParameterError(
                f"width_factor must be 'b2' or '2b2', got {width_factor!r}."
            )
        self.width, self.width_factor = b, width_factor
        inv_denom = 1.0 / (b**2 * (2.0 if width_factor == "2b2" else 1.0))
        # (m,) broadcasts against (..., n, m) features; (B, m) needs the joint axis
        self._inv_denom = inv_denom if b.ndim == 1 else inv_denom[:, None, :]
        self.gamma = gain(gamma, "gamma", self.n)
        self.leakage = gain(leakage, "leakage", self.n, low_inclusive=True)
        self._leaky = bool(np.any(self.leakage > 0))
        if weight_bound is not None:
            weight_bound = float(gain(weight_bound, "weight_bound", 1))
        self.weight_bound = weight_bound
        kp_, kd_ = float(gain(kp, "kp", 1)), float(gain(kd, "kd", 1))
        lam = np.array([[0.0, 1.0], [-kp_, -kd_]])
        P = solve_continuous_lyapunov(lam.T, -float(gain(lyapunov_q, "lyapunov_q", 1)) * np.eye(2))
        self.P = 0.5 * (P + P.T)
        self._pb = self.P[:, 1]  # P B
        self.input_scale = None
        if input_scale is not None:
            sc = np.asarray(input_scale, dtype=float)
            if sc.shape not in ((2,), (self.n, 2)) or not np.all(np.isfinite(sc) & (sc > 0)):
                raise InvalidParameterError(
                    f"input_scale must be (2,) or ({self.n}, 2) values > 0, got {sc.tolist()}."
                )
            self.input_scale = np.broadcast_to(sc, (self.n, 2)).copy()
            self._inv_scale = 1.0 / self.input_scale

    def features(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        """Gaussian features ``(..., n, m)`` of the inputs ``e``, ``ė`` ``(..., n)``."""
        c0, c1 = self.centers[:, 0], self.centers[:, 1]
        if self.input_scale is not None:
            e, de = e * self._inv_scale[:, 0], de * self._inv_scale[:, 1]
        d2 = (e[..., None] - c0) ** 2 + (de[..., None] - c1) ** 2
        return np.exp(-d2 * self._inv_denom)

    @staticmethod
    def output(W: np.ndarray, h: np.ndarray) -> np.ndarray:
        """Network output ``f̂ = Σ_j W_j h_j`` ``(..., n)`` (NumPy's ``sum``, whose order the
        compiled kernel follows)."""
        return (W * h).sum(axis=-1)

    def error_signal(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        """The paper's learning signal ``Eᵀ P B`` ``(..., n)`` for ``E = [e, ė]``."""
        return e * self._pb[0] + de * self._pb[1]

    def weight_rate(
        self, W: np.ndarray, h: np.ndarray, signal: np.ndarray, magnitude: np.ndarray
    ) -> np.ndarray:
        """``Ŵ' = γ · signal · h − γ κ · magnitude · Ŵ`` ``(..., n, m)``.

        Args:
            W: Current weights ``(..., n, m)``.
            h: Features ``(..., n, m)``.
            signal: Learning signal ``(..., n)`` (``Eᵀ P B``, or a sliding variable).
            magnitude: Size of the tracking error ``(..., n)`` scaling the leakage (``‖E‖``).
        """
        g = self.gamma
        rate = (g * signal)[..., None] * h
        if self._leaky:
            rate -= (g * self.leakage * magnitude)[..., None] * W
        return rate

    def project(self, W: np.ndarray) -> np.ndarray:
        """Scale each joint's weights back onto ``‖Ŵ_i‖ ≤ weight_bound`` (in place)."""
        if self.weight_bound is not None:
            norm = np.linalg.norm(W, axis=-1, keepdims=True)
            W *= np.minimum(1.0, self.weight_bound / np.maximum(norm, 1e-300))
        return W
