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

__all__ = ["DIVERGENCE_PENALTY", "EXTRAS", "Evaluation", "TuningProblem"]

#: Optional extra dimensions of a particle (one value shared by all joints), with default bounds:
#: ``log10_gamma`` (network learning rate), ``width`` (RBF base width), ``a1``, ``a2`` (HOSMC
#: gains).
EXTRAS: dict[str, tuple[float, float]] = {
    "log10_gamma": (0.0, 3.0),
    "width": (0.05, 1.0),
    "a1": (10.0, 80.0),
    "a2": (5.0, 30.0),
}

#: Fitness of a run that diverged (finite, so the optimiser can rank it).
DIVERGENCE_PENALTY = 1.0e3


@dataclass(frozen=True)
class Evaluation:
    """Fitness of a set of particles.

    Attributes:
        fitness: ``(P,)`` fitness values (lower is better).
        diverged: ``(P,)`` True where the closed loop diverged (fitness = the penalty).
        itae: ``(P, n)`` ITAE per joint [rad·s²].
        tv: ``(P, n)`` late total-variation rate per joint [N·m/s].
    """

    fitness: np.ndarray
    diverged: np.ndarray
    itae: np.ndarray
    tv: np.ndarray


@dataclass
class TuningProblem:
    """Tune HOSMC-NNA's initial network weights Ŵ(0) (and optional extras) on a scenario.

    A particle is ``x = [vec(Ŵ(0)), extras...]``: the ``n × m`` initial weights of every joint
    (bounds ``weight_bounds``), then the chosen :data:`EXTRAS`. Scoring a set of particles is one
    batched closed-loop simulation over the scenario's horizon with the online adaptive law active.
    The fitness is

        ``J = Σ_i ITAE_i / ITAE_i⁰ + λ Σ_i TV_i / TV_i⁰``

    with ``⁰`` the untuned controller (Ŵ(0) = 0, default extras) on the same scenario, TV the
    total-variation rate of τ_i on ``t >= late_start``; so the untuned controller scores
    ``n (1 + λ)``. A diverged run scores :data:`DIVERGENCE_PENALTY`.

    Args:
        scenario: The scenario (default: hoctl's reference scenario, the paper's setting on its
            arm, with a 5 s horizon).
        controller: Registered controller name (a :class:`~hoctl.controllers.HOSMCNNA`).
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
            extras = [e for e in extras.split(",") if e]
        if not isinstance(extras, dict):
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
        self._robot = None
        self._baseline: Evaluation | None = None
        from hoctl.controllers import HOSMCNNA

        probe = self._make_controller(self.robot)
        if not isinstance(probe, HOSMCNNA):
            raise InvalidParameterError(
                f"controller {self.controller!r} has no RBF network to tune; use 'hosmc-nna'."
            )
        self.n_joints, self.n_centers = probe.n, probe.network.m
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
        return self.n_joints * self.n_centers + len(self.extras)

    @property
    def names(self) -> list[str]:
        """Name of every particle coordinate."""
        w = [f"W0[{i},{j}]" for i in range(self.n_joints) for j in range(self.n_centers)]
        return w + list(self.extras)

    @property
    def bounds(self) -> np.ndarray:
        """``(dim, 2)`` search box."""
        rows = [self.weight_bounds] * (self.n_joints * self.n_centers) + list(self.extras.values())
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
        """The untuned controller as a particle: Ŵ(0) = 0 and the default extras."""
        d = self._extra_defaults()
        return np.r_[np.zeros(self.n_joints * self.n_centers), [d[k] for k in self.extras]]

    def decode(self, x: np.ndarray) -> dict[str, Any]:
        """Controller parameters of one particle ``(dim,)`` (or a batch ``(P, dim)``)."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != self.dim or x.ndim > 2:
            raise ShapeError(f"a particle has {self.dim} coordinates, got shape {x.shape}.")
        nw = self.n_joints * self.n_centers
        out: dict[str, Any] = {
            "W0": x[..., :nw].reshape(*x.shape[:-1], self.n_joints, self.n_centers)
        }
        for k, name in enumerate(self.extras):
            v = x[..., nw + k]
            out[name] = v
        return out

    def params_for(self, x: np.ndarray) -> dict[str, Any]:
        """Plain controller keyword arguments of one particle (for a params file)."""
        p = dict(self.controller_params)
        dec = self.decode(np.asarray(x, dtype=float).ravel())
        p["W0"] = dec["W0"].tolist()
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
        kw: dict[str, Any] = {"W0": dec["W0"]}
        for name in ("a1", "a2"):
            if name in dec:
                kw[name] = np.repeat(dec[name][:, None], self.n_joints, axis=1)
        if "log10_gamma" in dec:
            kw["gamma"] = np.repeat(10.0 ** dec["log10_gamma"][:, None], self.n_joints, axis=1)
        if "width" in dec:
            kw["width"] = np.repeat(dec["width"][:, None], self.n_centers, axis=1)
        robot = self.robot
        ctrl = self._make_controller(robot, kw)
        ref = self.scenario.build_reference(robot)
        q0, dq0 = self.scenario.initial_state(robot, ref)
        return self.scenario.run(ctrl, robot=robot, batch=P, q0=q0, dq0=dq0, record_signals=False)

    def raw_scores(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(itae (P, n), tv (P, n), diverged (P,))`` of the particles ``X``."""
        from hoctl import metrics

        result = self._simulate(X)
        itae = metrics.itae(result)
        tv = metrics.tv_rate(result, self.late_start)
        return itae, tv, np.asarray(result.diverged, dtype=bool)

    @property
    def baseline(self) -> Evaluation:
        """The untuned controller's scores (computed once)."""
        if self._baseline is None:
            itae, tv, div = self.raw_scores(self.default_vector()[None, :])
            if div[0]:
                raise InvalidParameterError(
                    "the untuned controller diverges on the tuning scenario; "
                    "nothing to normalise by."
                )
            fit = np.array([self.n_joints * (1.0 + self.lam)])
            self._baseline = Evaluation(fit, div, itae, tv)
        return self._baseline

    def fitness_from_scores(self, itae, tv, diverged) -> np.ndarray:
        """The normalised fitness of raw scores (penalty for diverged runs)."""
        base = self.baseline
        with np.errstate(invalid="ignore", divide="ignore"):
            j = np.sum(itae / base.itae, axis=1) + self.lam * np.sum(tv / base.tv, axis=1)
        j = np.where(diverged | ~np.isfinite(j), DIVERGENCE_PENALTY, j)
        return j

    def evaluate(self, X: np.ndarray) -> Evaluation:
        """Score particles ``X`` ``(P, dim)`` with one batched simulation (in this process)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != self.dim:
            raise ShapeError(f"particles must have {self.dim} coordinates, got {X.shape}.")
        self.baseline  # noqa: B018 - computed before the batch, once
        itae, tv, div = self.raw_scores(X)
        return Evaluation(self.fitness_from_scores(itae, tv, div), div, itae, tv)

    # ------------------------------------------------------------------ identity
    def describe(self) -> dict[str, Any]:
        """Plain-data description (checkpoints, params files)."""
        from hoctl._io import jsonable

        return {
            "scenario": self.scenario.describe(),
            "controller": self.controller,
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
