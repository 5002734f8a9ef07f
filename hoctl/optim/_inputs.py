"""The swarm's inputs checked: the search box, the counts, the objective's values."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["as_bounds", "check_count", "evaluate"]


def as_bounds(bounds) -> np.ndarray:
    """Validate a search box: ``(dim, 2)`` rows ``[lo, hi]`` or an object with ``lb``/``ub``.

    Raises:
        ShapeError: wrong shape or non-finite entries.
        InvalidParameterError: some ``lo >= hi``.
    """
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):  # scipy.optimize.Bounds
        lb = np.atleast_1d(np.asarray(bounds.lb, dtype=float))
        ub = np.atleast_1d(np.asarray(bounds.ub, dtype=float))
        if lb.shape != ub.shape or lb.ndim != 1:
            raise ShapeError(
                f"Bounds.lb and Bounds.ub must be 1-D of one length, got {lb.shape} and {ub.shape}"
            )
        b = np.stack([lb, ub], axis=1)
    else:
        try:
            b = np.array(bounds, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ShapeError(
                f"bounds must be a (dim, 2) array of [lo, hi] rows; could not read {bounds!r}"
            ) from exc
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ShapeError(
            f"bounds must have shape (dim, 2) with one [lo, hi] row per dimension, got {b.shape}"
        )
    if not np.all(np.isfinite(b)):
        raise ShapeError("bounds must be finite: a swarm needs a bounded box to start in")
    bad = np.flatnonzero(b[:, 0] >= b[:, 1])
    if bad.size:
        i = int(bad[0])
        raise InvalidParameterError(
            f"bounds need lo < hi in every dimension; dimension {i} has lo={b[i, 0]:g}, "
            f"hi={b[i, 1]:g}"
        )
    return b


def check_count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InvalidParameterError(f"`{name}` must be an integer >= {minimum}, got {value!r}")
    return int(value)


def evaluate(fun: Callable[[np.ndarray], np.ndarray], rows: np.ndarray) -> np.ndarray:
    """Call a vectorised objective and check it returned one value per row."""
    out = np.asarray(fun(rows), dtype=float)
    if out.shape != (rows.shape[0],):
        raise ShapeError(
            f"the objective must return one value per row: called with shape {rows.shape}, "
            f"it returned shape {out.shape}; make `fun` map (m, dim) -> (m,)"
        )
    return out
