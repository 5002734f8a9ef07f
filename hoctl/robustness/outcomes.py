"""What a robustness study keeps of each sample, and the scale between joint types: a sample's
outcomes (errors, chattering, peak torque; a prismatic joint's in m and N), its initial error on
each joint (rad, or m on a prismatic joint, inside the limits) and the score that ranks them."""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "OUTCOMES",
    "OUTCOMES_PRISMATIC",
    "PRISMATIC_PER_RAD",
    "initial_error_for",
    "joint_scales",
]

#: The per-sample values a study keeps, with their units: over the revolute joints; an arm with
#: prismatic joints also gets ``rmse_m``, ``max_error_late_m``, ``tv_rate_late_m`` and
#: ``peak_force`` over those (:data:`OUTCOMES_PRISMATIC`).
OUTCOMES = {
    "rmse": "rad", "max_error_late": "rad", "tv_rate_late": "N·m/s", "peak_torque": "N·m",
    "saturated": "1",
}  # fmt: skip
#: The per-sample values over an arm's prismatic joints, with their units.
OUTCOMES_PRISMATIC = {
    "rmse_m": "m", "max_error_late_m": "m", "tv_rate_late_m": "N/s", "peak_force": "N",
}  # fmt: skip

#: A prismatic joint's scale against a revolute one [m per rad]: its sampled initial error and
#: its success bound are the revolute ones × this (0.03–0.15 rad → 6–30 mm; 0.01 rad → 2 mm),
#: the ratio of the default reference amplitudes of the two joint types.
PRISMATIC_PER_RAD = 0.2


def joint_scales(joint_types) -> np.ndarray:
    """Per joint, 1 (revolute [rad]) or :data:`PRISMATIC_PER_RAD` (prismatic [m])."""
    return np.array([PRISMATIC_PER_RAD if t == "prismatic" else 1.0 for t in joint_types])


def initial_error_for(robot, q_d0: np.ndarray, value: float) -> np.ndarray:
    """A sample's initial error ``value`` [rad] on each joint of ``robot``, ``(n,)`` [rad or m]:
    scaled on a prismatic joint (:data:`PRISMATIC_PER_RAD`), and kept inside the joint's limits —
    the opposite sign if ``q_d(0) + e`` would leave them, else as much as fits (1 % of the range
    clear of the limit)."""
    e = float(value) * joint_scales(robot.joint_types)
    lo, hi = np.asarray(robot.position_limits, dtype=float)
    margin = np.where(np.isfinite(hi - lo), 0.01 * (hi - lo), 0.0)
    lo_ok, hi_ok = lo + margin, hi - margin
    q = q_d0 + e
    outside = (q < lo_ok) | (q > hi_ok)
    flipped = q_d0 - e
    use_flip = outside & (flipped >= lo_ok) & (flipped <= hi_ok)
    e = np.where(use_flip, -e, e)
    q = np.clip(q_d0 + e, np.minimum(lo_ok, q_d0), np.maximum(hi_ok, q_d0))
    return q - q_d0


def _outcome(result, late: float, bound: float) -> dict:
    """A sample's :data:`OUTCOMES` (and :data:`OUTCOMES_PRISMATIC` on an arm with prismatic
    joints): each the largest over the joints of one type, in that type's unit."""
    from hoctl import metrics

    types = metrics.result_joint_types(result)
    prismatic = np.array([t == "prismatic" for t in types])
    ok = not (bool(np.any(result.diverged)) or bool(np.any(result.limits_violated)))
    values = {
        "rmse": metrics.rmse(result),
        "max_error_late": metrics.max_abs_error(result, late) if ok else None,
        "tv_rate_late": metrics.tv_rate(result, late) if ok else None,
        "peak": np.max(np.abs(result.tau.reshape(-1, result.n)), axis=0),
    }

    def largest(key, joints):
        v = values[key]
        if v is None:
            return math.inf
        return float(np.max(np.asarray(v)[..., joints])) if joints.any() else 0.0

    out = {
        "rmse": largest("rmse", ~prismatic),
        "max_error_late": largest("max_error_late", ~prismatic),
        "tv_rate_late": largest("tv_rate_late", ~prismatic),
        "peak_torque": largest("peak", ~prismatic),
        "saturated": float(np.max(result.saturated_fraction)),
    }
    success = ok and out["max_error_late"] <= bound
    if prismatic.any():
        out.update({
            "rmse_m": largest("rmse", prismatic),
            "max_error_late_m": largest("max_error_late", prismatic),
            "tv_rate_late_m": largest("tv_rate_late", prismatic),
            "peak_force": largest("peak", prismatic),
        })  # fmt: skip
        success = success and out["max_error_late_m"] <= bound * PRISMATIC_PER_RAD
    out["success"] = bool(success)
    return out


def _p95(values: np.ndarray) -> float:
    """The 95th percentile; inf (not NaN) when it falls among failed samples' inf."""
    with np.errstate(invalid="ignore"):  # inf − inf between two failed samples
        p = float(np.percentile(values, 95))
    return math.inf if math.isnan(p) and np.isinf(values).any() else p


def _late_score(row: dict) -> float:
    """A sample's late error on one scale for ranking: rad, a prismatic joint's metres counted
    as 1 rad per :data:`PRISMATIC_PER_RAD` (the scale of its initial error and success bound)."""
    return max(row["max_error_late"], row.get("max_error_late_m", 0.0) / PRISMATIC_PER_RAD)
