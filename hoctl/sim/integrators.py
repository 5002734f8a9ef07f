"""Fixed-step plant integrators, all in one place: one step of the plant

    M(q) q̈ = τ − τ_d − (C(q, q̇) q̇ + G(q)) + τ_f(q̇)

with τ held over the step. Each integrator is named for the step it takes:

- ``"rk4"``: the classic fourth-order Runge–Kutta step on ``(q, q̇)`` (four ABA calls);
- ``"euler"``: semi-implicit (symplectic) Euler, ``q̇ ← q̇ + h q̈``, then ``q ← q + h q̇``;
- ``"imex-ars222"``: the IMEX Runge–Kutta step ARS(2,2,2) — rigid-body dynamics explicit, the
  joint friction τ_f implicit (L-stable), second order — RK4's counterpart under friction;
- ``"time-stepping"``: semi-implicit Euler with a backward-Euler friction step (exact sticking),
  first order — Euler's counterpart under friction.

Friction on light links is stiff (a wrist with ``b / I`` ≈ 10⁴ s⁻¹), beyond what an explicit 1 ms
step integrates, so an integrator says what it does with friction: ``handles_friction`` (it
integrates the friction itself), or ``with_friction`` (the name of the integrator that takes over
when the plant has friction; ``simulate`` and the result's ``meta["integrator"]`` then name that
one). An integrator with neither is refused on a plant with friction, with a message — never
silently replaced. :func:`register_integrator` adds one (see docs/simulator.md).

An integrator's :meth:`~Integrator.step` works on ``(n,)`` or ``(B, n)`` states through the
plant's :class:`Dynamics`: its rigid-body forward dynamics ``aba(q, v, τ)`` and, for the friction
integrators, its implicit friction solve.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar, Protocol

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = [
    "IMEXARS222",
    "INTEGRATORS",
    "RK4",
    "Dynamics",
    "Integrator",
    "SemiImplicitEuler",
    "TimeStepping",
    "make_integrator",
    "register_integrator",
    "resolve_integrator",
]


class Dynamics(Protocol):
    """What an integrator step calls on the plant (states ``(n,)`` or ``(B, n)``)."""

    def aba(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The rigid-body acceleration ``q̈`` under the torque ``tau`` (friction excluded); the
        result may be the plant's own buffer (copy it to keep it across calls)."""

    def solve_friction(self, q: np.ndarray, v: np.ndarray, s: float) -> None:
        """The implicit friction step in place on ``v``: ``M(q) (v⁺ − v) = s τ_f(v⁺)``, ``s``
        [s] (nothing on a frictionless plant)."""


class Integrator(ABC):
    """One fixed step of the plant.

    Args:
        h: The step [s], > 0.
    """

    #: Name used by ``simulate(integrator=...)`` and recorded in ``meta["integrator"]``.
    name: ClassVar[str]
    #: True if :meth:`step` integrates the joint friction itself (by ``solve_friction``).
    handles_friction: ClassVar[bool] = False
    #: The integrator that takes over on a plant with friction (``None``: refused there,
    #: unless :attr:`handles_friction`).
    with_friction: ClassVar[str | None] = None

    def __init__(self, h: float) -> None:
        self.h = float(h)

    @abstractmethod
    def step(
        self,
        dyn: Dynamics,
        q: np.ndarray,
        dq: np.ndarray,
        tau: np.ndarray,
        td0: np.ndarray,
        td_mid: np.ndarray,
        td1: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(q, q̇)`` after one step from ``(q, q̇)`` under the held torque ``tau`` [N·m] and the
        disturbance ``td0``, ``td_mid``, ``td1`` [N·m] at the start, middle and end of the step
        (new arrays; the inputs are not modified)."""


class RK4(Integrator):
    """The classic fourth-order Runge–Kutta step on ``x = (q, q̇)`` (four ABA calls per step)."""

    name = "rk4"
    with_friction = "imex-ars222"

    def __init__(self, h: float) -> None:
        super().__init__(h)
        self.hh, self.h6 = 0.5 * self.h, self.h / 6.0

    def step(self, dyn, q, dq, tau, td0, td_mid, td1):
        aba = dyn.aba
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
    with_friction = "time-stepping"

    def step(self, dyn, q, dq, tau, td0, td_mid, td1):
        dq = dq + self.h * dyn.aba(q, dq, tau - td0)
        return q + self.h * dq, dq


class IMEXARS222(Integrator):
    """The IMEX Runge–Kutta step ARS(2,2,2) (Ascher, Ruuth & Spiteri 1997), γ = 1 − 1/√2,
    δ = 1 − 1/(2γ): the rigid-body dynamics explicit, the friction implicit::

        a₁ = ABA(q, v, τ − τ_d(t)),
        Q₂ = q + γh v,        V₂: M(Q₂) (V₂ − v − γh a₁) = γh τ_f(V₂),
        a₂ = ABA(Q₂, V₂, τ − τ_d(t + γh)),
        Q₃ = q + h (δ v + (1 − δ) V₂),
        V₃: M(Q₃) (V₃ − v − h (δ a₁ + (1 − δ) a₂) − (1 − γ)/γ (V₂ − v − γh a₁)) = γh τ_f(V₃),

    ``(q, v) ← (Q₃, V₃)``, with τ_d at t + γh interpolated between the step's start and middle.
    Two ABA calls and two friction solves per step.
    """

    name = "imex-ars222"
    handles_friction = True

    def step(self, dyn, q, dq, tau, td0, td_mid, td1):
        from hoctl.sim import friction_kernels as kn

        h, g = self.h, kn.GAMMA
        hg = h * g
        shape = np.shape(q)
        q, v = np.reshape(q, (-1, shape[-1])), np.reshape(dq, (-1, shape[-1]))
        tau2 = np.reshape(tau, q.shape)
        a1, q2, r2, v2, q3, v3, teff, tmid = np.empty((8, *q.shape))
        kn.torque_minus(tau2, td0, teff)
        a1[...] = _rows(dyn.aba, q, v, teff, shape)  # a copy: aba may return its own buffer
        kn.imex_stage2(q, v, a1, hg, q2, r2, v2)
        dyn.solve_friction(q2, v2, hg)
        kn.torque_minus_between(tau2, td0, td_mid, 2.0 * g, tmid)
        a2 = _rows(dyn.aba, q2, v2, tmid, shape)
        kn.imex_stage3(q, v, a1, a2, v2, r2, h, 1.0 - 0.5 / g, (1.0 - g) / g, q3, v3)
        dyn.solve_friction(q3, v3, hg)
        return q3.reshape(shape), v3.reshape(shape)


class TimeStepping(Integrator):
    """Time-stepping: the free velocity ``v* = q̇ + h ABA(q, q̇, τ − τ_d)``, the backward-Euler
    friction step ``M(q) (v⁺ − v*) = h τ_f(v⁺)``, then ``q⁺ = q + h v⁺`` (exact sticking under the
    stick-slip law, first order; one ABA call and one friction solve per step)."""

    name = "time-stepping"
    handles_friction = True

    def step(self, dyn, q, dq, tau, td0, td_mid, td1):
        from hoctl.sim import friction_kernels as kn

        h = self.h
        shape = np.shape(q)
        q, v = np.reshape(q, (-1, shape[-1])), np.reshape(dq, (-1, shape[-1]))
        teff = np.empty(q.shape)
        kn.torque_minus(np.reshape(tau, q.shape), td0, teff)
        v = v + h * _rows(dyn.aba, q, v, teff, shape)
        dyn.solve_friction(q, v, h)
        return (q + h * v).reshape(shape), v.reshape(shape)


def _rows(aba, q, v, tau, shape):
    """``aba`` called on the state's own shape, its result as ``(B, n)`` rows."""
    return np.reshape(aba(q.reshape(shape), v.reshape(shape), tau.reshape(shape)), q.shape)


#: Integrator classes by name (:func:`register_integrator` adds one).
INTEGRATORS: dict[str, type[Integrator]] = {
    cls.name: cls for cls in (RK4, SemiImplicitEuler, IMEXARS222, TimeStepping)
}


def register_integrator(cls: type[Integrator]) -> type[Integrator]:
    """Add an :class:`Integrator` subclass to :data:`INTEGRATORS` under its ``name`` (usable
    as a class decorator). Its :meth:`~Integrator.step` runs in the NumPy loop.

    Raises:
        InvalidParameterError: Not an Integrator subclass, no name, a built-in's name, or a
            ``with_friction`` that names no registered integrator handling friction.
    """
    if not (isinstance(cls, type) and issubclass(cls, Integrator)):
        raise InvalidParameterError(
            f"an integrator must be a subclass of hoctl.sim.Integrator, got {cls!r}."
        )
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        raise InvalidParameterError(f"integrator {cls.__name__} needs a class attribute name.")
    if name in _BUILT_IN and INTEGRATORS[name] is not cls:
        raise InvalidParameterError(f"{name!r} is a built-in integrator's name; choose another.")
    target = cls.with_friction
    if target is not None and not (target in INTEGRATORS and INTEGRATORS[target].handles_friction):
        able = ", ".join(n for n, c in INTEGRATORS.items() if c.handles_friction)
        raise InvalidParameterError(
            f"integrator {name!r}: with_friction = {target!r} names no registered integrator that "
            f"handles friction ({able})."
        )
    INTEGRATORS[name] = cls
    return cls


_BUILT_IN = frozenset(INTEGRATORS)


def resolve_integrator(name: str, friction: bool) -> type[Integrator]:
    """The integrator that steps a plant asked for ``name``, with or without joint friction.

    Raises:
        InvalidParameterError: An unknown name, or an integrator that can integrate neither the
            friction itself nor names one that can.
    """
    cls = INTEGRATORS.get(name) if isinstance(name, str) else None
    if cls is None:
        raise InvalidParameterError(
            f"unknown integrator {name!r}; choose one of {list(INTEGRATORS)} "
            "(or register one with hoctl.sim.register_integrator)."
        )
    if not friction or cls.handles_friction:
        return cls
    if cls.with_friction is not None:
        return INTEGRATORS[cls.with_friction]
    raise InvalidParameterError(
        f"integrator {name!r} cannot integrate the plant's joint friction (it neither handles "
        "friction nor names an integrator that does, with_friction); run it on a frictionless "
        "plant (friction='none'), or choose one of "
        f"{[n for n, c in INTEGRATORS.items() if c.handles_friction or c.with_friction]}."
    )


def make_integrator(name: str, h: float, friction: bool = False) -> Integrator:
    """The integrator for ``name`` (with friction: the one :func:`resolve_integrator` picks)
    built for step ``h`` [s]."""
    return resolve_integrator(name, friction)(h)
