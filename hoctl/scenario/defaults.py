"""Robot-aware defaults: a reference, an initial error and a disturbance sized to each joint of
any robot, so that a scenario on an arm nobody has seen stays inside its limits.

Per joint ``j`` with position range ``[lo, hi]`` (span ``r``), velocity limit ``v̄``, effort limit
``τ̄`` and reference angular frequency ω:

- amplitude ``A_j = min(A, 0.1 r, 0.5 v̄ / ω)`` with ``A`` = 0.1 rad for a revolute joint and
  0.02 m for a prismatic one (a continuous joint has no range: ``A``);
- initial error ``e_j = 0.9 A_j`` (the paper's 0.09 rad for 0.1 rad);
- centre: the robot's reference posture (SRDF) if it exists, else the middle of the range (zero
  without one), moved inside ``[lo + A_j + e_j + 0.05 r, hi − A_j − e_j − 0.05 r]``;
- disturbance ``τ_d,j = d_j sin t`` with ``d_j = min(0.01 τ̄_j, 0.5 M_jj)``: 1 % of the effort
  limit, at most what accelerates the joint's own inertia ``M_jj`` (at the centre) by
  0.5 rad/s² (m/s²) — a light wrist with a generous limit is not shaken harder than the arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "DISTURBANCE_ACCELERATION",
    "DISTURBANCE_FRACTION",
    "JointDefaults",
    "disturbance",
    "joint_defaults",
]

#: Disturbance amplitude as a fraction of each joint's effort limit.
DISTURBANCE_FRACTION = 0.01
#: Largest acceleration the disturbance may give a joint's own inertia [rad/s² or m/s²].
DISTURBANCE_ACCELERATION = 0.5
#: Nominal amplitudes: revolute [rad], prismatic [m].
AMPLITUDE = {"revolute": 0.1, "continuous": 0.1, "prismatic": 0.02}


@dataclass(frozen=True)
class JointDefaults:
    """Per-joint defaults of a robot, each ``(n,)``.

    Attributes:
        center: Reference centre [rad or m].
        amplitude: Reference amplitude [rad or m].
        initial_error: ``q(0) − q_d(0)`` [rad or m].
        disturbance: Amplitude of ``τ_d = d sin t`` [N·m or N].
    """

    center: np.ndarray
    amplitude: np.ndarray
    initial_error: np.ndarray
    disturbance: np.ndarray


def joint_defaults(robot, omega: float = 1.0, home: np.ndarray | None = None) -> JointDefaults:
    """The defaults of :mod:`hoctl.scenario.defaults` for ``robot``.

    Args:
        robot: The :class:`~hoctl.Robot`.
        omega: Reference angular frequency [rad/s].
        home: The robot's reference posture ``(n,)`` (default zero).
    """
    lo, hi = robot.position_limits
    with np.errstate(invalid="ignore"):
        span = hi - lo
        mid = np.where(np.isfinite(span), 0.5 * (lo + hi), 0.0)
    finite = np.isfinite(span)
    base = np.array([AMPLITUDE[t] for t in robot.joint_types])
    amp = np.minimum(base, np.where(finite, 0.1 * np.where(finite, span, 0.0), np.inf))
    vmax = robot.velocity_limits  # a limit of 0 in a URDF means "not given"
    amp = np.minimum(amp, np.where(np.isfinite(vmax) & (vmax > 0), 0.5 * vmax / omega, np.inf))
    err = 0.9 * amp
    center = mid if home is None else np.array(home, dtype=float)
    margin = np.where(finite, 0.05 * np.where(finite, span, 0.0), 0.0)
    low = np.where(np.isfinite(lo), lo + amp + err + margin, -np.inf)
    high = np.where(np.isfinite(hi), hi - amp - err - margin, np.inf)
    center = np.where(low <= high, np.clip(center, low, high), mid)
    return JointDefaults(
        center=center, amplitude=amp, initial_error=err, disturbance=disturbance(robot, center)
    )


def disturbance(robot, q: np.ndarray, fraction: float = DISTURBANCE_FRACTION) -> np.ndarray:
    """Amplitudes ``d_j = min(fraction τ̄_j, 0.5 M_jj(q))`` [N·m or N], ``(n,)`` (no effort
    limit: the inertia bound alone)."""
    effort = robot.effort_limits
    inertia = DISTURBANCE_ACCELERATION * np.diag(robot.mass_matrix(np.asarray(q, dtype=float)))
    by_effort = np.where(np.isfinite(effort) & (effort > 0), fraction * effort, np.inf)
    return np.minimum(by_effort, inertia)
