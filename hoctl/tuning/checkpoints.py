"""Tuning checkpoints: a swarm's state (``hoctl.tuning.checkpoint/1``) or a library-driven
method's replay log (``hoctl.tuning.replay/1``), both ``.npz`` files of plain arrays and JSON
metadata written atomically and never unpickled; the checks that refuse another run's file."""

from __future__ import annotations

import itertools
import json
import os
from pathlib import Path

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = ["CheckpointRefused", "load_checkpoint"]

_CKPT_FORMAT = "hoctl.tuning.checkpoint/1"
_REPLAY_FORMAT = "hoctl.tuning.replay/1"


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


def _save_replay(path: Path, log, upto: int, meta: dict) -> None:
    """A replay checkpoint: the first ``upto`` populations asked and their fitness, plain arrays
    in an ``.npz`` (never pickled), and the run's metadata."""
    from hoctl._io import atomic_write, keep_on_failure

    rows, fit = log.rows[:upto], log.fitness[:upto]
    d = rows[0].shape[1] if rows else 0
    counts = np.array([r.shape[0] for r in rows], dtype=np.int64)

    def write(tmp_path):
        with open(tmp_path, "wb") as fh:
            np.savez(
                fh,
                rows=np.concatenate(rows) if rows else np.empty((0, d)),
                fitness=np.concatenate(fit) if fit else np.empty(0),
                counts=counts,
                meta=np.array(json.dumps({"format": _REPLAY_FORMAT, **meta})),
            )

    atomic_write(path, write)
    keep_on_failure(path)


def _load_replay(path: Path, dim: int):
    """``(rows, fitness, meta)`` of a replay checkpoint (lists per iteration), or refused."""
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            rows = np.array(data["rows"], dtype=float)
            fit = np.array(data["fitness"], dtype=float)
            counts = np.array(data["counts"], dtype=np.int64)
        if not isinstance(meta, dict) or meta.get("format") != _REPLAY_FORMAT:
            raise ValueError("it is not a hoctl replay checkpoint")
        if rows.ndim != 2 or rows.shape[1] != dim or fit.shape != (rows.shape[0],):
            raise ValueError(f"its populations are not rows of {dim} coordinates with a fitness")
        if counts.ndim != 1 or np.any(counts < 1) or int(counts.sum()) != rows.shape[0]:
            raise ValueError("its population sizes do not add up")
        for key in _CKPT_COUNTERS:
            value = meta.get(key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
                raise ValueError(f"its counter {key!r} is missing or invalid")
        if meta["nit"] != counts.size - 1:
            raise ValueError("its counters do not match its log")
    except CheckpointRefused:
        raise
    except Exception as exc:
        from hoctl._io import reason

        raise CheckpointRefused(
            f"the tuning checkpoint '{path}' is corrupted or not a hoctl checkpoint "
            f"({reason(exc)}); it was left untouched: delete it or choose another output folder."
        ) from exc
    edges = np.cumsum(counts)[:-1]
    return np.split(rows, edges), np.split(fit, edges), meta


def _checkpoint_format(path: Path) -> str | None:
    """The ``format`` a checkpoint file's metadata names (``None`` if unreadable)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return json.loads(str(data["meta"])).get("format")
    except Exception:  # the loaders say what is wrong
        return None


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
    if h is None:
        if state is None:
            raise CheckpointRefused("the tuning checkpoint names no planned iterations.")
        return [[0, state.max_iter]]
    if _planned(meta) is None:
        raise CheckpointRefused("the tuning checkpoint's planned iterations are malformed.")
    return [list(e) for e in h]


def checkpoint_progress(path: str | os.PathLike) -> tuple[int, int]:
    """``(iterations done, iterations planned)`` of a checkpoint of either format.

    Raises:
        CheckpointRefused: The file is missing, corrupted or not a hoctl checkpoint.
    """
    path = Path(path)
    if path.is_file() and _checkpoint_format(path) == _REPLAY_FORMAT:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
        planned = _planned(meta)
        if planned is None or type(meta.get("nit")) is not int:
            raise CheckpointRefused(f"the tuning checkpoint '{path}' is malformed.")
        return meta["nit"], planned
    state, meta = load_checkpoint(path)
    return int(meta["nit"]), int(state.max_iter)


def _check_logged_best(path, rows, fitness, problem, engine) -> None:
    """A replay log's best row, evaluated again, must score its logged fitness (another
    problem's log, or edited fitness values, are refused before anything is written)."""
    flat = np.concatenate(fitness)
    finite = np.isfinite(flat)
    if not finite.any():
        return
    k = int(np.argmin(np.where(finite, flat, np.inf)))
    row = np.concatenate(rows)[k : k + 1]
    again = float(engine.evaluate(problem, row).fitness[0])
    if not np.isclose(again, flat[k], rtol=1e-9, atol=1e-12):
        raise CheckpointRefused(
            f"the tuning checkpoint '{path}' logs a best fitness of {flat[k]:.6g}, but that row "
            f"scores {again:.6g}: it was not written by this run (edited, or another problem's); "
            "it was left untouched: delete it or choose another output folder."
        )
