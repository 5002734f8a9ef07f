"""Results of the particle swarm optimisers."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from hoctl.optim.state import SwarmState

__all__ = ["History", "OptimizeResult"]


@dataclass(frozen=True)
class History:
    """Per-iteration record of one swarm; entry 0 is the initial swarm, entry ``t`` iteration ``t``.

    Attributes:
        best: Best value found so far, shape ``(nit + 1,)``.
        mean: Mean of the finite current fitness values (``nan`` if none is finite).
        diversity: Root-mean-square distance of the particles to their centroid, each coordinate
            divided by the width of its interval (0 = collapsed swarm; a uniform swarm gives
            about ``0.29``).
        delta2: Group fitness variance ``delta2`` of the current fitness values.
        escaped: Whether the variance gate was open for the move into that iteration (IPSO).
    """

    best: np.ndarray
    mean: np.ndarray
    diversity: np.ndarray
    delta2: np.ndarray
    escaped: np.ndarray


@dataclass(frozen=True)
class OptimizeResult:
    """Outcome of :func:`~hoctl.optim.pso` / :func:`~hoctl.optim.ipso` (also the callback's input).

    Attributes:
        x: Best point found, shape ``(dim,)``.
        fun: Objective value at ``x`` (``inf`` if no finite value was ever seen).
        nit: Iterations performed (the initial evaluation is not an iteration).
        nfev: Objective evaluations (rows passed to ``fun``), including the initial swarm and the
            mutated global bests.
        n_nonfinite: Evaluations that returned ``nan`` or ``+-inf`` (counted as ``+inf``).
        n_escapes: Iterations at which the variance gate was open (IPSO; 0 for PSO).
        success: Whether a finite objective value was found.
        status: 0 when ``max_iter`` iterations were done, 1 when the callback stopped the run,
            2 while the run is still going (intermediate results).
        message: ``status`` in words.
        method: ``"pso"`` or ``"ipso"``.
        history: Per-iteration best/mean fitness, diversity and ``delta2``.
        state: The swarm's state at the end, to continue with :func:`~hoctl.optim.resume` or save
            with :meth:`~hoctl.optim.SwarmState.save`.
    """

    x: np.ndarray
    fun: float
    nit: int
    nfev: int
    n_nonfinite: int
    n_escapes: int
    success: bool
    status: int
    message: str
    method: str
    history: History
    state: SwarmState | None = None
