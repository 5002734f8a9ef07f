"""The paper's improved particle swarm optimisation (IPSO).

The defaults (:class:`~hoctl.optim.IPSOOptions`) are the variant that beats standard PSO on the
paper's Table 2 functions; ``options=IPSOOptions.spec()`` runs the spec's reconstruction
(``spec/algorithms.md`` section 4).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hoctl.optim.options import IPSOOptions
from hoctl.optim.pso import Callback, Objective, _options, drive, run_batch
from hoctl.optim.result import OptimizeResult
from hoctl.optim.swarm import Swarm

__all__ = ["ipso", "ipso_batch"]


def ipso(
    fun: Objective,
    bounds,
    *,
    n_particles: int = 50,
    max_iter: int = 200,
    rng=None,
    callback: Callback | None = None,
    options: IPSOOptions | None = None,
    **overrides: Any,
) -> OptimizeResult:
    """Minimise ``fun`` over a box with the improved PSO of Zhang et al. (2022).

    Components, each switchable through :class:`IPSOOptions` or a keyword: chaotic logistic
    initialisation (``chaotic_init``), adaptive inertia weight (``inertia``), the accelerations
    (``acceleration``: constant or time-varying), and, while the group fitness variance
    ``delta2`` is below ``epsilon``, the escape move (``escape``) and the global-best mutation
    (``mutation``). Velocity clamping and boundary handling as in :func:`~hoctl.optim.pso`.

    Defaults: chaotic initialisation, bounded adaptive inertia, constant ``c1 = c2 = 2``, the gate
    always open (``epsilon = inf``) with the global-best mutation at every iteration, no escape
    move. This departs from the spec, whose time-varying accelerations keep the swarm from
    contracting and whose gate never opens on the Table 2 functions (``docs/optim.md``);
    ``options=IPSOOptions.spec()`` is the spec's reconstruction (time-varying accelerations,
    ``epsilon = 1e-2``, escape move).

    Args:
        fun: Vectorised objective ``(m, dim) -> (m,)`` (read-only input). ``m`` is
            ``n_particles``, or ``n_particles + 1`` at iterations whose gate is open with
            ``mutation`` on (the last row is the mutated global best).
        bounds: Search box, ``(dim, 2)`` rows ``[lo, hi]`` (or ``scipy.optimize.Bounds``).
        n_particles: Swarm size (``>= 2``).
        max_iter: Iterations (``>= 1``).
        rng: Seed or ``numpy.random.Generator``; the same seed gives the same result.
        callback: ``callback(intermediate_result)`` after every iteration; return ``True`` to
            stop.
        options: :class:`IPSOOptions` (default ``IPSOOptions()``; e.g. ``IPSOOptions.spec()``);
            keyword arguments override its fields (``ipso(f, b, epsilon=0.0)``).

    Returns:
        :class:`OptimizeResult` (``n_escapes`` counts the iterations with the gate open).

    Raises:
        InvalidParameterError: ``lo >= hi``, ``n_particles < 2``, ``max_iter < 1``, bad options.
        ShapeError: malformed bounds, or ``fun`` not returning one value per row.

    Example:
        >>> from hoctl.optim import IPSOOptions, ipso, sphere
        >>> res = ipso(sphere, [(-5, 5)] * 3, rng=0)
        >>> bool(res.fun < 1e-6)
        True
        >>> spec = ipso(sphere, [(-5, 5)] * 3, rng=0, options=IPSOOptions.spec())
    """
    swarm = Swarm(
        bounds,
        n_particles=n_particles,
        max_iter=max_iter,
        options=_options(options, IPSOOptions, overrides),
        rng=rng,
    )
    return drive(swarm, fun, callback)


def ipso_batch(
    fun: Objective,
    bounds,
    rngs: Sequence,
    *,
    n_particles: int = 50,
    max_iter: int = 200,
    options: IPSOOptions | None = None,
    **overrides: Any,
) -> list[OptimizeResult]:
    """``len(rngs)`` independent :func:`ipso` runs computed together as one array computation.

    Run ``r`` gives exactly ``ipso(fun, bounds, rng=rngs[r], ...)`` (for an objective that treats
    rows independently). ``fun`` is called once per iteration with the swarms' rows stacked
    run-major, followed by one mutated global best per run whose gate is open (with the defaults:
    every run, every iteration).
    """
    return run_batch(
        fun,
        bounds,
        rngs,
        n_particles=n_particles,
        max_iter=max_iter,
        options=_options(options, IPSOOptions, overrides),
    )
