"""Controller gains designed from the model, for any arm (docs/controllers.md, "Design").

The design uses only what the controller is allowed to know — its :class:`Knowledge` (the model
and, in the ``"nominal"`` mode, the declared model error), the reference, the initial error, the
disturbance bound and the effort limits — to bound what the controller cannot compensate, and
sizes each controller's gains from those bounds:

1. **The tube**: ``S`` error trajectories around the reference,
   ``q = q_d(t) + e(t)``, ``e(t) = s ∘ e₀ (1 + ω t) e^{−ωt}`` (the critically damped convergence of
   the error from its initial value at the design bandwidth ω, with sign patterns ``s``), sampled
   at ``K`` instants over the horizon.
2. **The bounds**, per joint, over the tube and the worst sign of the disturbance (the plant's
   joint friction, when it has any, included: its viscous torque ``−b q̇`` along the tube, its
   Coulomb friction ``f_c`` added to the disturbance bound d̄):
   the unknown acceleration ``Δ`` (what the controller's torque leaves unexplained:
   ``−M⁻¹(C q̇ + G + τ_d)`` in the ``"paper"`` mode; for the ``"nominal"`` mode the plant may be the
   model with masses and inertias × ``1 ± model_error``, evaluated at both ends), its rate
   ``Δ̇`` (along the tube, plus ``|M⁻¹| d̄ ω_d`` of the disturbance), the torque the reference needs
   ``M q̈_d + C q̇ + G`` (± d̄), the torque PD leaves to its feedback, and ``M``'s diagonal.
3. **The gains** (``tol``: the steady error aimed at; ``h``: the control period):

   - ``smc``: ``ε = max(1.2 Δ̄ + 0.05, Δ̄ + ω e₀ / t_reach)`` (the margin the paper's ε = 5 has
     over its arm's 4.09, and what reaches the surface ``s = c e + ė``, ``|s(0)| = ω e₀``, within
     ``t_reach`` = 10 % of the horizon, at most 1 s), reduced (to as little as
     ``1.02 Δ̄ + 0.05``) while the switching torques ``Σ_k |M_jk| ε_k`` would exceed 95 % of the
     effort limits — the joints that then reach later are named — and ``c = ω``; a joint
     whose quasi-sliding band ``ε h / c`` (the sign law switched once per period) exceeds the
     tolerance is named too (and said to diverge when the band exceeds the divergence bound,
     ``|e(0)|`` + 1 rad);
   - ``computed-torque``: ``Kp = max(ω², Δ̄ / tol)``, ``Kd = 2 √Kp``;
   - ``pd``: ``Kp = max(m̄ ω², Ū / tol)``, ``Kd = 2 √(Kp m̄)`` (``m̄`` the largest ``M_jj``,
     ``Ū`` the torque left to the feedback), ``Kd ≤ 0.5 m_min / h``;
   - both ramp their gains from the bandwidth's (``ω²``, ``m̄ ω²``) to these over the first 0.5 s
     (``soft_start``), so that the initial error does not meet the full stiffness;
   - ``hosmc`` (and its network variants): ``a1 = ω² e₀^{1−k1}``, ``a2 = 2ω (ω e₀)^{1−k2}`` (the
     homogeneous law matching a linear one of bandwidth ω at the initial error); super-twisting
     gains from ``L = max(Δ̇, Δ̄ / t_r)`` (``t_r`` = 0.2 s: the integral term reaches the bound in
     that time): ``α₀ = 1.5 √L``, ``β₀ = 1.1 L``, projection bounds ``[ᾱ/40, ᾱ]`` and
     ``[β̄/40, β̄]`` (``ᾱ``, ``β̄``: twice the largest joint's), ``shtessel_eps = β₀ / (2α₀)``,
     adaptation rate α₀ per 2 s, dead zone ``5 β₀ h²`` (the σ the discrete loop keeps);
   - ``hosmc-nna``: the network's inputs scaled per joint to the tube (``input_scale``: the
     joint's ``(e₀, ω e₀)`` over the paper's 0.09 rad and 0.9 rad/s, whose centres span ±0.15) and
     its learning rate ``γ = 50 · max(1, Δ̄ / 4 rad/s²)`` (the paper's γ = 50 learns its arm's
     4 rad/s²).

   Every stiffness is capped for the control period (a discrete loop is stable only for
   ``ω h`` well below 1: ``Kp ≤ (0.2/h)²``, ``× m_eff`` for PD, where ``m_eff = 1/(M⁻¹)_jj`` is
   the inertia joint j moves when the others are free — below ``M_jj`` on coupled arms) and every
   design is checked against the effort limits: a joint whose reference needs more torque than
   its limit, or whose switching gain would saturate it, is named in :attr:`Design.warnings`
   before the run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hoctl.controllers.knowledge import Knowledge
from hoctl.errors import InvalidParameterError

__all__ = [
    "DESIGNED",
    "Design",
    "DesignBounds",
    "DesignProblem",
    "design",
    "design_bounds",
]

#: Controllers the design knows, by registry name (and what they get).
DESIGNED = ("pd", "computed-torque", "smc", "hosmc", "hosmc-nna", "hosmc-nn-pso", "hosmc-nn-ipso")

#: The paper's network: its centres span ±0.15 for an initial error of 0.09 rad.
_PAPER_E0 = 0.09
_PAPER_BANDWIDTH = 10.0
_PAPER_UNKNOWN = 4.0  # rad/s², joint 2 of the paper's arm
#: Ramp of the linear laws' stiffness from the bandwidth's to the tolerance's [s].
_SOFT_START = 0.5
#: SMC reaches its sliding surface within this share of the horizon, and at most
#: :data:`_REACH_MAX` [s].
_REACH_SHARE = 0.1
_REACH_MAX = 1.0
#: Largest ``Kd h / M_jj`` (damping per control period) of a PD design.
_DAMPING_STEP = 0.5
#: Largest ``ω h`` of a stiffness (the discrete loop's stability margin).
_STIFFNESS_STEP = 0.2
#: The super-twisting gains may change by α₀ in this time [s] (Shtessel's adaptation rate).
_ADAPT_TIME = 2.0
#: The adapted super-twisting gains stay above their upper bounds over this.
_GAIN_FLOOR = 40.0
#: The part of a joint's Coulomb friction a controller that compensates it, but not the rest
#: of the model (the paper mode), is still to reject at a velocity reversal.
_COULOMB_RESIDUAL = 0.1
#: Dead zone of the adaptation in units of β₀ h², the size of σ the discrete super-twisting
#: loop keeps (h: the control period): the gains stop growing once σ is down to its floor.
_DEAD_ZONE = 5.0


@dataclass(frozen=True)
class DesignProblem:
    """What a design may use.

    Attributes:
        knowledge: What the controller knows of the plant.
        reference: The reference trajectory.
        T: Horizon [s].
        initial_error: ``(n,)`` or a number: ``|q(0) − q_d(0)|`` [rad or m].
        disturbance: ``(n,)`` or a number: bound of ``|τ_d|`` [N·m or N].
        disturbance_omega: Angular frequency of the disturbance [rad/s] (its rate bound).
        friction: The plant's joint friction, as a :class:`~hoctl.sim.friction.JointFriction`
            (``None``: frictionless): its viscous torque is evaluated along the tube, its
            Coulomb friction is added to the disturbance bound.
        control_dt: Control period [s].
        coulomb_constraint: The plant's Coulomb friction is a constraint (MuJoCo's
            ``frictionloss``, hoctl's stick-slip law) rather than the smooth law the
            controllers compensate with: it is then all left to reject, and a compensation of
            it is named when its slope at rest is a negative damping faster than the control
            period.
        bandwidth: Design bandwidth ω of the error dynamics [rad/s].
        tolerance: Steady tracking error aimed at by PD and computed torque [rad or m] (the
            sliding-mode laws reject a bounded uncertainty exactly).
        samples: Instants ``K`` per error trajectory.
        trajectories: Sign patterns ``S`` of the initial error.
        seed: Seed of the sign patterns.
    """

    knowledge: Knowledge
    reference: Any
    T: float
    initial_error: Any = 0.09
    disturbance: Any = 0.0
    disturbance_omega: float = 1.0
    friction: Any = None
    control_dt: float = 1e-3
    coulomb_constraint: bool = False
    bandwidth: float = 10.0
    tolerance: float = 2e-3
    samples: int = 200
    trajectories: int = 8
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("T", "control_dt", "bandwidth", "tolerance"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidParameterError(f"{name} must be > 0, got {v!r}.")
        for name in ("samples", "trajectories"):
            v = getattr(self, name)
            if int(v) != v or v < 2:
                raise InvalidParameterError(f"{name} must be an integer >= 2, got {v!r}.")
        n = self.knowledge.n
        for name in ("initial_error", "disturbance"):
            v = np.abs(np.asarray(getattr(self, name), dtype=float))
            if v.shape not in ((), (n,)) or not np.all(np.isfinite(v)):
                raise InvalidParameterError(
                    f"{name} must be a number or {n} finite values, got {getattr(self, name)!r}."
                )
            object.__setattr__(self, name, np.broadcast_to(v, (n,)).copy())


@dataclass(frozen=True)
class DesignBounds:
    """The bounds a design comes from, each ``(n,)`` per joint.

    Attributes:
        unknown: ``max |Δ|``, the acceleration the controller cannot explain [rad/s² or m/s²].
        unknown_rate: ``max |Δ̇|`` [rad/s³ or m/s³].
        torque_needed: ``max |M q̈_d + C q̇ + G| + d̄``: the torque the reference needs [N·m or N].
        feedback_torque: ``max |M q̈_d + C q̇ + G − Ĝ| + d̄``: what PD leaves to its feedback.
        inertia_min: ``min 1/(M⁻¹)_jj``: the smallest inertia joint j moves when the others are
            free [kg·m² or kg] (at most ``M_jj``).
        inertia_max: ``max M_jj``.
        inertia_abs: ``(n, n)`` ``max |M_jk|`` (the coupling of joint k's command into j's torque).
        initial_error: ``e₀`` [rad or m].
        velocity_error: ``ω e₀``, the error velocity of the convergence [rad/s or m/s].
    """

    unknown: np.ndarray
    unknown_rate: np.ndarray
    torque_needed: np.ndarray
    feedback_torque: np.ndarray
    inertia_min: np.ndarray
    inertia_max: np.ndarray
    inertia_abs: np.ndarray
    initial_error: np.ndarray
    velocity_error: np.ndarray

    def as_dict(self) -> dict[str, list[float]]:
        """Plain lists, for metadata and ``hoctl design --json``."""
        return {k: np.asarray(v, dtype=float).tolist() for k, v in self.__dict__.items()}


@dataclass
class Design:
    """A designed controller.

    Attributes:
        controller: The registry name.
        params: The designed keyword parameters (pass them to ``make_controller``).
        bounds: What they were designed from.
        warnings: Effort-limit and control-period problems, each naming the joint.
    """

    controller: str
    params: dict[str, Any]
    bounds: DesignBounds
    warnings: list[str] = field(default_factory=list)

    def describe(self) -> dict[str, Any]:
        """Plain data (gains as lists)."""
        from hoctl._io import jsonable

        return {
            "controller": self.controller,
            "params": jsonable(self.params),
            "bounds": self.bounds.as_dict(),
            "warnings": list(self.warnings),
        }


# ---------------------------------------------------------------- the bounds
def _tube(problem: DesignProblem):
    """``(t (K,), q, dq, ddq_ref, a_fb)``: the tube's states, each ``(S, K, n)``."""
    n = problem.knowledge.n
    K, S = int(problem.samples), int(problem.trajectories)
    w = problem.bandwidth
    t = np.linspace(0.0, problem.T, K)
    qd, dqd, ddqd = problem.reference(t)  # (K, n)
    rng = np.random.default_rng(problem.seed)
    signs = rng.choice([-1.0, 1.0], size=(S, n))
    signs[0] = 1.0  # the all-positive pattern is always in
    decay = (1.0 + w * t) * np.exp(-w * t)  # e(t)/e0
    ddecay = -(w**2) * t * np.exp(-w * t)  # ė(t)/e0
    dddecay = w**2 * (w * t - 1.0) * np.exp(-w * t)  # ë(t)/e0
    e0 = problem.initial_error
    e = signs[:, None, :] * e0 * decay[None, :, None]
    de = signs[:, None, :] * e0 * ddecay[None, :, None]
    dde = signs[:, None, :] * e0 * dddecay[None, :, None]
    q = qd[None] + e
    dq = dqd[None] + de
    ddq = np.broadcast_to(ddqd[None], q.shape)
    return t, q, dq, ddq, ddq + dde


def _plants(knowledge: Knowledge) -> list:
    """The plants the design must cover: the model itself, or its ``1 ± model_error`` ends."""
    r = knowledge.model_error
    if r <= 0:
        return [knowledge.model]
    model = knowledge.model
    return [model.perturbed(mass_scale=1 + r), model.perturbed(mass_scale=1 - r)]


def design_bounds(problem: DesignProblem) -> DesignBounds:
    """The bounds of :mod:`hoctl.controllers.design` over the problem's tube."""
    kn = problem.knowledge
    model = kn.model
    n = kn.n
    t, q, dq, ddq_ref, a = _tube(problem)
    S, K = q.shape[:2]
    Q, DQ, A = (x.reshape(S * K, n) for x in (q, dq, a))
    DDQR = ddq_ref.reshape(S * K, n)
    zeros = np.zeros_like(Q)
    # the controller's torque for the desired acceleration a (its own model)
    tau_ctrl = kn.torque(Q, DQ, A) if Q.shape[0] else zeros
    g_known = kn.model.gravity(Q) if kn.knows_bias else zeros
    d = problem.disturbance
    fr = problem.friction
    known = kn.friction  # what the controller's torque compensates (in tau_ctrl)
    if fr is None:
        viscous, coulomb = np.zeros_like(Q), 0.0
    else:
        on = np.zeros(n, bool) if known is None else (known.damping > 0) | (known.coulomb > 0)
        # a compensated joint: what is left is the plant's law against the known one; another:
        # the plant's viscous torque on the tube, its Coulomb friction of the worst sign
        viscous = np.where(on, fr.torque(DQ), -fr.damping * DQ)
        kc = 0.0 if known is None else known.coulomb
        smooth = fr.model == "smooth" and not problem.coulomb_constraint
        left = np.abs(fr.coulomb - kc) if smooth else fr.coulomb
        coulomb = np.where(on, left, fr.coulomb)
    d_all = d + coulomb
    unknown = np.zeros(n)
    rate = np.zeros(n)
    needed = np.zeros(n)
    feedback = np.zeros(n)
    m_min = np.full(n, np.inf)
    m_max = np.zeros(n)
    m_abs = np.zeros((n, n))
    h_t = t[1] - t[0]
    for plant in _plants(kn):
        for sign in (1.0, -1.0):
            ddq = plant.forward_dynamics(Q, DQ, tau_ctrl + viscous - sign * d_all)
            delta = (ddq - A).reshape(S, K, n)
            unknown = np.maximum(unknown, np.abs(delta).max(axis=(0, 1)))
            rate = np.maximum(rate, (np.abs(np.diff(delta, axis=1)) / h_t).max(axis=(0, 1)))
        tau_ref = plant.inverse_dynamics(Q, DQ, DDQR) - viscous
        needed = np.maximum(needed, np.abs(tau_ref).max(axis=0) + d_all)
        feedback = np.maximum(feedback, np.abs(tau_ref - g_known).max(axis=0) + d_all)
        M = plant.mass_matrix(Q)
        diag = np.diagonal(M, axis1=1, axis2=2)
        free = 1.0 / np.diagonal(np.linalg.inv(M), axis1=1, axis2=2)
        m_min = np.minimum(m_min, free.min(axis=0))
        m_max = np.maximum(m_max, diag.max(axis=0))
        m_abs = np.maximum(m_abs, np.abs(M).max(axis=0))
    # the disturbance's own rate d̄ ω_d through the inverse inertia (at the start of the tube)
    minv = np.abs(np.linalg.inv(model.mass_matrix(Q[0])))
    rate = rate + minv @ (d * problem.disturbance_omega)
    return DesignBounds(
        unknown=unknown,
        unknown_rate=rate,
        torque_needed=needed,
        feedback_torque=feedback,
        inertia_min=m_min,
        inertia_max=m_max,
        inertia_abs=m_abs,
        initial_error=problem.initial_error.copy(),
        velocity_error=problem.bandwidth * problem.initial_error,
    )


# ---------------------------------------------------------------- the gains
def _cap(kp: np.ndarray, scale: np.ndarray, dt: float, names, what: str, warnings: list):
    """Cap a stiffness ``kp`` at ``scale (0.2/dt)²`` (the stable limit of the control period)."""
    top = scale * (_STIFFNESS_STEP / dt) ** 2
    over = kp > top
    for j in np.flatnonzero(over):
        warnings.append(
            f"joint {names[j]}: {what} would need {kp[j]:.3g}, above {top[j]:.3g}, the most a "
            f"{dt * 1e3:g} ms control period keeps stable; capped (the steady error is larger)."
        )
    return np.minimum(kp, top)


def _effort_warnings(robot, b: DesignBounds, extra: np.ndarray | None, what: str, warnings):
    names, limit = robot.joint_names, robot.effort_limits
    for j in np.flatnonzero(b.torque_needed > limit):
        warnings.append(
            f"joint {names[j]}: the reference needs up to {b.torque_needed[j]:.3g} N·m, its "
            f"effort limit is {limit[j]:.3g} N·m: it will saturate."
        )
    if extra is not None:
        for j in np.flatnonzero((b.torque_needed + extra > limit) & (b.torque_needed <= limit)):
            warnings.append(
                f"joint {names[j]}: {what} adds up to {extra[j]:.3g} N·m to the "
                f"{b.torque_needed[j]:.3g} N·m the reference needs, above its effort limit "
                f"{limit[j]:.3g} N·m."
            )


def _friction_warnings(problem: DesignProblem, b: DesignBounds, names, warnings) -> None:
    """Name the joints whose friction time constant ``m / b`` is shorter than the control
    period and which the controller does not compensate: the friction, not the inertia, sets
    how they move, which no law sized to the inertia (and blind to the friction) follows."""
    fr = problem.friction
    if fr is None:
        return
    known = problem.knowledge.friction
    on = np.zeros(len(names), bool) if known is None else (known.damping > 0)
    let = (
        "" if problem.coulomb_constraint and np.any(fr.coulomb > 0)
        else "let it (--friction-compensation on), "
    )  # fmt: skip
    for j in np.flatnonzero((fr.damping * problem.control_dt > b.inertia_min) & ~on):
        warnings.append(
            f"joint {names[j]}: its friction (b = {fr.damping[j]:.3g}, f_c = {fr.coulomb[j]:.3g}) "
            f"dominates its inertia ({b.inertia_min[j]:.3g}: time constant "
            f"{b.inertia_min[j] / fr.damping[j] * 1e3:.2g} ms, below the control period) and "
            f"the controller does not compensate it: {let}give the rotors' inertia if the URDF "
            "leaves it out (--armature), or run without friction (--no-friction)."
        )


def _constraint_warnings(problem: DesignProblem, b: DesignBounds, names, warnings) -> None:
    """Name the joints whose Coulomb compensation ``f_c tanh(v / v_s)`` meets a plant whose
    Coulomb friction is a constraint, where its slope ``f_c / v_s`` at rest is a negative
    damping: one that grows the joint's velocity e-fold within a control period (``m v_s /
    f_c < h``) outruns any discrete loop (measured: every such arm of the corpus diverges on
    MuJoCo within 1.5 s)."""
    known = problem.knowledge.friction
    if not problem.coulomb_constraint or known is None:
        return
    slope = known.coulomb / known.velocity_scale
    fold = b.inertia_min / np.maximum(slope, 1e-300)  # e-fold time [s]
    h = problem.control_dt
    fast = np.flatnonzero((known.coulomb > 0) & (fold < h))
    if fast.size:
        listed = ", ".join(f"{names[j]} ({fold[j] * 1e3:.2g} ms)" for j in fast)
        warnings.append(
            f"the plant's Coulomb friction is a constraint (no slope at rest); against it the "
            f"compensation f_c tanh(v / v_s) (v_s = {known.velocity_scale:g}) is a negative "
            f"damping that grows the velocity e-fold within the {h * 1e3:g} ms control period "
            f"on joints {listed}: the run will likely diverge. --friction-compensation auto "
            "(or off) leaves the friction to the robust terms."
        )


def design(name: str, problem: DesignProblem) -> Design:
    """Gains of controller ``name`` for ``problem`` (rules in :mod:`hoctl.controllers.design`).

    Raises:
        InvalidParameterError: A controller the design does not know (:data:`DESIGNED`).
    """
    if name not in DESIGNED:
        raise InvalidParameterError(
            f"no design for controller {name!r}; the design knows {list(DESIGNED)}."
        )
    b = design_bounds(problem)
    robot = problem.knowledge.model
    names = robot.joint_names
    w, tol, dt = problem.bandwidth, problem.tolerance, problem.control_dt
    warnings: list[str] = []
    _friction_warnings(problem, b, names, warnings)
    _constraint_warnings(problem, b, names, warnings)
    params: dict[str, Any]
    if name == "smc":
        # reach the surface s = c e + ė (|s(0)| = c e₀) within t_reach against the worst
        # unknown: ṡ = −ε sign s + Δ gives t ≤ |s(0)| / (ε − Δ̄)
        t_reach = min(_REACH_SHARE * problem.T, _REACH_MAX)
        reach = b.unknown + w * b.initial_error / t_reach
        eps = np.maximum(1.2 * b.unknown + 0.05, reach)
        # the switching torques Σ_k |M_jk| ε_k must fit in the effort limits: shrink the margin
        # (down to 2 %) until they do
        floor = 1.02 * b.unknown + 0.05
        switching = b.inertia_abs @ eps
        scale = np.min(0.95 * robot.effort_limits / np.maximum(switching, 1e-300))
        if scale < 1.0:
            eps = np.maximum(floor, scale * eps)
        params = {"c": w, "epsilon": eps}
        _effort_warnings(robot, b, b.inertia_abs @ eps, "the switching term Σ|M| ε", warnings)
        # switched once per control period, the sign law holds |s| only to about ε h: the
        # error |e| ≈ ε h / c stays that far off
        band = eps * dt / w
        from hoctl.robot.limits import divergence_bound, position_unit

        lost = np.broadcast_to(
            divergence_bound(robot, None, float(np.max(b.initial_error))), band.shape
        )
        for j in np.flatnonzero(band > tol):
            unit = position_unit(robot, j)
            verdict = (
                f"beyond the {lost[j]:.3g} {unit} at which a run counts as diverged: the run "
                "will likely diverge; "
                if band[j] > lost[j]
                else f"above the {tol:g} aimed at; "
            )
            warnings.append(
                f"joint {names[j]}: switched once per {dt * 1e3:g} ms period, the sign law keeps "
                f"the error within about ε h / c = {band[j]:.2g} {unit} (ε = {eps[j]:.3g}), "
                f"{verdict}a boundary layer (smc boundary_layer=...) or hosmc tracks closer."
            )
        slow = np.flatnonzero(eps < reach * (1 - 1e-9))
        if slow.size:
            t = w * b.initial_error[slow] / np.maximum(eps[slow] - b.unknown[slow], 1e-12)
            warnings.append(
                f"joints {', '.join(names[j] for j in slow)}: within the effort limits ε "
                f"reaches the sliding surface in up to {float(t.max()):.3g} s, beyond "
                f"{t_reach:.3g} s (10 % of the run, at most 1 s): the first seconds track "
                "loosely; a boundary layer (smc boundary_layer=...) keeps the switching torque "
                "lower."
            )
    elif name == "computed-torque":
        kp0 = np.full(robot.nv, w**2)
        kp = _cap(np.maximum(kp0, b.unknown / tol), np.ones(robot.nv), dt, names, "Kp", warnings)
        params = _soft_start(kp, 2.0 * np.sqrt(kp), kp0, 2.0 * np.sqrt(kp0))
        _effort_warnings(robot, b, None, "", warnings)
    elif name == "pd":
        m = b.inertia_max
        kp0 = m * w**2
        kp = _cap(
            np.maximum(kp0, b.feedback_torque / tol), b.inertia_min, dt, names, "Kp", warnings
        )
        kd = np.minimum(2.0 * np.sqrt(kp * m), b.inertia_min * _DAMPING_STEP / dt)
        params = _soft_start(kp, kd, kp0, 2.0 * np.sqrt(kp0 * m))
        _effort_warnings(robot, b, None, "", warnings)
    else:  # the HOSMC family
        params = _hosmc(problem, b)
        if name != "hosmc":
            params.update(_network(problem, b))
        _effort_warnings(
            robot,
            b,
            b.inertia_abs @ np.asarray(params["alpha0"]),
            "the super-twisting term",
            warnings,
        )
    return Design(controller=name, params=params, bounds=b, warnings=warnings)


def _soft_start(kp, kd, kp0, kd0) -> dict[str, Any]:
    """Final gains, with a ramp from the bandwidth's where the tolerance needs more."""
    if np.all(kp <= kp0 * (1 + 1e-12)):
        return {"kp": kp, "kd": kd}
    return {
        "kp": kp,
        "kd": kd,
        "kp0": np.minimum(kp0, kp),
        "kd0": np.minimum(kd0, kd),
        "soft_start": _SOFT_START,
    }


def _hosmc(problem: DesignProblem, b: DesignBounds) -> dict[str, Any]:
    w, k1 = problem.bandwidth, 0.5
    k2 = 2 * k1 / (1 + k1)
    e0 = np.maximum(b.initial_error, 1e-4)
    t_r = 0.2
    L = np.maximum(np.maximum(b.unknown_rate, b.unknown / t_r), 1.0)
    alpha0 = 1.5 * np.sqrt(L)
    beta0 = 1.1 * L
    a_top, b_top = float(2 * alpha0.max()), float(2 * beta0.max())
    a_low, b_low = a_top / _GAIN_FLOOR, b_top / _GAIN_FLOOR
    fr = problem.friction
    if fr is not None and np.any(fr.coulomb > 0):
        # the Coulomb friction flips at every velocity reversal, at any time: a joint's adapted
        # gains must not fall below what rejecting (the unknown part of) that step in t_r needs
        kn = problem.knowledge
        part = np.ones(kn.n)
        if kn.friction is not None:
            on = (kn.friction.damping > 0) | (kn.friction.coulomb > 0)
            # knowing the friction and the rest of the model, nothing of the step is left
            part[on] = 0.0 if kn.knows_bias else _COULOMB_RESIDUAL
        step = part * fr.coulomb / b.inertia_min / t_r
        a_low = np.maximum(a_low, np.minimum(1.5 * np.sqrt(step), a_top / 2))
        b_low = np.maximum(b_low, np.minimum(1.1 * step, b_top / 2))
    h = problem.control_dt
    return {
        "a1": w**2 * e0 ** (1 - k1),
        "a2": 2 * w * (w * e0) ** (1 - k2),
        "k1": k1,
        "alpha0": alpha0,
        "beta0": beta0,
        "alpha_bounds": (a_low, a_top),
        "beta_bounds": (b_low, b_top),
        "shtessel_eps": beta0 / (2 * alpha0),
        "gamma_alpha": alpha0 / _ADAPT_TIME / np.sqrt(0.5),
        "dead_zone": _DEAD_ZONE * beta0 * h**2,
    }


def _network(problem: DesignProblem, b: DesignBounds) -> dict[str, Any]:
    scale = np.maximum(b.initial_error / _PAPER_E0, 1e-3)
    return {
        "input_scale": np.stack([scale, scale * problem.bandwidth / _PAPER_BANDWIDTH], axis=1),
        "gamma": 50.0 * np.maximum(1.0, b.unknown / _PAPER_UNKNOWN),
    }
