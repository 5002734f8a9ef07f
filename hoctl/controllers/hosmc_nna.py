"""HOSMC with RBF-network compensation of the model error (HOSMC-NNA, paper §4)."""

from __future__ import annotations

import numpy as np

from hoctl.controllers.hosmc import HOSMC
from hoctl.controllers.rbf import RBFNetwork
from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["HOSMCNNA", "NN_SIGNALS"]

#: Learning signals of the weight law: the paper's ``Eᵀ P B`` (``"E"``), the controller's sliding
#: variable σ (``"sigma"``), or ``"auto"``: σ for the integral-sliding variant, E otherwise.
NN_SIGNALS = ("auto", "E", "sigma")


class HOSMCNNA(HOSMC):
    """:class:`~hoctl.controllers.HOSMC` whose command subtracts an RBF estimate f̂ of the unknown
    acceleration, learned online by the network's adaptive law.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        W0: Initial weights Ŵ(0): ``(n, m)`` or ``(B, n, m)`` per batch element; default zeros.
            The PSO/IPSO tuning sets them.
        centers, width, width_factor, gamma, leakage, nn_kp, nn_kd, nn_q, weight_bound: the
            :class:`~hoctl.controllers.RBFNetwork` (``nn_kp``, ``nn_kd``, ``nn_q`` are its ``kp``,
            ``kd``, ``lyapunov_q``).
        nn_signal: Learning signal of the weight law: ``"E"`` (the paper's ``Eᵀ P B``),
            ``"sigma"`` (the sliding variable σ) or ``"auto"`` (default: σ for ``variant="ism"``,
            E otherwise). With the integral sliding variable the paper's E-driven law has a
            continuum of equilibria where the network cancels the super-twisting term instead of
            learning f (see docs/paper-mapping.md), hence σ there.
        **hosmc: Every :class:`~hoctl.controllers.HOSMC` parameter.
    """

    name = "hosmc-nna"

    def __init__(
        self,
        model,
        *,
        W0=None,
        centers="default",
        width=0.2,
        width_factor="b2",
        gamma=50.0,
        leakage=1e-3,
        nn_kp=30.0,
        nn_kd=50.0,
        nn_q=500.0,
        weight_bound=None,
        nn_signal: str = "auto",
        **hosmc,
    ) -> None:
        super().__init__(model, **hosmc)
        if nn_signal not in NN_SIGNALS:
            raise InvalidParameterError(
                f"unknown nn_signal {nn_signal!r}; choose one of {list(NN_SIGNALS)}."
            )
        if nn_signal == "auto":
            nn_signal = "sigma" if self.variant == "ism" else "E"
        self.nn_signal = nn_signal
        self.network = RBFNetwork(
            self.n,
            centers=centers,
            width=width,
            width_factor=width_factor,
            gamma=gamma,
            leakage=leakage,
            kp=nn_kp,
            kd=nn_kd,
            lyapunov_q=nn_q,
            weight_bound=weight_bound,
        )
        self.W0 = None if W0 is None else self._check_weights(W0)
        self.W: np.ndarray | None = None

    def _check_weights(self, W0) -> np.ndarray:
        W = np.asarray(W0, dtype=float)
        m = self.network.m
        if W.shape[-2:] != (self.n, m) or W.ndim > 3:
            raise ShapeError(
                f"W0 must have shape ({self.n}, {m}) or (B, {self.n}, {m}), got {W.shape}."
            )
        if not np.all(np.isfinite(W)):
            raise ShapeError("W0 must be finite.")
        return W

    def set_initial_weights(self, W0) -> None:
        """Set Ŵ(0) (used from the next :meth:`reset`): ``(n, m)`` or ``(B, n, m)``."""
        self.W0 = self._check_weights(W0)

    def _reset_compensation(self, t, q, dq, ref):
        shape = (*self._state_shape(), self.network.m)
        if self.W0 is None:
            self.W = np.zeros(shape)
        else:
            if self.W0.ndim == 3 and self.batch is not None and self.W0.shape[0] != self.batch:
                raise ShapeError(
                    f"W0 has {self.W0.shape[0]} batch rows but the run has a batch of {self.batch}."
                )
            if self.W0.ndim == 3 and self.batch is None:
                raise ShapeError("W0 has a batch axis but the run is not batched.")
            self.W = np.broadcast_to(self.W0, shape).copy()
        self._h = None

    def _compensation(self, e, de):
        self._h = self.network.features(e, de)
        return self.network.output(self.W, self._h)

    def _update_compensation(self, e, de, dt):
        if self.nn_signal == "E":
            signal = self.network.error_signal(e, de)
            magnitude = np.hypot(e, de)
        else:
            signal = self._sigma
            magnitude = np.abs(self._sigma)
        W = self.W + dt * self.network.weight_rate(self.W, self._h, signal, magnitude)
        self.W = self.network.project(W)  # a new array: logged weights stay valid

    def signals(self):
        sig = dict(super().signals())
        W = self.W
        sig["W_norm"] = np.sqrt(np.einsum("...j,...j->...", W, W))
        if self.batch is None:
            sig["W"] = W
        return sig

    def params(self):
        p = super().params()
        p.update({f"nn_{k}": v for k, v in self.network.params().items()})
        p["W0"] = self.W0
        p["nn_signal"] = self.nn_signal
        return p
