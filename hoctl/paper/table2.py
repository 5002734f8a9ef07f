"""The paper's Table 2 protocol: best/mean/std of the final best value over independent runs.

For every benchmark function and optimiser, ``runs`` independent swarms (seeded from
``SeedSequence(seed).spawn(runs)``, the same seeds for every optimiser and function) are run
together as one batched array computation (see :class:`~hoctl.optim.Swarm`). The figure is written
with :func:`hoctl.viz.plots.save_figure`. The optimisers
compared are standard PSO (``pso``), hoctl's default IPSO (``ipso``) and the paper's IPSO read as
literally as it stays well-posed (``ipso-paper``, ``IPSOOptions.paper()``). Also here: the paper's
Table 2 values and the ablation variants. The protocol and the measured numbers are described in
``docs/optim.md`` ("Table 2 reproduction", "Ablation").
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.optim import IPSOOptions, PSOOptions, Swarm, get_benchmark

__all__ = [
    "OPTIMIZERS",
    "PAPER_COUNTERPART",
    "PAPER_RELIABLE",
    "PAPER_TABLE2",
    "PRESET_VARIANTS",
    "RunStats",
    "Table2Protocol",
    "Table2Result",
    "ablation_variants",
    "default_methods",
    "plot_convergence",
    "run_table2",
]

#: The paper's Table 2 (D = 10, 50 runs, population 50, 200 iterations), exponent signs restored.
PAPER_TABLE2: dict[str, dict[str, dict[str, float]]] = {
    "f1": {
        "pso": {"best": 2.869e-12, "mean": 6.149297e-4, "std": 2.296402e-3},
        "ipso": {"best": 2.931071e-22, "mean": 1.103658e-17, "std": 3.203834e-17},
    },
    "f2": {
        "pso": {"best": 2.136403, "mean": 6.277601, "std": 2.077086},
        "ipso": {"best": 9.210587e-2, "mean": 3.972730, "std": 2.757420},
    },
    "f3": {
        "pso": {"best": 3.253477e-9, "mean": 0.3731386, "std": 0.6930378},
        "ipso": {"best": 2.269699e-11, "mean": 1.493499e-9, "std": 1.896008e-9},
    },
    "f4": {
        "pso": {"best": 2.1520, "mean": 2.69, "std": 8.43},
        "ipso": {"best": 1.0473, "mean": 1.13, "std": 1.73},
    },
    "f5": {
        "pso": {"best": 2.82, "mean": 3.81, "std": 1.00},
        "ipso": {"best": 1.102, "mean": 1.39, "std": 1.78},
    },
}

#: Whether a paper row is internally consistent. The f4/f5 rows are not: a std of 8.43 with
#: best 2.15 and mean 2.69 over 50 runs is impossible, and a std above the mean - best gap as
#: in f4/f5 IPSO (1.73 vs 0.08) needs a heavy upper tail that contradicts the small means.
PAPER_RELIABLE: dict[str, bool] = {"f1": True, "f2": True, "f3": True, "f4": False, "f5": False}


@dataclass(frozen=True)
class Table2Protocol:
    """Parameters of the protocol (the defaults are the paper's).

    Attributes:
        runs: Independent runs per function and optimiser.
        iters: Iterations per run.
        pop: Particles per swarm.
        dim: Dimension ``D``.
        functions: Benchmark keys or names (``"f1"`` ... ``"f5"``).
        seed: Root seed; run ``r`` uses ``SeedSequence(seed).spawn(runs)[r]``.
    """

    runs: int = 50
    iters: int = 200
    pop: int = 50
    dim: int = 10
    functions: tuple[str, ...] = ("f1", "f2", "f3", "f4", "f5")
    seed: int = 0

    def __post_init__(self) -> None:
        for name, minimum in (("runs", 1), ("iters", 1), ("pop", 2), ("dim", 1), ("seed", 0)):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, np.integer))
                or (value < minimum)
            ):
                raise InvalidParameterError(
                    f"`{name}` must be an integer >= {minimum}, got {value!r}"
                )
        if not self.functions:
            raise InvalidParameterError("`functions` must name at least one benchmark")
        keys = tuple(get_benchmark(f).key for f in self.functions)
        for key in keys:
            if self.dim < get_benchmark(key).min_dim:
                raise InvalidParameterError(
                    f"{key} needs dim >= {get_benchmark(key).min_dim}, got {self.dim}"
                )
        object.__setattr__(self, "functions", tuple(dict.fromkeys(keys)))

    def seeds(self) -> list[np.random.SeedSequence]:
        """One seed sequence per run (shared by every optimiser and function)."""
        return np.random.SeedSequence(int(self.seed)).spawn(int(self.runs))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self) | {"functions": list(self.functions)}


@dataclass(frozen=True)
class RunStats:
    """Statistics of the final best values of the runs (``std`` with ``ddof=1``, as MATLAB)."""

    best: float
    mean: float
    std: float
    median: float
    worst: float

    @classmethod
    def of(cls, values: np.ndarray) -> RunStats:
        v = np.asarray(values, dtype=float)
        std = float(np.std(v, ddof=1)) if v.size > 1 else 0.0
        return cls(float(v.min()), float(v.mean()), std, float(np.median(v)), float(v.max()))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Table2Result:
    """Outcome of :func:`run_table2`.

    Attributes:
        protocol: The protocol run.
        methods: Optimiser label -> options.
        finals: ``finals[f][label]``: final best value of every run, shape ``(runs,)``.
        curves: ``curves[f][label]``: mean over runs of the best-so-far, shape ``(iters + 1,)``.
        escapes: ``escapes[f][label]``: mean number of iterations with the variance gate open.
        seconds: ``seconds[f][label]``: wall time of that batch [s].
        wall_s: Total wall time [s].
    """

    protocol: Table2Protocol
    methods: dict[str, PSOOptions]
    finals: dict[str, dict[str, np.ndarray]]
    curves: dict[str, dict[str, np.ndarray]]
    escapes: dict[str, dict[str, float]]
    seconds: dict[str, dict[str, float]]
    wall_s: float

    def stats(self, function: str, method: str) -> RunStats:
        return RunStats.of(self.finals[function][method])

    def method_seconds(self, method: str) -> float:
        """Wall time of one optimiser over all functions [s]."""
        return float(sum(self.seconds[f][method] for f in self.seconds))


#: The optimisers of the Table 2 comparison, by label.
OPTIMIZERS: dict[str, Callable[[], PSOOptions]] = {
    "pso": PSOOptions,
    "ipso": IPSOOptions,
    "ipso-paper": IPSOOptions.paper,
}

#: The row of the paper's Table 2 that each optimiser is compared with (both IPSO variants are
#: attempts at the paper's IPSO).
PAPER_COUNTERPART: dict[str, str] = {"pso": "pso", "ipso": "ipso", "ipso-paper": "ipso"}

#: Ablation rows that change several fields at once (every other row changes exactly one).
PRESET_VARIANTS = ("paper preset", "default preset")


def default_methods(labels: Sequence[str] | None = None) -> dict[str, PSOOptions]:
    """``pso`` (standard), ``ipso`` (hoctl's default IPSO) and ``ipso-paper``
    (``IPSOOptions.paper()``), or the subset named by ``labels``.

    Raises:
        InvalidParameterError: an unknown label.
    """
    labels = list(OPTIMIZERS) if labels is None else list(dict.fromkeys(labels))
    unknown = [label for label in labels if label not in OPTIMIZERS]
    if unknown or not labels:
        raise InvalidParameterError(
            f"unknown optimiser(s) {', '.join(map(repr, unknown)) or '(none given)'}; "
            f"choose from {', '.join(OPTIMIZERS)}"
        )
    return {label: OPTIMIZERS[label]() for label in labels}


def ablation_variants(base: IPSOOptions | None = None) -> dict[str, IPSOOptions]:
    """``base`` (default ``IPSOOptions()``) and ``base`` with each IPSO component turned off
    (or changed) in turn, plus the paper preset (``IPSOOptions.paper()``) and the default preset
    as whole rows.

    Every row except ``"full"`` and :data:`PRESET_VARIANTS` differs from ``base`` in exactly one
    field; rows equal to ``base`` are left out.
    """
    base = IPSOOptions() if base is None else base
    rep = dataclasses.replace
    variants = {
        "full": base,
        "no chaotic init": rep(base, chaotic_init=False),
        "linear inertia": rep(base, inertia="linear"),
        "AIWF inertia": rep(base, inertia="aiwf"),
        "constant c1=c2=2": rep(base, acceleration="constant"),
        "TVAC (paper preset)": rep(base, acceleration="tvac"),
        "TVAC as printed": rep(base, acceleration="literal"),
        "gate never opens": rep(base, epsilon=0.0),
        "paper-preset gate (eps=1e-2)": rep(base, epsilon=1e-2),
        "gate always open": rep(base, epsilon=np.inf),
        "no escape move": rep(base, escape=False),
        "with escape move": rep(base, escape=True),
        "no gbest mutation": rep(base, mutation=False),
        "paper preset": IPSOOptions.paper(),
        "default preset": IPSOOptions(),
    }
    # Drop the variants that equal the base (e.g. "TVAC (paper preset)" around the paper preset).
    return {k: v for k, v in variants.items() if k == "full" or v != base}


def run_table2(
    protocol: Table2Protocol | None = None,
    methods: Mapping[str, PSOOptions] | None = None,
) -> Table2Result:
    """Run the protocol for every function and optimiser (each as one batch of ``runs`` swarms).

    Args:
        protocol: Runs, iterations, population, dimension, functions, seed.
        methods: Label -> :class:`PSOOptions`/:class:`IPSOOptions`; default
            :func:`default_methods` (``pso``, ``ipso``, ``ipso-paper``).
    """
    protocol = Table2Protocol() if protocol is None else protocol
    methods = default_methods() if methods is None else dict(methods)
    if not methods:
        raise InvalidParameterError("`methods` must contain at least one optimiser")
    seeds = protocol.seeds()
    finals: dict = {}
    curves: dict = {}
    escapes: dict = {}
    seconds: dict = {}
    t_all = time.perf_counter()
    for key in protocol.functions:
        bench = get_benchmark(key)
        bounds = bench.bounds(protocol.dim)
        finals[key], curves[key], escapes[key], seconds[key] = {}, {}, {}, {}
        for label, options in methods.items():
            t0 = time.perf_counter()
            swarm = Swarm(
                bounds,
                n_particles=protocol.pop,
                max_iter=protocol.iters,
                options=options,
                rngs=seeds,
            )
            results = swarm.run(bench.fun).results()
            seconds[key][label] = time.perf_counter() - t0
            finals[key][label] = np.array([r.fun for r in results])
            curves[key][label] = np.mean([r.history.best for r in results], axis=0)
            escapes[key][label] = float(np.mean([r.n_escapes for r in results]))
    return Table2Result(
        protocol, dict(methods), finals, curves, escapes, seconds, time.perf_counter() - t_all
    )


_STYLES = {"pso": ("tab:blue", "-"), "ipso": ("tab:red", "-"), "ipso-paper": ("tab:orange", "--")}


def plot_convergence(result: Table2Result, methods: Sequence[str] | None = None):
    """Mean best-so-far vs iteration (log scale), one panel per function.

    Returns:
        A ``matplotlib.figure.Figure`` (made without pyplot, so no display is needed).

    Raises:
        HoctlError: matplotlib is not installed (``pip install hoctl[viz]``).
    """
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise HoctlError(
            "plotting needs matplotlib: pip install 'hoctl[viz]' (or pass --no-plot)"
        ) from exc
    labels = list(methods) if methods is not None else list(result.methods)
    keys = list(result.curves)
    ncols = min(3, len(keys))
    nrows = -(-len(keys) // ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.3 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    it = np.arange(result.protocol.iters + 1)
    floor = np.finfo(float).tiny
    for ax, key in zip(axes, keys, strict=False):
        bench = get_benchmark(key)
        for label in labels:
            color, ls = _STYLES.get(label, (None, ":"))
            y = np.maximum(result.curves[key][label], floor)
            ax.semilogy(it, y, color=color, linestyle=ls, label=label)
        ax.set_title(f"{key} {bench.title} (D={result.protocol.dim})")
        ax.set_xlabel("iteration")
        ax.set_ylabel(f"mean best-so-far ({result.protocol.runs} runs)")
        ax.grid(True, which="major", alpha=0.3)
    for ax in axes[len(keys) :]:
        ax.set_visible(False)
    axes[0].legend()
    return fig
