"""Pinocchio's results read in place: whether a ``Data`` vector is the memory a call writes."""

from __future__ import annotations

import numpy as np

__all__ = ["live_view"]


def live_view(call, view):
    """``view`` if it is the memory ``call()`` writes its result to (Pinocchio exposes its
    ``Data`` vectors as views: reading one spares a reshape per call), else ``None``. Tested
    by filling it with NaN first, so a stale copy cannot pass."""
    if not view.flags.writeable:
        return None
    view[...] = np.nan
    with np.errstate(all="ignore"):
        result = call()
    return view if np.array_equal(view[0], result) else None
