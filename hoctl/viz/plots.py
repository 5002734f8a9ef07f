"""The paper's figures and convergence curves (matplotlib).

Figures 4–7 of the paper, for a set of results on one scenario: position tracking, tracking error,
velocity tracking and control input per joint, each with an inset zooming on the late window where
chattering shows. Every function takes ``ax=None``/``axes=None`` and returns the figure and axes.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError

__all__ = [
    "FIGURES",
    "SIGNALS",
    "plot_convergence",
    "plot_joint_signal",
    "plot_paper_figure",
    "plot_result",
    "save_figure",
    "save_paper_figures",
]

#: The paper's figures: number → (signal, title, y label).
FIGURES: dict[int, tuple[str, str, str]] = {
    4: ("position", "Position tracking", "q [rad]"),
    5: ("error", "Tracking error", "e = q − q_d [rad]"),
    6: ("velocity", "Velocity tracking", "q̇ [rad/s]"),
    7: ("torque", "Control input", "τ [N·m]"),
}
#: The signals a result plot shows, with their y labels.
SIGNALS: dict[str, str] = {kind: label for kind, _title, label in FIGURES.values()}
_SIGNALS = tuple(SIGNALS)
_COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf")


def _pyplot():
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise HoctlError("plotting needs matplotlib: pip install 'hoctl[viz]'.") from exc

    headless = not os.environ.get("DISPLAY")
    if headless and matplotlib.get_backend().lower() not in ("agg", "pdf", "svg"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _labels(results: Sequence, labels: Sequence[str] | None) -> list[str]:
    if labels is None:
        return [str(r.meta.get("controller", f"run {i}")) for i, r in enumerate(results)]
    if len(labels) != len(results):
        raise InvalidParameterError(f"{len(labels)} labels for {len(results)} results.")
    return list(labels)


def _check_results(results: Sequence) -> None:
    if not results:
        raise InvalidParameterError("no results to plot.")
    n = results[0].n
    for r in results:
        if r.batch is not None:
            raise InvalidParameterError("plot single runs: use result.select(b) for a batch.")
        if r.n != n:
            raise InvalidParameterError("results with different numbers of joints in one figure.")


def _signal(r, signal: str, j: int) -> np.ndarray:
    if signal == "position":
        return r.q[:, j]
    if signal == "error":
        return r.e[:, j]
    if signal == "velocity":
        return r.dq[:, j]
    if signal == "torque":
        return r.tau[:, j]
    raise InvalidParameterError(f"unknown signal {signal!r}; choose one of {list(_SIGNALS)}.")


def plot_joint_signal(
    results: Sequence,
    signal: str,
    joint: int,
    *,
    labels: Sequence[str] | None = None,
    ax=None,
    inset: bool = True,
    late_start: float = 2.0,
    reference: bool = True,
):
    """One joint's signal for several results on one axes (``signal``: position, error,
    velocity or torque), the reference dashed, with an inset on ``t >= late_start`` [s].

    Returns:
        ``(figure, axes)``.
    """
    _check_results(results)
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 3))
    else:
        fig = ax.figure
    names = _labels(results, labels)
    for k, (r, name) in enumerate(zip(results, names, strict=True)):
        ax.plot(r.t, _signal(r, signal, joint), color=_COLORS[k % len(_COLORS)], lw=1.0, label=name)
    r0 = results[0]
    if reference and signal in ("position", "velocity"):
        ref = r0.q_ref[:, joint] if signal == "position" else r0.dq_ref[:, joint]
        ax.plot(r0.t, ref, "k--", lw=1.0, label="reference")
    if reference and signal == "error":
        ax.axhline(0.0, color="k", lw=0.6, ls="--")
    ax.set_xlim(r0.t[0], max(r.t[-1] for r in results))
    ax.grid(alpha=0.3)
    if inset and r0.t[-1] > late_start:
        axin = ax.inset_axes([0.58, 0.52, 0.4, 0.42])
        lo = hi = None
        for k, r in enumerate(results):
            m = r.t >= late_start
            if m.sum() < 2:
                continue
            y = _signal(r, signal, joint)[m]
            axin.plot(r.t[m], y, color=_COLORS[k % len(_COLORS)], lw=0.7)
            lo = y.min() if lo is None else min(lo, y.min())
            hi = y.max() if hi is None else max(hi, y.max())
        if lo is not None:
            pad = 0.05 * (hi - lo) if hi > lo else 1e-9
            axin.set_ylim(lo - pad, hi + pad)
        axin.set_xlim(late_start, r0.t[-1])
        axin.tick_params(labelsize=6)
        axin.set_title(f"t ≥ {late_start:g} s", fontsize=6)
        axin.grid(alpha=0.3)
    return fig, ax


def plot_result(
    result,
    kind: str = "error",
    *,
    joints: Sequence[int] | None = None,
    label: str | None = None,
    late_start: float = 2.0,
    inset: bool = True,
):
    """One signal of one result, one panel per joint (what :meth:`hoctl.sim.SimResult.plot`
    draws).

    Args:
        result: A single-run :class:`~hoctl.sim.SimResult` (``result.select(b)`` for a batch).
        kind: ``"position"``, ``"error"``, ``"velocity"`` or ``"torque"``.
        joints: Joint indices to draw (default: all).
        label: Legend label (default: the controller's name).
        late_start: Start of the inset's late window [s].
        inset: Draw the late-window inset.

    Returns:
        ``(figure, axes)`` with one axes per joint.

    Raises:
        InvalidParameterError: An unknown ``kind``, a batched result or a bad joint index.
    """
    if kind not in SIGNALS:
        raise InvalidParameterError(f"unknown plot kind {kind!r}; choose one of {list(SIGNALS)}.")
    _check_results([result])
    idx = list(range(result.n)) if joints is None else [int(j) for j in joints]
    if not idx or any(not 0 <= j < result.n for j in idx):
        raise InvalidParameterError(f"joints must be indices in [0, {result.n}), got {joints}.")
    plt = _pyplot()
    fig, axes = plt.subplots(len(idx), 1, figsize=(7, 2.2 * len(idx)), sharex=True, squeeze=False)
    axes = axes[:, 0]
    names = result.meta.get("joint_names") or [f"joint {j + 1}" for j in range(result.n)]
    labels = None if label is None else [label]
    for ax, j in zip(axes, idx, strict=True):
        plot_joint_signal(
            [result], kind, j, labels=labels, ax=ax, inset=inset, late_start=late_start
        )
        ax.set_ylabel(f"{names[j]}\n{SIGNALS[kind]}", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig, axes


def plot_paper_figure(
    results: Sequence,
    number: int,
    *,
    labels: Sequence[str] | None = None,
    axes=None,
    inset: bool = True,
    late_start: float = 2.0,
):
    """The paper's Figure ``number`` (4, 5, 6 or 7): one panel per joint.

    Args:
        results: Single-run :class:`~hoctl.sim.SimResult` s on one scenario.
        number: 4 position, 5 error, 6 velocity, 7 control input.
        labels: Legend labels (default: the controller names).
        axes: ``n`` axes to draw into (default: a new figure).
        inset: Add the late-window zoom.
        late_start: Start of the late window [s].

    Returns:
        ``(figure, axes)``.
    """
    if number not in FIGURES:
        raise InvalidParameterError(f"the paper's figures are {sorted(FIGURES)}, not {number}.")
    _check_results(results)
    plt = _pyplot()
    signal, title, ylabel = FIGURES[number]
    n = results[0].n
    if axes is None:
        fig, axes = plt.subplots(n, 1, figsize=(8, 2.4 * n), sharex=True, squeeze=False)
        axes = axes[:, 0]
    else:
        axes = np.atleast_1d(axes)
        fig = axes[0].figure
    if len(axes) != n:
        raise InvalidParameterError(f"need {n} axes, got {len(axes)}.")
    joint_names = results[0].meta.get("joint_names") or [f"joint {j + 1}" for j in range(n)]
    for j, ax in enumerate(axes):
        plot_joint_signal(
            results, signal, j, labels=labels, ax=ax, inset=inset, late_start=late_start
        )
        ax.set_ylabel(ylabel, fontsize=8)
        ax.set_title(f"({chr(97 + j)}) {joint_names[j]}", fontsize=9, loc="left")
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7, loc="lower left", ncol=min(5, len(results) + 1))
    robot = results[0].meta.get("robot", "")
    fig.suptitle(f"Figure {number}. {title} — {robot}", fontsize=10)
    fig.tight_layout()
    return fig, axes


def plot_convergence(
    histories: Mapping[str, Any],
    *,
    ax=None,
    log: bool = True,
    ylabel: str = "best fitness so far",
):
    """Convergence curves: for each label, a ``(nit + 1,)`` history or ``(runs, nit + 1)``
    histories (plotted as the mean with a min–max band).

    Returns:
        ``(figure, axes)``.
    """
    if not histories:
        raise InvalidParameterError("no histories to plot.")
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 3.5))
    else:
        fig = ax.figure
    for k, (label, h) in enumerate(histories.items()):
        arr = np.atleast_2d(np.asarray(h, dtype=float))
        it = np.arange(arr.shape[1])
        color = _COLORS[k % len(_COLORS)]
        ax.plot(it, arr.mean(axis=0), color=color, lw=1.3, label=label)
        if arr.shape[0] > 1:
            ax.fill_between(it, arr.min(axis=0), arr.max(axis=0), color=color, alpha=0.15)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("iteration")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig, ax


def save_figure(fig, path: str | os.PathLike, **kwargs) -> Path:
    """Save a figure atomically (format from the suffix: .png, .svg, .pdf)."""
    from hoctl._io import atomic_write

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"

    def write(tmp):
        fig.savefig(tmp, format=fmt, dpi=kwargs.pop("dpi", 130), **kwargs)

    return atomic_write(path, write)


def save_paper_figures(
    results: Sequence,
    folder: str | os.PathLike,
    *,
    labels: Sequence[str] | None = None,
    formats: Sequence[str] = ("png",),
    late_start: float = 2.0,
) -> list[Path]:
    """Figures 4–7 as ``folder/figure4.png`` ... (and ``.svg`` if asked)."""
    for fmt in formats:
        if fmt not in ("png", "svg", "pdf"):
            raise InvalidParameterError(f"figure format must be png, svg or pdf, got {fmt!r}.")
    plt = _pyplot()
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HoctlError(f"cannot create '{folder}': {exc.strerror}.") from exc
    paths = []
    for number in sorted(FIGURES):
        fig, _ = plot_paper_figure(results, number, labels=labels, late_start=late_start)
        for fmt in formats:
            paths.append(save_figure(fig, folder / f"figure{number}.{fmt}"))
        plt.close(fig)
    return paths
