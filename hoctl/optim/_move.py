"""The swarm's move, ``v' = w v + c1 r1 (p − x) + c2 r2 (g − x)`` (clamped), ``x' = x + v'``: one
compiled pass over every run, particle and coordinate (Numba), or its NumPy form — the same
operations in the same order, so both give the same numbers to the last bit. A swarm runs the
compiled passes when :func:`wanted` says so for its size (:mod:`hoctl._engine`'s rule).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "COMPILED_FROM",
    "COMPILED_FROM_COLD",
    "move",
    "passes",
    "per_dimension",
    "settle",
    "wanted",
]

#: Coordinate updates (runs × particles × dimensions × iterations) from which a swarm runs its
#: compiled passes in a process that has not loaded Numba yet. The passes save 15–25 % of the
#: NumPy passes' time (docs/performance.md), about 0.1 s per 10⁷ updates, against about a second
#: of Numba's start-up: the default ``hoctl bench-pso`` (5·10⁶ per optimiser and function) runs
#: faster without them.
COMPILED_FROM = 1e8
#: The same before the swarm's kernels are first compiled (a few seconds of compilation).
COMPILED_FROM_COLD = 1e9

_KERNEL = None
_SETTLE = None


def wanted(work: float) -> bool:
    """Whether a swarm of ``work`` coordinate updates runs the compiled passes (and Numba is
    there to run them)."""
    from hoctl._engine import worth_compiling

    return worth_compiling(work, COMPILED_FROM, "swarm", COMPILED_FROM_COLD) and bool(_kernel())


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        from hoctl._engine import compiled_enabled
        from hoctl._jit import announce_compilation

        if not compiled_enabled():
            _KERNEL = False
            return _KERNEL
        from hoctl._jit import njit

        @njit
        def kernel(x, v, pbest, gbest, r1, r2, c1, c2, w, vmax, clamp, xn, vn):
            R, n, d = x.shape
            for r in range(R):
                for i in range(n):
                    wi = w[r, i]
                    for k in range(d):
                        xv = x[r, i, k]
                        vv = v[r, i, k] * wi + (pbest[r, i, k] - xv) * r1[r, i, k] * c1
                        vv = vv + (gbest[r, k] - xv) * r2[r, i, k] * c2
                        if clamp:  # numpy.clip: NaN stays NaN
                            if vv < -vmax[k]:
                                vv = -vmax[k]
                            if vv > vmax[k]:
                                vv = vmax[k]
                        vn[r, i, k] = vv
                        xn[r, i, k] = xv + vv

        announce_compilation("swarm")
        _KERNEL = kernel
    return _KERNEL


def passes(compiled: bool = True):
    """The compiled bookkeeping passes (:mod:`hoctl.optim._kernels`) when ``compiled`` and the
    compiled passes are on, else ``None`` (the NumPy forms run)."""
    if not compiled or not _kernel():
        return None
    import hoctl.optim._kernels as kernels

    return kernels


def move(x, v, pbest, gbest, r1, r2, c1, c2, w, vmax, neg_vmax, xn, vn, tmp, compiled=True) -> None:
    """Write the next velocities ``vn`` and positions ``xn`` ``(R, n, d)``.

    Args:
        x, v, pbest: Positions, velocities, personal bests ``(R, n, d)``.
        gbest: Global bests ``(R, d)``.
        r1, r2: The move's uniforms ``(R, n, d)``.
        c1, c2: Accelerations (floats).
        w: Inertia: a float or an array broadcasting against ``(R, n, 1)``.
        vmax, neg_vmax: Velocity clamp (a float or ``(d,)``), or ``None``.
        xn, vn, tmp: Output and scratch arrays ``(R, n, d)``.
        compiled: Use the compiled pass (when there is one).
    """
    kernel = _kernel() if compiled else None
    if kernel:
        R, n, d = x.shape
        if isinstance(w, np.ndarray) and w.shape == (R, n, 1):  # per particle (IPSO's)
            wb = w.reshape(R, n)
        else:
            wb = np.broadcast_to(np.asarray(w, dtype=float).reshape(np.shape(w)[:2] or ()), (R, n))
        clamp = vmax is not None
        vm = per_dimension(vmax if clamp else 0.0, d)
        kernel(x, v, pbest, gbest, r1, r2, float(c1), float(c2), wb, vm, clamp, xn, vn)
        return
    np.subtract(pbest, x, out=tmp)
    tmp *= r1
    tmp *= c1
    np.multiply(v, w, out=vn)
    vn += tmp
    np.subtract(gbest[:, None, :], x, out=tmp)
    tmp *= r2
    tmp *= c2
    vn += tmp
    if vmax is not None:
        np.clip(vn, neg_vmax, vmax, out=vn)
    np.add(x, vn, out=xn)


def _settle_kernel():
    global _SETTLE
    if _SETTLE is None:
        if not _kernel():
            _SETTLE = False
            return _SETTLE
        from hoctl._jit import njit, numpy_sum

        @njit
        def kernel(xn, vn, lo, hi, reflect, inv_width, centre, squares, diversity):
            R, n, d = xn.shape
            for r in range(R):
                for k in range(d):
                    centre[k] = 0.0
                for i in range(n):
                    for k in range(d):
                        xv = xn[r, i, k]
                        if xv < lo[k] or xv > hi[k]:
                            if reflect:  # mirror back inside, reverse the velocity, then clip
                                xv = 2.0 * hi[k] - xv if xv > hi[k] else 2.0 * lo[k] - xv
                                vn[r, i, k] = -vn[r, i, k]
                            else:
                                vn[r, i, k] = 0.0
                            if xv < lo[k]:
                                xv = lo[k]
                            if xv > hi[k]:
                                xv = hi[k]
                            xn[r, i, k] = xv
                        centre[k] += xv
                for k in range(d):
                    centre[k] = centre[k] / n
                for i in range(n):
                    for k in range(d):
                        z = (xn[r, i, k] - centre[k]) * inv_width[k]
                        squares[i * d + k] = z * z
                diversity[r] = np.sqrt(numpy_sum(squares, 0, n * d) / (n * d))

        _SETTLE = kernel
    return _SETTLE


def settle(xn, vn, lo, hi, reflect: bool, inv_width, compiled: bool = True):
    """Put the moved particles back inside the box (``clip``: on the bound, velocity zero;
    ``reflect``: mirrored, velocity reversed, then clipped) and return their diversity ``(R,)``
    (RMS distance from their centre, in box widths) in one compiled pass, or ``None`` when the
    compiled passes are off or not ``compiled`` (the caller then does both with NumPy). Both give
    the NumPy values exactly (the sums in NumPy's order)."""
    kernel = _settle_kernel() if compiled else None
    if not kernel:
        return None
    R, n, d = xn.shape
    out = np.empty(R)
    f = per_dimension
    kernel(xn, vn, f(lo, d), f(hi, d), bool(reflect), f(inv_width, d), np.empty(d),
           np.empty(n * d), out)  # fmt: skip
    return out


def per_dimension(a, d: int) -> np.ndarray:
    """``a`` (a float or ``(d,)``) as a contiguous ``(d,)`` float array (``a`` itself when it
    is one)."""
    if isinstance(a, np.ndarray) and a.shape == (d,) and a.dtype == np.float64:
        if a.flags.c_contiguous:
            return a
    return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (d,)))
