"""Options of the particle swarm optimisers, as frozen dataclasses.

:class:`PSOOptions` configures the standard global-best PSO; :class:`IPSOOptions` adds the
paper's improvements, each of which can be switched off on its own (see ``docs/optim.md`` for the
ablation). ``PSOOptions()`` follows ``spec/algorithms.md`` section 4; ``IPSOOptions()`` departs
from it in three fields (constant accelerations, an always-open gate, no escape move), and
``IPSOOptions.spec()`` is the spec's reconstruction.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

from hoctl.errors import InvalidParameterError

__all__ = ["IPSOOptions", "PSOOptions", "options_from_dict", "options_to_dict", "with_overrides"]

Boundary = Literal["clip", "reflect"]
Inertia = Literal["linear", "adaptive", "aiwf", "literal"]
Acceleration = Literal["constant", "tvac", "literal"]

_O = TypeVar("_O", bound="PSOOptions")

_BOUNDARIES = ("clip", "reflect")
_INERTIAS = ("linear", "adaptive", "aiwf", "literal")
_ACCELERATIONS = ("constant", "tvac", "literal")


def _check_real(
    name: str,
    value: Any,
    *,
    low: float | None = None,
    low_open: bool = False,
    allow_inf: bool = False,
) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidParameterError(f"`{name}` must be a real number, got {value!r}")
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise InvalidParameterError(f"`{name}` must be finite, got {value!r}")
    if low is not None and (value <= low if low_open else value < low):
        op = ">" if low_open else ">="
        raise InvalidParameterError(f"`{name}` must be {op} {low}, got {value!r}")


def _check_choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise InvalidParameterError(
            f"`{name}` must be one of {', '.join(map(repr, choices))}, got {value!r}"
        )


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
        _check_real("w_max", self.w_max)
        _check_real("w_min", self.w_min)
        if self.w_min > self.w_max:
            raise InvalidParameterError(
                f"`w_min` ({self.w_min}) must not exceed `w_max` ({self.w_max})"
            )
        _check_real("c1", self.c1, low=0.0)
        _check_real("c2", self.c2, low=0.0)
        if self.velocity_clamp is not None:
            _check_real("velocity_clamp", self.velocity_clamp, low=0.0, low_open=True)
        _check_real("init_velocity", self.init_velocity, low=0.0)
        _check_choice("boundary", self.boundary, _BOUNDARIES)

    @property
    def method(self) -> str:
        """``"pso"`` or ``"ipso"``."""
        return "pso"

    def linear_inertia(self, t: int, T: int) -> float:
        """Inertia of the standard schedule at iteration ``t`` of ``T``: ``w_max - (w_max -
        w_min) t / T``."""
        return self.w_max - (self.w_max - self.w_min) * (t / T)

    def accelerations(self, t: int, T: int) -> tuple[float, float]:
        """``(c1, c2)`` at iteration ``t`` of ``T`` (constant for standard PSO)."""
        return self.c1, self.c2


@dataclass(frozen=True)
class IPSOOptions(PSOOptions):
    """The paper's improved PSO; every component can be switched on or off on its own.

    **Defaults.** ``IPSOOptions()`` is chaotic initialisation, the bounded adaptive inertia
    (``w`` in [0.4, 0.9]), *constant* ``c1 = c2 = 2`` (``acceleration="constant"``), the variance
    gate *always open* (``epsilon = inf``), *no* escape move (``escape=False``) and the global-best
    mutation (scale 0.5) at every iteration; velocity clamp and bounds as in :class:`PSOOptions`.
    These three values deviate from the spec, because with the spec's values the swarm never
    contracts (time-varying ``c1 + c2 ~ 4.5`` lies outside PSO's stability region for
    ``w >= 0.4``), the gate never opens on the Table 2 functions (``delta2 >= 1/n`` whenever the
    fitness spread exceeds 1, and ``epsilon = 1e-2 < 1/n``) and the escape move, when it runs,
    collapses the swarm. Measured on the Table 2 protocol, the spec's reconstruction loses to
    standard PSO's mean on all five functions and these defaults beat it on all five;
    ``c1 = c2 = 2`` are the values the paper itself lists in its simulation settings
    (``docs/optim.md`` has the numbers and the ablation, ``docs/paper-mapping.md`` the deviation).

    :meth:`spec` returns the spec's reconstruction (time-varying accelerations 3 -> 1.6 and
    1.5 -> 3.1, ``epsilon = 1e-2``, escape move on); :meth:`amended` is an alias of the defaults.

    Components (each independent):

    1. ``chaotic_init``: initial positions from the logistic map ``l <- 4 l (1 - l)`` (one chaotic
       sequence per dimension, ``l0 ~ U(0, 1)`` kept away from the map's fixed and pre-fixed
       points), ``x = lo + l (hi - lo)``. Off: uniform random positions.
    2. Group fitness variance ``delta2 = mean(((f_i - mean f) / F)^2)``,
       ``F = max(1, max_i |f_i - mean f|)``; the gated steps (escape, mutation) run when
       ``delta2 < epsilon``. ``epsilon = 0`` never opens the gate, ``epsilon = inf`` opens it at
       every iteration. Because the mean form gives ``delta2 >= 1/n`` whenever ``F > 1``, a
       finite ``epsilon`` only matters below ``1/n``.
    3. ``inertia``: ``"adaptive"`` (spec's bounded reconstruction) gives particle ``i``
       ``w_i = clip(w_min + (w_max - w_min)/2 phi_i + xi r_i (w_max - w_min), w_min, w_max)`` with
       ``phi_i = clip((f_i - mean f) / max(|mean f|, 1e-12), -1, 1)``, ``xi = (T - t) / T``,
       ``r_i ~ U(0, 1)``; ``"aiwf"`` is Liu et al.'s adaptive inertia weight factor
       (``w_min + (w_max - w_min)(f_i - f_min)/(mean f - f_min)`` for particles better than the
       mean, ``w_max`` otherwise); ``"literal"`` is the paper's printed form without the clips
       (unbounded, for the ablation only); ``"linear"`` is the standard schedule.
    4. ``acceleration``: ``"constant"`` uses ``c1``, ``c2``; ``"tvac"`` is
       ``c1 = c1_start + c1_change t/T``, ``c2 = c2_start + c2_change t/T`` (3 -> 1.6 and
       1.5 -> 3.1, Ratnaweera's direction, the spec's choice); ``"literal"`` uses ``(T - t)/T``
       instead of ``t/T`` as printed in the paper (runs the other way).
    5. ``escape``: when the gate is open, the position update of that iteration is the paper's
       ``x <- x + r (g - x)`` (``r`` per particle and dimension) instead of the velocity move;
       velocities are kept for the next iteration. ``mutation``: when the gate is open, the global
       best is mutated ``g' = clip(g (1 + mutation_scale eta))``, ``eta ~ N(0, I)`` (Lü & Hou),
       evaluated together with the swarm, and kept only if strictly better.

    Attributes:
        chaotic_init: Logistic-map initialisation (default on).
        inertia: ``"adaptive"`` (default), ``"aiwf"``, ``"literal"`` or ``"linear"``.
        acceleration: ``"constant"`` (default), ``"tvac"`` (spec) or ``"literal"``.
        c1_start: ``c1`` at ``t = 0`` for ``"tvac"`` (``"literal"``: at ``t = T``).
        c2_start: ``c2`` at ``t = 0`` for ``"tvac"``.
        c1_change: Total change of ``c1`` over the run.
        c2_change: Total change of ``c2`` over the run.
        epsilon: Gate threshold on ``delta2`` (``>= 0``, may be ``inf``; default ``inf``, spec
            ``1e-2``).
        escape: Escape position update while the gate is open (default off, spec on).
        mutation: Global-best mutation while the gate is open (default on).
        mutation_scale: Relative standard deviation of the mutation.
    """

    chaotic_init: bool = True
    inertia: Inertia = "adaptive"
    acceleration: Acceleration = "constant"
    c1_start: float = 3.0
    c2_start: float = 1.5
    c1_change: float = -1.4
    c2_change: float = 1.6
    epsilon: float = math.inf
    escape: bool = False
    mutation: bool = True
    mutation_scale: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("chaotic_init", "escape", "mutation"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(f"`{name}` must be True or False")
        _check_choice("inertia", self.inertia, _INERTIAS)
        _check_choice("acceleration", self.acceleration, _ACCELERATIONS)
        _check_real("c1_start", self.c1_start)
        _check_real("c2_start", self.c2_start)
        _check_real("c1_change", self.c1_change)
        _check_real("c2_change", self.c2_change)
        if self.acceleration != "constant":
            for which in ("c1", "c2"):
                start = getattr(self, f"{which}_start")
                end = start + getattr(self, f"{which}_change")
                if min(start, end) < 0:
                    raise InvalidParameterError(
                        f"`{which}` would become negative ({start} -> {end}); "
                        f"choose `{which}_start` and `{which}_change` with both ends >= 0"
                    )
        _check_real("epsilon", self.epsilon, low=0.0, allow_inf=True)
        _check_real("mutation_scale", self.mutation_scale, low=0.0, low_open=True)

    @property
    def method(self) -> str:
        return "ipso"

    def accelerations(self, t: int, T: int) -> tuple[float, float]:
        """``(c1, c2)`` at iteration ``t`` of ``T`` for the chosen ``acceleration`` form."""
        if self.acceleration == "constant":
            return self.c1, self.c2
        k = t / T if self.acceleration == "tvac" else (T - t) / T
        return self.c1_start + self.c1_change * k, self.c2_start + self.c2_change * k

    @classmethod
    def spec(cls, **overrides: Any) -> IPSOOptions:
        """The spec's reconstruction of the paper's IPSO (``spec/algorithms.md`` section 4).

        Time-varying accelerations ``c1 = 3 - 1.4 t/T`` (3 -> 1.6) and ``c2 = 1.5 + 1.6 t/T``
        (1.5 -> 3.1), the variance gate at ``epsilon = 1e-2`` and the escape move on; chaotic
        initialisation, adaptive inertia and the global-best mutation as in the defaults.
        Keyword arguments override fields (``IPSOOptions.spec(escape=False)``). Measured on the
        Table 2 protocol, this variant loses to standard PSO on all five functions (see
        ``docs/optim.md``); it is kept for comparison and for the ablation.
        """
        spec = cls(acceleration="tvac", epsilon=1e-2, escape=True)
        return with_overrides(spec, overrides)

    @classmethod
    def amended(cls, **overrides: Any) -> IPSOOptions:
        """Alias of ``IPSOOptions(**overrides)``: the defaults are the amended variant (constant
        ``c1 = c2 = 2``, gate always open, no escape move)."""
        return with_overrides(cls(), overrides)


def with_overrides(options: _O, overrides: dict[str, Any]) -> _O:
    """``dataclasses.replace`` that names the valid fields when a keyword is unknown."""
    if not overrides:
        return options
    names = {f.name for f in dataclasses.fields(options)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise InvalidParameterError(
            f"unknown option(s) {', '.join(unknown)} for {type(options).__name__}; "
            f"valid: {', '.join(sorted(names))}"
        )
    return dataclasses.replace(options, **overrides)


def options_to_dict(options: PSOOptions) -> dict[str, Any]:
    """Plain data (JSON-safe except ``inf``) with the class name under ``"type"``."""
    out: dict[str, Any] = {"type": type(options).__name__}
    out.update(dataclasses.asdict(options))
    return out


def options_from_dict(data: dict[str, Any]) -> PSOOptions:
    """Inverse of :func:`options_to_dict`."""
    data = dict(data)
    kind = data.pop("type", None)
    classes = {"PSOOptions": PSOOptions, "IPSOOptions": IPSOOptions}
    if kind not in classes:
        raise InvalidParameterError(
            f"unknown options type {kind!r}; expected one of {', '.join(classes)}"
        )
    return with_overrides(classes[kind](), data)
