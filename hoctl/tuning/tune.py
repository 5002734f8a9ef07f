"""Tune a controller with PSO/IPSO: one batched closed-loop evaluation per iteration, checkpoints,
resume, and the params files ``hoctl simulate --params`` reads."""

from __future__ import annotations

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
from hoctl.tuning.checkpoints import (
    _REPLAY_FORMAT,
    CheckpointRefused,
    _check_logged_best,
    _check_resumable,
    _check_same_run,
    _checkpoint_format,
    _horizons,
    _load_replay,
    _save_checkpoint,
    _save_replay,
    load_checkpoint,
)
from hoctl.tuning.problem import TuningProblem

__all__ = ["OPTIMIZERS", "CheckpointRefused", "TuningResult", "load_checkpoint", "tune"]

#: Optimisers usable for tuning: the swarms (checkpointed as their state) and the methods driven
#: through their library's ask/tell (checkpointed as a replay log); any method registered with
#: :func:`hoctl.optim.register_method` is accepted too.
OPTIMIZERS = ("ipso", "pso", "ipso-paper", "cma", "de")
_SWARMS = ("ipso", "pso", "ipso-paper")


@dataclass
class TuningResult:
    """Outcome of :func:`tune`.

    Attributes:
        optimizer: ``"ipso"`` or ``"pso"``.
        best_x: ``(dim,)`` best particle.
        best_params: Controller keyword arguments of the best particle (``W0`` as lists).
        best_fitness: Its fitness.
        baseline_fitness: Fitness of the untuned controller (``n + λ n``).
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
    n_particles: int | None = None,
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

    Any registered optimiser runs through the same ask/tell loop. Each iteration scores every
    particle with one call of the backend (one batched closed-loop
    simulation by default). With ``checkpoint``, the swarm (and the run's counters) is written
    atomically after every ``checkpoint_every`` iterations (default: every iteration, so a crash
    loses at most one) and whenever the run stops early (an interrupt, a failing backend); with
    ``resume=True`` the run continues from that file and reaches the same result as an
    uninterrupted run with the same seed. A swarm's checkpoint is its state; a method driven
    through its library (``cma``, ``de``) is checkpointed as its replay log — the populations it
    asked and their fitness, plain arrays — and rebuilt on resume from its seed, told the logged
    fitness again (each population checked against the log; no simulation repeated).

    Args:
        problem: The :class:`~hoctl.tuning.TuningProblem`.
        optimizer: ``"ipso"`` (default), ``"pso"``, ``"ipso-paper"``, ``"cma"`` (pycma),
            ``"de"`` (SciPy's differential evolution) or a method registered with
            :func:`hoctl.optim.register_method`.
        n_particles: Population per iteration (≥ 2): the swarm's particles, CMA-ES's λ, DE's
            individuals; ``None``: the method's default (50 for the swarms and DE, ``4 + 3 ln
            dim`` for CMA-ES).
        max_iter: Iterations (≥ 1).
        seed: Seed of the optimiser (the only randomness).
        backend: ``"serial"``, ``"batched"``, ``"process"``, ``"ray"`` or a :class:`Backend`.
        backend_options: Keyword arguments of the backend (``workers=``, ``address=``, ``tasks=``).
        options: :class:`~hoctl.optim.PSOOptions` / :class:`~hoctl.optim.IPSOOptions` for the
            swarms; a dict of the method's own options for the others (``{"sigma0": 0.2}``).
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
    from hoctl.optim.methods import METHODS, SwarmOptimizer, make_optimizer, replay

    problem = TuningProblem() if problem is None else problem
    if optimizer not in METHODS:
        raise InvalidParameterError(
            f"unknown optimizer {optimizer!r}; choose one of {sorted(METHODS)}."
        )
    if int(checkpoint_every) < 1:
        raise InvalidParameterError(f"checkpoint_every must be >= 1, got {checkpoint_every}.")
    swarm_method = optimizer in _SWARMS
    if n_particles is None:
        n_particles = METHODS[optimizer].popsize(problem.dim)
    if swarm_method and options is None:
        options = {"ipso": IPSOOptions, "pso": PSOOptions, "ipso-paper": IPSOOptions.paper}[
            optimizer
        ]()
    if not swarm_method and options is not None and not isinstance(options, dict):
        raise InvalidParameterError(
            f"options for {optimizer!r} are a dict of its own options, got "
            f"{type(options).__name__}."
        )
    method_options = {} if swarm_method or options is None else dict(options)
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
    if method_options:
        fingerprint["options"] = json.loads(json.dumps(method_options, default=str))
    ckpt = Path(checkpoint) if checkpoint is not None else None
    counters = {"evaluations": 0, "diverged": 0, "wall_s": 0.0}
    x0 = problem.default_vector()[None, :] if include_baseline else None

    def fresh(iterations: int):
        return make_optimizer(optimizer, problem.bounds, rng=seed, max_iter=iterations,
                              popsize=n_particles, x0=x0, **method_options)  # fmt: skip

    if resume:
        if ckpt is None:
            raise InvalidParameterError("resume=True needs the checkpoint file name.")
        if ckpt.is_file() and _checkpoint_format(ckpt) == _REPLAY_FORMAT:
            logged_rows, logged_fit, meta = _load_replay(ckpt, problem.dim)
            _check_same_run(ckpt, meta.get("fingerprint"), fingerprint)  # a swarm: refused
            _check_logged_best(ckpt, logged_rows, logged_fit, problem, engine)
            horizons = _horizons(meta, None)
            done_iters = int(meta["nit"])
            if int(max_iter) < max(done_iters, 1):
                raise CheckpointRefused(
                    f"the checkpoint '{ckpt}' has done {done_iters} iterations; --iters must be "
                    f"at least {max(done_iters, 1)} to continue it, got {int(max_iter)}."
                )
            if int(max_iter) != horizons[-1][1]:
                horizons.append([done_iters, int(max_iter)])
            from hoctl.optim.methods import ReplayMismatch

            try:  # the optimiser is rebuilt from its seed and told the logged fitness again
                opt = replay(fresh(int(max_iter)), logged_rows, logged_fit)
            except ReplayMismatch as exc:
                raise CheckpointRefused(
                    f"the tuning checkpoint '{ckpt}' cannot be continued: {exc} It was left "
                    "untouched: delete it or choose another output folder."
                ) from exc
        else:
            state, meta = load_checkpoint(ckpt)
            _check_same_run(ckpt, meta.get("fingerprint"), fingerprint)
            horizons = _horizons(meta, state)
            if int(max_iter) != state.max_iter:  # extended (or shortened) from the next one on
                if int(max_iter) < max(state.nit, 1):
                    raise CheckpointRefused(
                        f"the checkpoint '{ckpt}' has done {state.nit} iterations; --iters must "
                        f"be at least {max(state.nit, 1)} to continue it, got {int(max_iter)}."
                    )
                state = state.with_horizon(int(max_iter))
                horizons.append([state.nit, int(max_iter)])
            _check_resumable(ckpt, state, problem, n_particles, max_iter, engine)
            opt = SwarmOptimizer(Swarm.from_state(state), optimizer)
        counters.update({k: meta[k] for k in counters})
    else:
        horizons = [[0, int(max_iter)]]
        if swarm_method:
            swarm = Swarm(problem.bounds, n_particles=n_particles, max_iter=max_iter,
                          options=options, rng=seed)  # fmt: skip
            if include_baseline:  # the untuned (designed) controller is particle 0
                swarm = with_initial_particles(swarm, x0)
            opt = SwarmOptimizer(swarm, optimizer)
        else:
            opt = fresh(int(max_iter))
    t0 = time.perf_counter()
    bar = _Progress(int(max_iter), opt.nit, progress)

    def snapshot():
        """What a checkpoint of the run so far holds (taken after each complete iteration)."""
        if swarm_method:
            return opt.swarm.state
        return len(opt.log.rows)

    last_state = snapshot() if opt.nit > 0 or resume else None

    def save(state) -> None:
        if ckpt is not None and state is not None:
            meta = {
                "fingerprint": fingerprint,
                "horizons": horizons,
                "evaluations": counters["evaluations"],
                "diverged": counters["diverged"],
                "wall_s": counters["wall_s"] + time.perf_counter() - t0,
            }
            if swarm_method:
                _save_checkpoint(ckpt, state, {**meta, "nit": state.nit})
                saved["nit"] = state.nit
            else:
                _save_replay(ckpt, opt.log, state, {**meta, "nit": state - 1})
                saved["nit"] = state - 1

    def nit_of(state) -> int:
        return state.nit if swarm_method else state - 1

    saved = {"nit": opt.nit if resume else None}
    try:
        problem.baseline  # noqa: B018 - fail early if the untuned controller diverges
        while not opt.done:
            raise_pending()
            rows = opt.ask()
            ev = engine.evaluate(problem, rows)
            counters["evaluations"] += rows.shape[0]
            counters["diverged"] += int(np.sum(ev.diverged))
            opt.tell(ev.fitness)
            last_state = snapshot()
            best = (
                float(opt.result().fun)
                if not swarm_method
                else float(opt.swarm.result(with_state=False).fun)
            )
            bar.update(opt.nit, best)
            if opt.nit % int(checkpoint_every) == 0 or opt.done:
                save(last_state)
            if callback is not None and callback(opt.nit, best):
                opt.stop()
    except BaseException:
        if last_state is not None and saved["nit"] != nit_of(last_state):
            try:  # keep the last complete iteration; the error that stopped the run wins
                save(last_state)
            except BaseException:
                pass
        raise
    finally:
        bar.close()
        opt.close()
        if isinstance(backend, str):
            engine.close()
    res = opt.swarm.result(with_state=False) if swarm_method else opt.result()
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
        options=_options_dict(opt.swarm.options) if swarm_method else dict(opt.settings),
        horizons=[list(h) for h in horizons],
    )


def _options_dict(options) -> dict[str, Any]:
    import math

    from hoctl.optim.options import options_to_dict

    return {
        k: (str(v) if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in options_to_dict(options).items()
    }
