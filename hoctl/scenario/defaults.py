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
  0.5 rad/s² (m/s²) — a light wrist with a generous limit is not shaken harder than the arm;
- feasibility: the torque the reference needs, ``max_t |M q̈_d + C q̇_d + G(q_d)| + d_j`` over
  one period, must stay within 80 % of every effort limit (:data:`EFFORT_MARGIN`). Where it does
  not, the centre moves (inside the same box) to the posture nearest it that keeps every joint
  within half of its limit, or as close to it as it can (one gravity loads less: the
  feedback and switching terms need the rest) — and if no centre keeps 80 %, the amplitudes shrink
  (to as little as a quarter); :attr:`JointDefaults.infeasible` then names the joints that still
  need more, and the scenario says so before the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "DISTURBANCE_ACCELERATION",
    "DISTURBANCE_FRACTION",
    "EFFORT_MARGIN",
    "JointDefaults",
    "disturbance",
    "joint_defaults",
]

#: Disturbance amplitude as a fraction of each joint's effort limit.
DISTURBANCE_FRACTION = 0.01
#: Largest acceleration the disturbance may give a joint's own inertia [rad/s² or m/s²].
DISTURBANCE_ACCELERATION = 0.5
#: The share of each effort limit the robot-aware reference may need.
EFFORT_MARGIN = 0.8
#: The share a moved centre aims at (the feedback and switching terms need the rest).
EFFORT_AIM = 0.5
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
        needed: The torque the reference needs (with the disturbance) [N·m or N].
        infeasible: Joints whose needed torque exceeds :data:`EFFORT_MARGIN` of their effort
            limit even after the centre moved and the amplitude shrank (empty when feasible).
        moved: Whether the centre was moved (or the amplitude shrunk) for the effort limits.
    """

    center: np.ndarray
    amplitude: np.ndarray
    initial_error: np.ndarray
    disturbance: np.ndarray
    needed: np.ndarray | None = None
    infeasible: tuple[str, ...] = ()
    moved: bool = False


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
    box = (np.where(low <= high, low, center), np.where(low <= high, high, center))
    return _feasible(robot, center, amp, omega, box)


def _needed(robot, center, amp, omega, samples: int = 24) -> np.ndarray:
    """``max_t |M q̈_d + C q̇_d + G(q_d)| + d`` [N·m or N] over one period of the sinusoid."""
    t = np.linspace(0.0, 2 * np.pi / omega, samples, endpoint=False)
    s, c = np.sin(omega * t)[:, None], np.cos(omega * t)[:, None]
    q = center + amp * s
    tau = robot.inverse_dynamics(q, amp * omega * c, -amp * omega**2 * s)
    return np.abs(tau).max(axis=0) + disturbance(robot, center)


def _feasible(robot, center, amp, omega, box) -> JointDefaults:
    """The defaults with the centre (then the amplitude) changed until the reference's torque
    fits :data:`EFFORT_MARGIN` of every effort limit, as far as it can."""
    limit = robot.effort_limits
    bounded = np.isfinite(limit) & (limit > 0)
    top = np.where(bounded, EFFORT_MARGIN * np.where(bounded, limit, 1.0), np.inf)

    aim = np.where(bounded, EFFORT_AIM * np.where(bounded, limit, 1.0), np.inf)

    def excess(c, a) -> float:
        need = _needed(robot, c, a, omega)
        return float(np.sum(np.maximum(need / aim - 1.0, 0.0) ** 2))

    need = _needed(robot, center, amp, omega)
    moved = False
    if np.any(need > top):
        from scipy.optimize import minimize

        moved = True
        lo, hi = box
        span = np.where(np.isfinite(hi - lo) & (hi > lo), hi - lo, 1.0)
        free = hi > lo
        start = center.copy()
        for scale in (1.0, 0.5, 0.25):
            a = amp * scale

            def cost(x, a=a):
                c = start.copy()
                c[free] = x
                # the excess first, then the distance to the centre asked for
                return 1e3 * excess(c, a) + 1e-3 * float(np.sum(((c - start) / span) ** 2))

            best = start[free]
            if free.any():
                lo_f, hi_f = np.maximum(lo[free], -1e3), np.minimum(hi[free], 1e3)
                bounds = list(zip(lo_f, hi_f, strict=True))
                # a few starts: the centre asked for, and the box's middle and quarters
                finite = np.isfinite(lo[free]) & np.isfinite(hi[free])
                guesses = [start[free]] + [
                    np.where(finite, lo_f + f * (hi_f - lo_f), start[free])
                    for f in (0.5, 0.25, 0.75)
                ]
                for guess in guesses:
                    guess = np.clip(guess, lo_f, hi_f)
                    res = minimize(cost, guess, method="L-BFGS-B", bounds=bounds)
                    if cost(res.x) < cost(best):
                        best = res.x
                    if np.all(_needed(robot, _put(start, free, best), a, omega) <= top):
                        break
            center, amp = _put(start, free, best), a
            need = _needed(robot, center, amp, omega)
            if not np.any(need > top):
                break
    names = robot.joint_names
    return JointDefaults(
        center=center,
        amplitude=amp,
        initial_error=0.9 * amp,
        disturbance=disturbance(robot, center),
        needed=need,
        infeasible=tuple(names[j] for j in np.flatnonzero(need > top)),
        moved=moved,
    )


def _put(start: np.ndarray, free: np.ndarray, x: np.ndarray) -> np.ndarray:
    c = start.copy()
    c[free] = x
    return c


def disturbance(robot, q: np.ndarray, fraction: float = DISTURBANCE_FRACTION) -> np.ndarray:
    """Amplitudes ``d_j = min(fraction τ̄_j, 0.5 M_jj(q))`` [N·m or N], ``(n,)`` (no effort
    limit: the inertia bound alone)."""
    effort = robot.effort_limits
    inertia = DISTURBANCE_ACCELERATION * np.diag(robot.mass_matrix(np.asarray(q, dtype=float)))
    by_effort = np.where(np.isfinite(effort) & (effort > 0), fraction * effort, np.inf)
    return np.minimum(by_effort, inertia)
