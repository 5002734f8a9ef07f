"""The drivers shared by every optimiser function: options handling, one swarm with a callback,
a batch of swarms in lock-step.

:func:`minimize` and :func:`minimize_batch` are what :func:`~hoctl.optim.pso`,
:func:`~hoctl.optim.ipso` and their ``_batch`` forms run; they differ only in the options type.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.optim.options import PSOOptions, with_overrides
from hoctl.optim.result import OptimizeResult
from hoctl.optim.swarm import Swarm, evaluate

__all__ = [
    "Callback",
    "Objective",
    "drive",
    "minimize",
    "minimize_batch",
    "resolve_options",
    "run_batch",
    "with_initial_particles",
]

#: A vectorised objective: ``(m, dim)`` rows -> ``(m,)`` values.
Objective = Callable[[np.ndarray], np.ndarray]
#: Called with the intermediate :class:`OptimizeResult` after every iteration.
Callback = Callable[[OptimizeResult], Any]


def resolve_options(
    options: PSOOptions | None, kind: type[PSOOptions], overrides: dict[str, Any]
) -> PSOOptions:
    """``kind()`` or ``options`` (which must be exactly of type ``kind``), with ``overrides``.

    Raises:
        InvalidParameterError: ``options`` of another type, or an unknown override.
    """
    if options is None:
        options = kind()
    elif type(options) is not kind:
        raise InvalidParameterError(
            f"`options` must be a {kind.__name__}, got {type(options).__name__}"
        )
    return with_overrides(options, overrides)


def drive(swarm: Swarm, fun: Objective, callback: Callback | None) -> OptimizeResult:
    """Run a single swarm to the end, calling ``callback`` after every iteration.

    The callback receives the intermediate :class:`OptimizeResult` (with ``state``, so it can
    checkpoint); returning ``True`` or raising ``StopIteration`` stops the run.
    """
    if callback is not None and not callable(callback):
        raise InvalidParameterError("`callback` must be callable (or None)")
    while not swarm.done:
        swarm.step(fun)
        if callback is not None and swarm.nit > 0:
            try:
                stop = callback(swarm.result())
            except StopIteration:
                stop = True
            if stop is True:
                swarm.stop()
    return swarm.result()


def run_batch(
    fun: Objective,
    bounds,
    rngs: Sequence,
    *,
    n_particles: int,
    max_iter: int,
    options: PSOOptions,
) -> list[OptimizeResult]:
    """Run ``len(rngs)`` independent swarms in lock-step; ``fun`` sees all their rows at once."""
    swarm = Swarm(bounds, n_particles=n_particles, max_iter=max_iter, options=options, rngs=rngs)
    while not swarm.done:
        swarm.tell(evaluate(fun, swarm.ask()))
    return swarm.results()


def minimize(
    kind: type[PSOOptions],
    options: PSOOptions | None,
    overrides: dict[str, Any],
    fun: Objective,
    bounds,
    n_particles: int,
    max_iter: int,
    rng,
    callback: Callback | None,
    /,
) -> OptimizeResult:
    """One swarm of the variant ``kind`` (the body of :func:`~hoctl.optim.pso` and
    :func:`~hoctl.optim.ipso`, whose arguments it takes in their order, after the options)."""
    swarm = Swarm(
        bounds,
        n_particles=n_particles,
        max_iter=max_iter,
        options=resolve_options(options, kind, overrides),
        rng=rng,
    )
    return drive(swarm, fun, callback)


def minimize_batch(
    kind: type[PSOOptions],
    options: PSOOptions | None,
    overrides: dict[str, Any],
    fun: Objective,
    bounds,
    rngs: Sequence,
    n_particles: int,
    max_iter: int,
    /,
) -> list[OptimizeResult]:
    """``len(rngs)`` swarms of the variant ``kind`` as one batch (the body of
    :func:`~hoctl.optim.pso_batch` and :func:`~hoctl.optim.ipso_batch`, arguments likewise)."""
    return run_batch(
        fun,
        bounds,
        rngs,
        n_particles=n_particles,
        max_iter=max_iter,
        options=resolve_options(options, kind, overrides),
    )


def with_initial_particles(swarm: Swarm, rows: np.ndarray) -> Swarm:
    """A not-yet-started swarm whose first ``k`` particles (of every run) start at ``rows``
    ``(k, dim)`` (clipped to the box) instead of their random draws — e.g. a known good design,
    so the result can be no worse than it. The random draws are made as usual, so the other
    particles are those of the same seed.

    Raises:
        InvalidParameterError: The swarm has started, or more rows than particles.
        ShapeError: Rows of the wrong width.
    """
    state = swarm.state
    if state.started:
        raise InvalidParameterError("initial particles can only be set before the first ask().")
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    _, n, d = state.x.shape
    if rows.shape[1] != d:
        raise ShapeError(f"initial particles must have {d} coordinates, got {rows.shape}.")
    if rows.shape[0] > n:
        raise InvalidParameterError(f"{rows.shape[0]} initial particles for a swarm of {n}.")
    k = rows.shape[0]
    lo, hi = state.bounds[:, 0], state.bounds[:, 1]
    state.x[:, :k] = np.clip(rows, lo, hi)
    state.pbest_x[:, :k] = state.x[:, :k]
    return Swarm.from_state(state)
