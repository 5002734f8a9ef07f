"""The plotting API: every kind for a single and a batched result, logged signals, log scales,
layout (legend above the data, zoom panels beside it), colours shared with the playback, PNG
files."""

from __future__ import annotations

import numpy as np
import pytest

import hoctl
from hoctl.paper import paper_scenario
from hoctl.scenario import CircleSection, Scenario
from hoctl.viz import plots
from hoctl.viz.colors import CONTROLLER_COLORS, assign_colors

KINDS = ["position", "error", "velocity", "torque", "ee", "ee_path"]


@pytest.fixture(scope="module")
def paper():
    return paper_scenario(T=3.0)


@pytest.fixture(scope="module")
def single(paper, arm):
    return paper.run("hosmc-nna", arm)


@pytest.fixture(scope="module")
def batch(paper, arm):
    q0, _ = paper.initial_state(arm, paper.build_reference(arm))
    Q0 = np.stack([q0, q0 + 0.01])
    return paper.run("smc", arm, batch=2, q0=Q0, dq0=np.zeros_like(Q0))


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_renders_for_a_single_and_a_batched_result(single, batch, arm, kind):
    fig, axes = single.plot(kind, robot=arm)
    n_panels = 1 if kind.startswith("ee") else 3
    assert len(axes) == n_panels
    assert len(axes[0].get_lines()) >= 1
    fig, axes = batch.plot(kind, robot=arm)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "smc [0]" in labels and "smc [1]" in labels  # a batch is drawn as its runs


def test_a_logged_signal_plots(single, batch):
    _, axes = single.plot("sigma")
    assert len(axes) == 3 and len(axes[0].get_lines()) >= 1
    _, axes = single.plot("W_norm")
    assert len(axes) == 3
    _, axes = batch.plot("s")  # SMC's sliding variable
    assert len(axes) == 3
    with pytest.raises(hoctl.InvalidParameterError, match=r"unknown plot kind 'nope'.*sigma"):
        single.plot("nope")


def test_errors_spanning_decades_are_on_a_log_scale(single):
    _, axes = single.plot("error")
    assert axes[0].get_yscale() == "log"
    y = axes[0].get_lines()[0].get_ydata()
    assert y.min() > 0 and y.max() / y.min() > 1e6  # |e| from 1e-1 down to ~1e-10 rad
    _, axes = single.plot("error", log=False)
    assert axes[0].get_yscale() == "linear"
    _, axes = single.plot("position")
    assert axes[0].get_yscale() == "linear"


def test_layout_keeps_the_data_visible(paper, arm, single):
    """The legend is above the panels (outside every axes), the zoom panel beside its panel."""
    smc = paper.run("smc", arm)
    fig, _axes = plots.plot_results([smc, single], "position", late_start=2.0)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:
        box = ax.get_window_extent(renderer)
        assert legend.y0 >= box.y1 - 1  # above every panel
    main, side = fig.axes[0], fig.axes[1]
    assert side.get_window_extent(renderer).x0 > main.get_window_extent(renderer).x1
    assert side.get_xlim() == pytest.approx((0.0, 1.0))  # a position zoom: the transient
    title = fig._suptitle.get_text()
    assert title == "Joint positions — three_joint_arm" and "Figure" not in title


def test_titles_name_the_robot_and_the_quantity(ur5):
    sc = Scenario.for_robot(ur5, T=1.0, reference=CircleSection(radius=0.05), uncertainty="exact")
    r = sc.run("computed-torque", ur5)
    fig, _ = r.plot("error")
    assert fig._suptitle.get_text() == "Tracking error — ur5 — computed-torque"
    fig, axes = r.plot("ee")  # the robot is loaded back from the result's record
    assert "Tool position error — ur5" in fig._suptitle.get_text()
    assert "tool frame tool0" in axes[0].get_ylabel()


def test_a_controller_has_the_same_colour_everywhere(paper, arm, single):
    smc = paper.run("smc", arm)
    for order in ([smc, single], [single, smc]):
        _fig, axes = plots.plot_results(order, "torque")
        by_label = {ln.get_label(): ln.get_color() for ln in axes[0].get_lines()}
        assert by_label["smc"] == CONTROLLER_COLORS["smc"]
        assert by_label["hosmc-nna"] == CONTROLLER_COLORS["hosmc-nna"]
    assert assign_colors(["smc", "hosmc-nna"]) == [
        CONTROLLER_COLORS["smc"],
        CONTROLLER_COLORS["hosmc-nna"],
    ]
    assert len(set(assign_colors(["mine", "yours", "smc"]))) == 3


def test_axes_and_joints_and_bad_input(single):
    import matplotlib.pyplot as plt

    _fig, ax = plt.subplots()
    _, axes = single.plot("torque", joints=[1], axes=[ax])
    assert axes[0] is ax and len(ax.get_lines()) == 1
    with pytest.raises(hoctl.InvalidParameterError, match="joints must be indices"):
        single.plot("torque", joints=[5])
    with pytest.raises(hoctl.InvalidParameterError, match="need 3 axes"):
        single.plot("torque", axes=[ax])
    with pytest.raises(hoctl.InvalidParameterError, match="2 labels for 1 results"):
        plots.plot_results([single], labels=["a", "b"])


def test_png_files_are_written(single, arm, tmp_path):
    for kind in KINDS:
        fig, _ = single.plot(kind, robot=arm)
        path = plots.save_figure(fig, tmp_path / f"{kind}.png")
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
