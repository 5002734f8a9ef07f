"""One ask/tell interface over every optimiser hoctl drives, and the registry behind
:func:`hoctl.optim.minimize` and ``hoctl tune --optimizer``.

An :class:`AskTell` proposes a population (:meth:`~AskTell.ask`, rows ``(m, dim)`` inside the
box) and takes its fitness back (:meth:`~AskTell.tell`, ``(m,)``); it keeps the best point seen,
a per-iteration history and the evaluation count. The built-in methods:

- ``pso``, ``ipso``, ``ipso-paper``: hoctl's swarms (:class:`~hoctl.optim.Swarm`; their state is
  a :class:`~hoctl.optim.SwarmState`);
- ``cma``: CMA-ES (pycma, the optional dependency ``cma``), in the box scaled to the unit cube,
  its normal draws from the run's own generator;
- ``de``: SciPy's ``differential_evolution``, vectorised (one call per generation, deferred
  updating, no polishing), driven from a helper thread that waits on every call.

A method whose state is not plain arrays (pycma's, SciPy's solver) is checkpointed as its
**replay log** — the rows it asked and the fitness it was told, per iteration, plain arrays: it
is rebuilt from its seed and options and told the logged fitness again, each asked population
checked bit for bit against the log, so the continued run is the uninterrupted one and nothing
is unpickled. :func:`register_method` adds a method of your own.
"""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.optim.result import History, OptimizeResult

__all__ = [
    "METHODS",
    "AskTell",
    "Method",
    "ReplayMismatch",
    "ReplayOptimizer",
    "get_method",
    "make_optimizer",
    "register_method",
    "replay",
]


#: The fitness a library is told for a non-finite value.
_WORST = 1e150


class ReplayMismatch(HoctlError):
    """A replay log that the optimiser does not reproduce (another version of the library, other
    options or another seed)."""


# ---------------------------------------------------------------- the interface
class AskTell:
    """The interface the tuner and :func:`~hoctl.optim.minimize` drive.

    Attributes:
        method: The registry name.
        bounds: The box, ``(dim, 2)``.
        max_iter: Planned iterations (the initial evaluation is iteration 0).
    """

    method: str = ""
    bounds: np.ndarray
    max_iter: int

    def ask(self) -> np.ndarray:
        """The next population to evaluate, ``(m, dim)`` inside the box."""
        raise NotImplementedError

    def tell(self, fitness: np.ndarray) -> None:
        """The fitness of the population last asked, ``(m,)`` (non-finite: the worst)."""
        raise NotImplementedError

    @property
    def done(self) -> bool:
        """True once the planned iterations are done (or :meth:`stop` was called)."""
        raise NotImplementedError

    @property
    def nit(self) -> int:
        """Iterations done (``0`` after the initial evaluation)."""
        raise NotImplementedError

    def stop(self) -> None:
        """End the run now (the result is the best so far)."""
        raise NotImplementedError

    def result(self) -> OptimizeResult:
        """The :class:`OptimizeResult` so far."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what the method holds (a helper thread)."""


@dataclass(frozen=True)
class Method:
    """A registered optimiser.

    Attributes:
        name: Its registry name.
        make: ``make(bounds, *, rng, max_iter, popsize, x0, **options) -> AskTell``; ``x0``
            ``(k, dim)`` or ``None``: points evaluated first (the design), so the result can be
            no worse than them.
        popsize: The default population ``popsize(dim) -> int``.
        summary: One line for ``--help`` and the docs.
        requires: The module it imports (for the message when it is missing), or ``None``.
    """

    name: str
    make: Callable[..., AskTell]
    popsize: Callable[[int], int]
    summary: str
    requires: str | None = None


#: The registry: name -> :class:`Method`.
METHODS: dict[str, Method] = {}


def register_method(method: Method, *, replace: bool = False) -> Method:
    """Add ``method`` to :data:`METHODS` (``replace=True`` to overwrite a name)."""
    if not isinstance(method, Method):
        raise InvalidParameterError(f"register a hoctl.optim.Method, got {type(method).__name__}")
    if method.name in METHODS and not replace:
        raise InvalidParameterError(
            f"an optimiser named {method.name!r} is registered already; pass replace=True."
        )
    METHODS[method.name] = method
    return method


def get_method(name: str) -> Method:
    """The registered :class:`Method` ``name``.

    Raises:
        InvalidParameterError: No such method (the message lists them).
    """
    if name not in METHODS:
        raise InvalidParameterError(
            f"unknown optimiser {name!r}; choose one of {sorted(METHODS)} "
            "(or register your own with hoctl.optim.register_method)."
        )
    return METHODS[name]


def make_optimizer(
    method: str,
    bounds,
    *,
    rng=None,
    max_iter: int = 200,
    popsize: int | None = None,
    x0=None,
    **options: Any,
) -> AskTell:
    """A fresh :class:`AskTell` of the registered ``method`` (see :func:`~hoctl.optim.minimize`
    for the arguments)."""
    from hoctl.optim._inputs import as_bounds

    m = get_method(method)
    box = as_bounds(bounds)
    if int(max_iter) != max_iter or max_iter < 1:
        raise InvalidParameterError(f"max_iter must be a positive integer, got {max_iter!r}.")
    size = m.popsize(box.shape[0]) if popsize is None else popsize
    if int(size) != size or size < 2:
        raise InvalidParameterError(f"popsize must be an integer >= 2, got {popsize!r}.")
    rows = None
    if x0 is not None:
        rows = np.atleast_2d(np.asarray(x0, dtype=float))
        if rows.ndim != 2 or rows.shape[1] != box.shape[0]:
            raise ShapeError(f"x0 must have {box.shape[0]} coordinates, got {np.shape(x0)}.")
        rows = np.clip(rows, box[:, 0], box[:, 1])
    if m.requires is not None:
        _require(m.requires, m.name)
    return m.make(box, rng=rng, max_iter=int(max_iter), popsize=int(size), x0=rows, **options)


def _require(module: str, name: str) -> None:
    import importlib.util

    if importlib.util.find_spec(module) is None:
        raise HoctlError(
            f"the {name!r} optimiser needs the Python package '{module}'; install it with "
            f"pip install 'hoctl[{module}]' (or pip install {module})."
        )


def _seed_int(rng) -> int:
    """A 31-bit seed from ``rng`` (an int, a SeedSequence, a Generator or None)."""
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    return int(gen.integers(1, 2**31 - 1))


# ---------------------------------------------------------------- the swarms
class SwarmOptimizer(AskTell):
    """A :class:`~hoctl.optim.Swarm` as an :class:`AskTell` (its own ask/tell and state)."""

    def __init__(self, swarm, method: str) -> None:
        self.swarm, self.method = swarm, method
        self.bounds = swarm.state.bounds
        self.max_iter = swarm.state.max_iter

    def ask(self) -> np.ndarray:
        return self.swarm.ask()

    def tell(self, fitness) -> None:
        self.swarm.tell(fitness)

    @property
    def done(self) -> bool:
        return self.swarm.done

    @property
    def nit(self) -> int:
        return self.swarm.nit

    def stop(self) -> None:
        self.swarm.stop()

    def result(self) -> OptimizeResult:
        import dataclasses

        return dataclasses.replace(self.swarm.result(), method=self.method)


def _swarm_method(name: str, options: Callable[[], Any]) -> Callable[..., AskTell]:
    def make(bounds, *, rng, max_iter, popsize, x0, **overrides) -> AskTell:
        from hoctl.optim._driver import with_initial_particles
        from hoctl.optim.options import with_overrides
        from hoctl.optim.swarm import Swarm

        opts = overrides.pop("options", None) or options()
        swarm = Swarm(bounds, n_particles=popsize, max_iter=max_iter,
                      options=with_overrides(opts, overrides), rng=rng)  # fmt: skip
        if x0 is not None:
            swarm = with_initial_particles(swarm, x0[:popsize])
        return SwarmOptimizer(swarm, name)

    return make


# ---------------------------------------------------------------- replayable methods
@dataclass
class _Log:
    rows: list[np.ndarray] = field(default_factory=list)
    fitness: list[np.ndarray] = field(default_factory=list)


class ReplayOptimizer(AskTell):
    """The bookkeeping of a method driven through its library's own ask/tell (or a helper
    thread): the best point seen, the history, counts, the replay log; a subclass gives
    :meth:`_propose` (the library's next population in the box, or ``None`` when it has
    finished) and :meth:`_learn` (its fitness back).

    Iteration 0 is the initial evaluation: the ``x0`` rows when given (the design), else the
    library's first population. A non-finite fitness is told to the library as ``1e150`` (worse
    than any fitness a problem should give, and still squared without overflow by the
    libraries' statistics), and counted.
    """

    def __init__(self, bounds, max_iter: int, x0, settings: dict[str, Any]) -> None:
        self.bounds = np.asarray(bounds, dtype=float)
        self.max_iter = int(max_iter)
        self.settings = settings
        self._x0 = x0
        self._nit = -1  # the initial evaluation makes it 0
        self._stopped = False
        self._pending: np.ndarray | None = None
        self._from_library = False
        self._best_x = np.full(self.bounds.shape[0], np.nan)
        self._best_f = math.inf
        self._hist_best: list[float] = []
        self._hist_mean: list[float] = []
        self.nfev = 0
        self.n_nonfinite = 0
        self.log = _Log()

    # the library's side
    def _propose(self) -> np.ndarray | None:
        raise NotImplementedError

    def _learn(self, fitness: np.ndarray) -> None:
        raise NotImplementedError

    # AskTell
    def ask(self) -> np.ndarray:
        if self._pending is not None:
            return self._pending
        if self.done:
            raise InvalidParameterError("the optimiser is done; ask() has nothing to propose.")
        if self._nit < 0 and self._x0 is not None:
            rows, self._from_library = self._x0, False
        else:
            rows = self._propose()
            if rows is None:  # the library stopped by itself
                self._stopped = True
                raise InvalidParameterError("the optimiser has finished; nothing to propose.")
            self._from_library = True
        self._pending = np.clip(np.asarray(rows, dtype=float), self.bounds[:, 0], self.bounds[:, 1])
        return self._pending

    def tell(self, fitness) -> None:
        rows = self._pending
        if rows is None:
            raise InvalidParameterError("tell() without a pending ask().")
        f = np.asarray(fitness, dtype=float).reshape(-1)
        if f.shape != (rows.shape[0],):
            raise ShapeError(f"tell() needs {rows.shape[0]} values, got {np.shape(fitness)}.")
        self.log.rows.append(rows.copy())
        self.log.fitness.append(f.copy())
        finite = np.isfinite(f)
        self.nfev += f.size
        self.n_nonfinite += int(np.sum(~finite))
        if finite.any():
            i = int(np.argmin(np.where(finite, f, np.inf)))
            if f[i] < self._best_f:
                self._best_f, self._best_x = float(f[i]), rows[i].copy()
        self._pending = None
        if self._from_library:
            self._learn(np.where(finite, f, _WORST))
        self._nit += 1
        self._hist_best.append(self._best_f)
        self._hist_mean.append(float(np.mean(f[finite])) if finite.any() else math.nan)
        if self._nit >= self.max_iter:
            self.close()

    @property
    def done(self) -> bool:
        return self._stopped or self._nit >= self.max_iter

    @property
    def nit(self) -> int:
        return max(self._nit, 0)

    def stop(self) -> None:
        self._stopped = True
        self.close()

    def result(self) -> OptimizeResult:
        n = len(self._hist_best)
        status = 1 if self._stopped and self._nit < self.max_iter else (0 if self.done else 2)
        message = ("planned iterations done", "stopped", "running")[status]
        nan = np.full(n, np.nan)
        return OptimizeResult(
            x=self._best_x.copy(),
            fun=self._best_f,
            nit=self.nit,
            nfev=self.nfev,
            n_nonfinite=self.n_nonfinite,
            n_escapes=0,
            success=bool(np.isfinite(self._best_f)),
            status=status,
            message=message,
            method=self.method,
            history=History(
                best=np.array(self._hist_best),
                mean=np.array(self._hist_mean),
                diversity=nan,
                delta2=nan.copy(),
                escaped=np.zeros(n, dtype=bool),
            ),
        )


def replay(optimizer: ReplayOptimizer, rows: list[np.ndarray], fitness: list[np.ndarray]):
    """Tell a fresh ``optimizer`` a logged run again: each population it asks must equal the
    logged rows bit for bit; no objective is called.

    Raises:
        ReplayMismatch: A population differs (another library version, seed or options).
    """
    for k, (want, f) in enumerate(zip(rows, fitness, strict=True)):
        got = optimizer.ask()
        if got.shape != want.shape or not np.array_equal(got, want):
            optimizer.close()
            raise ReplayMismatch(
                f"the {optimizer.method} optimiser does not repeat iteration {k} of its log "
                "(another version of its library, another seed or other options)."
            )
        optimizer.tell(f)
    return optimizer


class CMAOptimizer(ReplayOptimizer):
    """CMA-ES (pycma) in the unit cube ``u = (x − lo) / (hi − lo)``, started at the first ``x0``
    row (else the box's centre) with step ``sigma0`` (default 0.3 of the box), pycma's
    ``BoundTransform`` keeping every row inside; normal draws from the run's generator."""

    method = "cma"

    def __init__(self, bounds, *, rng, max_iter, popsize, x0, sigma0: float = 0.3, **opts):
        import cma

        super().__init__(bounds, max_iter, x0, {"popsize": popsize, "sigma0": sigma0, **opts})
        if not 0 < float(sigma0) <= 1:
            raise InvalidParameterError(f"sigma0 must be in (0, 1] (box widths), got {sigma0!r}.")
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        self._lo, self._width = lo, hi - lo
        start = np.full(lo.size, 0.5) if x0 is None else (x0[0] - lo) / self._width
        gen = np.random.default_rng(_seed_int(rng))
        options = {
            "bounds": [0.0, 1.0],
            "popsize": int(popsize),
            "seed": math.nan,  # pycma leaves numpy's global state alone
            "randn": lambda lam, n: gen.standard_normal((lam, n)),
            "verbose": -10,  # no output, no signals file read
            "verb_log": 0,  # no outcmaes/ files
            "verb_disp": 0,
            "maxiter": math.inf,
            "tolfun": 0.0, "tolfunhist": 0.0, "tolx": 0.0, "tolstagnation": math.inf,
            "tolflatfitness": math.inf, "tolfunrel": 0.0,
            **opts,
        }  # fmt: skip
        try:
            self._es = cma.CMAEvolutionStrategy(np.clip(start, 0.0, 1.0), float(sigma0), options)
        except (ValueError, TypeError) as exc:
            raise InvalidParameterError(f"CMA-ES refused its options: {exc}") from exc
        self._asked: list | None = None

    def _propose(self):
        self._asked = self._es.ask()
        u = np.array(self._asked, dtype=float)
        return self._lo + np.clip(u, 0.0, 1.0) * self._width

    def _learn(self, fitness) -> None:
        self._es.tell(self._asked, [float(v) for v in fitness])


class _Stopped(BaseException):
    """Raised inside the DE thread's objective to end it."""


class DEOptimizer(ReplayOptimizer):
    """SciPy's ``differential_evolution`` (vectorised, ``updating="deferred"``, no polishing, no
    convergence stop: it runs its generations) in a helper thread whose objective hands each
    generation's trial rows to :meth:`ask` and waits for :meth:`tell`. The initial population:
    the ``x0`` rows, then a Latin hypercube from the run's generator."""

    method = "de"

    def __init__(self, bounds, *, rng, max_iter, popsize, x0, **opts):
        super().__init__(bounds, max_iter, None, {"popsize": popsize, **opts})
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        gen = np.random.default_rng(_seed_int(rng))
        from scipy.stats import qmc

        init = lo + qmc.LatinHypercube(d=lo.size, rng=gen).random(int(popsize)) * (hi - lo)
        self._design = None
        if x0 is not None:
            k = min(len(x0), int(popsize))
            init[:k] = self._design = x0[:k]
        if int(popsize) < 5:
            raise InvalidParameterError(f"de needs a population of at least 5, got {popsize}.")
        self._to_thread: queue.Queue = queue.Queue()
        self._from_thread: queue.Queue = queue.Queue()
        kwargs = {"mutation": (0.5, 1.0), "recombination": 0.7, "strategy": "best1bin", **opts}
        bounds_list = [tuple(b) for b in self.bounds]

        def objective(x):  # x (dim, S) -> (S,)
            self._from_thread.put(("ask", np.ascontiguousarray(np.asarray(x, dtype=float).T)))
            reply = self._to_thread.get()
            if reply is None:
                raise _Stopped
            return reply

        def run() -> None:
            from scipy.optimize import differential_evolution

            try:
                differential_evolution(
                    objective, bounds_list, init=init, maxiter=int(max_iter), tol=0.0, atol=0.0,
                    polish=False, updating="deferred", vectorized=True, rng=gen, **kwargs,
                )  # fmt: skip
                self._from_thread.put(("done", None))
            except _Stopped:
                pass
            except BaseException as exc:
                self._from_thread.put(("error", exc))

        self._thread = threading.Thread(target=run, name="hoctl-de", daemon=True)
        self._thread.start()

        self._next = self._receive()

    def _receive(self):
        """The thread's next message: a population, or ``None`` when it has finished."""
        kind, value = self._from_thread.get()
        if kind == "error":
            raise InvalidParameterError(f"differential evolution failed: {value}") from value
        if kind == "done":
            self._finished = True
            return None
        return value

    @property
    def done(self) -> bool:
        return super().done or getattr(self, "_finished", False)

    def _propose(self):
        rows, self._next = self._next, None
        if self._design is not None and rows is not None:  # SciPy keeps its population scaled
            k = len(self._design)  # to [0, 1]: the first rows are the design to round-off;
            rows = rows.copy()  # the design itself is evaluated
            rows[:k] = self._design
            self._design = None
        return rows

    def _learn(self, fitness) -> None:
        self._to_thread.put(np.asarray(fitness, dtype=float))
        self._next = self._receive()  # the next generation, or the end: done is then known

    def close(self) -> None:
        thread = getattr(self, "_thread", None)
        if thread is not None and thread.is_alive():
            self._to_thread.put(None)
            thread.join(timeout=5.0)


def _cma_popsize(d: int) -> int:
    return 4 + int(3 * math.log(d))


def _register_builtins() -> None:
    from hoctl.optim.ipso import IPSOOptions
    from hoctl.optim.options import PSOOptions

    for name, opts, text in (
        ("pso", PSOOptions, "standard PSO (linear inertia, constant accelerations)"),
        ("ipso", IPSOOptions, "hoctl's default improved PSO"),
        ("ipso-paper", IPSOOptions.paper, "the paper's IPSO as literally as it stays well-posed"),
    ):
        register_method(Method(name, _swarm_method(name, opts), lambda d: 50, text))
    register_method(Method("cma", CMAOptimizer, _cma_popsize,
                           "CMA-ES (pycma), in the unit-scaled box", requires="cma"))  # fmt: skip
    register_method(Method("de", DEOptimizer, lambda d: max(5, 15 * d) if d < 4 else 50,
                           "SciPy's differential evolution, vectorised"))  # fmt: skip


_register_builtins()
