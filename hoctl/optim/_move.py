"""The swarm's move, ``v' = w v + c1 r1 (p − x) + c2 r2 (g − x)`` (clamped), ``x' = x + v'``: one
compiled pass over every run, particle and coordinate (Numba), or its NumPy form — the same
operations in the same order, so both give the same numbers to the last bit. The compiled pass
is used unless ``HOCTL_COMPILED=0`` (or Numba is missing).
"""

from __future__ import annotations

import numpy as np

__all__ = ["move"]

_KERNEL = None


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        from hoctl._jit import announce_compilation, compiled_enabled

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


def move(x, v, pbest, gbest, r1, r2, c1, c2, w, vmax, neg_vmax, xn, vn, tmp) -> None:
    """Write the next velocities ``vn`` and positions ``xn`` ``(R, n, d)``.

    Args:
        x, v, pbest: Positions, velocities, personal bests ``(R, n, d)``.
        gbest: Global bests ``(R, d)``.
        r1, r2: The move's uniforms ``(R, n, d)``.
        c1, c2: Accelerations (floats).
        w: Inertia: a float or an array broadcasting against ``(R, n, 1)``.
        vmax, neg_vmax: Velocity clamp (a float or ``(d,)``), or ``None``.
        xn, vn, tmp: Output and scratch arrays ``(R, n, d)``.
    """
    kernel = _kernel()
    if kernel:
        R, n, d = x.shape
        wb = np.broadcast_to(np.asarray(w, dtype=float).reshape(np.shape(w)[:2] or ()), (R, n))
        clamp = vmax is not None
        vm = np.broadcast_to(np.asarray(vmax if clamp else 0.0, dtype=float), (d,))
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
