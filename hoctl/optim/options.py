"""Standard PSO's options and step rules: the base classes every swarm variant extends.

A swarm variant is a pair: a frozen options dataclass (its parameters, validated on construction)
and a rules class (the step rules those parameters select). The options object builds its rules
(:meth:`PSOOptions.make_rules`), and the engine (:class:`~hoctl.optim.Swarm`) calls the rules'
hooks every iteration, so it runs whatever variant it is given without knowing it.

:class:`PSOOptions` and :class:`PSORules` are standard PSO and the base classes; IPSO's pair,
``IPSOOptions``/``IPSORules``, is in :mod:`hoctl.optim.ipso`. They sit here, below the engine,
because the engine runs standard PSO when it is given no options. The helpers at the end
(:func:`with_overrides`, :func:`options_to_dict`, :func:`options_from_dict`) serve every variant.
The hooks and their order within a move are described in ``docs/optim.md`` ("How a variant plugs
into the engine").
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple, TypeVar

import numpy as np

from hoctl.errors import InvalidParameterError, listed

__all__ = [
    "FitnessStats",
    "PSOOptions",
    "PSORules",
    "check_choice",
    "check_real",
    "options_from_dict",
    "options_to_dict",
    "with_overrides",
]

Boundary = Literal["clip", "reflect"]

_O = TypeVar("_O", bound="PSOOptions")

_BOUNDARIES = ("clip", "reflect")


def check_real(
    name: str,
    value: Any,
    *,
    low: float | None = None,
    low_open: bool = False,
    allow_inf: bool = False,
) -> None:
    """Raise :class:`InvalidParameterError` unless ``value`` is a real number ``>= low`` (``> low``
    with ``low_open``), finite unless ``allow_inf``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidParameterError(f"`{name}` must be a real number, got {value!r}")
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise InvalidParameterError(f"`{name}` must be finite, got {value!r}")
    if low is not None and (value <= low if low_open else value < low):
        op = ">" if low_open else ">="
        raise InvalidParameterError(f"`{name}` must be {op} {low}, got {value!r}")


def check_choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    """Raise :class:`InvalidParameterError` unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise InvalidParameterError(
            f"`{name}` must be one of {', '.join(map(repr, choices))}, got {value!r}"
        )


class FitnessStats(NamedTuple):
    """Statistics of the current fitness of R swarms, computed once per iteration by the engine.

    Attributes:
        mean: Mean of the finite values per run, shape ``(R,)`` (``nan`` if none is finite).
        finite: Which values are finite, shape ``(R, n)``.
        delta2: Group fitness variance per run, shape ``(R,)`` (``docs/optim.md``, IPSO table).
    """

    mean: np.ndarray
    finite: np.ndarray
    delta2: np.ndarray


@dataclass(frozen=True)
class PSOOptions:
    """Standard global-best PSO (Shi & Eberhart): ``v <- w v + c1 r1 (p - x) + c2 r2 (g - x)``.

    ``r1``, ``r2`` are drawn per particle and per dimension. At iteration ``t`` (``t = 0`` for the
    first move, ``T = max_iter``) the inertia is ``w_max - (w_max - w_min) t / T``.

    Attributes:
        w_max: Inertia weight at the first iteration (and the upper bound of adaptive forms).
        w_min: Inertia weight approached at the last iteration (lower bound of adaptive forms).
        c1: Cognitive acceleration (towards the particle's own best).
        c2: Social acceleration (towards the swarm's best).
        velocity_clamp: Each velocity component is clipped to ``+-velocity_clamp * (hi - lo)`` of
            its dimension; ``None`` disables clamping.
        init_velocity: Initial velocities are uniform in ``+-init_velocity * (hi - lo)``.
        boundary: What happens to a component that leaves its interval: ``"clip"`` puts it on the
            bound and zeroes that velocity component; ``"reflect"`` mirrors it back inside and
            reverses that velocity component (then clips, should it still be outside).
    """

    w_max: float = 0.9
    w_min: float = 0.4
    c1: float = 2.0
    c2: float = 2.0
    velocity_clamp: float | None = 0.2
    init_velocity: float = 0.2
    boundary: Boundary = "clip"

    def __post_init__(self) -> None:
        check_real("w_max", self.w_max)
        check_real("w_min", self.w_min)
        if self.w_min > self.w_max:
            raise InvalidParameterError(
                f"`w_min` ({self.w_min}) must not exceed `w_max` ({self.w_max})"
            )
        check_real("c1", self.c1, low=0.0)
        check_real("c2", self.c2, low=0.0)
        if self.velocity_clamp is not None:
            check_real("velocity_clamp", self.velocity_clamp, low=0.0, low_open=True)
        check_real("init_velocity", self.init_velocity, low=0.0)
        check_choice("boundary", self.boundary, _BOUNDARIES)

    @property
    def method(self) -> str:
        """The optimiser's name in results: ``"pso"`` (``"ipso"`` for IPSO)."""
        return "pso"

    def linear_inertia(self, t: int, T: int) -> float:
        """Inertia of the standard schedule at iteration ``t`` of ``T``: ``w_max - (w_max -
        w_min) t / T``."""
        return self.w_max - (self.w_max - self.w_min) * (t / T)

    def accelerations(self, t: int, T: int) -> tuple[float, float]:
        """``(c1, c2)`` at iteration ``t`` of ``T`` (constant for standard PSO)."""
        return self.c1, self.c2

    def make_rules(
        self,
        gens: Sequence[np.random.Generator],
        n_particles: int,
        dim: int,
        lo: np.ndarray | float,
        hi: np.ndarray | float,
    ) -> PSORules:
        """The step rules these options select, for one :class:`~hoctl.optim.Swarm`.

        A variant overrides this to return its own :class:`PSORules` subclass.

        Args:
            gens: One random generator per run (the swarm's, in run order).
            n_particles: Particles per run ``n``.
            dim: Dimension ``d``.
            lo: Lower bounds, shape ``(d,)``, or one float when all dimensions share it.
            hi: Upper bounds, likewise.
        """
        return PSORules(self, gens, n_particles, dim, lo, hi)


class PSORules:
    """Standard PSO's step rules, and the hooks the engine calls for every variant.

    :class:`~hoctl.optim.Swarm` builds one rules object per swarm with
    :meth:`PSOOptions.make_rules`. Within a move (iteration ``t`` of ``T``) it calls, in this
    order: :meth:`accelerations`; then draws each run's uniform block ``r1``, ``r2`` (and the
    :attr:`inertia_draws` per particle); :meth:`inertia`; the velocity update, clamp and
    ``x + v``; :meth:`gate`; :meth:`gated_move` for the runs whose gate is open; the boundary
    handling; :meth:`gated_candidates`. :meth:`initial_positions` runs once, at construction.

    Every hook draws only from the generator of the run it works on, so run ``r`` of a batch stays
    bit-identical to the same run alone. Standard PSO: uniform initial positions, the linear
    inertia of :meth:`PSOOptions.linear_inertia`, constant accelerations, no gated steps.

    Args:
        options: The options that built these rules.
        gens: One random generator per run.
        n_particles: Particles per run ``n``.
        dim: Dimension ``d``.
        lo: Lower bounds, shape ``(d,)`` or a float.
        hi: Upper bounds, shape ``(d,)`` or a float.
    """

    #: Uniform numbers per particle that :meth:`inertia` takes from each move's block.
    inertia_draws: int = 0
    #: The compiled bookkeeping passes (:mod:`hoctl.optim._kernels`) the swarm runs, or ``None``
    #: (the NumPy forms); set by :meth:`use_passes`.
    _k = None

    def __init__(
        self,
        options: PSOOptions,
        gens: Sequence[np.random.Generator],
        n_particles: int,
        dim: int,
        lo: np.ndarray | float,
        hi: np.ndarray | float,
    ) -> None:
        self.options = options
        self.gens = list(gens)
        self.n_particles = n_particles
        self.dim = dim
        self.lo = lo
        self.hi = hi

    def use_passes(self, passes) -> None:
        """Called by the swarm with the compiled passes it runs (``None``: the NumPy forms), so
        that a rule with a compiled form of its own takes the same engine."""
        self._k = passes

    def initial_positions(self, gen: np.random.Generator, n: int, d: int) -> np.ndarray:
        """Initial positions of one run as fractions of the box, shape ``(n, d)``, in ``[0, 1]``
        (``x = lo + fraction (hi - lo)``); standard PSO: uniform."""
        return gen.random((n, d))

    def inertia(
        self, t: int, T: int, f: np.ndarray, stats: FitnessStats, u: np.ndarray | None
    ) -> float | np.ndarray:
        """Inertia weight of the move from iteration ``t``.

        Args:
            t: Iterations done (``0`` for the first move).
            T: ``max_iter``.
            f: Current fitness, shape ``(R, n)`` (non-finite values stored as ``+inf``).
            stats: :class:`FitnessStats` of ``f``.
            u: The :attr:`inertia_draws` uniforms per particle of this move, shape
                ``(R, inertia_draws * n)``, or ``None`` when :attr:`inertia_draws` is 0.

        Returns:
            A float, or an array broadcasting against ``(R, n, d)`` (e.g. ``(R, n, 1)``).
        """
        return self.options.linear_inertia(t, T)

    def accelerations(self, t: int, T: int) -> tuple[float, float]:
        """``(c1, c2)`` of the move from iteration ``t`` of ``T``."""
        return self.options.accelerations(t, T)

    def gate(self, stats: FitnessStats) -> np.ndarray | None:
        """Which runs take the gated steps at this move, shape ``(R,)`` bool, or ``None`` for no
        run (standard PSO has no gated steps). Counted in ``n_escapes``, recorded in
        ``history.escaped``."""
        return None

    def gated_move(
        self,
        runs: np.ndarray,
        x: np.ndarray,
        v: np.ndarray,
        gbest: np.ndarray,
        xn: np.ndarray,
        vn: np.ndarray,
    ) -> None:
        """Change the proposed move of the gated ``runs`` in place (before the boundary handling).

        Args:
            runs: Indices of the runs whose gate is open, ascending.
            x: Current positions, shape ``(R, n, d)`` (read only).
            v: Current velocities, shape ``(R, n, d)`` (read only).
            gbest: Global bests, shape ``(R, d)`` (read only).
            xn: Proposed positions, shape ``(R, n, d)``; may be overwritten for ``runs``.
            vn: Proposed velocities, shape ``(R, n, d)``; may be overwritten for ``runs``.
        """

    def gated_candidates(
        self, runs: np.ndarray, gbest: np.ndarray, out: np.ndarray
    ) -> np.ndarray | None:
        """Candidate global bests of the gated ``runs``, evaluated with the swarm's rows.

        Writes one point per run into ``out`` (shape ``(len(runs), d)``, inside the box); the
        engine keeps a candidate only if it is strictly better than its run's global best.

        Returns:
            The runs the rows of ``out`` belong to (``runs``), or ``None`` for no candidates.
        """
        return None


def with_overrides(options: _O, overrides: dict[str, Any]) -> _O:
    """``dataclasses.replace`` that names the valid fields when a keyword is unknown."""
    if not overrides:
        return options
    names = {f.name for f in dataclasses.fields(options)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise InvalidParameterError(
            f"unknown option(s) {listed(unknown)} for {type(options).__name__}; "
            f"valid: {', '.join(sorted(names))}"
        )
    return dataclasses.replace(options, **overrides)


def options_to_dict(options: PSOOptions) -> dict[str, Any]:
    """Plain data (JSON-safe except ``inf``) with the class name under ``"type"``."""
    out: dict[str, Any] = {"type": type(options).__name__}
    out.update(dataclasses.asdict(options))
    return out


def _options_classes() -> dict[str, list[type[PSOOptions]]]:
    """:class:`PSOOptions` and every subclass defined so far, by class name."""
    found: dict[str, list[type[PSOOptions]]] = {}
    stack: list[type[PSOOptions]] = [PSOOptions]
    while stack:
        cls = stack.pop()
        if cls not in found.get(cls.__name__, []):
            found.setdefault(cls.__name__, []).append(cls)
            stack.extend(cls.__subclasses__())
    return found


def options_from_dict(data: dict[str, Any]) -> PSOOptions:
    """Inverse of :func:`options_to_dict`.

    ``"type"`` names :class:`PSOOptions` or one of its subclasses (``IPSOOptions``, or a variant of
    your own whose module is imported).

    Raises:
        InvalidParameterError: an unknown or ambiguous type, or invalid fields.
    """
    data = dict(data)
    kind = data.pop("type", None)
    classes = _options_classes()
    if kind not in classes:
        raise InvalidParameterError(
            f"unknown options type {kind!r}; expected one of {', '.join(sorted(classes))}"
        )
    if len(classes[kind]) > 1:
        where = ", ".join(f"{c.__module__}.{c.__qualname__}" for c in classes[kind])
        raise InvalidParameterError(f"options type {kind!r} is ambiguous: {where}")
    return with_overrides(classes[kind][0](), data)
