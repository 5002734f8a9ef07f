"""Cartesian references: a task-space path of the tool turned into a joint reference by
closed-loop inverse kinematics on Pinocchio.

At knots every ``step`` seconds over ``[0, T]`` the joint positions are solved, each from the
previous solution (so the solution follows the path continuously), by damped least squares
(Levenberg–Marquardt) iterations on the tool's pose error, to ``tol``:

    e = [p_d − p(q);  log(R_d R(q)ᵀ)]      (position [m]; orientation in world axes [rad])
    Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e + N (q_post − q),   N = I − J⁺ J

with J the tool's Jacobian in world-aligned axes (its position rows only when the path leaves the
orientation free). The second term is the posture task of a redundant arm: in the Jacobian's null
space the solution is pulled towards the start posture ``q_post``, so among the joint positions
that put the tool on the path the reference takes the one nearest the start posture, a smooth
function of time. A C² cubic spline through the knots gives q_d(t), and q̇_d, q̈_d as its exact
derivatives (consistent by construction). Between knots the spline's error is O(step⁴): below
1e-9 m on a 10 cm circle at the default ``step`` (tests/test_cartesian.py checks 1e-6 m at every
1 kHz sample).

The solution must stay within the joint limits and must not jump (a singularity or a change of
branch): either failure, or a pose the iterations cannot reach, raises :class:`IKError` naming
the time and the pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.trajectories.base import Reference
from hoctl.trajectories.task_paths import TaskPath

__all__ = ["CartesianReference", "IKError", "IKOptions", "ready_posture", "solve_pose"]


class IKError(HoctlError):
    """The path cannot be followed: unreachable, beyond a joint limit, or through a jump.

    Attributes:
        t: The time at which it fails [s].
        target: The tool position asked for there ``(3,)`` [m].
    """

    def __init__(self, message: str, t: float, target: np.ndarray) -> None:
        super().__init__(message)
        self.t, self.target = t, target


@dataclass(frozen=True)
class IKOptions:
    """Settings of the inverse kinematics.

    Attributes:
        step: Knot spacing [s].
        tol: Convergence: tool position error [m] and orientation error [rad].
        damping: λ of the damped least squares [m] (keeps steps finite near singularities;
            the converged solution does not depend on it).
        max_iter: Iterations per knot.
        posture_gain: Fraction of the posture error corrected per iteration (redundant arms).
        max_jump: Largest joint change between two knots [rad or m] before the solution counts
            as a jump.
    """

    step: float = 0.005
    tol: float = 1e-10
    damping: float = 1e-4
    max_iter: int = 100
    posture_gain: float = 1.0
    max_jump: float = 0.1

    def __post_init__(self) -> None:
        for key in ("step", "tol", "damping", "posture_gain", "max_jump"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InvalidParameterError(
                    f"IKOptions.{key} must be a positive number, got {v!r}."
                )
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise InvalidParameterError(f"IKOptions.max_iter must be >= 1, got {self.max_iter!r}.")


def _fmt(x) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in np.asarray(x).ravel()) + ")"


def solve_pose(robot, p, R=None, q_start=None, *, frame=None, posture=None, options=None):
    """Joint positions that put ``frame``'s origin at ``p`` [m] (and its orientation at ``R``),
    iterated from ``q_start``, nearest ``posture`` in the null space (both default: the zero
    posture clipped to the limits).

    Returns:
        ``(q, error, sigma)``: ``(n,)`` joint positions, the final pose error norm [m, rad] and
        the smallest singular value of the task Jacobian there (near 0: a singularity).
    """
    import pinocchio as pin

    opts = options or IKOptions()
    n = robot.nv
    lo, hi = robot.position_limits
    q = np.clip(np.zeros(n), lo, hi) if q_start is None else np.array(q_start, dtype=float)
    posture = q.copy() if posture is None else np.asarray(posture, dtype=float)
    m, d, fid = robot.model, robot.model.createData(), robot.frame_id(frame)
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = slice(0, 6) if R is not None else slice(0, 3)
    lam2 = opts.damping**2
    err, sigma = np.inf, np.nan
    for _ in range(opts.max_iter):
        pin.framesForwardKinematics(m, d, q)
        M = d.oMf[fid]
        e = p - M.translation
        if R is not None:
            e = np.concatenate([e, pin.log3(R @ M.rotation.T)])
        J = pin.computeFrameJacobian(m, d, q, fid, LWA)[rows]
        err = float(np.linalg.norm(e))
        pull = posture - q
        U, sv, Vt = np.linalg.svd(J, full_matrices=False)
        sigma = float(sv[-1])
        keep = sv > 1e-10 * sv[0]
        Jp = (Vt[keep].T / sv[keep]) @ U[:, keep].T  # the pseudo-inverse
        null = pull - Jp @ (J @ pull)
        if err < opts.tol and float(np.linalg.norm(null)) < opts.tol:
            break
        dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(J.shape[0]), e)
        q = q + dq + opts.posture_gain * null
    return q, err, sigma


def _sigma(robot, q, frame, rows) -> float:
    return float(np.linalg.svd(robot.jacobian(q, frame)[:rows], compute_uv=False)[-1])


def ready_posture(robot, q, *, frame=None, rows: int = 6, sigma_min: float = 0.05) -> np.ndarray:
    """``q`` itself if the tool's Jacobian there is well conditioned (its smallest singular
    value, over the task's ``rows``, at least ``sigma_min``), else a nearby posture that is: from
    ``q`` bent by 0.3 rad per joint (inside the limits), steps of gradient ascent on the
    smallest singular value. The default start of a Cartesian reference in a scenario: a
    robot's zero posture is often singular (UR arms stretched out, an elbow straight).

    Raises:
        IKError: No well-conditioned posture found near ``q``.
    """
    lo, hi = robot.position_limits
    lo_m, hi_m = lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)
    q = np.asarray(q, dtype=float)
    if _sigma(robot, q, frame, rows) >= sigma_min:
        return q
    x = np.clip(q + 0.3, lo_m, hi_m)
    h = 1e-4
    for _ in range(200):
        f = _sigma(robot, x, frame, rows)
        if f >= sigma_min:
            return x
        g = np.empty_like(x)
        for i in range(x.size):
            e = np.zeros_like(x)
            e[i] = h
            g[i] = (_sigma(robot, x + e, frame, rows) - f) / h
        x = np.clip(x + 0.05 * g / max(float(np.linalg.norm(g)), 1e-12), lo_m, hi_m)
    raise IKError(
        f"no well-conditioned posture for the tool frame found near {_fmt(q)}: give a start "
        "posture (q_start, or the scenario's reference offset).",
        0.0, robot.frame_position(q, frame),
    )  # fmt: skip


class CartesianReference(Reference):
    """A joint reference whose tool follows a task-space ``path`` over ``[0, T]``.

    Args:
        robot: The :class:`~hoctl.Robot`.
        path: A :class:`~hoctl.trajectories.TaskPath` (anchored at the tool's pose in
            ``q_start`` where it leaves its start undetermined).
        T: Horizon [s]: the reference is defined on ``[0, T]``.
        q_start: Start posture ``(n,)`` [rad or m] (the IK's first guess and the posture task's
            target); default: the zero posture clipped to the limits, or the well-conditioned
            posture :func:`ready_posture` finds near it when it is singular.
        frame: The tool frame (default ``robot.tool_frame``).
        options: :class:`IKOptions`.

    Raises:
        IKError: The path leaves the reachable workspace, needs a joint beyond its limit, or
            makes the solution jump; the message names the time and the pose.

    Attributes:
        path: The anchored path. times: ``(K,)`` knot times [s]. knots: ``(K, n)`` solved
        joint positions. frame: The tool frame's name.
    """

    def __init__(self, robot, path: TaskPath, T: float, *, q_start=None, frame=None, options=None):
        from scipy.interpolate import CubicSpline

        if not isinstance(path, TaskPath):
            raise InvalidParameterError(
                f"path must be a Line, Circle or ViaPoses, got {type(path).__name__}."
            )
        if not (math.isfinite(float(T)) and float(T) > 0):
            raise InvalidParameterError(f"T must be a positive number of seconds, got {T!r}.")
        opts = options or IKOptions()
        self.n, self.T = robot.nv, float(T)
        self.frame = robot.tool_frame if frame is None else frame
        lo, hi = robot.position_limits
        if q_start is None:  # the zero posture (clipped), or a well-conditioned one near it
            held = path.anchored(np.zeros(3), np.eye(3), self.n).orientation is not None
            rows = 6 if held else 3
            q0 = ready_posture(robot, np.clip(np.zeros(self.n), lo, hi), frame=frame, rows=rows)
        else:
            q0 = np.asarray(q_start, dtype=float)
        if q0.shape != (self.n,) or not np.all(np.isfinite(q0)):
            raise InvalidParameterError(f"q_start must be {self.n} finite joint positions.")
        T0 = robot.frame_pose(q0, self.frame)
        self.path = path.anchored(T0[:3, 3], T0[:3, :3], self.n)
        rows = 6 if self.path.orientation is not None else 3
        sigma = _sigma(robot, q0, self.frame, rows)
        if sigma < 1e-3:
            raise IKError(
                f"the start posture {_fmt(q0)} is singular for the tool frame {self.frame!r} "
                f"(smallest singular value of its Jacobian {sigma:.2g}): the inverse kinematics "
                "cannot leave it reliably. Start from a bent posture (q_start, or the scenario's "
                "reference offset).",
                0.0, T0[:3, 3],
            )  # fmt: skip
        K = max(4, math.ceil(self.T / opts.step) + 1)
        self.times = np.linspace(0.0, self.T, K)
        sample = self.path.evaluate(self.times)
        knots = np.empty((K, self.n))
        q = q0
        for k, t in enumerate(self.times):
            R = None if sample.R is None else sample.R[k]
            q_new, err, sigma = solve_pose(
                robot, sample.p[k], R, q, frame=self.frame, posture=q0, options=opts
            )
            self._check(robot, float(t), sample.p[k], q, q_new, (err, sigma), k, opts)
            knots[k] = q = q_new
        self.knots = knots
        self._spline = CubicSpline(self.times, knots, axis=0)

    def _check(self, robot, t, target, q_prev, q, err_sigma, k, opts) -> None:
        where = f"at t = {t:.4g} s (tool target {_fmt(target)} m, frame {self.frame!r})"
        err, sigma = err_sigma
        if not err < 1e3 * opts.tol:
            what = f"leaves the reachable workspace {where}"
            if sigma < 1e-3:  # the edge of the workspace is a singularity too
                what = (
                    f"leaves the reachable workspace or passes through a singularity {where} "
                    f"(smallest singular value of the tool's Jacobian {sigma:.2g})"
                )
            raise IKError(
                f"the path {what}; the closest pose found is {err:.3g} m/rad away. Move or "
                "shrink the path, or start from another posture (q_start, or the scenario's "
                "reference offset).",
                t, target,
            )  # fmt: skip
        lo, hi = robot.position_limits
        out = np.flatnonzero((q < lo - 1e-9) | (q > hi + 1e-9))
        if out.size:
            j = int(out[0])
            raise IKError(
                f"the path needs joint {robot.joint_names[j]} at {q[j]:.4g} beyond its limits "
                f"[{lo[j]:.4g}, {hi[j]:.4g}] {where}. Move or shrink the path, or start from "
                "another posture.",
                t, target,
            )  # fmt: skip
        if k and float(np.max(np.abs(q - q_prev))) > opts.max_jump:
            raise IKError(
                f"the joint solution jumps by {np.max(np.abs(q - q_prev)):.3g} rad between two "
                f"knots {where}: a singularity or the edge of the workspace (smallest singular "
                f"value of the tool's Jacobian {sigma:.2g}), or a change of branch. Move the path "
                "away from it, or start from another posture.",
                t, target,
            )  # fmt: skip

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        if t.size and (t.min() < -1e-9 or t.max() > self.T + 1e-9):
            raise InvalidParameterError(
                f"this Cartesian reference is solved for t in [0, {self.T:g}] s, asked for "
                f"[{t.min():g}, {t.max():g}] s; build it with a longer T."
            )
        tc = np.clip(t, 0.0, self.T)
        return self._spline(tc), self._spline(tc, 1), self._spline(tc, 2)
