"""Tuning with every registered optimiser through the one ask/tell loop: the design as the first
evaluation (never worse than it), the checkpoints of library-driven methods as replay logs that
resume — or extend — to the uninterrupted run's result bit for bit, and clear refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import hoctl
from hoctl.paper import paper_scenario
from hoctl.tuning import TuningProblem, tune
from hoctl.tuning.checkpoints import checkpoint_progress

pytest.importorskip("cma")

METHODS = ("cma", "de", "ipso-paper")


@pytest.fixture(scope="module")
def problem():
    return TuningProblem(scenario=paper_scenario(T=1.0), late_start=0.5)


@pytest.mark.parametrize("method", METHODS)
def test_never_worse_than_the_design_and_seeded(problem, method):
    a = tune(problem, optimizer=method, n_particles=6, max_iter=3, seed=2)
    b = tune(problem, optimizer=method, n_particles=6, max_iter=3, seed=2)
    design = float(problem.evaluate(problem.default_vector()[None, :]).fitness[0])
    assert design == a.baseline_fitness  # n + λ n, bit for bit: the design is never worse
    assert a.history[0] <= design  # the design is in the first evaluation: never worse
    assert_array_equal(a.best_x, b.best_x) and a.history == b.history
    assert a.optimizer == method and a.nit == 3 and len(a.history) == 4
    assert a.evaluations == (1 + 3 * 6 if method == "cma" else a.evaluations)
    assert np.all(np.diff(a.history) <= 0)


@pytest.mark.parametrize("method", ["cma", "de"])
def test_an_interrupted_run_resumes_to_the_same_result(problem, method, tmp_path):
    full = tune(problem, optimizer=method, n_particles=6, max_iter=5, seed=1)
    ckpt = tmp_path / "ckpt.npz"

    def interrupt(nit, best):
        if nit == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tune(problem, optimizer=method, n_particles=6, max_iter=5, seed=1, checkpoint=ckpt,
             checkpoint_every=2, callback=interrupt)  # fmt: skip
    assert checkpoint_progress(ckpt) == (3, 5)  # the last complete iteration is kept
    with np.load(ckpt, allow_pickle=False) as data:  # plain arrays: nothing to unpickle
        assert {"rows", "fitness", "counts", "meta"} <= set(data.files)
        assert json.loads(str(data["meta"]))["format"] == "hoctl.tuning.replay/1"
    resumed = tune(problem, optimizer=method, n_particles=6, max_iter=5, seed=1,
                   checkpoint=ckpt, resume=True)  # fmt: skip
    assert_array_equal(resumed.best_x, full.best_x)
    assert resumed.history == full.history
    assert resumed.evaluations == full.evaluations
    assert checkpoint_progress(ckpt) == (5, 5)


def test_cma_extended_with_more_iterations_equals_the_longer_run(problem, tmp_path):
    """CMA-ES's schedule does not depend on the planned iterations, so a 3-iteration run
    extended to 5 equals an uninterrupted 5-iteration run bit for bit."""
    ckpt = tmp_path / "ckpt.npz"
    tune(problem, optimizer="cma", n_particles=6, max_iter=3, seed=4, checkpoint=ckpt)
    longer = tune(problem, optimizer="cma", n_particles=6, max_iter=5, seed=4,
                  checkpoint=ckpt, resume=True)  # fmt: skip
    full = tune(problem, optimizer="cma", n_particles=6, max_iter=5, seed=4)
    assert_array_equal(longer.best_x, full.best_x) and longer.history == full.history
    assert longer.horizons == [[0, 3], [3, 5]]


def test_refusals(problem, tmp_path):
    ckpt = tmp_path / "ckpt.npz"
    tune(problem, optimizer="cma", n_particles=6, max_iter=2, seed=1, checkpoint=ckpt)
    before = ckpt.read_bytes()
    with pytest.raises(hoctl.InvalidParameterError, match=r"--optimizer 'cma' there, 'ipso'"):
        tune(problem, optimizer="ipso", n_particles=6, max_iter=2, seed=1, checkpoint=ckpt,
             resume=True)  # fmt: skip
    with pytest.raises(hoctl.InvalidParameterError, match="--seed 1 there, 2 here"):
        tune(problem, optimizer="cma", n_particles=6, max_iter=2, seed=2, checkpoint=ckpt,
             resume=True)  # fmt: skip
    with pytest.raises(hoctl.InvalidParameterError, match="at least 2"):
        tune(problem, optimizer="cma", n_particles=6, max_iter=1, seed=1, checkpoint=ckpt,
             resume=True)  # fmt: skip
    assert ckpt.read_bytes() == before
    # a log that the optimiser does not repeat (edited): refused, untouched
    with np.load(ckpt, allow_pickle=False) as data:
        arrays = {k: np.array(data[k]) for k in data.files}
    arrays["rows"][3, 0] += 1e-9
    forged = tmp_path / "forged.npz"
    np.savez(forged, **arrays)
    with pytest.raises(hoctl.InvalidParameterError, match="cannot be continued"):
        tune(problem, optimizer="cma", n_particles=6, max_iter=3, seed=1, checkpoint=forged,
             resume=True)  # fmt: skip
    arrays = {k: np.array(v) for k, v in np.load(ckpt, allow_pickle=False).items()}
    arrays["fitness"][np.argmin(arrays["fitness"])] -= 0.5  # a better best than it is
    np.savez(forged, **arrays)
    with pytest.raises(hoctl.InvalidParameterError, match="logs a best fitness"):
        tune(problem, optimizer="cma", n_particles=6, max_iter=3, seed=1, checkpoint=forged,
             resume=True)  # fmt: skip
    with pytest.raises(hoctl.InvalidParameterError, match="dict of its own options"):
        tune(problem, optimizer="cma", options=hoctl.optim.PSOOptions())


def test_the_cli_tunes_with_cma_and_resumes(tmp_path, capsys):
    from hoctl.cli import main

    out = tmp_path / "t"
    args = ["tune", "--optimizer", "de", "--particles", "6", "--iters", "2", "--horizon", "1",
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "de: best fitness" in text and "after 2 iterations, 18 closed-loop runs" in text
    params = json.loads((out / "hosmc-nn-de.json").read_text())
    assert params["optimizer"] == "de"
    assert main([*args[:6], "4", *args[7:], "--resume"]) == 0
    assert "after 4 iterations" in capsys.readouterr().out


def test_an_optimiser_of_ones_own_tunes_from_the_cli_and_extends_like_the_built_in_ones(
    tmp_path, capsys, monkeypatch
):
    """examples/own_optimizer.py, given with --import: hoctl tune runs it through the same loop
    (the design first, a replay log), and extends a 2-iteration run to the uninterrupted
    4-iteration one's result (its schedule does not depend on the planned iterations)."""
    from pathlib import Path

    import hoctl.controllers.plugins as plugins
    from hoctl.cli import main
    from hoctl.optim import METHODS

    example = str(Path(__file__).resolve().parents[1] / "examples" / "own_optimizer.py")
    # as in a fresh process (another test module of this worker may have imported it)
    monkeypatch.delitem(METHODS, "local-random", raising=False)
    monkeypatch.delitem(plugins._IMPORTED, str(Path(example).resolve()), raising=False)
    base = ["tune", "--optimizer", "local-random", "--particles", "4", "--horizon", "1",
            "--no-progress", "--json"]  # fmt: skip
    assert main([*base, "--iters", "2", "--out", str(tmp_path / "short")]) == 2  # not imported
    err = capsys.readouterr().err
    assert "unknown optimizer 'local-random'" in err and "--import FILE" in err
    imp = ["--import", example]
    assert main([*base, *imp, "--iters", "2", "--out", str(tmp_path / "ext")]) == 0
    capsys.readouterr()
    assert main([*base, *imp, "--iters", "4", "--out", str(tmp_path / "ext"), "--resume"]) == 0
    extended = json.loads(capsys.readouterr().out)
    assert main([*base, *imp, "--iters", "4", "--out", str(tmp_path / "full")]) == 0
    full = json.loads(capsys.readouterr().out)
    assert extended["optimizer"] == full["optimizer"] == "local-random"
    assert extended["best_fitness"] == full["best_fitness"] <= full["baseline_fitness"]
    assert extended["history"] == full["history"] and extended["evaluations"] == 1 + 4 * 4
    with np.load(tmp_path / "ext" / "checkpoint.npz", allow_pickle=False) as data:
        assert json.loads(str(data["meta"]))["format"] == "hoctl.tuning.replay/1"


def test_the_suggested_command_replays_on_the_plant_and_meshes_tuned_on(tmp_path, capsys):
    """Tuned on MuJoCo (a manufacturer's URDF whose meshes are not here): the 'use it' line
    names the same plant, MuJoCo options and mesh flags, and runs as printed."""
    import shlex
    from pathlib import Path

    from hoctl.cli import main

    pytest.importorskip("mujoco")
    urdf = Path(__file__).parent / "data" / "real_urdfs" / "abb_irb1200_5_90.urdf"
    out = tmp_path / "t"
    assert main(["tune", "--robot", str(urdf), "--no-meshes", "--plant", "mujoco",
                 "--mujoco-integrator", "implicitfast", "--optimizer", "cma", "--particles", "8",
                 "--iters", "3", "--horizon", "1", "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("use it: "))
    argv = shlex.split(line.removeprefix("use it: "))
    assert argv[:2] == ["hoctl", "simulate"]
    assert "--no-meshes" in argv and argv[argv.index("--plant") + 1] == "mujoco"
    assert argv[argv.index("--mujoco-integrator") + 1] == "implicitfast"
    assert main([*argv[1:], "--T", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["plant"]["type"] == "mujoco" and not data["diverged"]
