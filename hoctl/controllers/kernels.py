"""What the compiled control laws share: the rows of the simulator's work array a law reads and
writes, NumPy's ``sign`` and pairwise sum for one value, and the named records that carry a
law's parameters, scalars and states into its kernel.

Each built-in law's kernel lives beside the law — :mod:`hoctl.controllers.linear_kernels` (PD,
computed torque), :mod:`hoctl.controllers.smc_kernel`, :mod:`hoctl.controllers.hosmc_kernel` —
and performs the operations of its controller's NumPy ``compute`` in the same order (no
fast-math; sums in NumPy's order, :func:`numpy_sum`; the law's ``power`` and ``exp`` are NumPy's
own, see :class:`~hoctl.controllers.LawKernel` and :mod:`hoctl._numpy_loops`), so the two give the
same numbers to the last bit. The Pinocchio part of a law (``M̂(q) a`` by RNEA, the gravity
``Ĝ(q)``) stays a Pinocchio call in the simulator's Python loop. Importing a kernel module
imports Numba.

A kernel's arguments:

- ``w`` ``(R, B, n)``: the simulator's work array (B = 1 for a single run); a law reads the
  measured state from rows :data:`Q` and :data:`DQ` and writes its output to row :data:`OUT`;
- ``ref`` ``(3, K, n)``: the reference ``q_d``, ``q̇_d``, ``q̈_d`` at every control instant;
- records (:func:`record`): one-element NumPy structured arrays whose fields are named — a
  parameter ``(B, n)`` per run and joint, a scalar, a state — read in the kernel as
  ``P[0].a1[b, i]``. A record is one argument (one array to pass, about 60 ns a call) however
  many fields it has, and its array fields are contiguous views (``rec[0]["pe"]``) NumPy's own
  loops can write into.
"""

from __future__ import annotations

import numpy as np

from hoctl._jit import njit, numpy_sum

__all__ = ["DQ", "MOTION", "OUT", "Q", "numpy_sum", "per_run", "record", "sign"]

#: Rows of the simulator's work array a law uses: the measured state, the law's output and
#: (a law with ``LawKernel.motion``) the acceleration it expects the joints to take — its
#: output without the terms that reject the unknown, which the known friction is timed with
#: (:mod:`hoctl.controllers.knowledge`).
Q, DQ, OUT, MOTION = 0, 1, 2, 3


@njit
def sign(x):
    """``numpy.sign`` of one value: ±1, the signed zero, or NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x  # 0.0 (signed) or NaN, as numpy.sign


def record(fields: dict) -> np.ndarray:
    """A one-element structured array with the named ``fields``: each a value (a Python bool,
    int or float: a scalar field) or an array (a subarray field of its shape, float64), aligned
    for the kernels."""
    spec = []
    for name, value in fields.items():
        if isinstance(value, (bool, np.bool_)):
            spec.append((name, np.bool_))
        elif isinstance(value, (int, np.integer)):
            spec.append((name, np.int64))
        elif np.ndim(value) == 0:
            spec.append((name, np.float64))
        else:
            spec.append((name, np.float64, np.shape(value)))
    rec = np.zeros(1, dtype=np.dtype(spec, align=True))
    for name, value in fields.items():
        rec[0][name] = value
    return rec


def per_run(shape: tuple[int, int], **values) -> dict[str, np.ndarray] | None:
    """Each value (a number, ``(n,)`` or, in a batch, ``(B, n)``) broadcast to ``shape``
    ``(B, n)`` as a float array, by name, for :func:`record`; ``None`` if one cannot be."""
    out = {}
    for name, v in values.items():
        try:
            out[name] = np.array(np.broadcast_to(np.asarray(v, dtype=float), shape))
        except ValueError:
            return None
    return out
