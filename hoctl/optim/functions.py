"""Benchmark functions of the paper's Table 1 (f1-f5), vectorised over rows.

Every function takes an array of shape ``(..., d)`` (one point per row, typically ``(n, d)``) and
returns the values with shape ``(...)``. Each carries its search domain (the same interval in every
dimension), its known minimum value and where that minimum is.

The formulas are rewritten so that the value at the minimum is exactly ``0.0`` in floating point
and values close to the minimum keep their relative precision (important when a swarm reaches
``1e-17``):

* Ackley: ``20 (1 - exp(-0.2 sqrt(mean x^2))) + (e - exp(mean cos 2 pi x))`` evaluated as
  ``-20 expm1(-0.2 sqrt(mean x^2)) - e expm1(-2 mean sin^2(pi x))`` (``cos 2t = 1 - 2 sin^2 t``).
* Rastrigin: ``x^2 - 10 cos(2 pi x) + 10 = x^2 + 20 sin^2(pi x)``.
* ``sin^2(pi x)`` is evaluated on ``x - rint(x)`` (period 1, exact reduction).

Sums over the coordinates add the columns one by one: twice as fast as ``sum(axis=-1)`` over a
short last axis, and, unlike a BLAS matrix-vector product, the value of a row never depends on how
many other rows are evaluated with it (a batch of swarms gives bit-identical values).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError

__all__ = [
    "BENCHMARKS",
    "BenchmarkFunction",
    "ackley",
    "get_benchmark",
    "noncontinuous_rastrigin",
    "rastrigin",
    "rosenbrock",
    "sphere",
]


def _as_points(x, min_dim: int = 1) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim < 1 or a.shape[-1] < min_dim:
        raise ShapeError(
            f"expected points of shape (..., d) with d >= {min_dim}, got shape {a.shape}; "
            "pass one point per row"
        )
    return a


def _rowsum(a: np.ndarray) -> np.ndarray:
    """Sum over the last axis, in a fixed order that does not depend on the number of rows."""
    d = a.shape[-1]
    if d > 32:
        return a.sum(axis=-1)
    s = a[..., 0].copy()
    for j in range(1, d):
        s += a[..., j]
    return s


def _sin2_pi(a: np.ndarray) -> np.ndarray:
    """``sin(pi a)^2``, using its period 1: ``a - rint(a)`` is exact and lies in [-1/2, 1/2],
    where ``sin`` is faster and more accurate than for large arguments (and 0 at integers)."""
    s = np.rint(a)
    np.subtract(a, s, out=s)
    s *= np.pi
    np.sin(s, out=s)
    s *= s
    return s


def sphere(x) -> np.ndarray:
    """Sphere ``f1(x) = sum x_i^2``; minimum 0 at the origin.

    Args:
        x: Points, shape ``(..., d)``.

    Returns:
        Values, shape ``(...)``.
    """
    a = _as_points(x)
    return _rowsum(a * a)


def rosenbrock(x) -> np.ndarray:
    """Rosenbrock ``f2(x) = sum_{i<d} 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2``; minimum 0 at ones.

    Args:
        x: Points, shape ``(..., d)`` with ``d >= 2``.

    Returns:
        Values, shape ``(...)``.
    """
    a = _as_points(x, min_dim=2)
    head = a[..., :-1]
    u = a[..., 1:] - head * head
    w = 1.0 - head
    return _rowsum(100.0 * (u * u) + w * w)


def ackley(x) -> np.ndarray:
    """Ackley ``f3``: ``-20 exp(-0.2 sqrt(mean x^2)) - exp(mean cos 2 pi x) + 20 + e``; 0 at 0.

    Args:
        x: Points, shape ``(..., d)``.

    Returns:
        Values, shape ``(...)``.
    """
    a = _as_points(x)
    d = a.shape[-1]
    mean_sq = _rowsum(a * a) / d
    mean_sin_sq = _rowsum(_sin2_pi(a)) / d
    return -20.0 * np.expm1(-0.2 * np.sqrt(mean_sq)) - math.e * np.expm1(-2.0 * mean_sin_sq)


def rastrigin(x) -> np.ndarray:
    """Rastrigin ``f4(x) = sum x_i^2 - 10 cos(2 pi x_i) + 10``; minimum 0 at the origin.

    Args:
        x: Points, shape ``(..., d)``.

    Returns:
        Values, shape ``(...)``.
    """
    a = _as_points(x)
    s = _sin2_pi(a)
    s *= 20.0
    s += a * a
    return _rowsum(s)


def noncontinuous_rastrigin(x) -> np.ndarray:
    """Non-continuous Rastrigin ``f5``: Rastrigin of ``y``; minimum 0 at the origin.

    ``y_i = x_i`` where ``|x_i| < 0.5``, else ``round(2 x_i) / 2`` with halves rounded away from
    zero (MATLAB's ``round``; NumPy's ``round`` would round half to even).

    Args:
        x: Points, shape ``(..., d)``.

    Returns:
        Values, shape ``(...)``.
    """
    a = _as_points(x)
    y = np.multiply(a, 2.0)
    np.abs(y, out=y)
    y += 0.5
    np.floor(y, out=y)
    y *= 0.5
    np.copysign(y, a, out=y)
    np.copyto(y, a, where=np.abs(a) < 0.5)
    return rastrigin(y)


def _zeros(d: int) -> np.ndarray:
    return np.zeros(d)


def _ones(d: int) -> np.ndarray:
    return np.ones(d)


@dataclass(frozen=True)
class BenchmarkFunction:
    """A benchmark function with its domain and known minimum.

    Attributes:
        key: Table 1 label (``"f1"`` ... ``"f5"``).
        name: Short name (``"sphere"``, ...).
        title: Human-readable name.
        lower: Lower end of the domain, the same in every dimension.
        upper: Upper end of the domain.
        f_min: Known minimum value.
        fun: The vectorised function ``(..., d) -> (...)``.
        argmin: ``d -> x*``, where the minimum is.
        min_dim: Smallest dimension the function is defined for.
        paper_domain: The domain as printed in the paper, when it differs (else ``None``).
    """

    key: str
    name: str
    title: str
    lower: float
    upper: float
    f_min: float
    fun: Callable[[np.ndarray], np.ndarray]
    argmin: Callable[[int], np.ndarray]
    min_dim: int = 1
    paper_domain: tuple[float, float] | None = None

    def __call__(self, x) -> np.ndarray:
        return self.fun(x)

    def bounds(self, dim: int) -> np.ndarray:
        """The search box for ``dim`` dimensions, shape ``(dim, 2)`` (``[lower, upper]`` rows)."""
        if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)) or dim < self.min_dim:
            raise InvalidParameterError(
                f"{self.name} needs an integer dimension >= {self.min_dim}, got {dim!r}"
            )
        return np.tile([self.lower, self.upper], (int(dim), 1)).astype(float)


#: The paper's five benchmark functions, in Table 1 order.
BENCHMARKS: tuple[BenchmarkFunction, ...] = (
    BenchmarkFunction("f1", "sphere", "Sphere", -100.0, 100.0, 0.0, sphere, _zeros),
    BenchmarkFunction(
        "f2", "rosenbrock", "Rosenbrock", -4.0, 4.0, 0.0, rosenbrock, _ones, min_dim=2
    ),
    BenchmarkFunction("f3", "ackley", "Ackley", -32.0, 32.0, 0.0, ackley, _zeros),
    BenchmarkFunction(
        "f4",
        "rastrigin",
        "Rastrigin",
        -5.12,
        5.12,
        0.0,
        rastrigin,
        _zeros,
        paper_domain=(-5.21, 5.21),
    ),
    BenchmarkFunction(
        "f5",
        "noncontinuous_rastrigin",
        "Non-continuous Rastrigin",
        -5.12,
        5.12,
        0.0,
        noncontinuous_rastrigin,
        _zeros,
        paper_domain=(-5.21, 5.21),
    ),
)


def get_benchmark(name: str) -> BenchmarkFunction:
    """Look a benchmark up by Table 1 key (``"f3"``) or name (``"ackley"``), case-insensitive."""
    key = str(name).strip().lower()
    for b in BENCHMARKS:
        if key in (b.key, b.name):
            return b
    known = ", ".join(f"{b.key} ({b.name})" for b in BENCHMARKS)
    raise InvalidParameterError(f"unknown benchmark function {name!r}; choose one of {known}")
