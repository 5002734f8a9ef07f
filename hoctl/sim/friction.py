"""Joint friction of the plant: viscous damping and Coulomb friction, as the URDF states them.

Pinocchio reads each joint's ``<dynamics damping="b" friction="f_c"/>`` into ``model.damping``
[N·m·s/rad or N·s/m] and ``model.friction`` [N·m or N]; by default the plant of
:func:`hoctl.simulate` applies both to every joint ``j``:

    τ_f,j = −b_j q̇_j − φ_j(q̇_j),

with ``φ_j = f_c,j tanh(q̇_j / v_s)`` (``"smooth"``, ``v_s`` = :attr:`Friction.velocity_scale`) or
``φ_j ∈ f_c,j Sign(q̇_j)`` (``"stick-slip"``: set-valued — a joint at rest stays at rest while the
other torques on it stay within ``f_c,j``; it slides with ``|φ_j| = f_c,j`` otherwise).

Friction on light links is stiff (xarm7's wrist: ``b / I`` ≈ 1.5·10⁴ s⁻¹, far beyond what an
explicit 1 ms step integrates), so it is integrated implicitly, with the rigid-body dynamics
``q̈ = ABA(q, q̇, τ − τ_d)`` explicit:

- ``integrator="rk4"``: the IMEX Runge–Kutta step ARS(2,2,2), ``"imex-ars222"`` (Ascher, Ruuth &
  Spiteri 1997; γ = 1 − 1/√2, δ = 1 − 1/(2γ)), L-stable in the friction, second order:

      a₁ = ABA(q, v, τ − τ_d(t)),
      Q₂ = q + γh v,        V₂: M(Q₂) (V₂ − v − γh a₁) = γh τ_f(V₂),
      a₂ = ABA(Q₂, V₂, τ − τ_d(t + γh)),
      Q₃ = q + h (δ v + (1 − δ) V₂),
      V₃: M(Q₃) (V₃ − v − h (δ a₁ + (1 − δ) a₂) − (1 − γ)/γ (V₂ − v − γh a₁)) = γh τ_f(V₃),

  and ``(q, v) ← (Q₃, V₃)`` (τ_d at t + γh interpolated between the step's start and middle).
  Frictionless runs keep the classic RK4 step.
- ``integrator="euler"``: time-stepping, ``"time-stepping"`` — ``v* = q̇ + h ABA(q, q̇, τ − τ_d)``,
  then the backward-Euler friction step ``M(q) (v⁺ − v*) = h τ_f(v⁺)``, then ``q⁺ = q + h v⁺``:
  exact sticking (``v⁺ = 0`` while the friction holds), first order.

Both steps hold a stuck joint exactly at rest under the stick-slip law (every stage velocity
is then 0); at the instants a joint sticks or slips the IMEX step's order drops to about ½ —
still 15 times more accurate than time-stepping at 1 ms on a swinging pendulum.

The steps are the integrators ``"imex-ars222"`` and ``"time-stepping"`` of
:mod:`hoctl.sim.integrators` (a result's ``meta["integrator"]`` names the one taken). Each implicit
equation ``M (V − r) = s τ_f(V)`` is a strictly convex minimisation, solved to round-off by
:mod:`hoctl.sim.friction_kernels`; both simulation loops call the same code, so they agree to the
last bit. The controllers compensate the friction the plant has unless a scenario says
``friction_compensation="off"`` (:mod:`hoctl.controllers.knowledge`); the gain design bounds
what is left (:mod:`hoctl.controllers.design`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = ["FRICTION_MODELS", "Friction", "FrictionStep", "JointFriction", "as_friction"]

#: The Coulomb laws of :class:`Friction`.
FRICTION_MODELS = ("smooth", "stick-slip")


def _per_joint(value: Any, base: np.ndarray, names: list[str], what: str) -> np.ndarray:
    """``value`` (``None``: ``base``; a number; ``(n,)``; or a mapping joint → value over
    ``base``) as ``(n,)``, checked finite and >= 0."""
    if value is None:
        out = np.array(base, dtype=float)
    elif isinstance(value, Mapping):
        out = np.array(base, dtype=float)
        for name, v in value.items():
            if name not in names:
                raise InvalidParameterError(
                    f"Friction.{what}: no joint {name!r}; the joints are {', '.join(names)}."
                )
            out[names.index(name)] = float(v)
    else:
        try:
            out = np.broadcast_to(np.asarray(value, dtype=float), base.shape).copy()
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(
                f"Friction.{what} must be one number, {base.size} numbers (one per joint) or a "
                f"table joint = value, got {value!r}."
            ) from exc
    if not (np.all(np.isfinite(out)) and np.all(out >= 0)):
        raise InvalidParameterError(f"Friction.{what} must be finite and >= 0, got {out.tolist()}.")
    return out


@dataclass(frozen=True)
class Friction:
    """The plant's joint friction (see the module's description for the equations).

    Attributes:
        model: ``"smooth"`` (default) or ``"stick-slip"``.
        damping: Viscous coefficients b [N·m·s/rad or N·s/m]: ``None`` (the URDF's), one value,
            ``(n,)`` values, or a mapping joint name → value (the others keep the URDF's).
        coulomb: Coulomb friction f_c [N·m or N], given as ``damping``.
        velocity_scale: The smooth law's velocity scale v_s [rad/s or m/s], > 0.
    """

    model: str = "smooth"
    damping: Any = None
    coulomb: Any = None
    velocity_scale: float = 0.01

    def __post_init__(self) -> None:
        if self.model not in FRICTION_MODELS:
            raise InvalidParameterError(
                f"Friction.model must be one of {', '.join(FRICTION_MODELS)}, got {self.model!r}."
            )
        vs = self.velocity_scale
        if isinstance(vs, bool) or not (isinstance(vs, (int, float)) and math.isfinite(vs)):
            raise InvalidParameterError(f"Friction.velocity_scale must be a number, got {vs!r}.")
        if vs <= 0:
            raise InvalidParameterError(f"Friction.velocity_scale must be > 0, got {vs!r}.")

    def resolve(self, robot) -> JointFriction | None:
        """The coefficients on ``robot`` (its URDF's where not given); ``None`` if all zero."""
        model = robot.model
        n, names = robot.nv, list(robot.joint_names)
        b = _per_joint(self.damping, np.asarray(model.damping)[:n], names, "damping")
        f = _per_joint(self.coulomb, np.asarray(model.friction)[:n], names, "coulomb")
        if not (b.any() or f.any()):
            return None
        return JointFriction(self.model, b, f, float(self.velocity_scale))


@dataclass(frozen=True)
class JointFriction:
    """Friction resolved on a robot: the law, ``(n,)`` damping b and Coulomb f_c, and v_s."""

    model: str
    damping: np.ndarray
    coulomb: np.ndarray
    velocity_scale: float

    def describe(self) -> dict[str, Any]:
        """As plain data (a result's ``meta["friction"]``)."""
        return {
            "model": self.model,
            "damping": self.damping.tolist(),
            "coulomb": self.coulomb.tolist(),
            "velocity_scale": self.velocity_scale,
        }

    def torque(self, dq: Any) -> np.ndarray:
        """The smooth law's friction torque ``−b q̇ − f_c tanh(q̇ / v_s)`` [N·m] for ``(n,)`` or
        ``(B, n)`` velocities (for the stick-slip law: its sliding value, ``−f_c sign(q̇)``)."""
        dq = np.asarray(dq, dtype=float)
        if self.model == "smooth":
            return -self.damping * dq - self.coulomb * np.tanh(dq / self.velocity_scale)
        return -self.damping * dq - self.coulomb * np.sign(dq)


def as_friction(value: Any, robot) -> JointFriction | None:
    """``simulate(friction=...)`` resolved on the plant ``robot``.

    Args:
        value: ``"urdf"`` (the URDF's coefficients, smooth law), ``"smooth"``/``"stick-slip"``
            (the URDF's coefficients with that law), a :class:`Friction`, or ``None``/``False``/
            ``"none"`` (a frictionless plant).
        robot: The plant.
    """
    if value is None or value is False or value == "none":
        return None
    if isinstance(value, str):
        if value != "urdf" and value not in FRICTION_MODELS:
            raise InvalidParameterError(
                f"friction must be 'urdf', 'none', one of {', '.join(FRICTION_MODELS)} or a "
                f"hoctl.sim.Friction, got {value!r}."
            )
        value = Friction() if value == "urdf" else Friction(model=value)
    if not isinstance(value, Friction):
        raise InvalidParameterError(
            "friction must be 'urdf', 'none', 'smooth', 'stick-slip', False or a "
            f"hoctl.sim.Friction, got {type(value).__name__}."
        )
    return value.resolve(robot)


class FrictionStep:
    """The implicit friction solve of a plant on ``(B, n)`` states, for both simulation loops
    (the friction integrators of :mod:`hoctl.sim.integrators` call it through the plant).

    Args:
        friction: The resolved friction.
        robot: The plant (its mass matrix M(q), armature included).
    """

    def __init__(self, friction: JointFriction, robot) -> None:
        from hoctl.sim import friction_kernels

        self.f = friction
        self.kernels = friction_kernels
        self.D = np.ascontiguousarray(friction.damping, dtype=float)
        self.F = np.ascontiguousarray(friction.coulomb, dtype=float)
        self.stick = friction.model == "stick-slip"
        self.set_plant(robot)

    def set_plant(self, robot) -> None:
        """Use ``robot``'s mass matrix from now on (a payload change)."""
        import pinocchio as pin

        self.crba, self.model, self.data = pin.crba, robot.model, robot.model.createData()
        self._M = None

    def _mass(self, q: np.ndarray) -> np.ndarray:
        B, n = q.shape
        if self._M is None or self._M.shape[0] != B:
            self._M = np.empty((B, n, n))
        crba, model, data, M = self.crba, self.model, self.data, self._M
        for b in range(B):
            M[b] = crba(model, data, q[b])
        return M

    def solve(self, q, v, s: float, alive, all_alive: bool) -> None:
        """The implicit friction step in place on ``v`` ``(B, n)``: ``M(q) (v⁺ − v) =
        −s (D v⁺ + φ(v⁺))``, ``s`` [s]; the runs not ``alive`` (``(B,)``) are skipped unless
        ``all_alive``."""
        self.kernels.implicit_step(
            self._mass(q), v, s, self.D, self.F, self.f.velocity_scale, self.stick,
            alive, all_alive,
        )  # fmt: skip
