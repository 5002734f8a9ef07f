"""Particle swarm optimisers: standard PSO and the paper's improved PSO (IPSO).

The core is a scipy.optimize-like function over a vectorised objective::

    from hoctl.optim import ipso, minimize, sphere
    res = ipso(sphere, [(-100, 100)] * 10, rng=1)
    res.x, res.fun, res.nit, res.nfev, res.history.best
    minimize(sphere, [(-100, 100)] * 10, method="cma", rng=1)   # pso, ipso, ipso-paper, cma, de

:func:`minimize` drives every registered method (:data:`METHODS`, :func:`register_method`)
through one ask/tell interface (:class:`AskTell`), the one ``hoctl tune --optimizer`` uses.

``fun`` receives all particles at once, shape ``(m, dim)``, and returns ``(m,)``. Randomness comes
only from ``rng``. ``ipso`` defaults to the variant that beats standard PSO on the paper's Table 2
(constant accelerations, global-best mutation at every iteration, no escape move);
``options=IPSOOptions.paper()`` is the paper's IPSO read as literally as it stays well-posed.
:class:`Swarm` is the engine behind both functions (ask/tell stepping, checkpoint/resume through
:class:`SwarmState`, and R independent swarms batched into one array computation for
:func:`pso_batch`/:func:`ipso_batch`); it runs the step rules its options build
(:class:`PSORules`, :class:`IPSORules`), so a variant of your own plugs in as an options subclass
with a rules subclass. See ``docs/optim.md``.
"""

from __future__ import annotations

from hoctl.optim.functions import (
    BENCHMARKS,
    BenchmarkFunction,
    ackley,
    get_benchmark,
    noncontinuous_rastrigin,
    rastrigin,
    rosenbrock,
    sphere,
)
from hoctl.optim.ipso import IPSOOptions, IPSORules, ipso, ipso_batch
from hoctl.optim.methods import (
    METHODS,
    AskTell,
    Method,
    ReplayMismatch,
    get_method,
    make_optimizer,
    register_method,
)
from hoctl.optim.minimize import minimize
from hoctl.optim.options import PSOOptions, PSORules
from hoctl.optim.pso import pso, pso_batch, resume
from hoctl.optim.result import History, OptimizeResult
from hoctl.optim.state import SwarmState
from hoctl.optim.swarm import Swarm

__all__ = [
    "BENCHMARKS",
    "METHODS",
    "AskTell",
    "BenchmarkFunction",
    "History",
    "IPSOOptions",
    "IPSORules",
    "Method",
    "OptimizeResult",
    "PSOOptions",
    "PSORules",
    "ReplayMismatch",
    "Swarm",
    "SwarmState",
    "ackley",
    "get_benchmark",
    "get_method",
    "ipso",
    "ipso_batch",
    "make_optimizer",
    "minimize",
    "noncontinuous_rastrigin",
    "pso",
    "pso_batch",
    "rastrigin",
    "register_method",
    "resume",
    "rosenbrock",
    "sphere",
]
