"""The paper's improved particle swarm optimisation (IPSO): its options, step rules and functions.

Everything IPSO adds to standard PSO is here: the logistic (chaotic) initialisation, the adaptive
inertia forms, the acceleration schedules, the variance gate, the escape move and the global-best
mutation. :class:`IPSOOptions` holds the switches, :class:`IPSORules` (a
:class:`~hoctl.optim.options.PSORules` subclass) the steps the engine calls, :func:`ipso` and
:func:`ipso_batch` run it. The formulas are written out in ``docs/optim.md`` (section "IPSO
(IPSOOptions)"); how each departs from the printed paper is in ``docs/paper-mapping.md`` (§6).

The defaults (``IPSOOptions()``) are the variant that beats standard PSO on the paper's Table 2
functions; ``options=IPSOOptions.paper()`` runs the paper's IPSO read as literally as it stays
well-posed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.optim._driver import Callback, Objective, minimize, minimize_batch
from hoctl.optim._move import per_dimension
from hoctl.optim.options import (
    FitnessStats,
    PSOOptions,
    PSORules,
    check_choice,
    check_real,
    with_overrides,
)
from hoctl.optim.result import OptimizeResult

__all__ = ["IPSOOptions", "IPSORules", "ipso", "ipso_batch", "logistic_sequence"]

Inertia = Literal["linear", "adaptive", "aiwf", "literal"]
Acceleration = Literal["constant", "tvac", "literal"]

_INERTIAS = ("linear", "adaptive", "aiwf", "literal")
_ACCELERATIONS = ("constant", "tvac", "literal")

#: Logistic-map starting values closer than this to 0, 1/4, 1/2, 3/4 or 1 are redrawn.
_CHAOS_GUARD = 1e-3


@dataclass(frozen=True)
class IPSOOptions(PSOOptions):
    """The paper's improved PSO; every component can be switched on or off on its own.

    **Defaults.** ``IPSOOptions()`` is chaotic initialisation, the bounded adaptive inertia
    (``w`` in [0.4, 0.9]), *constant* ``c1 = c2 = 2`` (``acceleration="constant"``), the variance
    gate *always open* (``epsilon = inf``), *no* escape move (``escape=False``) and the global-best
    mutation (scale 0.5) at every iteration; velocity clamp and bounds as in :class:`PSOOptions`.
    Three of these depart from :meth:`paper`, because with the paper's values the swarm never
    contracts (time-varying ``c1 + c2 ~ 4.5`` lies outside PSO's stability region for
    ``w >= 0.4``), the gate never opens on the Table 2 functions (``delta2 >= 1/n`` whenever the
    fitness spread exceeds 1, and ``epsilon = 1e-2 < 1/n``) and the escape move, when it runs,
    collapses the swarm. Measured on the Table 2 protocol, :meth:`paper` loses to standard PSO's
    mean on all five functions and these defaults beat it on all five; ``c1 = c2 = 2`` are the
    values the paper itself lists in its simulation settings (``docs/optim.md`` has the numbers
    and the ablation, ``docs/paper-mapping.md`` §6 the deviation).

    :meth:`paper` is the paper's IPSO read as literally as it stays well-posed (time-varying
    accelerations 3 -> 1.6 and 1.5 -> 3.1, ``epsilon = 1e-2``, escape move on);
    :meth:`amended` is an alias of the defaults.

    Components (each independent; formulas in ``docs/optim.md``, section "IPSO (IPSOOptions)"):

    1. ``chaotic_init``: initial positions from the logistic map ``l <- 4 l (1 - l)`` (one chaotic
       sequence per dimension, ``l0 ~ U(0, 1)`` kept away from the map's fixed and pre-fixed
       points), ``x = lo + l (hi - lo)``. Off: uniform random positions.
    2. Group fitness variance ``delta2 = mean(((f_i - mean f) / F)^2)``,
       ``F = max(1, max_i |f_i - mean f|)``; the gated steps (escape, mutation) run when
       ``delta2 < epsilon``. ``epsilon = 0`` never opens the gate, ``epsilon = inf`` opens it at
       every iteration. Because the mean form gives ``delta2 >= 1/n`` whenever ``F > 1``, a
       finite ``epsilon`` only matters below ``1/n``.
    3. ``inertia``: ``"adaptive"`` (bounded form of the paper's adaptive weight) gives particle
       ``i`` ``w_i = clip(w_min + (w_max - w_min)/2 phi_i + xi r_i (w_max - w_min), w_min,
       w_max)`` with ``phi_i = clip((f_i - mean f) / max(|mean f|, 1e-12), -1, 1)``,
       ``xi = (T - t) / T``, ``r_i ~ U(0, 1)``; ``"aiwf"`` is Liu et al.'s adaptive inertia
       weight factor (``w_min + (w_max - w_min)(f_i - f_min)/(mean f - f_min)`` for particles no
       worse than the mean, ``w_max`` otherwise); ``"literal"`` is the paper's printed form
       without the clips (unbounded, for the ablation only); ``"linear"`` is the standard
       schedule.
    4. ``acceleration``: ``"constant"`` uses ``c1``, ``c2``; ``"tvac"`` is
       ``c1 = c1_start + c1_change t/T``, ``c2 = c2_start + c2_change t/T`` (3 -> 1.6 and
       1.5 -> 3.1, Ratnaweera's direction); ``"literal"`` uses ``(T - t)/T`` instead of ``t/T``
       as printed in the paper (runs the other way).
    5. ``escape``: when the gate is open, the position update of that iteration is the paper's
       ``x <- x + r (g - x)`` (``r`` per particle and dimension) instead of the velocity move;
       velocities are kept for the next iteration. ``mutation``: when the gate is open, the global
       best is mutated ``g' = clip(g (1 + mutation_scale eta))``, ``eta ~ N(0, I)`` (Lü & Hou),
       evaluated together with the swarm, and kept only if strictly better.

    Attributes:
        chaotic_init: Logistic-map initialisation (default on).
        inertia: ``"adaptive"`` (default), ``"aiwf"``, ``"literal"`` or ``"linear"``.
        acceleration: ``"constant"`` (default), ``"tvac"`` (:meth:`paper`) or ``"literal"``.
        c1_start: ``c1`` at ``t = 0`` for ``"tvac"`` (``"literal"``: at ``t = T``).
        c2_start: ``c2`` at ``t = 0`` for ``"tvac"``.
        c1_change: Total change of ``c1`` over the run.
        c2_change: Total change of ``c2`` over the run.
        epsilon: Gate threshold on ``delta2`` (``>= 0``, may be ``inf``; default ``inf``,
            :meth:`paper` ``1e-2``).
        escape: Escape position update while the gate is open (default off, on in
            :meth:`paper`).
        mutation: Global-best mutation while the gate is open (default on).
        mutation_scale: Relative standard deviation of the mutation.
    """

    chaotic_init: bool = True
    inertia: Inertia = "adaptive"
    acceleration: Acceleration = "constant"
    c1_start: float = 3.0
    c2_start: float = 1.5
    c1_change: float = -1.4
    c2_change: float = 1.6
    epsilon: float = math.inf
    escape: bool = False
    mutation: bool = True
    mutation_scale: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("chaotic_init", "escape", "mutation"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(f"`{name}` must be True or False")
        check_choice("inertia", self.inertia, _INERTIAS)
        check_choice("acceleration", self.acceleration, _ACCELERATIONS)
        check_real("c1_start", self.c1_start)
        check_real("c2_start", self.c2_start)
        check_real("c1_change", self.c1_change)
        check_real("c2_change", self.c2_change)
        if self.acceleration != "constant":
            for which in ("c1", "c2"):
                start = getattr(self, f"{which}_start")
                end = start + getattr(self, f"{which}_change")
                if min(start, end) < 0:
                    raise InvalidParameterError(
                        f"`{which}` would become negative ({start} -> {end}); "
                        f"choose `{which}_start` and `{which}_change` with both ends >= 0"
                    )
        check_real("epsilon", self.epsilon, low=0.0, allow_inf=True)
        check_real("mutation_scale", self.mutation_scale, low=0.0, low_open=True)

    @property
    def method(self) -> str:
        return "ipso"

    def accelerations(self, t: int, T: int) -> tuple[float, float]:
        """``(c1, c2)`` at iteration ``t`` of ``T`` for the chosen ``acceleration`` form."""
        if self.acceleration == "constant":
            return self.c1, self.c2
        k = t / T if self.acceleration == "tvac" else (T - t) / T
        return self.c1_start + self.c1_change * k, self.c2_start + self.c2_change * k

    def make_rules(self, gens, n_particles, dim, lo, hi) -> IPSORules:
        """:class:`IPSORules` for one swarm (arguments as :meth:`PSOOptions.make_rules`)."""
        return IPSORules(self, gens, n_particles, dim, lo, hi)

    @classmethod
    def paper(cls, **overrides: Any) -> IPSOOptions:
        """The paper's IPSO read as literally as it stays well-posed.

        Time-varying accelerations ``c1 = 3 - 1.4 t/T`` (3 -> 1.6) and ``c2 = 1.5 + 1.6 t/T``
        (1.5 -> 3.1), the variance gate at ``epsilon = 1e-2``, the escape move on, bounded
        adaptive inertia (``w`` in [0.4, 0.9]), plus the global-best mutation (scale 0.5) while
        the gate is open; chaotic initialisation, velocity clamp and bounds as in the defaults.
        It differs from ``IPSOOptions()`` in ``acceleration="tvac"``, ``epsilon=1e-2`` and
        ``escape=True``. Keyword arguments override fields (``IPSOOptions.paper(escape=False)``).
        Measured on the Table 2 protocol, this variant loses to standard PSO on all five
        functions (``docs/optim.md``); it is kept for comparison and for the ablation.
        """
        preset = cls(acceleration="tvac", epsilon=1e-2, escape=True)
        return with_overrides(preset, overrides)

    @classmethod
    def amended(cls, **overrides: Any) -> IPSOOptions:
        """Alias of ``IPSOOptions(**overrides)``: the defaults are the amended variant (constant
        ``c1 = c2 = 2``, gate always open, no escape move)."""
        return with_overrides(cls(), overrides)


class IPSORules(PSORules):
    """IPSO's step rules: what :class:`IPSOOptions` switches on, as hooks of the engine.

    Overrides :meth:`initial_positions` (logistic map), :meth:`inertia` (adaptive forms),
    :meth:`gate` (``delta2 < epsilon``), :meth:`gated_move` (escape) and
    :meth:`gated_candidates` (global-best mutation); the accelerations come from
    :meth:`IPSOOptions.accelerations`. Within a move each run draws its uniform block first, then
    (gate open) the escape move's ``r``, then the mutation's ``eta``.

    Arguments as :class:`~hoctl.optim.options.PSORules`, with ``options`` an :class:`IPSOOptions`.
    """

    options: IPSOOptions

    def __init__(self, options: IPSOOptions, gens, n_particles, dim, lo, hi) -> None:
        super().__init__(options, gens, n_particles, dim, lo, hi)
        self.inertia_draws = 1 if options.inertia in ("adaptive", "literal") else 0
        self._escape_u = np.empty((n_particles, dim))
        self._eta = np.empty((len(self.gens), dim))
        # One bound method and one output row per run: the mutation draws, in run order.
        self._normal_draws = [(g.standard_normal, self._eta[r]) for r, g in enumerate(self.gens)]
        self._lo_d, self._hi_d = per_dimension(lo, dim), per_dimension(hi, dim)

    def initial_positions(self, gen: np.random.Generator, n: int, d: int) -> np.ndarray:
        """The logistic sequence of :func:`logistic_sequence` (``chaotic_init``), else uniform."""
        if self.options.chaotic_init:
            return logistic_sequence(gen, n, d)
        return super().initial_positions(gen, n, d)

    def inertia(self, t, T, f, stats: FitnessStats, u) -> float | np.ndarray:
        """The chosen ``inertia`` form: a float (``"linear"``) or ``(R, n, 1)`` per particle."""
        o = self.options
        if o.inertia == "linear":
            return super().inertia(t, T, f, stats, u)
        fbar, fin, _ = stats
        if o.inertia == "adaptive" and self._k is not None:
            w = np.empty(f.shape)
            self._k.adaptive_inertia(f, fbar, u, o.w_min, o.w_max, (T - t) / T, w)
            return w[..., None]
        fbar = np.where(np.isfinite(fbar), fbar, 0.0)[:, None]
        span = o.w_max - o.w_min
        xi = (T - t) / T
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            if o.inertia == "adaptive":
                phi = np.clip((f - fbar) / np.maximum(np.abs(fbar), 1e-12), -1.0, 1.0)
                w = np.clip(o.w_min + 0.5 * span * phi + xi * u * span, o.w_min, o.w_max)
            elif o.inertia == "literal":
                den = np.where(np.abs(fbar) < 1e-12, np.copysign(1e-12, fbar), fbar)
                w = o.w_min + 0.5 * span * (f - fbar) / den + xi * u * span
                w = np.where(np.isfinite(w), w, o.w_max)
            else:  # "aiwf"
                fmin = np.where(fin, f, np.inf).min(axis=1, keepdims=True)
                den = fbar - fmin
                ratio = np.where(den > 0, (f - fmin) / np.where(den > 0, den, 1.0), 0.0)
                w = np.where(f <= fbar, o.w_min + span * ratio, o.w_max)
        return w[..., None]

    def gate(self, stats: FitnessStats) -> np.ndarray:
        """The variance gate: open where ``delta2 < epsilon``."""
        return stats.delta2 < self.options.epsilon

    def gated_move(self, runs, x, v, gbest, xn, vn) -> None:
        """The escape move ``x <- x + r (g - x)`` (``escape``), replacing this iteration's velocity
        move of the gated runs; their velocities are kept."""
        if not self.options.escape:
            return
        re = self._escape_u
        for r in runs:
            self.gens[r].random(out=re)
            np.subtract(gbest[r], x[r], out=xn[r])
            xn[r] *= re
            xn[r] += x[r]
            vn[r] = v[r]

    def gated_candidates(self, runs, gbest, out) -> np.ndarray | None:
        """The global-best mutation ``g' = clip(g (1 + mutation_scale eta))`` (``mutation``)."""
        o = self.options
        if not o.mutation:
            return None
        k = runs.size
        if k == len(self.gens):
            for draw, row in self._normal_draws:
                draw(out=row)
            if self._k is not None:
                self._k.mutate(self._eta, o.mutation_scale, gbest, self._lo_d, self._hi_d, out)
                return runs
            np.multiply(self._eta, o.mutation_scale, out=out)
            out += 1.0
            out *= gbest
        else:
            eta = self._eta[:k]
            for j, r in enumerate(runs):
                self.gens[r].standard_normal(out=eta[j])
            np.multiply(eta, o.mutation_scale, out=out)
            out += 1.0
            out *= gbest[runs]
        np.clip(out, self.lo, self.hi, out=out)
        return runs


def logistic_sequence(gen: np.random.Generator, n: int, d: int) -> np.ndarray:
    """``(n, d)`` values of the logistic map ``l <- 4 l (1 - l)``, one sequence per dimension.

    ``l0 ~ U(0, 1)`` per dimension, redrawn while within 1e-3 of 0, 1/4, 1/2, 3/4 or 1 (the map's
    fixed and pre-fixed points); particle ``k`` takes the ``k``-th value.
    """
    lam = gen.random(d)
    special = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    while True:
        near = (np.abs(lam[:, None] - special) < _CHAOS_GUARD).any(axis=1)
        if not near.any():
            break
        lam[near] = gen.random(int(near.sum()))
    out = np.empty((n, d))
    for i in range(n):
        out[i] = lam
        lam = 4.0 * lam * (1.0 - lam)
    return out


def ipso(
    fun: Objective,
    bounds,
    *,
    n_particles: int = 50,
    max_iter: int = 200,
    rng=None,
    callback: Callback | None = None,
    options: IPSOOptions | None = None,
    **overrides: Any,
) -> OptimizeResult:
    """Minimise ``fun`` over a box with the improved PSO of Zhang et al. (2022).

    Components, each switchable through :class:`IPSOOptions` or a keyword: chaotic logistic
    initialisation (``chaotic_init``), adaptive inertia weight (``inertia``), the accelerations
    (``acceleration``: constant or time-varying), and, while the group fitness variance
    ``delta2`` is below ``epsilon``, the escape move (``escape``) and the global-best mutation
    (``mutation``). Velocity clamping and boundary handling as in :func:`~hoctl.optim.pso`.

    Defaults: chaotic initialisation, bounded adaptive inertia, constant ``c1 = c2 = 2``, the gate
    always open (``epsilon = inf``) with the global-best mutation at every iteration, no escape
    move. This departs from the paper, whose time-varying accelerations keep the swarm from
    contracting and whose gate never opens on the Table 2 functions (``docs/optim.md``);
    ``options=IPSOOptions.paper()`` is the paper's IPSO read as literally as it stays well-posed
    (time-varying accelerations, ``epsilon = 1e-2``, escape move).

    Args:
        fun: Vectorised objective ``(m, dim) -> (m,)`` (read-only input). ``m`` is
            ``n_particles``, or ``n_particles + 1`` at iterations whose gate is open with
            ``mutation`` on (the last row is the mutated global best).
        bounds: Search box, ``(dim, 2)`` rows ``[lo, hi]`` (or ``scipy.optimize.Bounds``).
        n_particles: Swarm size (``>= 2``).
        max_iter: Iterations (``>= 1``).
        rng: Seed or ``numpy.random.Generator``; the same seed gives the same result.
        callback: ``callback(intermediate_result)`` after every iteration; return ``True`` to
            stop.
        options: :class:`IPSOOptions` (default ``IPSOOptions()``; e.g. ``IPSOOptions.paper()``);
            keyword arguments override its fields (``ipso(f, b, epsilon=0.0)``).

    Returns:
        :class:`OptimizeResult` (``n_escapes`` counts the iterations with the gate open).

    Raises:
        InvalidParameterError: ``lo >= hi``, ``n_particles < 2``, ``max_iter < 1``, bad options.
        ShapeError: malformed bounds, or ``fun`` not returning one value per row.

    Example:
        >>> from hoctl.optim import IPSOOptions, ipso, sphere
        >>> res = ipso(sphere, [(-5, 5)] * 3, rng=0)
        >>> bool(res.fun < 1e-6)
        True
        >>> paper = ipso(sphere, [(-5, 5)] * 3, rng=0, options=IPSOOptions.paper())
    """
    return minimize(
        IPSOOptions, options, overrides, fun, bounds, n_particles, max_iter, rng, callback
    )


def ipso_batch(
    fun: Objective,
    bounds,
    rngs: Sequence,
    *,
    n_particles: int = 50,
    max_iter: int = 200,
    options: IPSOOptions | None = None,
    **overrides: Any,
) -> list[OptimizeResult]:
    """``len(rngs)`` independent :func:`ipso` runs computed together as one array computation.

    Run ``r`` gives exactly ``ipso(fun, bounds, rng=rngs[r], ...)`` (for an objective that treats
    rows independently). ``fun`` is called once per iteration with the swarms' rows stacked
    run-major, followed by one mutated global best per run whose gate is open (with the defaults:
    every run, every iteration).

    Args:
        fun: Vectorised objective ``(m, dim) -> (m,)`` with ``m = len(rngs) * n_particles + k``:
            the runs' rows, then one mutated global best for each of the ``k`` runs whose gate is
            open.
        bounds: Search box, ``(dim, 2)`` rows ``[lo, hi]``.
        rngs: One seed or ``Generator`` per run; run ``r`` equals ``ipso(..., rng=rngs[r])``.
        n_particles: Particles per run (``>= 2``).
        max_iter: Iterations (``>= 1``).
        options: :class:`IPSOOptions` (default ``IPSOOptions()``); keyword arguments override its
            fields.

    Returns:
        ``len(rngs)`` :class:`OptimizeResult` objects, in the order of ``rngs`` (without
        ``state``).
    """
    return minimize_batch(IPSOOptions, options, overrides, fun, bounds, rngs, n_particles, max_iter)
