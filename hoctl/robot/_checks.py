"""Argument checks of :class:`~hoctl.Robot`'s dynamics calls: one state ``(n,)`` or a batch
``(B, n)`` of finite floats, with the argument named when it is not."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hoctl.errors import ShapeError

__all__ = ["ArgumentChecks"]


class ArgumentChecks:
    """Mixin of :class:`~hoctl.Robot`: needs ``_n`` (joints), ``_name`` and ``_zeros`` (``(n,)``
    zeros) and a ``_zeros_cache`` dict."""

    _n: int
    _name: str
    _zeros: np.ndarray
    _zeros_cache: dict

    def _arg(self, x: Any, what: str, batch_finite: bool = True) -> tuple[np.ndarray, bool]:
        """Validate one ``(n,)`` or ``(B, n)`` argument; return (array, batched).

        ``batch_finite=False`` skips the NaN/inf scan of batches (the batched calls check their
        result instead and re-validate only when it is not finite).
        """
        if type(x) is not np.ndarray or x.dtype != np.float64:
            try:
                x = np.asarray(x, dtype=float)
            except (TypeError, ValueError) as exc:
                raise ShapeError(f"{what} must be an array of numbers: {exc}") from None
        n = self._n
        if x.shape == (n,):
            if not math.isfinite(x.dot(self._zeros)):
                raise ShapeError(f"{what} contains NaN or inf: {x}")
            return x, False
        if x.ndim == 2 and x.shape[1] == n:
            if batch_finite and not np.isfinite(x).all():
                rows = np.unique(np.nonzero(~np.isfinite(x))[0])[:5].tolist()
                raise ShapeError(f"{what} contains NaN or inf (batch rows {rows}).")
            return x, True
        raise ShapeError(
            f"{what} must have shape ({n},) or (B, {n}) for robot '{self._name}' with {n} joints; "
            f"got {x.shape}."
        )

    def _args(self, *pairs: tuple[Any, str], batch_finite: bool = True):
        arrays = []
        flags = []
        for x, w in pairs:
            a, b = self._arg(x, w, batch_finite)
            arrays.append(a)
            flags.append(b)
        batched = flags[0]
        if any(f != batched for f in flags) or (
            batched and any(a.shape[0] != arrays[0].shape[0] for a in arrays)
        ):
            shapes = ", ".join(f"{w}{a.shape}" for a, (_, w) in zip(arrays, pairs, strict=True))
            raise ShapeError(
                f"arguments must all be single states or batches of one size: {shapes}."
            )
        return arrays, batched

    def _is_plain_batch(self, *xs: Any) -> bool:
        """True for C-contiguous float64 ``(B, n)`` arrays of one shape (the batched fast lane)."""
        x0 = xs[0]
        if type(x0) is not np.ndarray or x0.ndim != 2 or x0.shape[1] != self._n:
            return False
        shape = x0.shape
        for x in xs:
            if (
                type(x) is not np.ndarray
                or x.shape != shape
                or x.dtype != np.float64
                or not x.flags.c_contiguous
            ):
                return False
        return True

    def _zeros_batch(self, shape: tuple[int, int]) -> np.ndarray:
        z = self._zeros_cache.get(shape)
        if z is None:
            z = np.zeros(shape)
            z.setflags(write=False)
            self._zeros_cache = {shape: z}
        return z

    def _checked_batch(self, out: np.ndarray, what: str, *pairs: tuple[Any, str]) -> np.ndarray:
        """Return a batched result, or name the non-finite input rows."""
        if math.isfinite(out.sum()):
            return out
        for x, name in pairs:
            self._arg(x, name, batch_finite=True)
        raise ShapeError(f"{what} is not finite for finite inputs; check the model's parameters.")

    def _nonfinite(self, what: str, *args: tuple[Any, str]):
        for x, name in args:
            self._arg(x, name)  # raises with the offending argument named
        return ShapeError(f"{what} is not finite for finite inputs; check the model's parameters.")
