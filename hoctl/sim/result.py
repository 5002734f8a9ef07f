"""The :class:`SimResult` of a closed-loop simulation: plain arrays, saved as ``.npz``."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl._io import atomic_write, jsonable, keep_on_failure
from hoctl.errors import HoctlError

__all__ = ["SimResult"]

_ARRAYS = ("t", "q", "dq", "q_ref", "dq_ref", "ddq_ref", "tau", "tau_cmd", "tau_d")
_FORMAT = "hoctl.SimResult/1"


@dataclass
class SimResult:
    """A closed-loop run, sampled at the control instants ``t_k = k · control_dt``.

    Arrays are ``(K, n)`` for a single run and ``(K, B, n)`` for a batch of B runs (the reference
    and the disturbance are shared: always ``(K, n)``). ``tau[k]`` is the torque applied on
    ``[t_k, t_{k+1})`` (after saturation), ``tau_cmd[k]`` the controller's command.

    Attributes:
        t: ``(K,)`` times [s].
        q, dq: Joint positions [rad] and velocities [rad/s].
        q_ref, dq_ref, ddq_ref: The reference ``(K, n)``.
        tau, tau_cmd: Applied and commanded torques [N·m].
        tau_d: ``(K, n)`` disturbance at ``t_k`` [N·m].
        signals: Controller signals by name, time first (e.g. ``alpha``, ``beta``, ``W_norm``).
        diverged: True (or ``(B,)`` bools) if the run diverged; its arrays stop (single run) or
            hold the last finite state (batch) from then on.
        diverged_at: Time of the divergence [s] (NaN if none), float or ``(B,)``.
        saturated_fraction: ``(n,)`` or ``(B, n)`` fraction of control steps at the torque limit.
        limits_violated: True (or ``(B,)`` bools) if a position left the URDF limits (the first
            exit of each joint is in ``meta["limit_violations"]``).
        message: Human-readable notes (divergence reason, saturation).
        meta: Scenario description (robot, controller and parameters, T, dt, ...).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_ref: np.ndarray
    dq_ref: np.ndarray
    ddq_ref: np.ndarray
    tau: np.ndarray
    tau_cmd: np.ndarray
    tau_d: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    diverged: bool | np.ndarray = False
    diverged_at: float | np.ndarray = float("nan")
    saturated_fraction: np.ndarray | None = None
    limits_violated: bool | np.ndarray = False
    message: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ views
    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q.shape[-1]

    @property
    def batch(self) -> int | None:
        """Batch size B, or ``None`` for a single run."""
        return self.q.shape[1] if self.q.ndim == 3 else None

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return float(self.meta.get("control_dt", self.t[1] - self.t[0] if self.t.size > 1 else 0))

    def _ref(self, x: np.ndarray) -> np.ndarray:
        return x[:, None, :] if self.q.ndim == 3 else x

    @property
    def e(self) -> np.ndarray:
        """Tracking error ``q − q_ref`` [rad]."""
        return self.q - self._ref(self.q_ref)

    @property
    def de(self) -> np.ndarray:
        """Velocity error ``dq − dq_ref`` [rad/s]."""
        return self.dq - self._ref(self.dq_ref)

    @property
    def saturated(self) -> bool:
        """True if the torque limit was reached at least once."""
        return self.saturated_fraction is not None and bool(np.any(self.saturated_fraction > 0))

    def select(self, b: int) -> SimResult:
        """Batch element ``b`` as a single-run result."""
        if self.batch is None:
            raise HoctlError("select() needs a batched result.")
        sel = {k: getattr(self, k) for k in _ARRAYS}
        for k in ("q", "dq", "tau", "tau_cmd"):
            sel[k] = sel[k][:, b]
        signals = {
            k: (v[:, b] if v.ndim >= 2 and v.shape[1] == self.batch else v)
            for k, v in self.signals.items()
        }
        div = np.asarray(self.diverged)
        at = np.asarray(self.diverged_at)
        sat = None if self.saturated_fraction is None else self.saturated_fraction[b]
        lim = np.asarray(self.limits_violated)
        events = [
            {k: v for k, v in e.items() if k != "run"}
            for e in self.meta.get("limit_violations", [])
            if e.get("run", b) == b
        ]
        return SimResult(
            **sel,
            signals=signals,
            diverged=bool(div[b]) if div.ndim else bool(div),
            diverged_at=float(at[b]) if at.ndim else float(at),
            saturated_fraction=sat,
            limits_violated=bool(lim[b]) if lim.ndim else bool(lim),
            message=self.message,
            meta={**self.meta, "batch_index": b, "limit_violations": events},
        )

    # ------------------------------------------------------------------ plots
    def _repr_html_(self) -> str:
        """The summary Jupyter shows: what ran, and per joint the tracking metrics with units."""
        from hoctl.sim.summary import result_html

        return result_html(self)

    def plot(self, kind: str = "error", **kwargs):
        """Plot ``kind``: ``"position"``, ``"error"`` (default), ``"velocity"``, ``"torque"``
        (one panel per joint), ``"ee"`` (the tool's position error), ``"ee_path"`` (its path) or
        a logged signal's name; keywords (``log``, ``joints``, ``zoom``, ``robot``, ``axes``,
        ...) as :func:`hoctl.viz.plots.plot_results` (needs matplotlib: ``pip install
        'hoctl[viz]'``). A batch is drawn as its runs.

        Returns:
            ``(figure, axes)``.
        """
        from hoctl.viz.plots import plot_results

        return plot_results([self], kind, **kwargs)

    # ------------------------------------------------------------------ I/O
    def save(self, path: str | os.PathLike) -> Path:
        """Save as ``.npz`` (atomically: temporary file, then rename)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = (
                path.with_suffix(path.suffix + ".npz") if path.suffix else path.with_suffix(".npz")
            )
        payload = {k: getattr(self, k) for k in _ARRAYS}
        payload.update({f"signal:{k}": v for k, v in self.signals.items()})
        payload["diverged"] = np.asarray(self.diverged)
        payload["limits_violated"] = np.asarray(self.limits_violated)
        payload["diverged_at"] = np.asarray(self.diverged_at, dtype=float)
        if self.saturated_fraction is not None:
            payload["saturated_fraction"] = self.saturated_fraction
        header = {"format": _FORMAT, "message": self.message, "meta": jsonable(self.meta)}
        payload["header"] = np.array(json.dumps(header))

        def write(tmp):
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **payload)

        saved = atomic_write(path, write)
        keep_on_failure(saved)  # once written, a result stays, whatever fails after it
        return saved

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimResult:
        """Load a result written by :meth:`save`.

        Raises:
            HoctlError: Missing file, or not a hoctl result.
        """
        path = Path(path)
        if path.is_dir():
            raise HoctlError(f"result file '{path}' is a folder; give the .npz file's path.")
        if not path.is_file():
            raise HoctlError(
                f"result file '{path}' does not exist; run `hoctl simulate --out DIR` first."
            )
        try:
            fields = _read_result(path)
        except HoctlError:
            raise
        except Exception as exc:  # zip, NumPy, JSON and type errors alike
            from hoctl._io import reason

            raise HoctlError(
                f"'{path}' is not a readable hoctl simulation result ({reason(exc)}); "
                "was it written by hoctl simulate and copied whole?"
            ) from exc
        return cls(**fields)

    def __repr__(self) -> str:
        shape = "x".join(str(s) for s in self.q.shape)
        return (
            f"SimResult(controller={self.meta.get('controller')!r}, "
            f"robot={self.meta.get('robot')!r}, q={shape}, "
            f"T={self.t[-1] if self.t.size else 0:g} s, diverged={np.any(self.diverged)})"
        )


#: Largest result hoctl reads, uncompressed [bytes] (1 GiB; a 10 s run of a 7-joint arm at
#: 1 kHz is about 5 MB).
MAX_RESULT_BYTES = 2**30


def _read_result(path: Path) -> dict:
    """The fields of a saved result, checked: a zip of ``.npy`` members within
    :data:`MAX_RESULT_BYTES`, a JSON header that is a table, numeric arrays of consistent
    shapes."""
    from hoctl._io import unpacked_size

    total = unpacked_size(path)  # refuses an empty or truncated file
    if total > MAX_RESULT_BYTES:
        raise HoctlError(
            f"'{path}' would unpack to {total / 2**30:.1f} GiB, more than the "
            f"{MAX_RESULT_BYTES // 2**30} GiB hoctl reads; it is not a hoctl result."
        )
    with np.load(path, allow_pickle=False) as data:
        header = json.loads(str(data["header"]))
        if not isinstance(header, dict) or header.get("format") != _FORMAT:
            raise ValueError("its header is not a hoctl result header")
        if not isinstance(header.get("meta", {}), dict):
            raise ValueError("its metadata is not a table")
        arrays = {k: np.array(data[k]) for k in _ARRAYS}
        signals = {
            k.split(":", 1)[1]: np.array(data[k]) for k in data.files if k.startswith("signal:")
        }
        div = np.array(data["diverged"])
        at = np.array(data["diverged_at"])
        lim = np.array(data["limits_violated"]) if "limits_violated" in data.files else None
        sat = np.array(data["saturated_fraction"]) if "saturated_fraction" in data.files else None
    numeric = {**arrays, **{f"signal:{k}": v for k, v in signals.items()}, "diverged_at": at}
    numeric.update({"diverged": div, **({} if lim is None else {"limits_violated": lim})})
    text = sorted(k for k, v in numeric.items() if v.dtype.kind not in "biuf")
    if text:
        raise ValueError(f"arrays {text} do not hold real numbers")
    flags = {"diverged", "limits_violated"}  # true/false by nature; the others are quantities
    boolean = sorted(k for k, v in numeric.items() if v.dtype.kind == "b" and k not in flags)
    if boolean:
        raise ValueError(f"arrays {boolean} hold true/false values, not numbers")
    t, q = arrays["t"], arrays["q"]
    if t.ndim != 1 or q.ndim not in (2, 3) or q.shape[0] != t.size:
        raise ValueError(f"its time {t.shape} and positions {q.shape} do not match")
    bad = [k for k, v in arrays.items() if v.ndim < 1 or v.shape[0] != t.size]
    if bad:
        raise ValueError(f"arrays {bad} do not have one row per time sample ({t.size})")
    return {
        **arrays,
        "signals": signals,
        "diverged": bool(div) if div.ndim == 0 else div,
        "diverged_at": float(at) if at.ndim == 0 else at,
        "saturated_fraction": sat,
        "limits_violated": (False if lim is None else (bool(lim) if lim.ndim == 0 else lim)),
        "message": str(header.get("message", "")),
        "meta": header.get("meta", {}),
    }
