"""External disturbance torques τ_d(t), with the same interface as the references.

A :class:`Disturbance` has ``n`` joints and :meth:`~Disturbance.evaluate` maps times ``(K,)`` [s]
to torques ``(K, n)`` [N·m], as :meth:`hoctl.trajectories.Reference.evaluate` maps them to
positions. A disturbance given by numbers only (the same on every joint) has ``n = None`` until
:meth:`~Disturbance.for_joints` fixes it; the simulator does that for the plant.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError

__all__ = [
    "ConstantDisturbance",
    "Disturbance",
    "FunctionDisturbance",
    "NoDisturbance",
    "SinusoidDisturbance",
    "as_disturbance",
    "paper_disturbance",
]


class Disturbance(ABC):
    """A disturbance torque ``τ_d(t)`` [N·m] entering ``M q̈ + C q̇ + G + τ_d = τ``.

    Subclasses implement :meth:`_evaluate` for an array of times and a known ``n``.

    Attributes:
        n: Number of joints, or ``None`` for "the same on every joint" (see :meth:`for_joints`).
        description: A short text for a result's metadata.
    """

    n: int | None = None
    description = "disturbance"

    @abstractmethod
    def _evaluate(self, t: np.ndarray, n: int) -> np.ndarray:
        """``(K, n)`` torques at times ``t`` ``(K,)`` [s]."""

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """Torques ``(K, n)`` [N·m] at times ``t`` ``(K,)`` [s].

        Raises:
            InvalidParameterError: ``n`` is not known yet (call :meth:`for_joints`).
        """
        if self.n is None:
            raise InvalidParameterError(
                f"{type(self).__name__} applies to every joint: fix the number of joints first "
                "with .for_joints(n) (the simulator does it for its plant)."
            )
        return self._evaluate(np.asarray(t, dtype=float), self.n)

    def __call__(self, t: float | np.ndarray) -> np.ndarray:
        """``(n,)`` torques for a scalar ``t``, else ``(K, n)``."""
        ts = np.asarray(t, dtype=float)
        out = self.evaluate(np.atleast_1d(ts))
        return out[0] if ts.ndim == 0 else out

    def check_size(self, n: int) -> None:
        """Raise if the disturbance has a number of joints other than ``n``."""
        if self.n is not None and self.n != n:
            raise ShapeError(
                f"the disturbance has {self.n} joints but the robot has {n}; build it for {n} "
                "joints."
            )

    def for_joints(self, n: int) -> Disturbance:
        """This disturbance for ``n`` joints (itself if its size is already ``n``).

        Raises:
            ShapeError: It was built for another number of joints.
        """
        self.check_size(n)
        if self.n == n:
            return self
        bound = copy.copy(self)
        bound.n = int(n)
        return bound


class NoDisturbance(Disturbance):
    """``τ_d = 0``."""

    description = "none"

    def __init__(self, n: int | None = None) -> None:
        self.n = n

    def _evaluate(self, t, n):
        return np.zeros((t.shape[0], n))


class SinusoidDisturbance(Disturbance):
    """``τ_d = amplitude · sin(omega t + phase)`` per joint.

    Each argument is a number (every joint) or ``(n,)``; ``n`` comes from the array arguments, or
    is fixed later (:meth:`~Disturbance.for_joints`) when all are numbers.

    Args:
        amplitude: [N·m].
        omega: [rad/s].
        phase: [rad].
        n: Number of joints (optional).
    """

    def __init__(self, amplitude=0.5, omega=1.0, phase=0.0, n: int | None = None) -> None:
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.omega = np.asarray(omega, dtype=float)
        self.phase = np.asarray(phase, dtype=float)
        sizes = set()
        for name, v in (
            ("amplitude", self.amplitude),
            ("omega", self.omega),
            ("phase", self.phase),
        ):
            if not np.all(np.isfinite(v)):
                raise InvalidParameterError(f"disturbance {name} must be finite.")
            if v.ndim > 1:
                raise ShapeError(f"disturbance {name} must be a number or (n,), got {v.shape}.")
            if v.ndim == 1:
                sizes.add(v.size)
        if n is not None:
            sizes.add(int(n))
        if len(sizes) > 1:
            raise ShapeError(f"disturbance arguments have different lengths {sorted(sizes)}.")
        self.n = sizes.pop() if sizes else None
        self.description = (
            f"{np.round(self.amplitude, 6).tolist()} sin({np.round(self.omega, 6).tolist()} t)"
        )

    def _evaluate(self, t, n):
        out = self.amplitude * np.sin(np.outer(t, np.broadcast_to(self.omega, (n,))) + self.phase)
        return np.broadcast_to(out, (t.shape[0], n)).copy()


class ConstantDisturbance(Disturbance):
    """A constant torque ``(n,)`` [N·m].

    Args:
        value: ``(n,)`` torques [N·m].
    """

    def __init__(self, value) -> None:
        arr = np.asarray(value, dtype=float)
        if arr.ndim != 1 or not np.all(np.isfinite(arr)):
            raise InvalidParameterError("a constant disturbance must be a finite (n,) array.")
        self.value = arr
        self.n = arr.size
        self.description = f"constant {np.round(arr, 6).tolist()}"

    def _evaluate(self, t, n):
        return np.broadcast_to(self.value, (t.shape[0], n)).copy()


class FunctionDisturbance(Disturbance):
    """A user function ``f(t) -> (n,)`` [N·m] of a scalar time [s] (or a number: every joint).

    Args:
        fun: The function.
        n: Number of joints (optional: fixed by the simulator).
    """

    def __init__(self, fun: Callable[[float], np.ndarray], n: int | None = None) -> None:
        if not callable(fun):
            raise InvalidParameterError("fun must be callable: f(t) -> (n,) torques.")
        self.fun, self.n = fun, n
        self.description = getattr(fun, "__name__", "function")

    def _evaluate(self, t, n):
        out = np.empty((t.shape[0], n))
        for k, tk in enumerate(t):
            v = np.asarray(self.fun(float(tk)), dtype=float)
            if v.shape not in ((n,), ()):
                raise ShapeError(
                    f"the disturbance function must return ({n},) torques, got {v.shape}."
                )
            out[k] = v
        if not np.all(np.isfinite(out)):
            raise InvalidParameterError("the disturbance function returned NaN or inf.")
        return out


def paper_disturbance(n: int | None = None) -> SinusoidDisturbance:
    """The paper's disturbance ``τ_d = 0.5 sin t`` [N·m] on every joint."""
    return SinusoidDisturbance(0.5, 1.0, n=n)


def as_disturbance(value, n: int | None = None) -> Disturbance:
    """A :class:`Disturbance` from ``None`` (none), ``"paper"``, ``"none"``, a
    :class:`Disturbance`, a callable ``f(t) -> (n,)`` or a constant ``(n,)`` array; for ``n``
    joints if given.

    Raises:
        InvalidParameterError: An unknown name or a malformed value.
        ShapeError: A disturbance built for another number of joints.
    """
    if value is None:
        dist: Disturbance = NoDisturbance()
    elif isinstance(value, Disturbance):
        dist = value
    elif isinstance(value, str):
        if value == "paper":
            dist = paper_disturbance()
        elif value == "none":
            dist = NoDisturbance()
        else:
            raise InvalidParameterError(
                f"unknown disturbance {value!r}; use 'paper', 'none' or a function."
            )
    elif callable(value):
        dist = FunctionDisturbance(value)
    else:
        dist = ConstantDisturbance(value)
    return dist if n is None else dist.for_joints(n)
