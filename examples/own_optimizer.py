"""An optimiser of one's own, registered beside hoctl's and used by ``hoctl tune``.

A (1, λ) local random search: each iteration draws λ points around the best point so far, with a
step that grows after an iteration that found a better point and shrinks after one that did not
(a success rule, as in the early evolution strategies). Subclassing ``ReplayOptimizer`` gives it
hoctl's bookkeeping — the best point, the history, the counts, the design as the first evaluation
— and a replay log, so its runs are seeded, checkpointed and resumed by ``hoctl tune`` like the
built-in methods'.

Run it from Python::

    python examples/own_optimizer.py

or tune with it from the command line (the file registers the method when imported)::

    hoctl tune --import examples/own_optimizer.py --optimizer local-random --iters 10 --out tune-lrs
"""

from __future__ import annotations

import numpy as np

from hoctl.optim import Method, minimize, rastrigin, register_method
from hoctl.optim.methods import ReplayOptimizer

__all__ = ["LocalRandomSearch"]


class LocalRandomSearch(ReplayOptimizer):
    """λ normal draws around the best point, the step ``scale`` box widths at first, × 1.5 after
    an iteration that improved the best point (at most 0.5) and × 0.75 after one that did not.

    Args:
        bounds: The box, ``(dim, 2)``.
        rng: A seed or generator: the only source of randomness.
        max_iter: Iterations after the initial evaluation.
        popsize: Points per iteration (λ).
        x0: Points evaluated first ``(k, dim)`` (the tuner's design), or ``None``.
        scale: The initial step [box widths].
    """

    method = "local-random"

    def __init__(self, bounds, *, rng, max_iter, popsize, x0, scale: float = 0.2):
        super().__init__(bounds, max_iter, x0, {"popsize": popsize, "scale": scale})
        self._gen = np.random.default_rng(rng)
        self._lam = int(popsize)
        self._step = float(scale)
        self._last_best = np.inf

    def _propose(self) -> np.ndarray:
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        if not np.isfinite(self._best_f):  # nothing evaluated yet: the whole box
            return self._gen.uniform(lo, hi, (self._lam, lo.size))
        z = self._gen.standard_normal((self._lam, lo.size))
        return self._best_x + self._step * (hi - lo) * z  # clipped to the box by the base class

    def _learn(self, fitness: np.ndarray) -> None:
        improved = self._best_f < self._last_best  # the base class has taken the new best in
        self._step = min(1.5 * self._step, 0.5) if improved else 0.75 * self._step
        self._last_best = self._best_f


register_method(
    Method("local-random", LocalRandomSearch, lambda dim: 10, "local random search (an example)"),
    replace=True,  # importing the file twice (a script, then a tuner's --import) is harmless
)


if __name__ == "__main__":
    res = minimize(rastrigin, [(-5.12, 5.12)] * 4, method="local-random", rng=0, maxiter=100)
    print(f"{res.method}: f = {res.fun:.4g} after {res.nit} iterations, {res.nfev} evaluations")
