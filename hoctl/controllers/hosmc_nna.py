"""HOSMC with RBF-network compensation of the model error (HOSMC-NNA, paper §4)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hoctl.controllers.hosmc import HOSMC, HOSMCParams
from hoctl.controllers.params import (
    Gain,
    _as_float_array,
    check_choice,
    gain_field,
    scalar_field,
)
from hoctl.controllers.rbf import RBFNetwork
from hoctl.errors import ShapeError

__all__ = ["HOSMCNNA", "NN_SIGNALS", "HOSMCNNAParams"]

#: Learning signals of the weight law: the paper's ``Eᵀ P B`` (``"E"``), the controller's sliding
#: variable σ (``"sigma"``), or ``"auto"``: σ for the integral-sliding variant, E otherwise.
NN_SIGNALS = ("auto", "E", "sigma")


@dataclass(frozen=True, eq=False)
class HOSMCNNAParams(HOSMCParams):
    """Parameters of :class:`HOSMCNNA`: every :class:`~hoctl.controllers.HOSMCParams` field and
    the network's.

    Attributes:
        W0: Initial weights Ŵ(0): ``(n, m)`` or ``(B, n, m)`` per batch element; ``None``: zeros.
            The PSO/IPSO tuning sets them.
        centers: ``(m, 2)`` centres in the (e, ė) plane [rad, rad/s], or ``"default"``/``"liu"``.
        width: Base width b: a number, ``(m,)`` per centre or ``(B, m)`` per batch element, > 0.
        width_factor: ``"b2"`` (``‖x − c‖²/b²``) or ``"2b2"`` (``‖x − c‖²/(2b²)``).
        gamma: Learning rate γ, > 0 (number, ``(n,)`` or ``(B, n)``).
        leakage: σ-modification κ, ≥ 0.
        nn_kp, nn_kd: The error dynamics ``Λ = [[0, 1], [−kp, −kd]]`` of the weight law's
            Lyapunov equation, > 0.
        nn_q: ``Q = q I`` of that equation, > 0.
        weight_bound: Optional bound on ``‖Ŵ_i‖`` (projection), > 0.
        input_scale: Optional ``(2,)`` or ``(n, 2)`` scales of the network's inputs ``(e, ė)``
            per joint (see :class:`~hoctl.controllers.RBFNetwork`); ``None``: rad and rad/s.
        nn_signal: Learning signal of the weight law: ``"E"`` (the paper's ``Eᵀ P B``),
            ``"sigma"`` (the sliding variable σ) or ``"auto"`` (default: σ for ``variant="ism"``,
            E otherwise). With the integral sliding variable the paper's E-driven law has a
            continuum of equilibria where the network cancels the super-twisting term instead of
            learning f (see docs/paper-mapping.md), hence σ there.
    """

    W0: Any = None
    centers: Any = "default"
    width: Any = 0.2
    width_factor: str = "b2"
    gamma: Gain = gain_field(50.0)
    leakage: Gain = gain_field(1e-3, low_inclusive=True)
    nn_kp: float = scalar_field(30.0)
    nn_kd: float = scalar_field(50.0)
    nn_q: float = scalar_field(500.0)
    weight_bound: float | None = scalar_field(None, optional=True)
    nn_signal: str = "auto"
    input_scale: Any = None

    def _validate(self) -> None:
        super()._validate()
        check_choice("nn_signal", self.nn_signal, NN_SIGNALS)
        if self.W0 is not None:
            W = np.array(_as_float_array(self.W0, "W0"), dtype=float)
            if not np.all(np.isfinite(W)):
                raise ShapeError("W0 must be finite.")
            W.flags.writeable = False
            object.__setattr__(self, "W0", W)


class HOSMCNNA(HOSMC):
    """:class:`~hoctl.controllers.HOSMC` whose command subtracts an RBF estimate f̂ of the unknown
    acceleration, learned online by the network's adaptive law.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        params: :class:`HOSMCNNAParams`; keyword arguments override its fields.
        uncertainty: Uncertainty mode.

    Attributes:
        network: The :class:`~hoctl.controllers.RBFNetwork`.
        W: Current weights ``(n, m)`` or ``(B, n, m)`` (after :meth:`reset`).
    """

    name = "hosmc-nna"
    Params = HOSMCNNAParams

    def __init__(self, model, params=None, *, uncertainty=None, **overrides) -> None:
        super().__init__(model, params, uncertainty=uncertainty, **overrides)
        p = self.params
        self.nn_signal = p.nn_signal
        if self.nn_signal == "auto":
            self.nn_signal = "sigma" if p.variant == "ism" else "E"
        self._learning_signal = self._signal_E if self.nn_signal == "E" else self._signal_sigma
        self.network = RBFNetwork(
            self.n,
            centers=p.centers,
            width=p.width,
            width_factor=p.width_factor,
            gamma=p.gamma,
            leakage=p.leakage,
            kp=p.nn_kp,
            kd=p.nn_kd,
            lyapunov_q=p.nn_q,
            weight_bound=p.weight_bound,
            input_scale=p.input_scale,
        )
        if p.W0 is not None:
            self._check_weights(p.W0)
        self.W: np.ndarray | None = None

    @property
    def W0(self) -> np.ndarray | None:
        """The initial weights Ŵ(0) (``None``: zeros)."""
        return self.params.W0

    def _check_weights(self, W: np.ndarray) -> None:
        m = self.network.m
        if W.shape[-2:] != (self.n, m) or W.ndim > 3:
            raise ShapeError(
                f"W0 must have shape ({self.n}, {m}) or (B, {self.n}, {m}), got {W.shape}."
            )

    def _reset_compensation(self, t, q, dq, ref):
        shape = (*self._state_shape(), self.network.m)
        W0 = self.params.W0
        if W0 is None:
            self.W = np.zeros(shape)
        else:
            if W0.ndim == 3 and self.batch is not None and W0.shape[0] != self.batch:
                raise ShapeError(
                    f"W0 has {W0.shape[0]} batch rows but the run has a batch of {self.batch}."
                )
            if W0.ndim == 3 and self.batch is None:
                raise ShapeError("W0 has a batch axis but the run is not batched.")
            self.W = np.broadcast_to(W0, shape).copy()
        self._h = None

    def _compensation(self, e, de):
        self._h = self.network.features(e, de)
        return self.network.output(self.W, self._h)

    def _signal_E(self, e, de):
        """The paper's learning signal ``Eᵀ P B`` and its leakage scale ``‖E‖``."""
        return self.network.error_signal(e, de), np.hypot(e, de)

    def _signal_sigma(self, e, de):
        """The sliding variable σ as the learning signal, ``|σ|`` as the leakage scale."""
        return self._sigma, np.abs(self._sigma)

    def _update_compensation(self, e, de, dt):
        signal, magnitude = self._learning_signal(e, de)
        W = self.W + dt * self.network.weight_rate(self.W, self._h, signal, magnitude)
        self.W = self.network.project(W)  # a new array: logged weights stay valid

    def _network_kernel(self, steps, record):
        from hoctl.controllers.hosmc_kernel import NetworkKernel

        net, n = self.network, self.n
        B = 1 if self.batch is None else self.batch
        m = net.m
        scaled = net.input_scale is not None
        return NetworkKernel(
            gamma=net.gamma,
            leakage=net.leakage,
            scale=net._inv_scale if scaled else np.ones((n, 2)),
            scaled=scaled,
            W=self.W.reshape(B, n, m),
            centers=net.centers,
            inv_denom=np.broadcast_to(np.asarray(net._inv_denom).reshape(-1, m), (B, m)),
            leaky=bool(net._leaky),
            pb=np.asarray(net._pb, dtype=float),
            weight_bound=-1.0 if net.weight_bound is None else float(net.weight_bound),
            learn_sigma=self.nn_signal != "E",
        )

    def signals(self):
        sig = dict(super().signals())
        W = self.W
        sig["W_norm"] = np.sqrt((W * W).sum(axis=-1))
        if self.batch is None:
            sig["W"] = W
        return sig
