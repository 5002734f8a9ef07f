"""Standard particle swarm optimisation (scipy.optimize-like API), and resuming any saved swarm.

The options and step rules of standard PSO (:class:`~hoctl.optim.PSOOptions`,
:class:`~hoctl.optim.options.PSORules`) are in :mod:`hoctl.optim.options`, below the engine that
runs them by default; this module is what calls them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hoctl.errors import InvalidParameterError
from hoctl.optim._driver import Callback, Objective, drive, minimize, minimize_batch
from hoctl.optim.options import PSOOptions
from hoctl.optim.result import OptimizeResult
from hoctl.optim.state import SwarmState
from hoctl.optim.swarm import Swarm

__all__ = ["pso", "pso_batch", "resume"]


def pso(
    fun: Objective,
    bounds,
    *,
    n_particles: int = 50,
    max_iter: int = 200,
    rng=None,
    callback: Callback | None = None,
    options: PSOOptions | None = None,
    **overrides: Any,
) -> OptimizeResult:
    """Minimise ``fun`` over a box with the standard global-best particle swarm.

    ``v <- w v + c1 r1 (p - x) + c2 r2 (g - x)`` with ``w`` linear from 0.9 to 0.4,
    ``c1 = c2 = 2``, velocities clamped to ``+-0.2 (hi - lo)`` and positions clipped to the box
    (the velocity component that hit a bound is zeroed); see :class:`PSOOptions`.

    Args:
        fun: Vectorised objective: receives an array of shape ``(m, dim)`` (read-only; ``m`` is
            ``n_particles``) and returns the ``m`` values, shape ``(m,)``. Non-finite values
            count as ``+inf``.
        bounds: Search box, ``(dim, 2)`` rows ``[lo, hi]`` (or ``scipy.optimize.Bounds``).
        n_particles: Swarm size (``>= 2``).
        max_iter: Iterations (``>= 1``); ``fun`` is called ``max_iter + 1`` times.
        rng: Seed or ``numpy.random.Generator``; the same seed gives the same result.
        callback: ``callback(intermediate_result)`` after every iteration; return ``True`` to
            stop.
        options: :class:`PSOOptions`; keyword arguments override its fields
            (``pso(f, b, c1=1.5)``).

    Returns:
        :class:`OptimizeResult` with ``x``, ``fun``, ``nit``, ``nfev``, ``history``, ``state``.

    Raises:
        InvalidParameterError: ``lo >= hi``, ``n_particles < 2``, ``max_iter < 1``, bad options.
        ShapeError: malformed bounds, or ``fun`` not returning one value per row.

    Example:
        >>> from hoctl.optim import pso, sphere
        >>> res = pso(sphere, [(-5, 5)] * 3, rng=0)
        >>> bool(res.fun < 1e-6)
        True
    """
    return minimize(
        PSOOptions, options, overrides, fun, bounds, n_particles, max_iter, rng, callback
    )


def pso_batch(
    fun: Objective,
    bounds,
    rngs: Sequence,
    *,
    n_particles: int = 50,
    max_iter: int = 200,
    options: PSOOptions | None = None,
    **overrides: Any,
) -> list[OptimizeResult]:
    """``len(rngs)`` independent :func:`pso` runs computed together as one array computation.

    Run ``r`` gives exactly the result of ``pso(fun, bounds, rng=rngs[r], ...)`` (when ``fun``
    treats rows independently), but ``fun`` is called once per iteration with the rows of all
    runs stacked run-major: shape ``(len(rngs) * n_particles, dim)``.

    Args:
        fun: Vectorised objective ``(m, dim) -> (m,)``.
        bounds: Search box, ``(dim, 2)``.
        rngs: One seed or ``Generator`` per run (e.g. ``SeedSequence(0).spawn(50)``).
        n_particles: Particles per run.
        max_iter: Iterations.
        options: :class:`PSOOptions`; keyword arguments override its fields.

    Returns:
        One :class:`OptimizeResult` per run (without ``state``).
    """
    return minimize_batch(PSOOptions, options, overrides, fun, bounds, rngs, n_particles, max_iter)


def resume(
    fun: Objective, state: SwarmState, *, callback: Callback | None = None
) -> OptimizeResult:
    """Continue a single-run :class:`SwarmState` (from ``result.state`` or ``SwarmState.load``)
    to ``max_iter``; the outcome is identical to the run never having stopped.

    Works for any variant (the state's options select its rules). A state stopped by a callback
    continues too (its ``stopped`` flag is cleared).

    Raises:
        InvalidParameterError: the state holds several runs (use ``state.select(r)``).
    """
    if not isinstance(state, SwarmState):
        raise InvalidParameterError(f"expected a SwarmState, got {type(state).__name__}")
    if state.n_runs != 1:
        raise InvalidParameterError(
            f"the state holds {state.n_runs} runs; resume one with state.select(r) or use "
            "Swarm.from_state for the whole batch"
        )
    s = state.copy()
    s.stopped = False
    return drive(Swarm.from_state(s), fun, callback)
