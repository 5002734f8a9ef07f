"""The :class:`Reference` interface and the simplest references."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["Constant", "FunctionReference", "Reference", "as_joint_array"]


def as_joint_array(value, n: int | None, what: str) -> np.ndarray:
    """A finite ``(n,)`` float array from a scalar or a sequence (``n=None``: any length ≥ 1)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 and n is not None:
        arr = np.full(n, float(arr))
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)) or arr.size == 0:
        expect = f"({n},)" if n is not None else "(n,)"
        raise ShapeError(f"{what} must be a number or have shape {expect}, got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{what} must be finite, got {arr.tolist()}.")
    return arr


class Reference(ABC):
    """A joint-space reference trajectory.

    Subclasses implement :meth:`evaluate`; :meth:`__call__` accepts a scalar time or an array of
    times.

    Attributes:
        n: Number of joints.
    """

    n: int

    @abstractmethod
    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference at times ``t`` ``(K,)`` [s] → ``(q_d, dq_d, ddq_d)``, each ``(K, n)``."""

    def __call__(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_d, dq_d, ddq_d)`` [rad, rad/s, rad/s²]: ``(n,)`` each for a scalar ``t``, else
        ``(K, n)``."""
        ts = np.asarray(t, dtype=float)
        q, dq, ddq = self.evaluate(np.atleast_1d(ts))
        if ts.ndim == 0:
            return q[0], dq[0], ddq[0]
        return q, dq, ddq

    def check_size(self, n: int) -> None:
        """Raise if the reference does not have ``n`` joints."""
        if self.n != n:
            raise ShapeError(
                f"the reference has {self.n} joints but the robot has {n}; build the reference "
                f"for {n} joints."
            )


class Constant(Reference):
    """Hold a constant position.

    Args:
        q: ``(n,)`` positions [rad or m].
    """

    def __init__(self, q) -> None:
        self.q = as_joint_array(q, None, "q")
        self.n = self.q.size

    def evaluate(self, t):
        k = t.shape[0]
        z = np.zeros((k, self.n))
        return np.broadcast_to(self.q, (k, self.n)).copy(), z, z.copy()


class FunctionReference(Reference):
    """Wrap a user function ``f(t) -> (q_d, dq_d, ddq_d)`` (each ``(n,)``) as a reference.

    Args:
        fun: The function of a scalar time [s].
        n: Number of joints.
    """

    def __init__(self, fun: Callable[[float], tuple], n: int) -> None:
        if not callable(fun):
            raise InvalidParameterError("fun must be callable: f(t) -> (q_d, dq_d, ddq_d).")
        self.fun, self.n = fun, int(n)

    def evaluate(self, t):
        out = np.empty((3, t.shape[0], self.n))
        for k, tk in enumerate(t):
            values = self.fun(float(tk))
            if len(values) != 3:
                raise ShapeError("a reference function must return (q_d, dq_d, ddq_d).")
            for j, v in enumerate(values):
                out[j, k] = as_joint_array(v, self.n, ("q_d", "dq_d", "ddq_d")[j])
        return out[0], out[1], out[2]
