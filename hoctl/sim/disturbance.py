"""External disturbance torques τ_d(t)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["Disturbance", "Sinusoidal", "as_disturbance", "paper_disturbance"]


class Disturbance(ABC):
    """A disturbance torque ``τ_d(t)`` [N·m] entering ``M q̈ + C q̇ + G + τ_d = τ``.

    Subclasses implement :meth:`evaluate` for an array of times.
    """

    description = "disturbance"

    @abstractmethod
    def evaluate(self, t: np.ndarray, n: int) -> np.ndarray:
        """``(K, n)`` torques at times ``t`` ``(K,)`` [s]."""

    def __call__(self, t: float, n: int) -> np.ndarray:
        return self.evaluate(np.atleast_1d(float(t)), n)[0]


class _Zero(Disturbance):
    description = "none"

    def evaluate(self, t, n):
        return np.zeros((t.shape[0], n))


class Sinusoidal(Disturbance):
    """``τ_d = amplitude · sin(omega t + phase)`` on every joint (number or ``(n,)``).

    Args:
        amplitude: [N·m].
        omega: [rad/s].
        phase: [rad].
    """

    def __init__(self, amplitude=0.5, omega=1.0, phase=0.0) -> None:
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.omega = np.asarray(omega, dtype=float)
        self.phase = np.asarray(phase, dtype=float)
        for name, v in (
            ("amplitude", self.amplitude),
            ("omega", self.omega),
            ("phase", self.phase),
        ):
            if not np.all(np.isfinite(v)):
                raise InvalidParameterError(f"disturbance {name} must be finite.")
        self.description = (
            f"{np.round(self.amplitude, 6).tolist()} sin({np.round(self.omega, 6).tolist()} t)"
        )

    def evaluate(self, t, n):
        out = self.amplitude * np.sin(np.outer(t, np.broadcast_to(self.omega, (n,))) + self.phase)
        return np.broadcast_to(out, (t.shape[0], n)).copy()


class _Constant(Disturbance):
    def __init__(self, value: np.ndarray) -> None:
        self.value = value
        self.description = f"constant {np.round(value, 6).tolist()}"

    def evaluate(self, t, n):
        if self.value.shape != (n,):
            raise ShapeError(
                f"a constant disturbance must have shape ({n},), got {self.value.shape}."
            )
        return np.broadcast_to(self.value, (t.shape[0], n)).copy()


class _Function(Disturbance):
    def __init__(self, fun: Callable[[float], np.ndarray]) -> None:
        self.fun = fun
        self.description = getattr(fun, "__name__", "function")

    def evaluate(self, t, n):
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


def paper_disturbance() -> Sinusoidal:
    """The paper's disturbance ``τ_d = 0.5 sin t`` [N·m] on every joint."""
    return Sinusoidal(0.5, 1.0)


def as_disturbance(value) -> Disturbance:
    """``None`` (none), ``"paper"``, a :class:`Disturbance`, a callable ``f(t) -> (n,)`` or a
    constant ``(n,)`` array."""
    if value is None:
        return _Zero()
    if isinstance(value, Disturbance):
        return value
    if isinstance(value, str):
        if value == "paper":
            return paper_disturbance()
        if value == "none":
            return _Zero()
        raise InvalidParameterError(
            f"unknown disturbance {value!r}; use 'paper', 'none' or a function."
        )
    if callable(value):
        return _Function(value)
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise InvalidParameterError("a constant disturbance must be a finite (n,) array.")
    return _Constant(arr)
