"""Tune a controller with PSO/IPSO: one batched closed-loop evaluation per iteration, checkpoints,
resume, and the params files ``hoctl simulate --params`` reads."""

from __future__ import annotations

import itertools
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl._signals import raise_pending
from hoctl.errors import InvalidParameterError
from hoctl.tuning.backends import Backend, make_backend
from hoctl.tuning.problem import TuningProblem

__all__ = ["OPTIMIZERS", "CheckpointRefused", "TuningResult", "load_checkpoint", "tune"]

#: Optimisers usable for tuning.
OPTIMIZERS = ("ipso", "pso")
_CKPT_FORMAT = "hoctl.tuning.checkpoint/1"


@dataclass
class TuningResult:
    """Outcome of :func:`tune`.

    Attributes:
        optimizer: ``"ipso"`` or ``"pso"``.
        best_x: ``(dim,)`` best particle.
        best_params: Controller keyword arguments of the best particle (``W0`` as lists).
        best_fitness: Its fitness.
        baseline_fitness: Fitness of the untuned controller (``n (1 + λ)``).
        history: Best fitness so far, per iteration (entry 0: the initial swarm).
        mean_history: Mean fitness of the swarm per iteration.
        evaluations: Closed-loop simulations run (particles scored; the baseline not included).
        diverged: Of those, how many diverged.
        wall_s: Wall time [s] (summed over resumed sessions).
        nit: Iterations done.
        n_particles: Swarm size.
        max_iter: Planned iterations.
        seed: Seed of the optimiser.
        backend: Backend name.
        problem: The problem's description.
        options: The optimiser's options.
        params_file: Where :meth:`save_params` wrote the parameters, if it did.
        horizons: The planned iterations and where each plan started, ``[[0, 5], [5, 8]]`` for a
            5-iteration run extended to 8 with ``--resume --iters 8``.
    """

    optimizer: str
    best_x: np.ndarray
    best_params: dict[str, Any]
    best_fitness: float
    baseline_fitness: float
    history: list[float]
    mean_history: list[float]
    evaluations: int
    diverged: int
    wall_s: float
    nit: int
    n_particles: int
    max_iter: int
    seed: int | None
    backend: str
    problem: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    params_file: str | None = None
    horizons: list[list[int]] = field(default_factory=list)

    @property
    def improved(self) -> bool:
        """True if the best particle beats the untuned (designed) controller."""
        return self.best_fitness < self.baseline_fitness

    def save_params(self, path: str | os.PathLike, *, command: str | None = None) -> Path:
        """Write the best parameters as a tuned-parameters file (atomically; the format of
        :mod:`hoctl.controllers.params_file`)."""
        from hoctl.controllers.params_file import save_params

        path = save_params(
            path,
            self.problem.get("controller", "hosmc-nna"),
            self.best_params,
            optimizer=self.optimizer,
            best_fitness=self.best_fitness,
            baseline_fitness=self.baseline_fitness,
            evaluations=self.evaluations,
            nit=self.nit,
            max_iter=self.max_iter,
            horizons=self.horizons,
            n_particles=self.n_particles,
            seed=self.seed,
            options=self.options,
            problem=self.problem,
            command=command,
        )
        self.params_file = str(path)
        return path

    def summary(self) -> dict[str, Any]:
        """The fields ``hoctl tune --json`` prints."""
        return {
            "optimizer": self.optimizer,
            "best_fitness": self.best_fitness,
            "baseline_fitness": self.baseline_fitness,
            "history": self.history,
            "evaluations": self.evaluations,
            "diverged": self.diverged,
            "wall_s": self.wall_s,
            "params_file": self.params_file,
            "improved": self.improved,
            "nit": self.nit,
            "horizons": self.horizons,
            "n_particles": self.n_particles,
            "seed": self.seed,
            "backend": self.backend,
        }


# ---------------------------------------------------------------- checkpoints
class CheckpointRefused(InvalidParameterError):
    """A checkpoint that ``--resume`` will not continue (another run's, corrupted, forged, or
    asked for fewer iterations than it has done); the file is left untouched."""


def _save_checkpoint(path: Path, state, meta: dict) -> None:
    from hoctl._io import atomic_write, keep_on_failure

    blob = np.frombuffer(state.to_bytes(), dtype=np.uint8)

    def write(tmp_path):
        with open(tmp_path, "wb") as fh:
            np.savez(fh, swarm=blob, meta=np.array(json.dumps({"format": _CKPT_FORMAT, **meta})))

    atomic_write(path, write)
    keep_on_failure(path)  # --resume continues it, whatever fails later


#: Counters a checkpoint's metadata must carry, with their types.
_CKPT_COUNTERS = {"evaluations": int, "diverged": int, "wall_s": float, "nit": int}


def load_checkpoint(path: str | os.PathLike):
    """``(SwarmState, meta)`` of a tuning checkpoint.

    Raises:
        HoctlError: The file is missing, truncated or not a hoctl tuning checkpoint (it is never
            modified).
    """
    from hoctl.optim import Swarm, SwarmState

    path = Path(path)
    if not path.is_file():
        what = "a folder" if path.is_dir() else "no file"
        raise CheckpointRefused(
            f"no tuning checkpoint at '{path}' ({what}); run without --resume to start one."
        )
    try:
        from hoctl._io import unpacked_size
        from hoctl.optim.state import MAX_STATE_BYTES

        unpacked = unpacked_size(path)  # an inflating archive is refused unread
        if unpacked > MAX_STATE_BYTES:
            raise ValueError(
                f"it would unpack to {unpacked / 2**20:.0f} MiB, more than the "
                f"{MAX_STATE_BYTES // 2**20} MiB a checkpoint may take"
            )
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            blob = np.array(data["swarm"], dtype=np.uint8).tobytes()
        if not isinstance(meta, dict) or meta.get("format") != _CKPT_FORMAT:
            raise ValueError("it is not a hoctl tuning checkpoint")
        for key, kind in _CKPT_COUNTERS.items():
            value = meta.get(key)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float) if kind is float else int)
                or value < 0
            ):
                raise ValueError(f"its counter {key!r} is missing or invalid")
        state = SwarmState.from_bytes(blob, "its swarm")
        if state.nit != meta["nit"]:
            raise ValueError("its counters do not match its swarm")
        if _planned(meta) != state.max_iter:
            raise ValueError("its planned iterations do not match its swarm")
        Swarm.from_state(state)  # shapes and values consistent: it can be resumed
    except Exception as exc:  # zip, JSON, key and state errors alike
        from hoctl._io import reason

        raise CheckpointRefused(
            f"the tuning checkpoint '{path}' is corrupted or not a hoctl checkpoint "
            f"({reason(exc)}); "
            "it was left untouched: delete it or choose another output folder."
        ) from exc
    return state, meta


def _check_resumable(path, state, problem, n_particles: int, max_iter: int, engine) -> None:
    """A checkpoint's swarm is this run's (its sizes are the settings the fingerprint names)
    and its best is what it claims: the best position is evaluated again and must give the
    stored fitness. Checked before anything is written or the swarm's kernels run."""
    R, n, d = state.x.shape
    want = {"runs": (R, 1), "particles": (n, int(n_particles)), "dimensions": (d, problem.dim),
            "planned iterations": (state.max_iter, int(max_iter))}  # fmt: skip
    for what, (got, expected) in want.items():
        if got != expected:
            raise CheckpointRefused(
                f"the tuning checkpoint '{path}' holds {got} {what} where this run has "
                f"{expected}; it was left untouched: delete it or choose another output folder."
            )
    lo, hi = problem.bounds[:, 0], problem.bounds[:, 1]
    if not (np.allclose(state.bounds[:, 0], lo) and np.allclose(state.bounds[:, 1], hi)):
        raise CheckpointRefused(
            f"the tuning checkpoint '{path}' searches another box than this problem's; it was "
            "left untouched: delete it or choose another output folder."
        )
    if state.started and np.isfinite(state.gbest_f[0]):
        again = float(engine.evaluate(problem, state.gbest_x[:1]).fitness[0])
        stored = float(state.gbest_f[0])
        if not np.isclose(again, stored, rtol=1e-9, atol=1e-12):
            raise CheckpointRefused(
                f"the tuning checkpoint '{path}' claims a best fitness of {stored:.6g}, but its "
                f"best position scores {again:.6g}: it was not written by this run (edited, or "
                "another problem's); it was left untouched: delete it or choose another output "
                "folder."
            )


# ---------------------------------------------------------------- progress
class _Progress:
    def __init__(self, total: int, initial: int, enabled: bool) -> None:
        self.bar = None
        self.enabled = enabled
        if not enabled:
            return
        try:
            from tqdm import tqdm
        except ImportError:  # pragma: no cover - tqdm is a dependency
            tqdm = None
        self.tty = sys.stderr.isatty()
        if tqdm is not None and self.tty:  # a bar on a terminal; a log gets plain lines
            self.bar = tqdm(total=total, initial=initial, desc="tune", unit="it", file=sys.stderr)
        self.t0, self.start, self.total = time.perf_counter(), initial, total
        self.said = initial

    def update(self, nit: int, best: float) -> None:
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix(best=f"{best:.5g}")
            self.bar.update(nit - self.bar.n)
            return
        step = max(1, self.total // 10)  # not a terminal: a line per tenth of the run
        if nit - self.said >= step or nit == self.total:
            done = nit - self.start
            eta = (time.perf_counter() - self.t0) / max(done, 1) * (self.total - nit)
            end = "\r" if self.tty else "\n"
            print(f"tune {nit}/{self.total} best {best:.5g} ETA {eta:.0f} s", end=end,
                  file=sys.stderr, flush=True)  # fmt: skip
            self.said = nit

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# ---------------------------------------------------------------- tune
def tune(
    problem: TuningProblem | None = None,
    *,
    optimizer: str = "ipso",
    n_particles: int = 50,
    max_iter: int = 200,
    seed: int = 0,
    backend: str | Backend = "batched",
    backend_options: dict[str, Any] | None = None,
    options=None,
    checkpoint: str | os.PathLike | None = None,
    checkpoint_every: int = 1,
    resume: bool = False,
    progress: bool = False,
    callback: Callable[[int, float], Any] | None = None,
    include_baseline: bool = True,
) -> TuningResult:
    """Tune ``problem`` (default: HOSMC-NNA's Ŵ(0) on the paper scenario, 5 s horizon).

    Each iteration scores every particle with one call of the backend (one batched closed-loop
    simulation by default). With ``checkpoint``, the swarm (and the run's counters) is written
    atomically after every ``checkpoint_every`` iterations (default: every iteration, so a crash
    loses at most one) and whenever the run stops early (an interrupt, a failing backend); with
    ``resume=True`` the run continues from that file and reaches the same result as an
    uninterrupted run with the same seed.

    Args:
        problem: The :class:`~hoctl.tuning.TuningProblem`.
        optimizer: ``"ipso"`` (default) or ``"pso"``.
        n_particles: Swarm size (≥ 2).
        max_iter: Iterations (≥ 1).
        seed: Seed of the optimiser (the only randomness).
        backend: ``"serial"``, ``"batched"``, ``"process"``, ``"ray"`` or a :class:`Backend`.
        backend_options: Keyword arguments of the backend (``workers=``, ``address=``, ``tasks=``).
        options: :class:`~hoctl.optim.PSOOptions` / :class:`~hoctl.optim.IPSOOptions`.
        checkpoint: Checkpoint file (``.npz``).
        checkpoint_every: Iterations between checkpoints (≥ 1).
        resume: Continue from ``checkpoint``.
        progress: Show a progress bar on stderr.
        callback: ``callback(nit, best_fitness)`` after every iteration; return True to stop.
        include_baseline: Start particle 0 at the untuned controller (the designed gains on a
            robot-aware scenario, Ŵ(0) = 0): the result is then never worse than it.

    Returns:
        The :class:`TuningResult`.

    Raises:
        InvalidParameterError: Unknown optimiser or backend, bad counts, a checkpoint that
            belongs to another problem, ``resume`` without a checkpoint file name.
        HoctlError: A corrupted checkpoint (left untouched), Ray missing for ``backend="ray"``,
            a backend that failed (a worker pool that broke twice, a lost Ray cluster), a
            checkpoint that cannot be written (full disk; the previous one is left intact).
    """
    from hoctl.optim import IPSOOptions, PSOOptions, Swarm
    from hoctl.optim._driver import with_initial_particles

    problem = TuningProblem() if problem is None else problem
    if optimizer not in OPTIMIZERS:
        raise InvalidParameterError(
            f"unknown optimizer {optimizer!r}; choose one of {list(OPTIMIZERS)}."
        )
    if int(checkpoint_every) < 1:
        raise InvalidParameterError(f"checkpoint_every must be >= 1, got {checkpoint_every}.")
    if options is None:
        options = IPSOOptions() if optimizer == "ipso" else PSOOptions()
    engine = (
        make_backend(backend, **(backend_options or {})) if isinstance(backend, str) else backend
    )
    backend_name = engine.name
    fingerprint = {
        "problem": problem.fingerprint(),
        "optimizer": optimizer,
        "n_particles": int(n_particles),
        "seed": int(seed),
        "include_baseline": bool(include_baseline),
    }
    ckpt = Path(checkpoint) if checkpoint is not None else None
    counters = {"evaluations": 0, "diverged": 0, "wall_s": 0.0}
    if resume:
        if ckpt is None:
            raise InvalidParameterError("resume=True needs the checkpoint file name.")
        state, meta = load_checkpoint(ckpt)
        _check_same_run(ckpt, meta.get("fingerprint"), fingerprint)
        horizons = _horizons(meta, state)
        if int(max_iter) != state.max_iter:  # extended (or shortened) from the next iteration on
            if int(max_iter) < max(state.nit, 1):
                raise CheckpointRefused(
                    f"the checkpoint '{ckpt}' has done {state.nit} iterations; --iters must be "
                    f"at least {max(state.nit, 1)} to continue it, got {int(max_iter)}."
                )
            state = state.with_horizon(int(max_iter))
            horizons.append([state.nit, int(max_iter)])
        _check_resumable(ckpt, state, problem, n_particles, max_iter, engine)
        swarm = Swarm.from_state(state)
        counters.update({k: meta[k] for k in counters})
    else:
        horizons = [[0, int(max_iter)]]
        swarm = Swarm(
            problem.bounds, n_particles=n_particles, max_iter=max_iter, options=options, rng=seed
        )
        if include_baseline:  # the untuned (designed) controller is particle 0
            swarm = with_initial_particles(swarm, problem.default_vector()[None, :])
    t0 = time.perf_counter()
    bar = _Progress(int(max_iter), swarm.nit, progress)
    last_state = swarm.state if swarm.nit > 0 or resume else None

    def save(state) -> None:
        if ckpt is not None and state is not None:
            meta = {
                "fingerprint": fingerprint,
                "horizons": horizons,
                "evaluations": counters["evaluations"],
                "diverged": counters["diverged"],
                "wall_s": counters["wall_s"] + time.perf_counter() - t0,
                "nit": state.nit,
            }
            _save_checkpoint(ckpt, state, meta)
            saved["nit"] = state.nit

    saved = {"nit": swarm.nit if resume else None}
    try:
        problem.baseline  # noqa: B018 - fail early if the untuned controller diverges
        while not swarm.done:
            raise_pending()
            rows = swarm.ask()
            ev = engine.evaluate(problem, rows)
            counters["evaluations"] += rows.shape[0]
            counters["diverged"] += int(np.sum(ev.diverged))
            swarm.tell(ev.fitness)
            last_state = swarm.state
            best = float(swarm.result(with_state=False).fun)
            bar.update(swarm.nit, best)
            if swarm.nit % int(checkpoint_every) == 0 or swarm.done:
                save(last_state)
            if callback is not None and callback(swarm.nit, best):
                swarm.stop()
    except BaseException:
        if last_state is not None and saved["nit"] != last_state.nit:
            try:  # keep the last complete iteration; the error that stopped the run wins
                save(last_state)
            except BaseException:
                pass
        raise
    finally:
        bar.close()
        if isinstance(backend, str):
            engine.close()
    res = swarm.result(with_state=False)
    hist = res.history
    return TuningResult(
        optimizer=optimizer,
        best_x=np.array(res.x),
        best_params=problem.params_for(res.x),
        best_fitness=float(res.fun),
        baseline_fitness=float(problem.baseline.fitness[0]),
        history=[float(v) for v in hist.best],
        mean_history=[float(v) for v in hist.mean],
        evaluations=int(counters["evaluations"]),
        diverged=int(counters["diverged"]),
        wall_s=float(counters["wall_s"] + time.perf_counter() - t0),
        nit=int(res.nit),
        n_particles=int(n_particles),
        max_iter=int(max_iter),
        seed=int(seed),
        backend=backend_name,
        problem=problem.describe(),
        options=_options_dict(swarm.options),
        horizons=[list(h) for h in horizons],
    )


#: The settings a resumed run must share with its checkpoint, as the command line names them.
_SETTINGS = {"problem": "the problem (controller, scenario, horizon, fitness)",
             "optimizer": "--optimizer", "n_particles": "--particles", "seed": "--seed",
             "include_baseline": "the design as particle 0"}  # fmt: skip


def _check_same_run(path, theirs, ours: dict) -> None:
    """Refuse a checkpoint of another run, naming each setting that differs (the planned
    iterations may differ: the run is then extended or shortened)."""
    if not isinstance(theirs, dict):
        raise CheckpointRefused(
            f"the checkpoint '{path}' names no tuning run; it was left untouched: delete it or "
            "choose another output folder."
        )
    differ = [
        f"{label} {theirs.get(k)!r} there, {ours[k]!r} here"
        for k, label in _SETTINGS.items()
        if theirs.get(k) != ours[k]
    ]
    if differ:
        raise CheckpointRefused(
            f"the checkpoint '{path}' belongs to another tuning run ({'; '.join(differ)}); "
            "resume with its settings, or give another output folder to start a new run. It was "
            "left untouched."
        )


def _planned(meta: dict) -> int | None:
    """The iterations a checkpoint's metadata plans: its last horizon's (or, in a checkpoint
    written before runs could be extended, its fingerprint's ``max_iter``); ``None`` if
    malformed."""
    h = meta.get("horizons")
    if h is None:
        fp = meta.get("fingerprint")
        value = fp.get("max_iter") if isinstance(fp, dict) else None
        return value if type(value) is int else None
    ok = (
        isinstance(h, list)
        and 0 < len(h) <= 10_000
        and all(isinstance(e, list) and len(e) == 2 and all(type(v) is int for v in e) for e in h)
        and h[0][0] == 0
        and all(a[0] <= b[0] for a, b in itertools.pairwise(h))
    )
    return h[-1][1] if ok else None


def _horizons(meta: dict, state) -> list[list[int]]:
    """The checkpoint's planned horizons ``[[from_iteration, max_iter], ...]`` (one entry for a
    run never extended; :func:`load_checkpoint` checked they end at the swarm's plan)."""
    h = meta.get("horizons")
    return [list(e) for e in h] if h is not None else [[0, state.max_iter]]


def _options_dict(options) -> dict[str, Any]:
    import math

    from hoctl.optim.options import options_to_dict

    return {
        k: (str(v) if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in options_to_dict(options).items()
    }
