"""Plots of simulation results (matplotlib): any signal of one or several results, the tool's
path and error, the paper's Figures 4–7, convergence curves.

:func:`plot_results` is the one plotting function of results (``SimResult.plot`` calls it): one
row of panels per joint, each with a zoom panel beside it (never over the data: the transient of
positions and velocities, the late window of errors and torques), the legend above the panels,
the same colour for a controller in every plot and in the playback
(:func:`hoctl.viz.colors.assign_colors`), errors spanning decades on a log scale, titles naming
the quantity and the robot. Every function returns the figure and its axes.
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
    "KINDS",
    "SIGNALS",
    "plot_convergence",
    "plot_joint_signal",
    "plot_paper_figure",
    "plot_result",
    "plot_results",
    "save_figure",
    "save_paper_figures",
]

#: Built-in plot kinds → (quantity, y label). Any name of a result's ``signals`` is a kind too.
KINDS: dict[str, tuple[str, str]] = {
    "position": ("Joint positions", "q [rad]"),
    "error": ("Tracking error", "e = q − q_d [rad]"),
    "velocity": ("Joint velocities", "q̇ [rad/s]"),
    "torque": ("Applied torque", "τ [N·m]"),
    "ee": ("Tool position error", "‖p − p_d‖ [mm]"),
    "ee_path": ("Tool path", "[m]"),
}
#: The paper's figures: number → (kind, title, y label).
FIGURES: dict[int, tuple[str, str, str]] = {
    4: ("position", "Position tracking", "q [rad]"),
    5: ("error", "Tracking error", "e = q − q_d [rad]"),
    6: ("velocity", "Velocity tracking", "q̇ [rad/s]"),
    7: ("torque", "Control input", "τ [N·m]"),
}
#: The joint signals of a result, with their y labels.
SIGNALS: dict[str, str] = {kind: label for kind, _title, label in FIGURES.values()}
#: Kinds whose values are errors (plotted as |·| on a log scale when they span decades).
_ERRORS = ("error", "ee")


def _pyplot():
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise HoctlError("plotting needs matplotlib: pip install 'hoctl[viz]'.") from exc

    headless = not os.environ.get("DISPLAY")
    backend = matplotlib.get_backend().lower()
    notebook = "inline" in backend or "ipympl" in backend or "widget" in backend
    if headless and not notebook and backend not in ("agg", "pdf", "svg"):
        matplotlib.use("Agg")  # a terminal without a display (Jupyter keeps its own backend)
    import matplotlib.pyplot as plt

    return plt


def _runs(results, labels) -> tuple[list, list[str]]:
    """Single runs and their labels: a batch becomes its runs (``"name [b]"``)."""
    results = [results] if hasattr(results, "q") else list(results)
    if not results:
        raise InvalidParameterError("no results to plot.")
    if labels is not None and len(labels) != len(results):
        raise InvalidParameterError(f"{len(labels)} labels for {len(results)} results.")
    runs, names = [], []
    for i, r in enumerate(results):
        name = str(labels[i]) if labels is not None else str(r.meta.get("controller", f"run {i}"))
        if r.batch is None:
            runs.append(r)
            names.append(name)
        else:
            for b in range(r.batch):
                runs.append(r.select(b))
                names.append(f"{name} [{b}]")
    n = runs[0].n
    if any(r.n != n for r in runs):
        raise InvalidParameterError("results with different numbers of joints in one figure.")
    return runs, names


def _robot_for(run, robot):
    if robot is not None:
        return robot
    from hoctl.robot import load_recorded

    record = run.meta.get("robot_source")
    if not record:
        raise InvalidParameterError("this plot needs the robot: pass robot=...")
    return load_recorded(record)


def _series(runs, kind: str, robot, frame) -> tuple[list[list[np.ndarray]], list[str], str]:
    """Per panel, one array per run; the panels' names; the y label."""
    r0 = runs[0]
    joints = list(r0.meta.get("joint_names") or [f"joint {j + 1}" for j in range(r0.n)])
    if kind in ("position", "error", "velocity", "torque"):
        attr = {"position": "q", "error": "e", "velocity": "dq", "torque": "tau"}[kind]
        data = [getattr(r, attr) for r in runs]
        return [[d[:, j] for d in data] for j in range(r0.n)], joints, KINDS[kind][1]
    if kind == "ee":
        from hoctl.metrics import ee_errors

        frame = frame or r0.meta.get("tool_frame")
        err = [1e3 * np.linalg.norm(ee_errors(r, robot, frame)[0], axis=-1) for r in runs]
        name = frame or robot.tool_frame
        return [err], [f"tool frame {name}"], KINDS["ee"][1]
    missing = [i for i, r in enumerate(runs) if kind not in r.signals]
    if missing:
        known = sorted(set(KINDS) | set(runs[missing[0]].signals))
        raise InvalidParameterError(f"unknown plot kind {kind!r}; choose one of {known}.")
    data = []
    for r in runs:
        x = np.asarray(r.signals[kind], dtype=float).reshape(r.t.size, -1)
        if x.ndim == 2 and x.shape[1] > r0.n:  # e.g. the weights (K, n, m): a norm per joint
            x = np.linalg.norm(x.reshape(r.t.size, r0.n, -1), axis=-1)
        data.append(x)
    cols = data[0].shape[1]
    names = joints if cols == r0.n else [kind]
    return [[d[:, j] for d in data] for j in range(cols)], names, kind


def _chattering(runs, joint: int, late_start: float) -> set[int]:
    """The runs whose torque on ``joint`` chatters next to the others: a late total variation
    rate (:func:`hoctl.metrics.tv_rate`) more than 10× the smallest of the runs' (with two runs
    or more; a run that stopped before the late window counts as 0)."""
    if len(runs) < 2:
        return set()
    from hoctl.metrics import tv_rate

    tv = []
    for r in runs:
        try:
            tv.append(float(tv_rate(r, late_start)[joint]))
        except InvalidParameterError:  # fewer than two samples in its late window
            tv.append(0.0)
    low = min(tv)
    return {k for k, v in enumerate(tv) if v > 10.0 * low and v > 0}


#: A revolute joint's units in the y labels, and a prismatic joint's.
_PRISMATIC_UNITS = (("[rad/s]", "[m/s]"), ("[rad]", "[m]"), ("[N·m]", "[N]"))


def _ylabel(label: str, joint_type: str, log: bool) -> str:
    """``label`` in the units of the joint's type, as a magnitude on a log axis
    (``e = q − q_d [rad]`` becomes ``|q − q_d| [rad]``)."""
    if joint_type == "prismatic":
        for rad, m in _PRISMATIC_UNITS:
            label = label.replace(rad, m)
    if not log:
        return label
    text, bracket, unit = label.rpartition(" [")
    text = text or label
    if "=" in text:  # "e = q − q_d": the magnitude of the right-hand side
        text = text.split("=", 1)[1].strip()
    if not (text.startswith("|") or text.startswith("‖")):
        text = f"|{text}|"
    return f"{text} [{unit}" if bracket else text


def _spans_decades(panels, t, late_start) -> bool:
    """Whether the errors fall by more than two decades from their peak to the late window."""
    late = t >= late_start if late_start < t[-1] else t >= t[-1] - 0.2 * (t[-1] - t[0])
    for series in panels:
        for y in series:
            a = np.abs(y)
            peak, end = float(np.nanmax(a)), float(np.nanmax(a[late[: a.size]]))
            if peak > 0 and end < 1e-2 * peak:
                return True
    return False


def plot_results(
    results,
    kind: str = "error",
    *,
    labels: Sequence[str] | None = None,
    colors: Sequence[str] | None = None,
    joints: Sequence[int] | None = None,
    log: bool | None = None,
    zoom: bool | None = None,
    late_start: float = 2.0,
    robot=None,
    frame: str | None = None,
    title: str | None = None,
    reference: bool = True,
    axes=None,
):
    """Plot ``kind`` for one or several results.

    Args:
        results: A :class:`~hoctl.sim.SimResult` or a sequence of them (a batch is drawn as
            its runs, ``"name [b]"``).
        kind: ``"position"``, ``"error"`` (default), ``"velocity"``, ``"torque"`` (one panel
            per joint), ``"ee"`` (the tool's position error [mm]), ``"ee_path"`` (the tool's
            path in 3-D, desired dashed) or the name of a logged signal (``"sigma"``,
            ``"fhat"``, ``"W_norm"``, ...; per joint where it has one column per joint).
        labels: Legend labels (default: the controllers' names).
        colors: One colour per result (default: each controller's own).
        joints: Joint indices to draw (default: all).
        log: Plot ``|y|`` on a log scale (default: for errors that fall by more than two
            decades, which a linear scale would show as a flat zero).
        zoom: A zoom panel beside each panel (default: on linear scales): the transient
            ``t ≤ min(1, late_start / 2)`` of positions and velocities, the late window
            ``t >= late_start`` of the other kinds.
        late_start: Start of the late window [s].
        robot: The robot (``"ee"``/``"ee_path"``; default: loaded from the result's record).
        frame: The tool frame (default: the result's, else the robot's tool frame).
        title: The figure's title (default: the quantity, the robot and, for one result, the
            controller).
        reference: Draw the reference (dashed) where it applies.
        axes: Axes to draw into: one per panel (without zoom panels).

    Returns:
        ``(figure, axes)``: the main axes, one per panel (a 3-D axes for ``"ee_path"``).

    Raises:
        InvalidParameterError: An unknown kind or joint, mismatched labels, colours or axes.
    """
    runs, names = _runs(results, labels)
    plt = _pyplot()
    from hoctl.viz.colors import assign_colors

    if colors is not None and len(colors) != len(names):
        raise InvalidParameterError(f"{len(colors)} colours for {len(names)} runs.")
    cols = list(colors) if colors is not None else assign_colors(names)
    r0 = runs[0]
    robot_name = r0.meta.get("robot", "")
    if title is None:
        who = f" — {names[0]}" if len(names) == 1 else ""
        title = f"{KINDS.get(kind, (kind,))[0]} — {robot_name}{who}"
    if kind == "ee_path":
        return _plot_path(runs, names, cols, _robot_for(r0, robot), frame, title, plt, axes)
    if kind == "ee":
        robot = _robot_for(r0, robot)
    panels, panel_names, ylabel = _series(runs, kind, robot, frame)
    from hoctl.metrics import result_joint_types

    types = result_joint_types(r0)
    rl = max(runs, key=lambda r: r.t.size)  # the longest run (a diverged one stops early)
    idx = list(range(len(panels))) if joints is None or len(panels) == 1 else list(joints)
    if not idx or any(not 0 <= int(j) < len(panels) for j in idx):
        raise InvalidParameterError(f"joints must be indices in [0, {len(panels)}), got {joints}.")
    is_error = kind in _ERRORS or kind == "sigma"
    if log is None:
        log = is_error and _spans_decades([panels[j] for j in idx], rl.t, late_start)
    if zoom is None:
        zoom = not log
    zoom = zoom and rl.t[-1] > late_start and axes is None
    # positions and velocities: the zoom shows the transient, where the controllers differ
    # (their late curves lie on the reference, as the main panel shows); errors and torques:
    # the late window, where the error's size and the torque's chattering are read
    if kind in ("position", "velocity"):
        w0, w1 = float(rl.t[0]), float(rl.t[0]) + min(1.0, 0.5 * late_start)
        zoom_title = f"t ≤ {w1:g} s"
    else:
        w0, w1 = late_start, float(rl.t[-1])
        zoom_title = f"t ≥ {late_start:g} s"

    def window(t: np.ndarray) -> np.ndarray:
        return (t >= w0 - 1e-12) & (t <= w1 + 1e-12)

    fig, main, side = _layout(plt, len(idx), zoom, axes, len(names))
    floor = 1e-16
    for row, j in enumerate(idx):
        ax = main[row]
        chatter = _chattering(runs, j, late_start) if kind == "torque" else set()
        for k, (r, y) in enumerate(zip(runs, panels[j], strict=True)):
            yy = np.maximum(np.abs(y), floor) if log else y
            # thick lines first, thin ones over them: coinciding curves stay visible; a
            # chattering torque's band is drawn translucent, under the others
            lw = max(0.7, 1.8 - 0.3 * k)
            style = {"alpha": 0.45, "zorder": 1} if k in chatter else {"zorder": 2 + k}
            for a, m in ((ax, slice(None)), (side[row] if zoom else None, window(r.t))):
                if a is not None:
                    a.plot(r.t[m], yy[m], color=cols[k], lw=lw, label=names[k], **style)
        if reference and kind in ("position", "velocity") and not log:
            ref = (rl.q_ref if kind == "position" else rl.dq_ref)[:, j]
            for a in (ax, side[row] if zoom else None):
                if a is not None:
                    a.plot(rl.t, ref, "k--", lw=0.9, zorder=10, label="reference")
        if zoom:
            late = [y[window(r.t)] for r, y in zip(runs, panels[j], strict=True)]
            if reference and kind in ("position", "velocity") and not log:
                late.append(ref[window(rl.t)])
            _fit_y(side[row], late)
        if log:
            ax.set_yscale("log")
        jt = types[j] if len(panels) == len(types) else "revolute"
        ax.set_ylabel(f"{panel_names[j]}\n{_ylabel(ylabel, jt, log)}", fontsize=8)
        ax.set_xlim(rl.t[0], max(r.t[-1] for r in runs))
        ax.grid(alpha=0.3, which="both")
        if zoom:
            side[row].set_xlim(w0, w1)
            side[row].grid(alpha=0.3)
            side[row].tick_params(labelsize=7)
            if row == 0:
                side[row].set_title(zoom_title, fontsize=8)
    if axes is None:
        for a in [*main[:-1], *(side[:-1] if zoom else [])]:
            a.tick_params(labelbottom=False)
        main[-1].set_xlabel("t [s]")
        if zoom:
            side[-1].set_xlabel("t [s]")
        _legend_and_title(fig, main[0], title, len(idx))
    return fig, np.asarray(main)


def _fit_y(ax, ys) -> None:
    lo = min(float(np.min(y)) for y in ys if y.size)
    hi = max(float(np.max(y)) for y in ys if y.size)
    pad = 0.08 * (hi - lo) if hi > lo else max(1e-12, 1e-3 * abs(hi))
    ax.set_ylim(lo - pad, hi + pad)


def _layout(plt, rows: int, zoom: bool, axes, n_labels: int):
    """The figure and its main and zoom axes, room left above for the legend and title."""
    if axes is not None:
        main = list(np.atleast_1d(axes))
        if len(main) != rows:
            raise InvalidParameterError(f"need {rows} axes, got {len(main)}.")
        return main[0].figure, main, [None] * rows
    legend_rows = -(-n_labels // 5)
    height = max(2.1 * rows, 2.9) + 0.45 + 0.25 * legend_rows
    fig = plt.figure(figsize=(9.0 if zoom else 7.5, height))
    grid = fig.add_gridspec(rows, 2 if zoom else 1, width_ratios=[3.2, 1.0] if zoom else [1.0])
    main, side = [], []
    for i in range(rows):
        main.append(fig.add_subplot(grid[i, 0], sharex=main[0] if main else None))
        side.append(fig.add_subplot(grid[i, 1], sharex=side[0] if side else None) if zoom else None)
    fig._hoctl_top = 1.0 - (0.45 + 0.25 * legend_rows) / height  # what the legend leaves
    return fig, main, side


def _legend_and_title(fig, ax, title: str, rows: int) -> None:
    handles, labels = ax.get_legend_handles_labels()
    seen, keep = set(), []
    for h, lab in zip(handles, labels, strict=True):
        if lab not in seen:
            seen.add(lab)
            keep.append((h, lab))
    top = getattr(fig, "_hoctl_top", 0.9)
    fig.tight_layout(rect=(0, 0, 1, top))
    fig.suptitle(title, fontsize=10, y=0.995)
    if keep:
        handles, labels = zip(*keep, strict=True)
        fig.legend(
            handles, labels, loc="upper center", ncol=min(5, len(keep)), fontsize=8,
            frameon=False, bbox_to_anchor=(0.5, top + 0.5 * (1 - top) + 0.01),
        )  # fmt: skip


def _plot_path(runs, names, cols, robot, frame, title, plt, axes):
    """The tool's path of each run in 3-D, the desired one dashed black."""
    frame = frame or runs[0].meta.get("tool_frame")
    fig = plt.figure(figsize=(6.5, 6.0)) if axes is None else np.atleast_1d(axes)[0].figure
    ax = fig.add_subplot(projection="3d") if axes is None else np.atleast_1d(axes)[0]
    pts = []
    desired = robot.frame_position(np.asarray(runs[0].q_ref), frame)
    ax.plot(*desired.T, "k--", lw=1.0, label="desired", zorder=10)
    pts.append(desired)
    for k, (r, name) in enumerate(zip(runs, names, strict=True)):
        p = robot.frame_position(np.asarray(r.q), frame)
        ax.plot(*p.T, color=cols[k], lw=max(0.7, 1.8 - 0.3 * k), label=name)
        pts.append(p)
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * max(float(np.max(hi - lo)), 1e-6)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    if axes is None:
        fig._hoctl_top = 0.9
        _legend_and_title(fig, ax, title, 1)
    return fig, np.asarray([ax])


# ---------------------------------------------------------------- compatible entry points
def plot_joint_signal(results, signal: str, joint: int, *, labels=None, ax=None, **kwargs):
    """One joint's ``signal`` for several results on one axes (:func:`plot_results` on one
    panel, without zoom)."""
    if ax is None:
        return plot_results(results, signal, labels=labels, joints=[joint], zoom=False, **kwargs)
    fig, axes = plot_results(
        results, signal, labels=labels, joints=[joint], zoom=False, axes=[ax], **kwargs
    )
    return fig, axes[0]


def plot_result(result, kind: str = "error", *, label: str | None = None, **kwargs):
    """One result (:func:`plot_results` with one label)."""
    return plot_results([result], kind, labels=None if label is None else [label], **kwargs)


def plot_paper_figure(results, number: int, *, labels=None, late_start: float = 2.0, **kwargs):
    """The paper's Figure ``number`` (4 position, 5 error, 6 velocity, 7 control input) for
    results on the paper's scenario: :func:`plot_results` titled with the figure's number.

    Returns:
        ``(figure, axes)``.
    """
    if number not in FIGURES:
        raise InvalidParameterError(f"the paper's figures are {sorted(FIGURES)}, not {number}.")
    kind, title, _ = FIGURES[number]
    runs, _names = _runs(results, labels)
    robot = runs[0].meta.get("robot", "")
    return plot_results(
        results, kind, labels=labels, late_start=late_start,
        title=f"Figure {number}. {title} — {robot}", **kwargs,
    )  # fmt: skip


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
    from hoctl.viz.colors import assign_colors

    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 3.5))
    else:
        fig = ax.figure
    for color, (label, h) in zip(assign_colors(list(histories)), histories.items(), strict=True):
        arr = np.atleast_2d(np.asarray(h, dtype=float))
        it = np.arange(arr.shape[1])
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
