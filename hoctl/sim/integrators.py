"""Fixed-step plant integrators: one step of ``q̈ = ABA(q, q̇, τ − τ_d)`` with τ held.

Each integrator is a small object built for a step ``h`` [s]; calling it advances ``(q, q̇)`` by
one step, given the forward-dynamics function and the disturbance at the start, the middle and
the end of the step. States are ``(n,)`` or ``(B, n)``; the disturbance is ``(n,)`` (shared by a
batch).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import ClassVar

import numpy as np

__all__ = ["INTEGRATORS", "RK4", "Integrator", "SemiImplicitEuler", "make_integrator"]

#: Forward dynamics ``aba(q, dq, tau) -> ddq`` on validated arrays.
Dynamics = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


class Integrator(ABC):
    """One fixed step of the plant.

    Args:
        h: The step [s], > 0.
    """

    #: Name used by ``simulate(integrator=...)``.
    name: ClassVar[str]

    def __init__(self, h: float) -> None:
        self.h = h

    @abstractmethod
    def __call__(
        self,
        aba: Dynamics,
        q: np.ndarray,
        dq: np.ndarray,
        tau: np.ndarray,
        td0: np.ndarray,
        td_mid: np.ndarray,
        td1: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(q, q̇)`` after one step from ``(q, q̇)`` under torque ``tau`` [N·m] and the
        disturbance ``td0``, ``td_mid``, ``td1`` at the start, middle and end of the step."""


class RK4(Integrator):
    """The classic fourth-order Runge–Kutta step on ``x = (q, q̇)`` (four ABA calls per step)."""

    name = "rk4"

    def __init__(self, h: float) -> None:
        super().__init__(h)
        self.hh, self.h6 = 0.5 * h, h / 6.0

    def __call__(self, aba, q, dq, tau, td0, td_mid, td1):
        h, hh, h6 = self.h, self.hh, self.h6
        a1 = aba(q, dq, tau - td0)
        v2 = dq + hh * a1
        tm = tau - td_mid
        a2 = aba(q + hh * dq, v2, tm)
        v3 = dq + hh * a2
        a3 = aba(q + hh * v2, v3, tm)
        v4 = dq + h * a3
        a4 = aba(q + h * v3, v4, tau - td1)
        return q + h6 * (dq + 2.0 * (v2 + v3) + v4), dq + h6 * (a1 + 2.0 * (a2 + a3) + a4)


class SemiImplicitEuler(Integrator):
    """``q̇ ← q̇ + h q̈(q, q̇)``, then ``q ← q + h q̇`` (one ABA call per step, symplectic)."""

    name = "euler"

    def __call__(self, aba, q, dq, tau, td0, td_mid, td1):
        dq = dq + self.h * aba(q, dq, tau - td0)
        return q + self.h * dq, dq


#: Integrator classes by name.
INTEGRATORS: dict[str, type[Integrator]] = {cls.name: cls for cls in (RK4, SemiImplicitEuler)}


def make_integrator(name: str, h: float) -> Integrator:
    """The integrator ``name`` for step ``h`` [s] (names: :data:`INTEGRATORS`)."""
    return INTEGRATORS[name](h)
