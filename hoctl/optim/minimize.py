"""``hoctl.optim.minimize``: every registered optimiser behind one scipy-style function."""

from __future__ import annotations

from typing import Any

from hoctl.errors import InvalidParameterError
from hoctl.optim._inputs import evaluate
from hoctl.optim.result import OptimizeResult

__all__ = ["minimize"]


def minimize(
    fun,
    bounds,
    *,
    method: str = "ipso",
    rng=None,
    maxiter: int = 200,
    popsize: int | None = None,
    x0=None,
    callback=None,
    **options: Any,
) -> OptimizeResult:
    """Minimise a vectorised objective over a box with a registered method.

    ``fun`` receives a whole population at once, rows ``(m, dim)``, and returns ``(m,)``; a
    non-finite value counts as the worst. Randomness comes only from ``rng``: the same seed
    gives the same result, for every method.

    Args:
        fun: The objective ``(m, dim) -> (m,)``.
        bounds: ``(dim, 2)`` rows ``[lo, hi]`` or a ``scipy.optimize.Bounds``.
        method: ``"pso"``, ``"ipso"`` (default), ``"ipso-paper"``, ``"cma"`` (pycma: ``pip
            install 'hoctl[cma]'``), ``"de"`` (SciPy's differential evolution) or a name added
            with :func:`~hoctl.optim.register_method` (:data:`~hoctl.optim.METHODS`).
        rng: Seed, ``SeedSequence`` or ``Generator``.
        maxiter: Iterations after the initial evaluation (generations for ``de``).
        popsize: Rows per iteration: particles (swarms, default 50), λ (``cma``, default
            ``4 + 3 ln dim``), individuals (``de``, default 50; ``15 dim`` below 4 dimensions).
        x0: Points ``(k, dim)`` evaluated in the first population (a design to improve on):
            the swarm's first particles, CMA-ES's initial evaluation and mean, DE's first
            individuals. The result is then never worse than the best of them.
        callback: Called with the intermediate :class:`OptimizeResult` after every iteration;
            ``True`` or ``StopIteration`` stops the run.
        **options: The method's own: a swarm's :class:`~hoctl.optim.PSOOptions` /
            :class:`~hoctl.optim.IPSOOptions` fields (or ``options=``), pycma options and
            ``sigma0`` (box widths, default 0.3), ``differential_evolution``'s ``mutation``,
            ``recombination``, ``strategy``.

    Returns:
        The :class:`OptimizeResult` (``state`` only for the swarms).

    Raises:
        InvalidParameterError: An unknown method or option, bad counts.
        HoctlError: The method's package is missing (the message names the install command).
    """
    from hoctl.optim.methods import make_optimizer

    if callback is not None and not callable(callback):
        raise InvalidParameterError("`callback` must be callable (or None)")
    opt = make_optimizer(method, bounds, rng=rng, max_iter=maxiter, popsize=popsize, x0=x0,
                         **options)  # fmt: skip
    try:
        while not opt.done:
            opt.tell(evaluate(fun, opt.ask()))
            if callback is not None and opt.nit > 0:
                try:
                    stop = callback(opt.result())
                except StopIteration:
                    stop = True
                if stop is True:
                    opt.stop()
    finally:
        opt.close()
    return opt.result()
