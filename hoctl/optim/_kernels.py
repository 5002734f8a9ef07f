"""Compiled passes of the swarm's bookkeeping: the commit of a move (``tell``: personal and
global bests, counters), the fitness statistics, the history columns, IPSO's adaptive inertia
and its global-best mutation.

Each kernel performs the NumPy code it replaces (in :mod:`hoctl.optim.swarm` and
:mod:`hoctl.optim.ipso`) operation for operation, in the same order, with the sums in NumPy's
pairwise order (:func:`~hoctl._jit.numpy_sum`), so the results are NumPy's to the last bit
(tests/test_compiled.py compares both). A few dozen NumPy calls on ``(R, n)`` arrays per
iteration — about a microsecond each — become four kernel calls. Importing this module imports
Numba; the engine imports it only when the compiled passes are on (:mod:`hoctl.optim._move`).
"""

from __future__ import annotations

import math

from hoctl._jit import clip as _clip
from hoctl._jit import njit, numpy_sum

__all__ = ["adaptive_inertia", "commit", "fitness_stats", "mutate", "record"]


@njit
def _value(v):
    """A value as the engine stores it: non-finite values are ``+inf``."""
    return v if math.isfinite(v) else math.inf


@njit
def commit(vals, f, pbest_f, pbest_x, x, gbest_f, gbest_x, nfev, n_nonfinite, cruns, cands):
    """The commit of a move (``Swarm.tell``): ``f`` takes the values of the swarm's rows (the
    first ``R n`` of ``vals``, non-finite ones as ``+inf`` and counted), better particles become
    their personal bests, the best personal best becomes the global best when better, then the
    candidate global bests ``cands`` of the runs ``cruns`` (values after the swarm's) replace
    it when better."""
    R, n = f.shape
    d = x.shape[2]
    for r in range(R):
        for i in range(n):
            raw = vals[r * n + i]
            v = _value(raw)
            if not math.isfinite(raw):
                n_nonfinite[r] += 1
            f[r, i] = v
            if v < pbest_f[r, i]:
                pbest_f[r, i] = v
                for k in range(d):
                    pbest_x[r, i, k] = x[r, i, k]
        best = 0
        for i in range(1, n):  # numpy.argmin: the first of the smallest
            if pbest_f[r, i] < pbest_f[r, best]:
                best = i
        if pbest_f[r, best] < gbest_f[r]:
            gbest_f[r] = pbest_f[r, best]
            for k in range(d):
                gbest_x[r, k] = pbest_x[r, best, k]
        nfev[r] += n
    m = R * n
    for j in range(cruns.shape[0]):
        r = cruns[j]
        raw = vals[m + j]
        v = _value(raw)
        if not math.isfinite(raw):
            n_nonfinite[r] += 1
        nfev[r] += 1
        if v < gbest_f[r]:
            gbest_f[r] = v
            for k in range(d):
                gbest_x[r, k] = cands[j, k]


@njit
def fitness_stats(f, mean, finite, delta2, squares):
    """``Swarm._fitness_stats`` when every value is finite: the mean per run ``(R,)``, the
    finite mask ``(R, n)`` and the group fitness variance ``(R,)``.

    Returns:
        False (nothing written past the mask) if some value is not finite: the NumPy form then
        handles the masked case.
    """
    R, n = f.shape
    ok = True
    for r in range(R):
        for i in range(n):
            finite[r, i] = math.isfinite(f[r, i])
            ok = ok and finite[r, i]
    if not ok:
        return False
    for r in range(R):
        fbar = numpy_sum(f[r], 0, n) / n
        top = 0.0
        for i in range(n):
            dev = abs(f[r, i] - fbar)
            if dev > top:
                top = dev
        scale = max(1.0, top)
        for i in range(n):
            z = (f[r, i] - fbar) / scale
            squares[i] = z * z
        mean[r] = fbar
        delta2[r] = numpy_sum(squares, 0, n) / n
    return True


@njit
def record(t, gbest_f, mean, diversity, delta2, gate, best_h, mean_h, div_h, delta2_h, esc_h):
    """Column ``t`` of the history (``Swarm._record``)."""
    for r in range(gbest_f.shape[0]):
        best_h[r, t] = gbest_f[r]
        mean_h[r, t] = mean[r]
        div_h[r, t] = diversity[r]
        delta2_h[r, t] = delta2[r]
        esc_h[r, t] = gate[r]


@njit
def adaptive_inertia(f, mean, u, w_min, w_max, xi, w):
    """IPSO's ``"adaptive"`` inertia per particle into ``w`` ``(R, n)``:
    ``clip(w_min + ½ span φ + ξ u span)``, ``φ = clip((f − f̄) / max(|f̄|, 1e-12), −1, 1)``
    (``f̄`` 0 where the mean is not finite), as ``IPSORules.inertia`` computes it."""
    R, n = f.shape
    span = w_max - w_min
    half = 0.5 * span
    for r in range(R):
        fbar = mean[r] if math.isfinite(mean[r]) else 0.0
        den = max(abs(fbar), 1e-12)
        for i in range(n):
            phi = _clip((f[r, i] - fbar) / den, -1.0, 1.0)
            w[r, i] = _clip(w_min + half * phi + xi * u[r, i] * span, w_min, w_max)


@njit
def mutate(eta, scale, gbest, lo, hi, out):
    """The global-best mutation ``clip(g (1 + scale η))`` of every run (``out`` ``(R, d)``,
    ``lo``/``hi`` ``(d,)``), as ``IPSORules.gated_candidates`` computes it."""
    R, d = out.shape
    for r in range(R):
        for k in range(d):
            out[r, k] = _clip((eta[r, k] * scale + 1.0) * gbest[r, k], lo[k], hi[k])
