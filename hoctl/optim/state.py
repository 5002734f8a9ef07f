"""The complete state of one or more swarms, for checkpoint and resume."""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.optim.options import PSOOptions, options_from_dict, options_to_dict

__all__ = ["MAX_STATE_BYTES", "SwarmState", "check_state"]

#: Largest swarm state read, unpacked [bytes] (64 MiB: 50 particles × 23 dimensions × 200
#: iterations take about 150 kB).
MAX_STATE_BYTES = 64 * 2**20
#: Most iterations a state may plan (its history arrays hold one row each).
MAX_ITER = 10**7

_FORMAT = "hoctl.optim.SwarmState/1"
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
_ARRAYS = (
    "bounds",
    "x",
    "v",
    "f",
    "pbest_x",
    "pbest_f",
    "gbest_x",
    "gbest_f",
    "nfev",
    "n_nonfinite",
    "n_escapes",
    "hist_best",
    "hist_mean",
    "hist_diversity",
    "hist_delta2",
    "hist_escaped",
)


def _encode(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _encode(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return {"__ndarray__": obj.tolist(), "dtype": str(obj.dtype)}
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _decode(obj: Any) -> Any:
    if isinstance(obj, dict):
        if "__ndarray__" in obj:
            return np.asarray(obj["__ndarray__"], dtype=obj["dtype"])
        return {k: _decode(v) for k, v in obj.items()}
    return obj


def check_state(s: SwarmState) -> None:
    """Refuse a state whose arrays do not fit one another or its counters, or that no run
    could have reached (positions outside the box, velocities over the clamp, bests that are
    not the best of what was seen). Raises ``ValueError`` naming the first problem."""
    if s.x.ndim != 3 or min(s.x.shape) < 1:
        raise ValueError(f"positions x have shape {s.x.shape}, not (runs, particles, dims)")
    R, n, d = s.x.shape
    if not (1 <= s.max_iter <= MAX_ITER and 0 <= s.nit <= s.max_iter):
        raise ValueError(f"nit = {s.nit} and max_iter = {s.max_iter} are not 0 ≤ nit ≤ max_iter")
    H = s.max_iter + 1
    shapes = {
        "bounds": (d, 2), "v": (R, n, d), "f": (R, n), "pbest_x": (R, n, d), "pbest_f": (R, n),
        "gbest_x": (R, d), "gbest_f": (R,), "nfev": (R,), "n_nonfinite": (R,),
        "n_escapes": (R,), "hist_best": (R, H), "hist_mean": (R, H), "hist_diversity": (R, H),
        "hist_delta2": (R, H), "hist_escaped": (R, H),
    }  # fmt: skip
    for name, shape in shapes.items():
        got = getattr(s, name).shape
        if got != shape:
            raise ValueError(f"{name} has shape {got}, expected {shape} for x {s.x.shape}")
    if len(s.rng_states) != R:
        raise ValueError(f"{len(s.rng_states)} generator states for {R} runs")
    lo, hi = s.bounds[:, 0], s.bounds[:, 1]
    if not (np.all(np.isfinite(s.bounds)) and np.all(lo < hi)):
        raise ValueError("its bounds are not finite with lower < upper")
    slack = 1e-9 * (hi - lo)
    for name in ("x", "pbest_x", "gbest_x"):
        a = getattr(s, name)
        if not (np.all(np.isfinite(a)) and np.all(a >= lo - slack) and np.all(a <= hi + slack)):
            raise ValueError(f"{name} has positions outside its search box")
    clamp = s.options.velocity_clamp
    vmax = (hi - lo) * (clamp if clamp is not None else 1e6)
    if not (np.all(np.isfinite(s.v)) and np.all(np.abs(s.v) <= vmax * (1 + 1e-9))):
        raise ValueError("its velocities are not finite or exceed the velocity clamp")
    for name in ("f", "pbest_f", "gbest_f"):
        a = getattr(s, name)
        if np.any(np.isnan(a)) or np.any(a == -np.inf):
            raise ValueError(f"{name} holds NaN or -inf (a fitness is finite, or +inf)")
    for name in ("nfev", "n_nonfinite", "n_escapes"):
        a = getattr(s, name)
        if not (np.all(np.isfinite(a)) and np.all(a >= 0) and np.all(a == np.round(a))):
            raise ValueError(f"its counter {name} is not a whole number ≥ 0")
    if np.any(s.n_nonfinite > s.nfev) or np.any(s.n_escapes > s.nit):
        raise ValueError("its counters do not fit one another")
    if s.started:
        if np.any(s.nfev < n):
            raise ValueError("it is started but has fewer evaluations than particles")
        if np.any(s.pbest_f > s.f):
            raise ValueError("a personal best is worse than that particle's current fitness")
        if np.any(s.gbest_f > s.pbest_f.min(axis=1)):
            raise ValueError("its global best is worse than a personal best")


def generator_from_state(state: dict) -> np.random.Generator:
    """A ``Generator`` whose bit generator is restored from ``bit_generator.state``."""
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in _BIT_GENERATORS:
        raise InvalidParameterError(
            f"cannot restore a random generator of type {name!r}; "
            f"supported: {', '.join(_BIT_GENERATORS)}"
        )
    bit_generator = getattr(np.random, name)()
    bit_generator.state = state
    return np.random.Generator(bit_generator)


@dataclass
class SwarmState:
    """Everything needed to continue R independent swarms exactly where they stopped.

    Arrays carry a leading run axis of length ``R`` (1 for a single optimisation). Save it with
    :meth:`save`, restore it with :meth:`load`, continue with :func:`hoctl.optim.resume` or
    :meth:`hoctl.optim.Swarm.from_state`: the continued run gives bit-identical results to an
    uninterrupted one.

    Attributes:
        options: The optimiser's options (they build the step rules the swarm runs).
        max_iter: Total number of iterations (the schedules depend on it).
        nit: Iterations done.
        started: Whether the initial swarm has been evaluated.
        stopped: Whether a callback stopped the run.
        bounds: Search box, shape ``(dim, 2)``.
        x: Positions, shape ``(R, n, dim)``.
        v: Velocities, shape ``(R, n, dim)``.
        f: Fitness of ``x`` (non-finite values stored as ``+inf``), shape ``(R, n)``.
        pbest_x: Personal best positions, shape ``(R, n, dim)``.
        pbest_f: Personal best values, shape ``(R, n)``.
        gbest_x: Global best positions, shape ``(R, dim)``.
        gbest_f: Global best values, shape ``(R,)``.
        nfev: Objective evaluations per run, shape ``(R,)``.
        n_nonfinite: Non-finite objective values per run, shape ``(R,)``.
        n_escapes: Iterations with the variance gate open, per run, shape ``(R,)``.
        hist_best: Best-so-far per iteration, shape ``(R, max_iter + 1)`` (``nan`` not yet run).
        hist_mean: Mean finite fitness per iteration.
        hist_diversity: Swarm diversity per iteration.
        hist_delta2: Group fitness variance per iteration.
        hist_escaped: Gate open for the move into that iteration, shape ``(R, max_iter + 1)``.
        rng_states: ``Generator.bit_generator.state`` of each run's generator.
    """

    options: PSOOptions
    max_iter: int
    nit: int
    started: bool
    stopped: bool
    bounds: np.ndarray
    x: np.ndarray
    v: np.ndarray
    f: np.ndarray
    pbest_x: np.ndarray
    pbest_f: np.ndarray
    gbest_x: np.ndarray
    gbest_f: np.ndarray
    nfev: np.ndarray
    n_nonfinite: np.ndarray
    n_escapes: np.ndarray
    hist_best: np.ndarray
    hist_mean: np.ndarray
    hist_diversity: np.ndarray
    hist_delta2: np.ndarray
    hist_escaped: np.ndarray
    rng_states: list[dict] = field(default_factory=list)

    @property
    def n_runs(self) -> int:
        """Number of independent swarms ``R``."""
        return int(self.x.shape[0])

    @property
    def n_particles(self) -> int:
        return int(self.x.shape[1])

    @property
    def dim(self) -> int:
        return int(self.x.shape[2])

    def copy(self) -> SwarmState:
        """A deep copy."""
        arrays = {name: getattr(self, name).copy() for name in _ARRAYS}
        return self._copy_with(arrays, [_decode(_encode(s)) for s in self.rng_states])

    def _copy_with(self, arrays: dict[str, np.ndarray], rng_states: list[dict]) -> SwarmState:
        return SwarmState(
            options=self.options,
            max_iter=self.max_iter,
            nit=self.nit,
            started=self.started,
            stopped=self.stopped,
            rng_states=rng_states,
            **arrays,
        )

    def with_horizon(self, max_iter: int) -> SwarmState:
        """A copy planned for ``max_iter`` iterations instead (at least those done): its history
        arrays lengthened (NaN, not escaped) or cut to ``max_iter + 1`` entries. The schedules that
        depend on the horizon (the inertia's and accelerations' ``t / T``) run over the new one
        from the next iteration on; a run that does not use them continues as if planned so.

        Raises:
            InvalidParameterError: ``max_iter`` below the iterations done, or above the cap.
        """
        if (
            isinstance(max_iter, bool)
            or not isinstance(max_iter, (int, np.integer))
            or not (max(self.nit, 1) <= max_iter <= MAX_ITER)
        ):
            raise InvalidParameterError(
                f"a swarm at iteration {self.nit} can be planned for {max(self.nit, 1)} to "
                f"{MAX_ITER} iterations, not {max_iter!r}"
            )
        H, keep = int(max_iter) + 1, min(int(max_iter), self.max_iter) + 1
        arrays = {}
        for name in _ARRAYS:
            a = getattr(self, name)
            if name.startswith("hist_"):
                b = np.zeros((a.shape[0], H), dtype=a.dtype) if a.dtype == bool else np.full(
                    (a.shape[0], H), np.nan)  # fmt: skip
                b[:, :keep] = a[:, :keep]
                a = b
            arrays[name] = a.copy()
        out = self._copy_with(arrays, [_decode(_encode(s)) for s in self.rng_states])
        out.max_iter = int(max_iter)
        return out

    def select(self, run: int) -> SwarmState:
        """The state of run ``run`` alone (``R = 1``), e.g. to continue one run of a batch."""
        if not -self.n_runs <= run < self.n_runs:
            raise InvalidParameterError(f"run index {run} out of range for {self.n_runs} run(s)")
        run = run % self.n_runs
        arrays = {
            name: (
                getattr(self, name).copy()
                if name == "bounds"
                else getattr(self, name)[run : run + 1].copy()
            )
            for name in _ARRAYS
        }
        return self._copy_with(arrays, [_decode(_encode(self.rng_states[run]))])

    def to_bytes(self) -> bytes:
        """The state as the bytes of a NumPy ``.npz`` archive (what :meth:`save` writes)."""
        meta = {
            "format": _FORMAT,
            "options": options_to_dict(self.options),
            "max_iter": int(self.max_iter),
            "nit": int(self.nit),
            "started": bool(self.started),
            "stopped": bool(self.stopped),
            "rng_states": _encode(self.rng_states),
        }
        buffer = io.BytesIO()
        np.savez(
            buffer,
            meta=np.array(json.dumps(meta)),
            **{name: getattr(self, name) for name in _ARRAYS},
        )
        return buffer.getvalue()

    def save(self, path: str | os.PathLike) -> None:
        """Write the state to ``path`` (NumPy ``.npz``; written atomically).

        Raises:
            HoctlError: ``path`` cannot be written.
        """
        from hoctl._io import write_bytes

        write_bytes(path, self.to_bytes())

    @classmethod
    def from_bytes(cls, data: bytes, where: str = "swarm state") -> SwarmState:
        """Read the bytes :meth:`to_bytes` gives.

        Raises:
            InvalidParameterError: ``data`` is not a saved swarm state (truncated, another
                format, a missing array, an invalid generator state).
        """
        try:
            from hoctl._io import unpacked_size

            unpacked = unpacked_size(data)
            if unpacked > MAX_STATE_BYTES:
                raise ValueError(
                    f"it would unpack to {unpacked / 2**20:.0f} MiB, more than the "
                    f"{MAX_STATE_BYTES // 2**20} MiB a swarm state may take"
                )
            with np.load(io.BytesIO(data), allow_pickle=False) as archive:
                meta = json.loads(str(archive["meta"]))
                arrays = {name: np.array(archive[name]) for name in _ARRAYS}
            text = [name for name, arr in arrays.items() if arr.dtype.kind not in "biuf"]
            if text:
                raise ValueError(f"arrays {text} do not hold numbers")
            unset = [k for k in ("bounds", "x", "v") if not np.all(np.isfinite(arrays[k]))]
            if unset:
                raise ValueError(f"arrays {unset} hold non-finite values")
            if not isinstance(meta, dict) or meta.get("format") != _FORMAT:
                found = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
                raise ValueError(f"format {found!r}, expected {_FORMAT!r}")
            rng_states = _decode(meta["rng_states"])
            if not isinstance(rng_states, list):
                raise ValueError("its generator states are not a list")
            for rng_state in rng_states:
                generator_from_state(rng_state)  # a bad generator state fails here, not later
            state = cls(
                options=options_from_dict(meta["options"]),
                max_iter=int(meta["max_iter"]),
                nit=int(meta["nit"]),
                started=bool(meta["started"]),
                stopped=bool(meta["stopped"]),
                rng_states=rng_states,
                **arrays,
            )
            check_state(state)  # before any compiled swarm code indexes its arrays
            return state
        except Exception as exc:  # zip, JSON, key, type and generator-state errors alike
            from hoctl._io import reason

            raise InvalidParameterError(
                f"{where} is not a readable hoctl swarm state ({reason(exc)}); "
                "pass a file written by SwarmState.save"
            ) from exc

    @classmethod
    def load(cls, path: str | os.PathLike) -> SwarmState:
        """Read a state written by :meth:`save`.

        Raises:
            InvalidParameterError: the file is missing or is not a saved swarm state.
        """
        path = os.fspath(path)
        try:
            data = Path(path).read_bytes()
        except OSError as exc:
            raise InvalidParameterError(
                f"{path!r} cannot be read ({exc.strerror or exc}); "
                "pass a file written by SwarmState.save"
            ) from exc
        return cls.from_bytes(data, repr(path))
