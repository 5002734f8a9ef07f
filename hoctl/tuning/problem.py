"""The tuning problem: which controller parameters a particle encodes, the scenario it is scored
on, and the fitness (docs/tuning.md)."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.scenario import Scenario

__all__ = [
    "DIVERGENCE_PENALTY",
    "EXTRAS",
    "TUNABLE_GAINS",
    "WHAT",
    "Evaluation",
    "TuningProblem",
]

#: Optional extra dimensions of a particle (one value shared by all joints), with default bounds:
#: ``log10_gamma`` (network learning rate), ``width`` (RBF base width), ``a1``, ``a2`` (HOSMC
#: gains).
EXTRAS: dict[str, tuple[float, float]] = {
    "log10_gamma": (0.0, 3.0),
    "width": (0.05, 1.0),
    "a1": (10.0, 80.0),
    "a2": (5.0, 30.0),
}

#: Fitness of a run that diverged or left the joint limits (finite, so the optimiser can rank it).
DIVERGENCE_PENALTY = 1.0e3

#: What a tuning searches: the network's initial weights, the gains, or both.
WHAT = ("weights", "gains", "all")

#: The gains ``what="gains"``/``"all"`` searches, per controller: each by one factor shared by the
#: joints, ``2^s`` times its designed (or default) value, ``s`` within ``±log2(gain_range)``.
TUNABLE_GAINS: dict[str, tuple[str, ...]] = {
    "pd": ("kp", "kd"),
    "computed-torque": ("kp", "kd"),
    "smc": ("c", "epsilon"),
    "hosmc": ("a1", "a2", "alpha0", "beta0", "gamma_alpha"),
    "hosmc-nna": ("a1", "a2", "alpha0", "beta0", "gamma_alpha", "gamma"),
}
#: Saturated steps are counted from this time on [s] (the transient may saturate).
SATURATION_START = 0.5


@dataclass(frozen=True)
class Evaluation:
    """Fitness of a set of particles.

    Attributes:
        fitness: ``(P,)`` fitness values (lower is better).
        diverged: ``(P,)`` True where the closed loop diverged (fitness = the penalty).
        itae: ``(P, n)`` ITAE per joint [rad·s²].
        tv: ``(P, n)`` late total-variation rate per joint [N·m/s].
        saturation: ``(P,)`` fraction of the steps after 0.5 s with a joint at its effort limit.
    """

    fitness: np.ndarray
    diverged: np.ndarray
    itae: np.ndarray
    tv: np.ndarray
    saturation: np.ndarray | None = None


@dataclass
class TuningProblem:
    """Tune a controller on a scenario: HOSMC-NNA's initial network weights Ŵ(0), the gains of
    any controller in :data:`TUNABLE_GAINS`, or both (``what``).

    A particle is ``x = [vec(Ŵ(0)), s_g..., extras...]``: the ``n × m`` initial weights of every
    joint (``what`` = ``"weights"`` or ``"all"``, bounds ``weight_bounds``), one log2 factor per
    tunable gain (``what`` = ``"gains"`` or ``"all"``: the gain is ``2^s`` times the controller's
    value on the scenario — designed from the model on a robot-aware scenario — with
    ``|s| ≤ log2(gain_range)``), then the chosen :data:`EXTRAS`. Scoring a set of particles is one
    batched closed-loop simulation over the scenario's horizon with the online adaptive law active.
    The fitness is

        ``J = Σ_i ITAE_i / ITAE_i⁰ + λ Σ_i TV_i / TV_i⁰ + w_s · saturation``

    with ``⁰`` the untuned controller (Ŵ(0) = 0, every factor 1, default extras) on the same
    scenario, TV the total-variation rate of τ_i on ``t >= late_start``, ``saturation`` the
    fraction of the steps after 0.5 s with a joint at its effort limit; so the untuned controller
    scores ``n (1 + λ)`` (plus its own saturation). A run that diverged or left the joint limits
    scores :data:`DIVERGENCE_PENALTY`.

    Args:
        scenario: The scenario (default: hoctl's reference scenario, the paper's setting on its
            arm, with a 5 s horizon).
        controller: Registered controller name (:data:`TUNABLE_GAINS`; the weights need a
            :class:`~hoctl.controllers.HOSMCNNA`).
        what: ``"weights"`` (default), ``"gains"`` or ``"all"``.
        gain_range: Each gain within ``[value / gain_range, value × gain_range]``, > 1.
        saturation_weight: Weight ``w_s`` of the saturation term.
        controller_params: Fixed parameters of the controller.
        weight_bounds: ``(lo, hi)`` of every initial weight.
        extras: Names of :data:`EXTRAS` to tune as well, optionally with bounds
            (``{"log10_gamma": (0, 3)}``).
        lam: Weight λ of the chattering term.
        late_start: Start of the chattering window [s].
        n_threads: OpenMP threads of the batched dynamics (default 1, as :class:`hoctl.Robot`; the
            process and Ray backends use one per worker).
    """

    scenario: Scenario = field(default_factory=lambda: Scenario(T=5.0))
    controller: str = "hosmc-nna"
    what: str = "weights"
    gain_range: float = 4.0
    saturation_weight: float = 10.0
    controller_params: dict[str, Any] = field(default_factory=dict)
    weight_bounds: tuple[float, float] = (-5.0, 5.0)
    extras: Any = ()
    lam: float = 0.2
    late_start: float = 2.0
    n_threads: int | None = None

    def __post_init__(self) -> None:
        lo, hi = (float(b) for b in self.weight_bounds)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InvalidParameterError(
                f"weight_bounds must be (lo, hi) with lo < hi, got {self.weight_bounds}."
            )
        self.weight_bounds = (lo, hi)
        extras = self.extras
        if isinstance(extras, str):
            extras = [e.strip() for e in extras.split(",") if e.strip()]
        if not isinstance(extras, dict):
            extras = list(extras)
            twice = sorted({e for e in extras if extras.count(e) > 1})
            if twice:
                raise InvalidParameterError(
                    f"extras {twice} are given more than once; name each one once."
                )
            extras = {name: None for name in extras}
        resolved: dict[str, tuple[float, float]] = {}
        for name, bounds in extras.items():
            if name not in EXTRAS:
                raise InvalidParameterError(
                    f"unknown tuning extra {name!r}; choose among {list(EXTRAS)}."
                )
            b = EXTRAS[name] if bounds is None else tuple(float(v) for v in bounds)
            if len(b) != 2 or not b[0] < b[1]:
                raise InvalidParameterError(f"bounds of {name!r} must be (lo, hi), lo < hi.")
            resolved[name] = b
        self.extras = resolved
        if not (self.lam >= 0 and math.isfinite(self.lam)):
            raise InvalidParameterError(f"lam must be >= 0, got {self.lam}.")
        if not 0 <= self.late_start < self.scenario.T:
            raise InvalidParameterError(
                f"late_start = {self.late_start} s must lie inside the horizon "
                f"T = {self.scenario.T} s."
            )
        if self.what not in WHAT:
            raise InvalidParameterError(f"unknown what {self.what!r}; choose one of {list(WHAT)}.")
        if not (math.isfinite(self.gain_range) and self.gain_range > 1.0):
            raise InvalidParameterError(f"gain_range must be > 1, got {self.gain_range}.")
        self._robot = None
        self._baseline: Evaluation | None = None
        from hoctl.controllers import HOSMCNNA

        probe = self._make_controller(self.robot)
        network = isinstance(probe, HOSMCNNA)
        if self.what != "gains" and not network:
            raise InvalidParameterError(
                f"controller {self.controller!r} has no RBF network: its weights cannot be "
                "tuned; use what='gains' (CLI: --what gains) or controller 'hosmc-nna'."
            )
        if self.what != "weights" and probe.name not in TUNABLE_GAINS:
            raise InvalidParameterError(
                f"no tunable gains for controller {self.controller!r}; choose among "
                f"{list(TUNABLE_GAINS)}."
            )
        network_extras = sorted({"log10_gamma", "width"} & set(self.extras))
        if network_extras and not network:
            raise InvalidParameterError(
                f"extras {network_extras} belong to the RBF network, which controller "
                f"{self.controller!r} has not; use them with controller 'hosmc-nna'."
            )
        if not network and probe.name not in ("hosmc",) and {"a1", "a2"} & set(self.extras):
            raise InvalidParameterError(
                f"extras a1/a2 are HOSMC gains, which controller {self.controller!r} has not."
            )
        self.n_joints = probe.n
        self.n_centers = probe.network.m if network and self.what != "gains" else 0
        self.gains = TUNABLE_GAINS[probe.name] if self.what != "weights" else ()
        both = sorted(set(self.gains) & {"a1", "a2"} & set(self.extras))
        both += ["log10_gamma"] if "gamma" in self.gains and "log10_gamma" in self.extras else []
        if both:
            raise InvalidParameterError(
                f"extras {both} are tuned as gains already with what={self.what!r}; drop them."
            )
        self._base = {g: _gain_value(probe, g) for g in self.gains}
        defaults = self.default_vector()
        inside = (self.bounds[:, 0] <= defaults) & (defaults <= self.bounds[:, 1])
        if not inside.all():
            bad = [self.names[i] for i in np.nonzero(~inside)[0]]
            raise InvalidParameterError(
                f"the bounds exclude the untuned controller's value of {bad}; widen them so "
                "that the baseline (Ŵ(0) = 0 and the default extras) is a feasible particle."
            )

    # ------------------------------------------------------------------ pickling (workers)
    def __getstate__(self):
        state = dict(self.__dict__)
        state["_robot"] = None
        return state

    # ------------------------------------------------------------------ encoding
    @property
    def robot(self):
        """The scenario's robot (loaded once)."""
        if self._robot is None:
            self._robot = self.scenario.load_robot(n_threads=self.n_threads)
        return self._robot

    def single_threaded(self) -> TuningProblem:
        """This problem for a worker process: one OpenMP thread, nothing loaded yet."""
        state = self.__getstate__()
        clone = object.__new__(type(self))
        clone.__dict__.update(state)
        clone.n_threads = 1
        return clone

    @property
    def dim(self) -> int:
        """Particle dimension."""
        return self.n_joints * self.n_centers + len(self.gains) + len(self.extras)

    @property
    def names(self) -> list[str]:
        """Name of every particle coordinate."""
        w = [f"W0[{i},{j}]" for i in range(self.n_joints) for j in range(self.n_centers)]
        return w + [f"log2_scale:{g}" for g in self.gains] + list(self.extras)

    @property
    def bounds(self) -> np.ndarray:
        """``(dim, 2)`` search box."""
        s = math.log2(self.gain_range)
        rows = (
            [self.weight_bounds] * (self.n_joints * self.n_centers)
            + [(-s, s)] * len(self.gains)
            + list(self.extras.values())
        )
        return np.array(rows, dtype=float)

    def _extra_defaults(self) -> dict[str, float]:
        probe = self._make_controller(self.robot)
        return {
            "log10_gamma": float(np.log10(np.mean(probe.network.gamma))),
            "width": float(np.mean(probe.network.width)),
            "a1": float(np.mean(probe.params.a1)),
            "a2": float(np.mean(probe.params.a2)),
        }

    def default_vector(self) -> np.ndarray:
        """The untuned controller as a particle: Ŵ(0) = 0, every gain factor 1, the default
        extras."""
        d = self._extra_defaults() if self.extras else {}
        head = np.zeros(self.n_joints * self.n_centers + len(self.gains))
        return np.r_[head, [d[k] for k in self.extras]]

    def decode(self, x: np.ndarray) -> dict[str, Any]:
        """Controller parameters of one particle ``(dim,)`` (or a batch ``(P, dim)``)."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != self.dim or x.ndim > 2:
            raise ShapeError(f"a particle has {self.dim} coordinates, got shape {x.shape}.")
        nw = self.n_joints * self.n_centers
        out: dict[str, Any] = {}
        if nw:
            out["W0"] = x[..., :nw].reshape(*x.shape[:-1], self.n_joints, self.n_centers)
        for k, g in enumerate(self.gains):  # gain = base × 2^s, (..., n)
            scale = np.exp2(x[..., nw + k])[..., None]
            out[g] = self._base[g] * scale
        ng = nw + len(self.gains)
        for k, name in enumerate(self.extras):
            out[name] = x[..., ng + k]
        return out

    def params_for(self, x: np.ndarray) -> dict[str, Any]:
        """Plain controller keyword arguments of one particle (for a params file)."""
        from hoctl._io import jsonable

        probe = self._make_controller(self.robot)
        p = {k: v for k, v in jsonable(probe.params.as_dict()).items() if v is not None}
        p.update(jsonable(self.controller_params))
        dec = self.decode(np.asarray(x, dtype=float).ravel())
        if "W0" in dec:
            p["W0"] = dec["W0"].tolist()
        for g in self.gains:
            p[g] = np.asarray(dec[g], dtype=float).tolist()
        for name in self.extras:
            v = float(dec[name])
            if name == "log10_gamma":
                p["gamma"] = 10.0**v
            else:
                p[name] = v
        return p

    # ------------------------------------------------------------------ evaluation
    def _make_controller(self, robot, batch_params: dict | None = None):
        params = dict(self.controller_params)
        if batch_params:
            params.update(batch_params)
        return self.scenario.controller(self.controller, robot, **params)

    def _simulate(self, X: np.ndarray):
        """One batched closed-loop simulation of the particles ``X`` ``(P, dim)``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        P = X.shape[0]
        dec = self.decode(X)
        kw: dict[str, Any] = {}
        if "W0" in dec:
            kw["W0"] = dec["W0"]
        for g in self.gains:
            kw[g] = dec[g]
        for name in ("a1", "a2"):
            if name in self.extras:
                kw[name] = np.repeat(dec[name][:, None], self.n_joints, axis=1)
        if "log10_gamma" in self.extras:
            kw["gamma"] = np.repeat(10.0 ** dec["log10_gamma"][:, None], self.n_joints, axis=1)
        if "width" in self.extras:
            kw["width"] = np.repeat(dec["width"][:, None], self.n_centers, axis=1)
        robot = self.robot
        ctrl = self._make_controller(robot, kw)
        ref = self.scenario.build_reference(robot)
        q0, dq0 = self.scenario.initial_state(robot, ref)
        return self.scenario.run(ctrl, robot=robot, batch=P, q0=q0, dq0=dq0, record_signals=False)

    def raw_scores(self, X: np.ndarray):
        """``(itae (P, n), tv (P, n), failed (P,), saturation (P,))`` of the particles ``X``
        (``failed``: diverged or left the joint limits)."""
        from hoctl import metrics

        result = self._simulate(X)
        itae = metrics.itae(result)
        tv = metrics.tv_rate(result, self.late_start)
        failed = np.asarray(result.diverged, dtype=bool) | np.asarray(result.limits_violated)
        late = result.t >= min(SATURATION_START, self.late_start)
        saturated = np.any(result.tau[late] != result.tau_cmd[late], axis=-1)  # (K', P)
        return itae, tv, failed, saturated.mean(axis=0)

    @property
    def baseline(self) -> Evaluation:
        """The untuned controller's scores (computed once)."""
        if self._baseline is None:
            itae, tv, div, sat = self.raw_scores(self.default_vector()[None, :])
            if div[0]:
                raise InvalidParameterError(
                    "the untuned controller diverges (or leaves the joint limits) on the tuning "
                    "scenario; nothing to normalise by."
                )
            # n + λ n: what fitness_from_scores gives the design (n ratios of 1 summed, in
            # the same order), so the design's evaluated fitness equals it bit for bit
            n = float(self.n_joints)
            fit = np.array([n + self.lam * n]) + self.saturation_weight * sat
            self._baseline = Evaluation(fit, div, itae, tv, sat)
        return self._baseline

    def fitness_from_scores(self, itae, tv, diverged, saturation=None) -> np.ndarray:
        """The normalised fitness of raw scores (penalty for diverged runs)."""
        base = self.baseline
        with np.errstate(invalid="ignore", divide="ignore"):
            j = np.sum(itae / base.itae, axis=1) + self.lam * np.sum(tv / base.tv, axis=1)
            if saturation is not None:
                j = j + self.saturation_weight * saturation
        j = np.where(diverged | ~np.isfinite(j), DIVERGENCE_PENALTY, j)
        return j

    def evaluate(self, X: np.ndarray) -> Evaluation:
        """Score particles ``X`` ``(P, dim)`` with one batched simulation (in this process)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != self.dim:
            raise ShapeError(f"particles must have {self.dim} coordinates, got {X.shape}.")
        self.baseline  # noqa: B018 - computed before the batch, once
        itae, tv, div, sat = self.raw_scores(X)
        return Evaluation(self.fitness_from_scores(itae, tv, div, sat), div, itae, tv, sat)

    # ------------------------------------------------------------------ identity
    def describe(self) -> dict[str, Any]:
        """Plain-data description (checkpoints, params files)."""
        from hoctl._io import jsonable

        return {
            "scenario": self.scenario.describe(),
            "robot": self.robot.provenance(),
            "controller": self.controller,
            "what": self.what,
            "gains": list(self.gains),
            "gain_range": self.gain_range,
            "controller_params": jsonable(self.controller_params),
            "weight_bounds": list(self.weight_bounds),
            "extras": {k: list(v) for k, v in self.extras.items()},
            "lam": self.lam,
            "late_start": self.late_start,
            "dim": self.dim,
        }

    def fingerprint(self) -> str:
        """A short hash identifying the problem (a checkpoint is only resumed for the same one)."""
        text = json.dumps(self.describe(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _gain_value(controller, name: str) -> np.ndarray:
    """The ``(n,)`` value of gain ``name`` a controller runs with (derived ones included)."""
    value = getattr(controller.params, name, None)
    if value is None:  # HOSMC's alpha0/beta0 default to values derived from lipschitz
        value = getattr(controller, name)
    return np.broadcast_to(np.asarray(value, dtype=float), (controller.n,)).copy()
