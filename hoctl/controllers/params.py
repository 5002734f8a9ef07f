"""Typed controller parameters: one frozen dataclass per controller, validated once.

Every controller declares its parameters as a :class:`ControllerParams` subclass (as the
optimisers declare theirs as options dataclasses). Constructing it validates every value; the
controller then checks the per-joint shapes against its robot (:meth:`ControllerParams.check`).
:meth:`ControllerParams.as_dict` is the plain form stored in a result's metadata, from which
``make_controller(name, robot, **params)`` rebuilds the same controller.

Gains are declared with :func:`gain_field`: a number (every joint), an ``(n,)`` array (per joint)
or a ``(B, n)`` array (per batch element), held as read-only float arrays.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError, listed

__all__ = [
    "ControllerParams",
    "Gain",
    "GainRange",
    "SoftStart",
    "check_choice",
    "gain",
    "gain_field",
    "scalar_field",
]

_P = TypeVar("_P", bound="ControllerParams")

#: A gain: a number (every joint), ``(n,)`` (per joint) or ``(B, n)`` (per batch element); held as
#: a read-only float array once validated.
Gain = float | np.ndarray


@dataclass(frozen=True)
class GainRange:
    """The admissible interval of a gain: ``(low, high)``, each end open unless inclusive."""

    low: float = 0.0
    high: float = math.inf
    low_inclusive: bool = False
    high_inclusive: bool = False

    def check(self, arr: np.ndarray, name: str) -> None:
        """Raise :class:`InvalidParameterError` unless every entry is finite and inside."""
        lo_ok = arr >= self.low if self.low_inclusive else arr > self.low
        hi_ok = arr <= self.high if self.high_inclusive else arr < self.high
        if not np.all(np.isfinite(arr) & lo_ok & hi_ok):
            lb, hb = "[" if self.low_inclusive else "(", "]" if self.high_inclusive else ")"
            shown = [float(f"{x:.6g}") for x in np.asarray(arr, dtype=float).reshape(-1)]
            raise InvalidParameterError(
                f"{name} must be in {lb}{self.low:g}, {self.high:g}{hb}, "
                f"got {shown if np.ndim(arr) else shown[0]}."
            )  # 6 digits shown without np.round, which overflows on 1e308


def _as_float_array(value: Any, name: str) -> np.ndarray:
    raw = np.asarray(value, dtype=object) if not isinstance(value, np.ndarray) else value
    if raw.dtype == bool or (
        raw.dtype == object and any(isinstance(v, (bool, np.bool_)) for v in raw.reshape(-1))
    ):
        raise InvalidParameterError(
            f"{name} must be a number or an array of numbers, got {value!r}."
        )
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        text = repr(value)
        text = text if len(text) <= 80 else text[:77] + "..."
        raise InvalidParameterError(
            f"{name} must be a number or a rectangular array of numbers, got {text}."
        ) from None


def _check_gain_shape(arr: np.ndarray, name: str, n: int) -> None:
    if arr.ndim > 0 and arr.shape[-1] != n and not (arr.ndim == 1 and arr.size == 1):
        raise ShapeError(
            f"{name} must be a number, ({n},) per joint or (B, {n}) per batch element; "
            f"got shape {arr.shape}."
        )
    if arr.ndim > 2:
        raise ShapeError(f"{name} has too many dimensions: {arr.shape}.")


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
    arr = _as_float_array(value, name)
    _check_gain_shape(arr, name, n)
    GainRange(low, high, low_inclusive, high_inclusive).check(arr, name)
    return arr


def check_choice(name: str, value: Any, choices, what: str | None = None) -> None:
    """Raise :class:`InvalidParameterError` unless ``value`` is one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidParameterError(
            f"unknown {what or name} {value!r}; choose one of {list(choices)}."
        )


def gain_field(default: Any, *, optional: bool = False, **bounds: Any) -> Any:
    """A per-joint gain field (number, ``(n,)`` or ``(B, n)``) with its admissible range.

    Args:
        default: Default value.
        optional: ``None`` is a valid value (the controller derives the gain).
        **bounds: :class:`GainRange` fields (``low``, ``high``, ``low_inclusive``,
            ``high_inclusive``); default ``(0, inf)``.
    """
    return field(default=default, metadata={"gain": GainRange(**bounds), "optional": optional})


def scalar_field(default: Any, *, optional: bool = False, **bounds: Any) -> Any:
    """A single-number field (one value for every joint) with its admissible range.

    Args:
        default: Default value (``None`` allowed when ``optional``).
        optional: ``None`` is a valid value (e.g. "no bound").
        **bounds: :class:`GainRange` fields; default ``(0, inf)``.
    """
    return field(default=default, metadata={"scalar": GainRange(**bounds), "optional": optional})


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class ControllerParams:
    """Base class of the controllers' parameter dataclasses (no parameters of its own).

    Subclasses declare fields with :func:`gain_field` (validated and stored as read-only float
    arrays), :func:`scalar_field` (stored as ``float``) or plain fields checked in
    :meth:`_validate`. Instances are immutable; :meth:`replace` makes a changed copy.
    """

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is None and f.metadata.get("optional"):
                continue
            if "gain" in f.metadata:
                arr = _as_float_array(value, f.name)
                if arr.ndim > 2:
                    raise ShapeError(f"{f.name} has too many dimensions: {arr.shape}.")
                f.metadata["gain"].check(arr, f.name)
                object.__setattr__(self, f.name, _readonly(arr))
            elif "scalar" in f.metadata:
                arr = _as_float_array(value, f.name)
                if arr.size != 1:
                    raise InvalidParameterError(
                        f"{f.name} must be a single number, got shape {arr.shape}."
                    )
                f.metadata["scalar"].check(arr, f.name)
                object.__setattr__(self, f.name, float(arr.reshape(-1)[0]))
        self._validate()

    def _validate(self) -> None:
        """Subclass hook: check the fields that are neither gains nor scalars."""

    # ------------------------------------------------------------------ use
    def check(self, n: int) -> None:
        """Check every gain's shape against ``n`` joints.

        Raises:
            ShapeError: A gain whose last axis is not ``n``.
        """
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if "gain" in f.metadata and value is not None:
                _check_gain_shape(value, f.name, n)

    @classmethod
    def names(cls) -> list[str]:
        """The parameter names, in declaration order."""
        return [f.name for f in dataclasses.fields(cls)]

    def replace(self: _P, **changes: Any) -> _P:
        """A copy with some parameters changed (validated again).

        Raises:
            InvalidParameterError: An unknown parameter name.
        """
        unknown = sorted(set(changes) - set(self.names()))
        if unknown:
            raise InvalidParameterError(
                f"unknown parameter(s) {listed(unknown)} of {type(self).__name__}; its parameters "
                f"are {sorted(self.names())}."
            )
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """Every parameter by name (arrays as NumPy arrays): the keyword arguments that rebuild
        these parameters."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True, eq=False)
class SoftStart(ControllerParams):
    """A stiffness ramp shared by the linear laws (PD, computed torque): from ``kp0``/``kd0`` at
    ``t = 0`` to ``kp``/``kd`` at ``t = soft_start`` along ``3s² − 2s³``, so that a stiff law does
    not meet the initial error with its full gain (a saturated transient). ``soft_start = 0``
    (default): the gains are constant.

    Attributes:
        soft_start: Ramp duration [s], ≥ 0.
        kp0: Stiffness at ``t = 0`` (``None``: ``kp``, no ramp).
        kd0: Damping at ``t = 0`` (``None``: ``kd``).
    """

    soft_start: float = scalar_field(0.0, low_inclusive=True)
    kp0: Gain | None = gain_field(None, optional=True)
    kd0: Gain | None = gain_field(None, optional=True)

    def gains(self, t: float):
        """``(kp, kd)`` at time ``t`` [s]."""
        kp, kd = self.kp, self.kd  # fields of the subclass
        if self.soft_start <= 0.0 or t >= self.soft_start:
            return kp, kd
        s = t / self.soft_start
        r = s * s * (3.0 - 2.0 * s)
        kp0 = kp if self.kp0 is None else self.kp0
        kd0 = kd if self.kd0 is None else self.kd0
        return kp0 + (kp - kp0) * r, kd0 + (kd - kd0) * r
