"""The Table 2 protocol and the ``hoctl bench-pso`` command (tiny protocols)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hoctl.cli import main
from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.optim import IPSOOptions, PSOOptions, get_benchmark, ipso, ipso_batch, pso, pso_batch
from hoctl.paper.table2 import (
    OPTIMIZERS,
    PAPER_COUNTERPART,
    PAPER_RELIABLE,
    PAPER_TABLE2,
    PRESET_VARIANTS,
    RunStats,
    Table2Protocol,
    ablation_variants,
    default_methods,
    plot_convergence,
    run_table2,
)
from hoctl.viz.plots import save_figure

TINY = Table2Protocol(runs=4, iters=12, pop=8, dim=4, functions=("f1", "ackley"), seed=3)


def test_protocol_runs_equal_independent_single_runs():
    result = run_table2(TINY)
    assert list(result.curves) == ["f1", "f3"]
    assert list(result.methods) == ["pso", "ipso", "ipso-paper"]
    assert result.methods["ipso"] == IPSOOptions() and result.methods["pso"] == PSOOptions()
    assert result.methods["ipso-paper"] == IPSOOptions.paper()
    seeds = TINY.seeds()
    for key in ("f1", "f3"):
        b = get_benchmark(key)
        for r, seed in enumerate(seeds):
            kw = {"n_particles": 8, "max_iter": 12, "rng": seed}
            assert result.finals[key]["pso"][r] == pso(b, b.bounds(4), **kw).fun
            assert result.finals[key]["ipso"][r] == ipso(b, b.bounds(4), **kw).fun
            preset = ipso(b, b.bounds(4), options=IPSOOptions.paper(), **kw)
            assert result.finals[key]["ipso-paper"][r] == preset.fun
        for label in result.methods:
            curve = result.curves[key][label]
            assert curve.shape == (13,) and np.all(np.diff(curve) <= 0)
            assert_allclose(curve[-1], result.finals[key][label].mean(), rtol=1e-12)


def test_run_stats_use_the_sample_std():
    st = RunStats.of(np.array([1.0, 2.0, 3.0, 6.0]))
    assert (st.best, st.mean, st.median, st.worst) == (1.0, 3.0, 2.5, 6.0)
    assert_allclose(st.std, np.std([1, 2, 3, 6], ddof=1), rtol=1e-15)


def test_paper_values_and_reliability():
    assert set(PAPER_TABLE2) == set(PAPER_RELIABLE) == {"f1", "f2", "f3", "f4", "f5"}
    assert PAPER_TABLE2["f1"]["ipso"]["mean"] == 1.103658e-17
    assert not PAPER_RELIABLE["f4"] and not PAPER_RELIABLE["f5"] and PAPER_RELIABLE["f3"]
    # What makes f4 unreliable: 50 values >= 2.152 with mean 2.69 cannot have std 8.43.
    best, mean, std = (PAPER_TABLE2["f4"]["pso"][k] for k in ("best", "mean", "std"))
    n = 50
    # Largest possible sample std given the minimum and the mean: all mass at best except one.
    top = n * mean - (n - 1) * best
    max_std = np.std([best] * (n - 1) + [top], ddof=1)
    assert std > max_std


@pytest.mark.parametrize("base", [IPSOOptions(), IPSOOptions.paper()])
def test_ablation_variants_switch_one_thing_each(base):
    variants = ablation_variants(base)
    assert variants["full"] == base
    for label, opt in variants.items():
        if label != "full" and label not in PRESET_VARIANTS:
            diff = [f for f in base.__dataclass_fields__ if getattr(opt, f) != getattr(base, f)]
            assert len(diff) == 1, (label, diff)
        if label != "full":
            assert opt != base, label


def test_ablation_around_the_default_includes_the_paper_preset():
    variants = ablation_variants()
    assert variants["full"] == IPSOOptions()
    assert variants["paper preset"] == IPSOOptions.paper()
    assert "default preset" not in variants and "gate always open" not in variants
    assert variants["TVAC (paper preset)"].acceleration == "tvac"
    assert variants["paper-preset gate (eps=1e-2)"].epsilon == 1e-2
    assert variants["with escape move"].escape is True
    around_paper = ablation_variants(IPSOOptions.paper())
    assert (
        "TVAC (paper preset)" not in around_paper
        and around_paper["default preset"] == IPSOOptions()
    )


def test_optimiser_labels():
    assert list(OPTIMIZERS) == ["pso", "ipso", "ipso-paper"] == list(default_methods())
    assert PAPER_COUNTERPART == {"pso": "pso", "ipso": "ipso", "ipso-paper": "ipso"}
    assert list(default_methods(["ipso-paper", "pso", "pso"])) == ["ipso-paper", "pso"]
    with pytest.raises(InvalidParameterError, match="unknown optimiser"):
        default_methods(["ipso", "ipso_amended"])
    with pytest.raises(InvalidParameterError):
        default_methods([])


REDUCED_SEEDS = list(range(10))  # seeds 0..9, fixed before the test was written


@pytest.mark.parametrize("key", ["f1", "f3"])
def test_default_ipso_beats_pso_under_a_reduced_protocol(key):
    """Table 2 claim at reduced size: 10 runs x 100 iterations x 50 particles, D = 10, run r
    seeded with r (0..9), same seeds for both optimisers. Measured means: f1 PSO 0.22, default
    IPSO 1.7e-7, paper preset 1.0; f3 PSO 0.46, default IPSO 1.7e-4, paper preset 1.8. The default
    IPSO must beat PSO's mean by a factor of 100 at least (measured 1e6 on f1, 2.8e3 on f3)."""
    b = get_benchmark(key)
    kw = {"n_particles": 50, "max_iter": 100}
    p = np.array([r.fun for r in pso_batch(b, b.bounds(10), REDUCED_SEEDS, **kw)])
    i = np.array([r.fun for r in ipso_batch(b, b.bounds(10), REDUCED_SEEDS, **kw)])
    preset = ipso_batch(b, b.bounds(10), REDUCED_SEEDS, options=IPSOOptions.paper(), **kw)
    s = np.array([r.fun for r in preset])
    assert i.mean() * 100 < p.mean()
    assert np.all(i < p)  # run by run too
    # The paper preset does not: its mean is worse than PSO's on both functions.
    assert s.mean() > p.mean()


@pytest.mark.parametrize(
    "kw",
    [
        {"runs": 0},
        {"pop": 1},
        {"iters": 0},
        {"seed": -1},
        {"functions": ()},
        {"functions": ("f9",)},
        {"functions": ("f2",), "dim": 1},
    ],
)
def test_bad_protocol(kw):
    with pytest.raises(InvalidParameterError):
        Table2Protocol(**kw)


def test_plot_is_written_atomically(tmp_path):
    pytest.importorskip("matplotlib")
    fig = plot_convergence(run_table2(TINY))
    path = save_figure(fig, tmp_path / "c.png")
    assert open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["c.png"]  # no temporary file left behind
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(HoctlError, match="writable"):
        save_figure(fig, blocker / "missing" / "c.png")  # a folder that cannot be created


ARGS = [
    "bench-pso",
    "--runs",
    "3",
    "--iters",
    "10",
    "--pop",
    "6",
    "--dim",
    "3",
    "--functions",
    "f1",
    "f5",
]


def test_cli_json(tmp_path, capsys):
    pytest.importorskip("matplotlib")  # the PNG needs the viz extra
    assert main([*ARGS, "--json", "--out", str(tmp_path / "out")]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert {"protocol", "results", "paper", "wall_s"} <= set(obj)
    assert obj["protocol"]["runs"] == 3 and obj["protocol"]["functions"] == ["f1", "f5"]
    assert set(obj["results"]) == {"f1", "f5"}
    for key in ("f1", "f5"):
        assert list(obj["results"][key]) == ["pso", "ipso", "ipso-paper"]
        for method in ("pso", "ipso", "ipso-paper"):
            stats = obj["results"][key][method]
            assert {"best", "mean", "std"} <= set(stats)
            assert 0 <= stats["best"] <= stats["mean"]
    methods = obj["protocol"]["methods"]
    assert methods["ipso"]["acceleration"] == "constant" and methods["ipso"]["escape"] is False
    assert (
        methods["ipso-paper"]["acceleration"] == "tvac" and methods["ipso-paper"]["escape"] is True
    )
    assert obj["paper_counterpart"]["ipso-paper"] == "ipso"
    assert obj["paper"]["f5"]["reliable"] is False and obj["paper"]["f1"]["reliable"] is True
    assert obj["paper"]["f1"]["ipso"]["mean"] == 1.103658e-17
    assert obj["wall_s"] > 0
    png = tmp_path / "out" / "pso_convergence.png"
    assert obj["png"] == str(png)
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_cli_table_and_ablation(tmp_path, capsys):
    assert main([*ARGS, "--ablation", "--no-plot", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "paper row unreliable" in out and "ablation around ipso" in out
    assert "ipso-paper" in out and "paper preset" in out
    assert "no chaotic init" in out and "TVAC (paper preset)" in out and "with escape move" in out
    assert not any(tmp_path.iterdir())  # --no-plot writes nothing


def test_cli_ablation_json(tmp_path, capsys):
    assert main([*ARGS, "--functions", "f1", "--ablation", "--json", "--no-plot"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert {"protocol", "results", "paper", "wall_s"} <= set(obj) and obj["png"] is None
    assert {"best", "mean", "std"} <= set(obj["results"]["f1"]["ipso"])
    assert set(obj["ablation"]) == {"ipso"}
    abl = obj["ablation"]["ipso"]
    assert "f1" in abl["full"]["mean"]
    assert abl["paper preset"]["options"]["acceleration"] == "tvac"
    assert abl["full"]["options"]["acceleration"] == "constant"


def test_cli_optimizers_and_ablation_base(capsys):
    cmd = [*ARGS, "--functions", "f1", "--json", "--no-plot"]
    assert main([*cmd, "--optimizers", "ipso-paper", "pso"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert list(obj["results"]["f1"]) == ["ipso-paper", "pso"]
    assert main([*cmd, "--ablation", "--ablation-base", "ipso-paper", "--optimizers", "ipso"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert set(obj["ablation"]) == {"ipso-paper"}
    abl = obj["ablation"]["ipso-paper"]
    assert abl["full"]["options"]["acceleration"] == "tvac"
    assert "default preset" in abl and "constant c1=c2=2" in abl
    assert main([*cmd, "--optimizers", "ipso_amended"]) == 2
    assert "unknown optimiser" in capsys.readouterr().err


def test_cli_unwritable_out_is_a_clear_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main([*ARGS, "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "writable" in err
    assert len(err.strip().splitlines()) == 1


def test_cli_bad_input_is_a_clear_error(capsys):
    assert main([*ARGS, "--functions", "f9", "--no-plot"]) == 2
    assert "unknown benchmark" in capsys.readouterr().err
    assert main([*ARGS, "--pop", "1", "--no-plot"]) == 2
    assert "pop" in capsys.readouterr().err
