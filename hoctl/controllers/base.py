"""The :class:`Controller` base class and gain validation shared by every controller."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, NamedTuple

import numpy as np

from hoctl.controllers.knowledge import Knowledge, as_knowledge
from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.robot import Robot

__all__ = ["Controller", "RefSample", "gain", "sig"]


class RefSample(NamedTuple):
    """The reference at one instant: each ``(n,)`` [rad, rad/s, rad/s²]."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


def sig(x: np.ndarray, p: float | np.ndarray) -> np.ndarray:
    """``sig(x)^p = sign(x) |x|^p`` (``sig(0)^p = 0``), element-wise."""
    return np.sign(x) * np.abs(x) ** p


def gain(
    value: Any,
    name: str,
    n: int,
    *,
    low: float = 0.0,
    high: float = np.inf,
    low_inclusive: bool = False,
    high_inclusive: bool = False,
) -> np.ndarray:
    """Validate a gain: a number, ``(n,)`` per joint, or ``(B, n)`` per batch element.

    Returns:
        A float array broadcastable against ``(B, n)`` state arrays.

    Raises:
        InvalidParameterError: A value outside ``(low, high)`` (bounds inclusive if asked).
        ShapeError: A shape that does not end in ``n``.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"{name} must be a number or an array, got {value!r}."
        ) from None
    if arr.ndim > 0 and arr.shape[-1] != n and not (arr.ndim == 1 and arr.size == 1):
        raise ShapeError(
            f"{name} must be a number, ({n},) per joint or (B, {n}) per batch element; "
            f"got shape {arr.shape}."
        )
    if arr.ndim > 2:
        raise ShapeError(f"{name} has too many dimensions: {arr.shape}.")
    lo_ok = arr >= low if low_inclusive else arr > low
    hi_ok = arr <= high if high_inclusive else arr < high
    if not np.all(np.isfinite(arr) & lo_ok & hi_ok):
        lb, hb = "[" if low_inclusive else "(", "]" if high_inclusive else ")"
        raise InvalidParameterError(
            f"{name} must be in {lb}{low:g}, {high:g}{hb}, got {np.round(arr, 6).tolist()}."
        )
    return arr


class Controller(ABC):
    """Base class of every controller.

    A controller maps the measured state and the reference to joint torques. The simulator calls
    :meth:`reset` once, then :meth:`compute` once per control period ``dt``; a controller with
    internal states (integrators, adaptive gains, network weights) advances them by ``dt`` inside
    :meth:`compute` (explicit Euler, after computing the output: a causal digital controller).

    Arrays may carry a leading batch axis: ``q``, ``dq`` are ``(n,)`` or ``(B, n)`` and the torque
    has the same shape, so one controller object serves a single run or a batch of B runs.

    Subclasses implement :meth:`compute` (and :meth:`_reset` for internal states; :meth:`signals`
    to expose them to the simulator's log).

    Args:
        model: The robot model (or a :class:`Knowledge`) the controller uses.
        uncertainty: ``"exact"``, ``"paper"`` (default) or ``"nominal"`` — see
            :mod:`hoctl.controllers.knowledge`.
    """

    #: Registry name.
    name: ClassVar[str] = "controller"

    def __init__(self, model: Robot | Knowledge, *, uncertainty: str | Knowledge | None = None):
        self.knowledge = as_knowledge(model, uncertainty)
        self.n = self.knowledge.n
        self.dt: float | None = None
        self.batch: int | None = None

    # -------------------------------------------------------------- life cycle
    def reset(
        self,
        *,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        ref: RefSample,
        dt: float,
    ) -> None:
        """Initialise internal states for a run starting at ``t`` [s] in state ``(q, dq)``.

        Args:
            t: Start time [s].
            q: ``(n,)`` or ``(B, n)`` initial positions [rad].
            dq: Initial velocities, same shape [rad/s].
            ref: The reference at ``t``.
            dt: Control period [s].
        """
        if not (np.isfinite(dt) and dt > 0):
            raise InvalidParameterError(f"the control period dt must be > 0, got {dt}.")
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.n or q.ndim > 2:
            raise ShapeError(
                f"controller for {self.n} joints got a state of shape {q.shape}; "
                f"expected ({self.n},) or (B, {self.n})."
            )
        self.dt = float(dt)
        self.batch = q.shape[0] if q.ndim == 2 else None
        self._reset(t, q, np.asarray(dq, dtype=float), ref)

    def _reset(self, t: float, q: np.ndarray, dq: np.ndarray, ref: RefSample) -> None:  # noqa: B027
        """Subclass hook: initialise internal states (default: none)."""

    @abstractmethod
    def compute(self, t: float, q: np.ndarray, dq: np.ndarray, ref: RefSample) -> np.ndarray:
        """Torque ``(n,)`` or ``(B, n)`` [N·m] for the measured state at time ``t`` [s]."""

    def signals(self) -> dict[str, np.ndarray]:
        """Internal signals of the last :meth:`compute` (logged by the simulator)."""
        return {}

    def params(self) -> dict[str, Any]:
        """The controller's parameters, for the result's metadata."""
        return {}

    def _state_shape(self) -> tuple[int, ...]:
        return (self.n,) if self.batch is None else (self.batch, self.n)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, uncertainty={self.knowledge.mode!r})"
