"""The swarm engine: R independent particle swarms advanced in lock-step.

One :class:`Swarm` holds ``R >= 1`` independent swarms (``R = 1`` behind the single-run
functions such as :func:`~hoctl.optim.pso`). Every run has its own random generator and draws
from it in the same order whatever ``R`` is, and every computation is independent per run, so
run ``r`` of a batch is bit-identical to the same run alone. The objective of a batch is
evaluated once per iteration on the rows of all runs stacked (run-major).

The engine does what every variant shares (ask/tell, row buffers, the velocity update
``v' = w v + c1 r1 (p - x) + c2 r2 (g - x)`` and its clamp, boundaries, bests, fitness statistics,
history); the rest comes from the rules the options build (:meth:`PSOOptions.make_rules`, hooks on
:class:`~hoctl.optim.options.PSORules`): initial positions, inertia, accelerations, gated steps.

Stepping protocol (ask/tell)::

    swarm = Swarm(bounds, options=PSOOptions(), rng=1)
    while not swarm.done:
        rows = swarm.ask()          # (m, dim), read-only
        swarm.tell(fun(rows))       # (m,)
    result = swarm.result()

The first ``ask`` returns the initial swarm; every later one returns the moved swarm of the next
iteration, followed by one candidate global best for each run whose rules propose one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.optim._inputs import as_bounds, check_count, evaluate
from hoctl.optim._move import move, passes, per_dimension, settle, wanted
from hoctl.optim.options import FitnessStats, PSOOptions, PSORules
from hoctl.optim.result import History, OptimizeResult
from hoctl.optim.state import SwarmState, check_state, generator_from_state

__all__ = ["Swarm", "as_bounds", "evaluate"]


@dataclass
class _Pending:
    kind: str  # "init" or "move"
    rows: np.ndarray  # (m, d)
    gate: np.ndarray | None = None  # (R,) bool: runs whose gated steps ran
    candidate_runs: np.ndarray | None = None  # indices of runs with a candidate global best row
    candidates: np.ndarray | None = None  # (k, d)
    diversity: np.ndarray | None = None  # (R,) of the proposed swarm


def _readonly(a: np.ndarray) -> np.ndarray:
    view = a.view()
    view.flags.writeable = False
    return view


class Swarm:
    """R independent particle swarms advanced in lock-step, running the rules of ``options``.

    Args:
        bounds: Search box, ``(dim, 2)`` rows ``[lo, hi]`` (or ``scipy.optimize.Bounds``).
        n_particles: Particles per swarm (``>= 2``).
        max_iter: Iterations (``>= 1``); the time-varying schedules run over this horizon.
        options: :class:`PSOOptions` (standard PSO, the default) or a subclass of it; its
            :meth:`~PSOOptions.make_rules` gives the step rules the swarm runs.
        rng: Seed or ``Generator`` of a single swarm (``np.random.default_rng(rng)``).
        rngs: One seed or ``Generator`` per swarm, for a batch; excludes ``rng``.

    Raises:
        InvalidParameterError: bad counts, options or ``lo >= hi``.
        ShapeError: malformed bounds.
    """

    def __init__(
        self,
        bounds,
        *,
        n_particles: int = 50,
        max_iter: int = 200,
        options: PSOOptions | None = None,
        rng=None,
        rngs: Iterable | None = None,
    ) -> None:
        options = PSOOptions() if options is None else options
        if not isinstance(options, PSOOptions):
            raise InvalidParameterError(
                "`options` must be a PSOOptions or an instance of a subclass of it, got "
                f"{type(options).__name__}"
            )
        b = as_bounds(bounds)
        n = check_count("n_particles", n_particles, 2)
        max_iter = check_count("max_iter", max_iter, 1)
        if rngs is not None:
            if rng is not None:
                raise InvalidParameterError("pass either `rng` (one swarm) or `rngs` (a batch)")
            try:
                items = [] if isinstance(rngs, (str, bytes)) else list(rngs)
            except TypeError:
                items = []
            if not items:
                raise InvalidParameterError(
                    "`rngs` must be a non-empty sequence with one seed or Generator per run"
                )
            gens = [np.random.default_rng(r) for r in items]
            if len({id(g) for g in gens}) != len(gens):
                raise InvalidParameterError(
                    "`rngs` contains the same Generator twice; give every run its own"
                )
        else:
            gens = [np.random.default_rng(rng)]
        d = b.shape[0]
        lo, hi = b[:, 0], b[:, 1]
        width = hi - lo
        rules = self._make_rules(options, gens, n, b)
        xs, vs = [], []
        for g in gens:
            lam = rules.initial_positions(g, n, d)
            xs.append(np.clip(lo + lam * width, lo, hi))
            vs.append((2.0 * g.random((n, d)) - 1.0) * (options.init_velocity * width))
        R = len(gens)
        nan_hist = np.full((R, max_iter + 1), np.nan)
        state = SwarmState(
            options=options,
            max_iter=max_iter,
            nit=0,
            started=False,
            stopped=False,
            bounds=b,
            x=np.stack(xs),
            v=np.stack(vs),
            f=np.full((R, n), np.inf),
            pbest_x=np.stack(xs),
            pbest_f=np.full((R, n), np.inf),
            gbest_x=np.stack([x[0] for x in xs]),
            gbest_f=np.full(R, np.inf),
            nfev=np.zeros(R, dtype=np.int64),
            n_nonfinite=np.zeros(R, dtype=np.int64),
            n_escapes=np.zeros(R, dtype=np.int64),
            hist_best=nan_hist.copy(),
            hist_mean=nan_hist.copy(),
            hist_diversity=nan_hist.copy(),
            hist_delta2=nan_hist.copy(),
            hist_escaped=np.zeros((R, max_iter + 1), dtype=bool),
        )
        self._attach(state, gens, rules)

    # ------------------------------------------------------------------ construction helpers
    @staticmethod
    def _make_rules(options: PSOOptions, gens: list, n: int, bounds: np.ndarray) -> PSORules:
        lo, hi = _compact(bounds[:, 0]), _compact(bounds[:, 1])
        rules = options.make_rules(gens, n, bounds.shape[0], lo, hi)
        if not isinstance(rules, PSORules):
            raise InvalidParameterError(
                f"{type(options).__name__}.make_rules() must return a PSORules, got "
                f"{type(rules).__name__}"
            )
        return rules

    def _attach(
        self, state: SwarmState, gens: list[np.random.Generator], rules: PSORules | None = None
    ) -> None:
        self._s = state
        self._gens = gens
        self._pending: _Pending | None = None
        self._stats = None
        o = state.options
        R, n, d = state.x.shape
        self._rules = self._make_rules(o, gens, n, state.bounds) if rules is None else rules
        lo, hi = state.bounds[:, 0], state.bounds[:, 1]
        width = hi - lo
        # Per-dimension constants collapse to scalars when every dimension has the same box
        # (3-4 times faster element-wise operations than broadcasting a (dim,) array).
        self._lo, self._hi = _compact(lo), _compact(hi)
        self._width = _compact(width)
        self._inv_width = _compact(1.0 / width)
        self._vmax = None if o.velocity_clamp is None else _compact(o.velocity_clamp * width)
        self._n_inertia_draws = n * int(self._rules.inertia_draws)
        self._neg_vmax = None if self._vmax is None else -self._vmax
        self._ar = np.arange(R)
        # Positions live in (R n + R, d) row buffers: the first R n rows are the swarm, the last
        # R rows hold the candidate global bests, so the objective's rows need no concatenation.
        # The current positions and the proposal swap buffers on every commit.
        self._rows_cur = np.empty((R * n + R, d))
        self._rows_new = np.empty((R * n + R, d))
        self._rows_cur[: R * n] = state.x.reshape(R * n, d)
        state.x = self._rows_cur[: R * n].reshape(R, n, d)
        self._xbuf = self._rows_new[: R * n].reshape(R, n, d)
        state.pbest_x = np.ascontiguousarray(state.pbest_x)
        # A particle's d coordinates as one opaque element: copying whole rows under an (R, n)
        # mask is then a contiguous masked copy instead of a broadcast (R, n, 1) mask.
        self._row_dtype = np.dtype((np.void, d * state.x.itemsize))
        self._pbest_rows = state.pbest_x.view(self._row_dtype).reshape(R, n)
        self._vbuf = np.empty((R, n, d))
        self._tmp = np.empty((R, n, d))
        self._mask = np.empty((R, n, d), dtype=bool)
        self._mask2 = np.empty((R, n, d), dtype=bool)
        self._ubuf = np.empty((R, 2 * n * d + self._n_inertia_draws))
        # One bound method and one output row per run: the draws of a move, in run order.
        self._draws = [(g.random, self._ubuf[r]) for r, g in enumerate(gens)]
        # The compiled bookkeeping (None: the NumPy forms), with its (d,) bounds and scratch.
        # The compiled passes when the run is long enough to repay Numba's start-up (None: the
        # NumPy forms; the numbers are the same).
        self._compiled = wanted(R * n * d * max(1, state.max_iter - state.nit))
        self._k = passes(self._compiled)
        self._rules.use_passes(self._k)
        self._lo_d, self._hi_d = per_dimension(self._lo, d), per_dimension(self._hi, d)
        self._inv_width_d = per_dimension(self._inv_width, d)
        self._vmax_d = None if self._vmax is None else per_dimension(self._vmax, d)
        self._squares = np.empty(n)
        self._no_runs, self._no_rows = np.empty(0, dtype=np.intp), np.empty((0, d))

    @classmethod
    def from_state(cls, state: SwarmState) -> Swarm:
        """Continue from a :class:`SwarmState` (the state is copied, never modified)."""
        if not isinstance(state, SwarmState):
            raise InvalidParameterError(f"expected a SwarmState, got {type(state).__name__}")
        s = state.copy()
        try:  # once, at entry: the compiled passes index these arrays without bounds checks
            check_state(s)
        except ValueError as e:
            raise ShapeError(f"inconsistent swarm state: {e}; was it edited by hand?") from None
        obj = cls.__new__(cls)
        obj._attach(s, [generator_from_state(st) for st in s.rng_states])
        return obj

    # ------------------------------------------------------------------ public properties
    @property
    def n_runs(self) -> int:
        return self._s.n_runs

    @property
    def nit(self) -> int:
        """Iterations done."""
        return self._s.nit

    @property
    def done(self) -> bool:
        """``max_iter`` iterations done, or stopped."""
        return self._s.stopped or self._s.nit >= self._s.max_iter

    @property
    def options(self) -> PSOOptions:
        return self._s.options

    @property
    def rules(self) -> PSORules:
        """The step rules this swarm runs (built by ``options.make_rules``)."""
        return self._rules

    @property
    def state(self) -> SwarmState:
        """A copy of the complete state (positions, velocities, bests, counters, rng states).

        Raises:
            InvalidParameterError: between an :meth:`ask` of a move and its :meth:`tell` (the
                random numbers of that move are already drawn).
        """
        if self._pending is not None and self._pending.kind == "move":
            raise InvalidParameterError(
                "the state is defined between iterations only: call tell() with the values of "
                "the pending ask() first"
            )
        s = self._s
        s.rng_states = [g.bit_generator.state for g in self._gens]
        return s.copy()

    def stop(self) -> None:
        """Mark the run as stopped (what a callback returning ``True`` does)."""
        self._pending = None
        self._s.stopped = True

    # ------------------------------------------------------------------ ask / tell
    def ask(self) -> np.ndarray:
        """Rows to evaluate next, shape ``(m, dim)`` (read-only); the same until :meth:`tell`.

        Raises:
            InvalidParameterError: the run is already done.
        """
        if self._pending is None:
            if self.done:
                raise InvalidParameterError(
                    f"the swarm is done ({self._s.nit} of {self._s.max_iter} iterations"
                    f"{', stopped' if self._s.stopped else ''}); read result() instead"
                )
            if not self._s.started:
                R, n, d = self._s.x.shape
                self._pending = _Pending("init", self._s.x.reshape(R * n, d))
            else:
                self._pending = self._propose()
        return _readonly(self._pending.rows)

    def tell(self, values) -> None:
        """Give the objective values of the rows of the last :meth:`ask`.

        Non-finite values (``nan``, ``+-inf``) are treated as ``+inf`` and counted.

        Raises:
            InvalidParameterError: no pending :meth:`ask`.
            ShapeError: ``values`` is not one number per row.
        """
        p = self._pending
        if p is None:
            raise InvalidParameterError("tell() without a pending ask(): call ask() first")
        vals = np.asarray(values, dtype=float)
        m = p.rows.shape[0]
        if vals.shape != (m,):
            raise ShapeError(f"expected {m} objective values (shape ({m},)), got {vals.shape}")
        s = self._s
        R, n = s.f.shape
        raw = vals
        if p.kind == "move" and self._k is not None:  # the kernel reads the raw values
            bad = None
        else:
            bad = ~np.isfinite(vals)
        if bad is not None and bad.any():
            vals = np.where(bad, np.inf, vals)
            s.n_nonfinite += bad[: R * n].reshape(R, n).sum(axis=1)
            if p.candidate_runs is not None:
                np.add.at(s.n_nonfinite, p.candidate_runs, bad[R * n :])
        fx = vals[: R * n].reshape(R, n)
        if p.kind == "init":
            s.f[...] = fx
            s.pbest_x[...] = s.x
            s.pbest_f[...] = fx
            i = np.argmin(fx, axis=1)
            s.gbest_f[...] = fx[self._ar, i]
            s.gbest_x[...] = s.x[self._ar, i]
            s.nfev += n
            s.started = True
            self._record(0, np.zeros(R, dtype=bool))
        elif self._k is not None:  # the same commit, compiled
            self._xbuf, s.x = s.x, self._xbuf
            self._rows_cur, self._rows_new = self._rows_new, self._rows_cur
            self._vbuf, s.v = s.v, self._vbuf
            runs = self._no_runs if p.candidate_runs is None else p.candidate_runs
            rows = self._no_rows if p.candidates is None else p.candidates
            self._k.commit(raw, s.f, s.pbest_f, s.pbest_x, s.x, s.gbest_f, s.gbest_x, s.nfev,
                           s.n_nonfinite, runs, rows)  # fmt: skip
            s.n_escapes += p.gate
            s.nit += 1
            self._record(s.nit, p.gate, p.diversity)
        else:
            # Commit the move: the proposal buffers become the current swarm.
            self._xbuf, s.x = s.x, self._xbuf
            self._rows_cur, self._rows_new = self._rows_new, self._rows_cur
            self._vbuf, s.v = s.v, self._vbuf
            s.f[...] = fx
            better = fx < s.pbest_f
            np.copyto(self._pbest_rows, s.x.view(self._row_dtype).reshape(R, n), where=better)
            np.copyto(s.pbest_f, fx, where=better)
            i = np.argmin(s.pbest_f, axis=1)
            cand = s.pbest_f[self._ar, i]
            upd = cand < s.gbest_f
            if upd.any():
                s.gbest_f[upd] = cand[upd]
                s.gbest_x[upd] = s.pbest_x[self._ar[upd], i[upd]]
            s.nfev += n
            if p.candidate_runs is not None:
                cvals = vals[R * n :]
                s.nfev[p.candidate_runs] += 1
                keep = cvals < s.gbest_f[p.candidate_runs]
                runs = p.candidate_runs[keep]
                s.gbest_f[runs] = cvals[keep]
                s.gbest_x[runs] = p.candidates[keep]
            s.n_escapes += p.gate
            s.nit += 1
            self._record(s.nit, p.gate, p.diversity)
        self._pending = None

    def step(self, fun: Callable[[np.ndarray], np.ndarray]) -> None:
        """One :meth:`ask`/:meth:`tell` round with ``fun`` (the first round evaluates the
        initial swarm)."""
        rows = self.ask()
        self.tell(evaluate(fun, rows))

    def run(self, fun: Callable[[np.ndarray], np.ndarray]) -> Swarm:
        """Step until done; returns ``self``."""
        while not self.done:
            self.step(fun)
        return self

    # ------------------------------------------------------------------ results
    def result(self, run: int = 0, *, with_state: bool = True) -> OptimizeResult:
        """The result of run ``run`` so far (``state`` included unless ``with_state=False``)."""
        s = self._s
        if not -s.n_runs <= run < s.n_runs:
            raise InvalidParameterError(f"run index {run} out of range for {s.n_runs} run(s)")
        k = s.nit + 1 if s.started else 0
        fun = float(s.gbest_f[run])
        if s.stopped:
            status, message = 1, "stopped by the callback"
        elif s.nit >= s.max_iter:
            status, message = 0, "maximum number of iterations reached"
        else:
            status, message = 2, "in progress"
        history = History(
            best=s.hist_best[run, :k].copy(),
            mean=s.hist_mean[run, :k].copy(),
            diversity=s.hist_diversity[run, :k].copy(),
            delta2=s.hist_delta2[run, :k].copy(),
            escaped=s.hist_escaped[run, :k].copy(),
        )
        state = self.state.select(run) if with_state and self._pending is None else None
        return OptimizeResult(
            x=s.gbest_x[run].copy(),
            fun=fun,
            nit=int(s.nit),
            nfev=int(s.nfev[run]),
            n_nonfinite=int(s.n_nonfinite[run]),
            n_escapes=int(s.n_escapes[run]),
            success=bool(np.isfinite(fun)),
            status=status,
            message=message,
            method=s.options.method,
            history=history,
            state=state,
        )

    def results(self, *, with_state: bool = False) -> list[OptimizeResult]:
        """The result of every run."""
        return [self.result(r, with_state=with_state) for r in range(self.n_runs)]

    # ------------------------------------------------------------------ internals
    def _fitness_stats(self, f: np.ndarray) -> FitnessStats:
        """Mean of the finite values ``(R,)``, their mask, and the group fitness variance
        ``delta2 = (1/n) sum(((f_i - mean f) / F)^2)``, ``F = max(1, max_i |f_i - mean f|)``,
        ``(R,)`` (over the finite values)."""
        if self._k is not None:
            R, n = f.shape
            mean, fin, delta2 = np.empty(R), np.empty((R, n), dtype=bool), np.empty(R)
            if self._k.fitness_stats(f, mean, fin, delta2, self._squares):
                return FitnessStats(mean, fin, delta2)
        fin = np.isfinite(f)
        n = f.shape[1]
        if fin.all():  # the usual case, without masks
            fbar = f.sum(axis=1) / n
            dev = f - fbar[:, None]
            z = dev / np.maximum(1.0, np.abs(dev).max(axis=1))[:, None]
            return FitnessStats(fbar, fin, (z * z).sum(axis=1) / n)
        cnt = fin.sum(axis=1)
        fbar = np.where(fin, f, 0.0).sum(axis=1) / np.maximum(cnt, 1)
        dev = np.where(fin, f - fbar[:, None], 0.0)
        z = dev / np.maximum(1.0, np.abs(dev).max(axis=1))[:, None]
        delta2 = (z * z).sum(axis=1) / np.maximum(cnt, 1)
        none = cnt == 0
        fbar[none] = np.nan
        delta2[none] = np.nan
        return FitnessStats(fbar, fin, delta2)

    def _current_stats(self) -> FitnessStats:
        """:meth:`_fitness_stats` of the current fitness, computed once per iteration."""
        key = (self._s.nit, self._s.started)
        if self._stats is None or self._stats[0] != key:
            self._stats = (key, self._fitness_stats(self._s.f))
        return self._stats[1]

    def _diversity(self, x: np.ndarray) -> np.ndarray:
        """RMS distance of the particles from their centre, in box widths, ``(R,)`` (NumPy
        sums, whose order the compiled pass follows)."""
        R, n, d = x.shape
        z = self._tmp
        centre = x.sum(axis=1) / n
        np.subtract(x, centre[:, None, :], out=z)
        z *= self._inv_width
        z2 = z.reshape(R, n * d)
        return np.sqrt((z2 * z2).sum(axis=1) / (n * d))

    def _record(self, t: int, gate: np.ndarray, diversity: np.ndarray | None = None) -> None:
        s = self._s
        mean, _, delta2 = self._current_stats()
        if self._k is not None:
            div = self._diversity(s.x) if diversity is None else diversity
            self._k.record(t, s.gbest_f, mean, div, delta2, gate, s.hist_best, s.hist_mean,
                           s.hist_diversity, s.hist_delta2, s.hist_escaped)  # fmt: skip
            return
        s.hist_best[:, t] = s.gbest_f
        s.hist_mean[:, t] = mean
        s.hist_diversity[:, t] = self._diversity(s.x) if diversity is None else diversity
        s.hist_delta2[:, t] = delta2
        s.hist_escaped[:, t] = gate

    def _propose(self) -> _Pending:
        """The next move, calling the rules' hooks in the order given on :class:`PSORules`."""
        s, rules = self._s, self._rules
        R, n, d = s.x.shape
        nd = n * d
        t, T = s.nit, s.max_iter
        c1, c2 = rules.accelerations(t, T)
        for draw, row in self._draws:
            draw(out=row)
        u = self._ubuf
        r1 = u[:, :nd].reshape(R, n, d)
        r2 = u[:, nd : 2 * nd].reshape(R, n, d)
        stats = self._current_stats()
        w = rules.inertia(t, T, s.f, stats, u[:, 2 * nd :] if self._n_inertia_draws else None)
        x, v, gbest = s.x, s.v, s.gbest_x
        xn, vn, tmp = self._xbuf, self._vbuf, self._tmp
        # v' = w v + c1 r1 (p - x) + c2 r2 (g - x), clamped; x' = x + v' (compiled when it can)
        vmax = self._vmax if self._k is None else self._vmax_d
        move(x, v, s.pbest_x, gbest, r1, r2, c1, c2, w, vmax, self._neg_vmax, xn, vn, tmp,
             self._compiled)  # fmt: skip

        gate = self._gate(rules.gate(stats), R)
        runs = np.flatnonzero(gate) if gate.any() else None
        if runs is not None:
            rules.gated_move(runs, x, v, gbest, xn, vn)
        reflect = self._s.options.boundary != "clip"
        diversity = settle(xn, vn, self._lo_d, self._hi_d, reflect, self._inv_width_d,
                           self._compiled)  # fmt: skip
        if diversity is None:  # the NumPy passes
            self._apply_boundary(xn, vn)
            diversity = self._diversity(xn)  # recorded at tell(); computed while xn is in cache
        m = R * n
        candidate_runs = candidates = None
        if runs is not None:
            # Candidate global bests are written after the swarm's rows.
            out = self._rows_new[m : m + runs.size]
            if (candidate_runs := rules.gated_candidates(runs, gbest, out)) is not None:
                candidate_runs = np.asarray(candidate_runs, dtype=np.intp)
                candidates = out[: candidate_runs.size]
                m += candidate_runs.size
        return _Pending(
            "move",
            self._rows_new[:m],
            gate=gate,
            candidate_runs=candidate_runs,
            candidates=candidates,
            diversity=diversity,
        )

    @staticmethod
    def _gate(gate, R: int) -> np.ndarray:
        """The rules' gate as an ``(R,)`` bool array (``None``: closed for every run)."""
        gate = np.zeros(R, dtype=bool) if gate is None else np.asarray(gate)
        if gate.shape != (R,) or gate.dtype != bool:
            raise ShapeError(
                f"gate() must return None or ({R},) bools, got {gate.dtype} {gate.shape}"
            )
        return gate

    def _apply_boundary(self, xn: np.ndarray, vn: np.ndarray) -> None:
        # Few components are outside after a move (typically < 0.1 %): find them, then fix only
        # those (the same values as clipping or reflecting the whole array).
        lo, hi = self._lo, self._hi
        under, over = self._mask, self._mask2
        np.less(xn, lo, out=under)
        np.greater(xn, hi, out=over)
        under |= over
        if not under.any():
            return
        idx = np.flatnonzero(under)
        xf, vf = xn.reshape(-1), vn.reshape(-1)
        xi = xf[idx]
        if isinstance(lo, float) and isinstance(hi, float):
            lo_i, hi_i = lo, hi
        else:
            dim = idx % xn.shape[-1]
            lo_i = lo if isinstance(lo, float) else lo[dim]
            hi_i = hi if isinstance(hi, float) else hi[dim]
        if self._s.options.boundary == "clip":
            xf[idx] = np.minimum(np.maximum(xi, lo_i), hi_i)
            vf[idx] = 0.0
        else:  # "reflect": mirror back inside, reverse the velocity, then clip
            xi = np.where(xi > hi_i, 2.0 * hi_i - xi, 2.0 * lo_i - xi)
            xf[idx] = np.minimum(np.maximum(xi, lo_i), hi_i)
            vf[idx] = -vf[idx]


def _compact(a: np.ndarray) -> np.ndarray | float:
    """``a`` itself, or its single value when all entries are equal."""
    return float(a[0]) if np.all(a == a[0]) else a
