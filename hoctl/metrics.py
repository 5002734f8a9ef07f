"""Tracking and chattering metrics: pure functions of a :class:`~hoctl.sim.SimResult`
(definitions in docs/controllers.md).

Every joint-space function returns one value per joint: ``(n,)`` for a single run, ``(B, n)`` for
a batch; the task-space ones (``ee_*``, given the robot) one value per run (a float, or ``(B,)``):
the tool frame's position error [m] and orientation error [rad] against the pose the reference
puts it in, ``p(q) − p(q_d)`` and the angle of ``R(q_d)ᵀ R(q)``.
Integrals use the trapezoidal rule on the control instants. ``start`` restricts a metric to the
window ``t >= start`` [s]; the chattering metrics default to the late window ``t >= 2 s`` (the
paper's "smooth after 2 s" claim). The total variation of a discontinuous control law scales with
``1/dt``: always compare chattering at equal ``dt`` (:func:`summary` reports it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = [
    "LATE_START",
    "QUANTITY_UNITS",
    "UNITS",
    "UNITS_PRISMATIC",
    "control_effort",
    "convergence_time",
    "ee_errors",
    "ee_max_error",
    "ee_orientation_max_error",
    "ee_orientation_rmse",
    "ee_rmse",
    "hf_energy_ratio",
    "iae",
    "input_convergence_time",
    "ise",
    "itae",
    "joint_units",
    "late_start_for",
    "max_abs_error",
    "mean_squared_derivative",
    "overshoot",
    "reference_torque",
    "result_joint_types",
    "rmse",
    "settling_time",
    "sign_change_rate",
    "summary",
    "task_summary",
    "tv_rate",
    "unit_label",
]

#: Start of the late window [s].
LATE_START = 2.0
#: The unit of each metric of :func:`summary` and :func:`task_summary` on a revolute joint
#: (:func:`joint_units` gives a prismatic joint's: m for rad, N for N·m).
UNITS = {
    "rmse": "rad", "iae": "rad·s", "ise": "rad²·s", "itae": "rad·s²", "max_error_late": "rad",
    "settling_time": "s", "overshoot": "rad", "effort": "N²·m²·s", "tv_rate_late": "N·m/s",
    "msd_late": "N²·m²/s²", "hf_ratio_late": "1", "sign_changes_late": "1/s",
    "ee_rmse": "m", "ee_max_error_late": "m", "ee_orientation_rmse": "rad",
    "ee_orientation_max_error_late": "rad",
}  # fmt: skip


#: The unit of each joint-space metric on a prismatic joint.
UNITS_PRISMATIC = {
    "rmse": "m", "iae": "m·s", "ise": "m²·s", "itae": "m·s²", "max_error_late": "m",
    "settling_time": "s", "overshoot": "m", "effort": "N²·s", "tv_rate_late": "N/s",
    "msd_late": "N²/s²", "hf_ratio_late": "1", "sign_changes_late": "1/s",
}  # fmt: skip

#: Units of a joint's position, velocity, acceleration and generalised force (torque or force),
#: by joint type.
QUANTITY_UNITS = {
    "revolute": {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s²",
                 "jerk": "rad/s³", "force": "N·m"},
    "prismatic": {"position": "m", "velocity": "m/s", "acceleration": "m/s²", "jerk": "m/s³",
                  "force": "N"},
}  # fmt: skip


def _kind(joint_type: str) -> str:
    return "prismatic" if joint_type == "prismatic" else "revolute"  # continuous: rad


def joint_units(key: str, joint_types) -> list[str]:
    """The unit of metric ``key`` (a :data:`UNITS` key) or quantity (``"position"``,
    ``"velocity"``, ``"acceleration"``, ``"jerk"``, ``"force"``) on each joint, by its type
    (``"revolute"``, ``"continuous"`` or ``"prismatic"``): ``joint_units("rmse", ("revolute",
    "prismatic"))`` is ``["rad", "m"]``."""
    out = []
    for jt in joint_types:
        kind = _kind(jt)
        if key in QUANTITY_UNITS[kind]:
            out.append(QUANTITY_UNITS[kind][key])
        elif kind == "prismatic" and key in UNITS_PRISMATIC:
            out.append(UNITS_PRISMATIC[key])
        else:
            out.append(UNITS.get(key, ""))
    return out


def result_joint_types(result) -> tuple[str, ...]:
    """The joint types a result records (``meta["joint_types"]``); all revolute for a result
    written before they were recorded, or by a plant that does not say."""
    types = (getattr(result, "meta", None) or {}).get("joint_types")
    n = int(np.shape(result.q)[-1])
    if (
        isinstance(types, (list, tuple))
        and len(types) == n
        and all(isinstance(t, str) for t in types)
    ):
        return tuple(types)
    return ("revolute",) * n


def unit_label(key: str, joint_types) -> str:
    """One unit for a metric over several joints: the common one, or ``"rad | m"`` when the
    joints' types give different ones (revolute first)."""
    kinds = sorted({_kind(t) for t in joint_types}, key=("revolute", "prismatic").index)
    return " | ".join(dict.fromkeys(joint_units(key, kinds)))


def late_start_for(T: float, late_start: float = LATE_START) -> float:
    """Start of the late window for a run of duration ``T`` [s]: ``late_start``, at most half the
    run (so that a short run still has a late window)."""
    return min(float(late_start), 0.5 * float(T))


def _window(result, start: float | None, end: float | None = None) -> np.ndarray:
    t = result.t
    mask = np.ones(t.shape, dtype=bool)
    if start is not None:
        mask &= t >= start - 1e-12
    if end is not None:
        mask &= t <= end + 1e-12
    if mask.sum() < 2:
        raise InvalidParameterError(
            f"the window t in [{start}, {end}] holds fewer than 2 samples of the run "
            f"(t from {t[0]:g} to {t[-1]:g} s); choose another start."
        )
    return mask


def _trapz(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    trapezoid = getattr(np, "trapezoid", None) or np.trapz  # noqa: NPY201 (NumPy < 2)
    return trapezoid(y, t, axis=0)


def rmse(result, start: float | None = None) -> np.ndarray:
    """Root-mean-square tracking error [rad] (mean over samples)."""
    m = _window(result, start)
    return np.sqrt(np.mean(result.e[m] ** 2, axis=0))


def iae(result, start: float | None = None) -> np.ndarray:
    """Integral of the absolute error ∫|e| dt [rad·s]."""
    m = _window(result, start)
    return _trapz(np.abs(result.e[m]), result.t[m])


def ise(result, start: float | None = None) -> np.ndarray:
    """Integral of the squared error ∫e² dt [rad²·s]."""
    m = _window(result, start)
    return _trapz(result.e[m] ** 2, result.t[m])


def itae(result, start: float | None = None) -> np.ndarray:
    """Integral of the time-weighted absolute error ∫t|e| dt [rad·s²]."""
    m = _window(result, start)
    t = result.t[m]
    tt = t.reshape((-1,) + (1,) * (result.e.ndim - 1))
    return _trapz(tt * np.abs(result.e[m]), t)


def max_abs_error(result, start: float | None = LATE_START) -> np.ndarray:
    """``max |e|`` for ``t >= start`` [rad] (default: the late window)."""
    m = _window(result, start)
    return np.max(np.abs(result.e[m]), axis=0)


def convergence_time(t, x, band) -> np.ndarray:
    """First instant after which ``|x| <= band`` for the rest of the signal [s] (``t[0]`` if
    always, ``inf`` if the last sample is outside). A pure function of arrays.

    Args:
        t: ``(K,)`` instants [s].
        x: ``(K, ...)`` the signal (an error, a torque deviation).
        band: The band, > 0: a number or an array broadcasting against ``x[0]``.
    """
    band = np.asarray(band, dtype=float)
    if not np.all(band > 0):
        raise InvalidParameterError(f"the band must be > 0, got {band.tolist()}.")
    outside = ~(np.abs(np.asarray(x)) <= band)  # NaN counts as outside
    K = outside.shape[0]
    rev = outside[::-1]
    any_out = rev.any(axis=0)
    last_out = K - 1 - np.argmax(rev, axis=0)  # the last sample outside the band
    idx = np.where(any_out, last_out + 1, 0)
    return np.append(np.asarray(t, dtype=float), np.inf)[idx]


def settling_time(result, tol: float = 1e-3) -> np.ndarray:
    """First time after which ``|e| <= tol`` for the rest of the run [s] (``inf`` if never)."""
    if not tol > 0:
        raise InvalidParameterError(f"tol must be > 0, got {tol}.")
    return convergence_time(result.t, result.e, tol)


def reference_torque(result, robot) -> np.ndarray:
    """The torque that holds the plant exactly on the reference [N·m]: ``M(q_d) q̈_d + C(q_d,
    q̇_d) q̇_d + G(q_d) + τ_d`` on ``robot`` (the plant), plus its joint friction at ``q̇_d`` when
    the run had any (``meta["friction"]``; the stick-slip law taken at its sliding value)."""
    qd, dqd, ddqd = result.q_ref, result.dq_ref, result.ddq_ref
    tau = robot.inverse_dynamics(qd.reshape(-1, qd.shape[-1]), dqd.reshape(-1, qd.shape[-1]),
                                 ddqd.reshape(-1, qd.shape[-1])).reshape(qd.shape)  # fmt: skip
    tau = tau + result.tau_d
    fr = result.meta.get("friction") if isinstance(result.meta, dict) else None
    if fr:
        b, fc = np.asarray(fr["damping"]), np.asarray(fr["coulomb"])
        law = np.tanh(dqd / fr["velocity_scale"]) if fr["model"] == "smooth" else np.sign(dqd)
        tau = tau + b * dqd + fc * law
    if np.ndim(result.tau) == 3:  # a batch: the same reference for every run
        tau = np.broadcast_to(tau[:, None, :], result.tau.shape)
    return tau


def input_convergence_time(result, robot, band: float = 0.05, reference=None) -> np.ndarray:
    """When the control input settles [s]: the first time after which ``|τ − τ_ref| <= band ·
    max |τ_ref|`` for the rest of the run, per joint (``inf`` if never). ``τ_ref`` is the
    :func:`reference_torque` (a tracking controller's torque tends to it; a chattering one never
    stays near it), and the band one value for every joint: ``band`` times the largest
    ``|τ_ref|`` of any joint over the run (a light joint needs almost no torque, and a band
    relative to its own would measure noise).

    Args:
        result: The run.
        robot: The plant it ran on.
        band: The band, relative to the largest ``|τ_ref|`` (default 5 %).
        reference: ``reference_torque(result, robot)`` if already computed (runs of one
            scenario share it).
    """
    if not band > 0:
        raise InvalidParameterError(f"band must be > 0, got {band}.")
    ref = reference_torque(result, robot) if reference is None else reference
    scale = max(float(np.max(np.abs(ref))), 1e-9)
    return convergence_time(result.t, result.tau - ref, band * scale)


def overshoot(result) -> np.ndarray:
    """Largest excursion of the error past zero, to the side opposite its initial value [rad]
    (0 if none): ``max(−sign(e(0)) e)`` — an error that crosses zero and goes on."""
    e = result.e
    s0 = np.sign(e[0])
    s0 = np.where(s0 == 0, 1.0, s0)
    return np.maximum(0.0, np.max(-s0 * e, axis=0))


def control_effort(result, start: float | None = None) -> np.ndarray:
    """∫τ² dt [N²·m²·s] of the applied torque."""
    m = _window(result, start)
    return _trapz(result.tau[m] ** 2, result.t[m])


def tv_rate(result, start: float | None = LATE_START) -> np.ndarray:
    """Total-variation rate ``Σ|τ_{k+1} − τ_k| / T_w`` [N·m/s] on ``t >= start`` (primary
    chattering measure)."""
    m = _window(result, start)
    tau, t = result.tau[m], result.t[m]
    return np.sum(np.abs(np.diff(tau, axis=0)), axis=0) / (t[-1] - t[0])


def mean_squared_derivative(result, start: float | None = LATE_START) -> np.ndarray:
    """Mean of ``(Δτ/Δt)²`` on ``t >= start`` [N²·m²/s²]."""
    m = _window(result, start)
    tau, t = result.tau[m], result.t[m]
    d = np.diff(tau, axis=0) / np.diff(t).reshape((-1,) + (1,) * (tau.ndim - 1))
    return np.mean(d**2, axis=0)


def hf_energy_ratio(result, start: float | None = LATE_START, cutoff: float = 5.0) -> np.ndarray:
    """Fraction of the (linearly detrended) torque's energy above ``cutoff`` [Hz] on
    ``t >= start`` (0: smooth, → 1: dominated by chattering)."""
    m = _window(result, start)
    tau, t = result.tau[m], result.t[m]
    x = _detrend_linear(tau)
    spec = np.abs(np.fft.rfft(x, axis=0)) ** 2
    freqs = np.fft.rfftfreq(x.shape[0], d=float(np.mean(np.diff(t))))
    total = spec[1:].sum(axis=0)
    high = spec[freqs > cutoff].sum(axis=0)
    return np.where(total > 0, high / np.where(total > 0, total, 1.0), 0.0)


def _detrend_linear(x: np.ndarray) -> np.ndarray:
    """``scipy.signal.detrend(x, axis=0, type="linear")``, computed the way SciPy computes it
    (the least-squares line by ``scipy.linalg.lstsq`` on the same design matrix, so the same
    numbers) without importing ``scipy.signal`` (a third of a second at every start)."""
    from scipy import linalg

    n = x.shape[0]
    data = np.array(x, dtype=float).reshape(n, -1)
    A = np.ones((n, 2))
    A[:, 0] = np.arange(1, n + 1, dtype=float) / n
    coef = linalg.lstsq(A, data)[0]
    return (data - A @ coef).reshape(x.shape)


def sign_change_rate(result, start: float | None = LATE_START) -> np.ndarray:
    """Sign changes of the torque's increments per second on ``t >= start`` [1/s]."""
    m = _window(result, start)
    tau, t = result.tau[m], result.t[m]
    d = np.sign(np.diff(tau, axis=0))
    changes = np.sum((d[1:] * d[:-1]) < 0, axis=0)
    return changes / (t[-1] - t[0])


def summary(result, late_start: float = LATE_START) -> dict[str, Any]:
    """The standard metrics of one result, per joint, with the window and ``dt`` they refer to."""
    return {
        "late_start": late_start,
        "dt": result.dt,
        "rmse": rmse(result),
        "iae": iae(result),
        "ise": ise(result),
        "itae": itae(result),
        "max_error_late": max_abs_error(result, late_start),
        "settling_time": settling_time(result),
        "overshoot": overshoot(result),
        "effort": control_effort(result),
        "tv_rate_late": tv_rate(result, late_start),
        "msd_late": mean_squared_derivative(result, late_start),
        "hf_ratio_late": hf_energy_ratio(result, late_start),
        "sign_changes_late": sign_change_rate(result, late_start),
    }


# ---------------------------------------------------------------- task space
def ee_errors(result, robot, frame: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The tool's pose error at every sample: position ``p(q) − p(q_d)`` ``(K, 3)`` or
    ``(K, B, 3)`` [m] and orientation angle ``∠ R(q_d)ᵀ R(q)`` ``(K,)`` or ``(K, B)`` [rad]
    (``frame``: default the robot's tool frame)."""
    q = np.asarray(result.q)
    if q.shape[-1] != robot.nv:
        raise InvalidParameterError(
            f"the result has {q.shape[-1]} joints but {robot.name} has {robot.nv}: pass the "
            "robot the result was simulated on."
        )
    T = robot.frame_pose(q.reshape(-1, robot.nv), frame).reshape(*q.shape[:-1], 4, 4)
    Td = robot.frame_pose(np.asarray(result.q_ref), frame)
    if q.ndim == 3:
        Td = Td[:, None]
    M = np.swapaxes(Td[..., :3, :3], -1, -2) @ T[..., :3, :3]
    skew = np.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]],
        axis=-1,
    )
    cos = 0.5 * (np.trace(M, axis1=-2, axis2=-1) - 1.0)
    angle = np.arctan2(0.5 * np.linalg.norm(skew, axis=-1), cos)
    return T[..., :3, 3] - Td[..., :3, 3], angle


def _ee(result, robot, frame, start, which: int, reduce) -> np.ndarray | float:
    mask = _window(result, start)
    err = ee_errors(result, robot, frame)[which][mask]
    size = np.linalg.norm(err, axis=-1) if which == 0 else err
    out = reduce(size)
    return float(out) if np.ndim(out) == 0 else out


def _rms(x):
    return np.sqrt(np.mean(x * x, axis=0))


def ee_rmse(result, robot, frame: str | None = None, start: float | None = None):
    """Root-mean-square tool position error [m] (over the samples with ``t >= start``)."""
    return _ee(result, robot, frame, start, 0, _rms)


def ee_max_error(result, robot, frame: str | None = None, start: float | None = LATE_START):
    """Largest tool position error [m] for ``t >= start`` (default: the late window)."""
    return _ee(result, robot, frame, start, 0, lambda x: np.max(x, axis=0))


def ee_orientation_rmse(result, robot, frame: str | None = None, start: float | None = None):
    """Root-mean-square tool orientation error [rad]."""
    return _ee(result, robot, frame, start, 1, _rms)


def ee_orientation_max_error(
    result, robot, frame: str | None = None, start: float | None = LATE_START
):
    """Largest tool orientation error [rad] for ``t >= start``."""
    return _ee(result, robot, frame, start, 1, lambda x: np.max(x, axis=0))


def task_summary(result, robot, late_start: float = LATE_START, frame: str | None = None):
    """The task-space metrics of one result: the frame, ``ee_rmse``, ``ee_max_error_late`` [m],
    ``ee_orientation_rmse``, ``ee_orientation_max_error_late`` [rad]."""
    pos, ang = ee_errors(result, robot, frame)
    mask = _window(result, late_start)
    size = np.linalg.norm(pos, axis=-1)
    return {
        "frame": robot.tool_frame if frame is None else frame,
        "ee_rmse": _rms(size),
        "ee_max_error_late": np.max(size[mask], axis=0),
        "ee_orientation_rmse": _rms(ang),
        "ee_orientation_max_error_late": np.max(ang[mask], axis=0),
    }
