"""Tuning: problem encoding, fitness, identical backends, checkpoints and resume, shipped
controllers, ``hoctl tune``."""

from __future__ import annotations

import json
import os
import sys

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import hoctl
from hoctl.cli import main
from hoctl.controllers import make_controller
from hoctl.paper import paper_scenario
from hoctl.tuning import (
    BACKENDS,
    DIVERGENCE_PENALTY,
    TuningProblem,
    load_checkpoint,
    make_backend,
    tune,
)


@pytest.fixture(scope="module")
def short_problem():
    """A cheap problem: 1.5 s horizon, chattering window from 0.5 s."""
    return TuningProblem(scenario=paper_scenario(T=1.5), late_start=0.5)


def particles(problem, k, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = problem.bounds.T
    return np.vstack([problem.default_vector(), lo + (hi - lo) * rng.random((k - 1, problem.dim))])


def test_encoding(short_problem):
    p = short_problem
    assert p.dim == 21 and p.bounds.shape == (21, 2)
    assert np.all(p.bounds == [-5.0, 5.0])
    assert_array_equal(p.default_vector(), np.zeros(21))
    x = np.arange(21, dtype=float) / 10
    dec = p.decode(x)
    assert dec["W0"].shape == (3, 7) and dec["W0"][1, 0] == pytest.approx(0.7)
    params = p.params_for(x)
    assert np.asarray(params["W0"]).shape == (3, 7)
    with pytest.raises(hoctl.ShapeError):
        p.decode(np.zeros(5))


def test_extras_encoding():
    p = TuningProblem(scenario=paper_scenario(T=1.0), late_start=0.5, extras="log10_gamma,a1")
    assert p.dim == 23 and p.names[-2:] == ["log10_gamma", "a1"]
    d = p.default_vector()
    assert d[-2] == pytest.approx(np.log10(50.0)) and d[-1] == pytest.approx(40.0)
    x = d.copy()
    x[-2] = 2.0
    assert p.params_for(x)["gamma"] == pytest.approx(100.0)
    fit = p.evaluate(np.vstack([d, x])).fitness
    assert fit[0] == pytest.approx(3 * 1.2) and fit[1] != fit[0]


def test_bad_problems():
    with pytest.raises(hoctl.InvalidParameterError, match="unknown tuning extra"):
        TuningProblem(scenario=paper_scenario(T=1.0), late_start=0.5, extras=["kp"])
    with pytest.raises(hoctl.InvalidParameterError, match="exclude the untuned"):
        TuningProblem(scenario=paper_scenario(T=1.0), late_start=0.5, weight_bounds=(1.0, 5.0))
    with pytest.raises(hoctl.InvalidParameterError, match="exclude the untuned"):
        TuningProblem(scenario=paper_scenario(T=1.0), late_start=0.5, extras={"a1": (50.0, 60.0)})
    with pytest.raises(hoctl.InvalidParameterError, match="no RBF network"):
        TuningProblem(scenario=paper_scenario(T=1.0), late_start=0.5, controller="smc")
    with pytest.raises(hoctl.InvalidParameterError, match="late_start"):
        TuningProblem(scenario=paper_scenario(T=1.0), late_start=2.0)


def test_baseline_normalisation(short_problem):
    p = short_problem
    ev = p.evaluate(p.default_vector()[None, :])
    assert ev.fitness[0] == pytest.approx(3 * (1 + p.lam), rel=1e-12)
    assert p.baseline.itae.shape == (1, 3)


def test_divergent_particles_get_the_finite_penalty():
    # a learning rate of 1e9 makes the discrete weight law explode
    p = TuningProblem(
        scenario=paper_scenario(T=1.0), late_start=0.5, extras={"log10_gamma": (0, 9)}
    )
    d = p.default_vector()
    x = d.copy()
    x[-1] = 9.0
    ev = p.evaluate(np.vstack([d, x]))
    assert ev.diverged.tolist() == [False, True]
    assert ev.fitness[1] == DIVERGENCE_PENALTY and np.isfinite(ev.fitness).all()


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    backend = make_backend("ray")  # a local instance, as hoctl starts it (loopback only)
    backend.connect()
    yield ray
    backend.close()


def test_all_backends_give_identical_fitness(short_problem, local_ray):
    X = particles(short_problem, 5)
    values = {}
    for name in BACKENDS:
        opts = {"workers": 2} if name == "process" else {}
        with make_backend(name, **opts) as backend:
            values[name] = backend.evaluate(short_problem, X).fitness
    for name, v in values.items():
        assert_array_equal(v, values["batched"], err_msg=name)


def test_unknown_backend_lists_them():
    with pytest.raises(hoctl.InvalidParameterError, match="serial, batched, process, ray"):
        make_backend("gpu")


def test_missing_ray_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(hoctl.HoctlError, match=r"pip install hoctl\[ray\]"):
        make_backend("ray")


def test_tune_improves_and_is_repeatable(short_problem):
    a = tune(short_problem, n_particles=6, max_iter=4, seed=3)
    b = tune(short_problem, n_particles=6, max_iter=4, seed=3)
    assert_array_equal(a.best_x, b.best_x)
    assert a.history == b.history
    assert all(x >= y for x, y in zip(a.history, a.history[1:], strict=False))  # best-so-far
    assert a.best_fitness == a.history[-1] and a.nit == 4
    assert a.evaluations >= 6 * 5 and a.baseline_fitness == pytest.approx(3.6)
    assert np.asarray(a.best_params["W0"]).shape == (3, 7)


def test_interrupted_run_resumes_to_the_same_result(short_problem, tmp_path):
    full = tune(short_problem, n_particles=5, max_iter=6, seed=1)

    ckpt = tmp_path / "ckpt.npz"

    def interrupt(nit, best):
        if nit == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tune(
            short_problem,
            n_particles=5,
            max_iter=6,
            seed=1,
            checkpoint=ckpt,
            checkpoint_every=3,
            callback=interrupt,
        )
    state, meta = load_checkpoint(ckpt)
    assert state.nit == 4 and meta["evaluations"] > 0  # the last complete iteration is kept
    resumed = tune(short_problem, n_particles=5, max_iter=6, seed=1, checkpoint=ckpt, resume=True)
    assert_array_equal(resumed.best_x, full.best_x)
    assert resumed.history == full.history
    assert resumed.evaluations == full.evaluations


def test_checkpoint_of_another_run_is_refused(short_problem, tmp_path):
    ckpt = tmp_path / "ckpt.npz"
    tune(short_problem, n_particles=4, max_iter=1, seed=1, checkpoint=ckpt)
    with pytest.raises(hoctl.InvalidParameterError, match="another tuning run"):
        tune(short_problem, n_particles=4, max_iter=1, seed=2, checkpoint=ckpt, resume=True)


def test_corrupted_checkpoint_is_refused_and_untouched(short_problem, tmp_path):
    ckpt = tmp_path / "ckpt.npz"
    ckpt.write_bytes(b"PK\x03\x04 truncated")
    before = ckpt.read_bytes()
    with pytest.raises(hoctl.HoctlError, match="corrupted"):
        tune(short_problem, n_particles=4, max_iter=2, checkpoint=ckpt, resume=True)
    assert ckpt.read_bytes() == before


def test_bad_tune_arguments(short_problem):
    with pytest.raises(hoctl.InvalidParameterError, match="unknown optimizer"):
        tune(short_problem, optimizer="ga")
    with pytest.raises(hoctl.InvalidParameterError, match="checkpoint_every"):
        tune(short_problem, checkpoint_every=0)
    with pytest.raises(hoctl.InvalidParameterError, match="needs the checkpoint"):
        tune(short_problem, resume=True)


# ---------------------------------------------------------------- shipped controllers
@pytest.mark.parametrize("name", ["hosmc-nn-pso", "hosmc-nn-ipso"])
def test_shipped_tuned_controllers(arm, name):
    ctrl = make_controller(name, arm)
    assert ctrl.W0.shape == (3, 7) and np.abs(ctrl.W0).max() > 0
    # the shipped weights improve the tuning fitness over the untuned network
    problem = TuningProblem()
    x = ctrl.W0.ravel()
    assert problem.evaluate(x[None, :]).fitness[0] < problem.baseline.fitness[0]


def test_shipped_weights_refuse_another_robot(ur5):
    with pytest.raises(hoctl.InvalidParameterError, match="hoctl tune"):
        make_controller("hosmc-nn-ipso", ur5)


# ---------------------------------------------------------------- CLI
def test_cli_tune_then_simulate(tmp_path, capsys):
    out = tmp_path / "t"
    argv = [
        "tune",
        "--particles",
        "4",
        "--iters",
        "2",
        "--horizon",
        "1.5",
        "--out",
        str(out),
        "--no-progress",
        "--json",
    ]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    for key in (
        "optimizer",
        "best_fitness",
        "baseline_fitness",
        "history",
        "evaluations",
        "diverged",
        "wall_s",
        "params_file",
    ):
        assert key in data
    params = out / "hosmc-nn-ipso.json"
    assert data["params_file"] == str(params) and params.is_file()
    assert (out / "checkpoint.npz").is_file()
    # a second run into the same folder must not overwrite the checkpoint
    assert main(argv) == 2
    assert "--resume" in capsys.readouterr().err
    # resuming a finished run just reports it
    assert main([*argv, "--resume"]) == 0
    capsys.readouterr()
    assert (
        main(
            [
                "simulate",
                "--controller",
                "hosmc-nn-ipso",
                "--params",
                str(params),
                "--T",
                "2",
                "--json",
            ]
        )
        == 0
    )
    sim = json.loads(capsys.readouterr().out)
    assert sim["controller"] == "hosmc-nn-ipso" and not sim["diverged"]


def test_cli_tune_bad_input(tmp_path, capsys):
    assert main(["tune", "--backend", "gpu", "--out", str(tmp_path / "a")]) == 2
    assert "serial, batched, process, ray" in capsys.readouterr().err
    assert main(["tune", "--optimizer", "ga", "--out", str(tmp_path / "b")]) == 2
    bad = tmp_path / "c"
    bad.mkdir()
    (bad / "checkpoint.npz").write_bytes(b"garbage")
    assert main(["tune", "--resume", "--out", str(bad), "--no-progress"]) == 2
    assert "corrupted" in capsys.readouterr().err
    assert (bad / "checkpoint.npz").read_bytes() == b"garbage"


# ---------------------------------------------------------------- any arm, the whole controller
def whole_controller_argv(robot: str, out) -> list[str]:
    """`hoctl tune` of the acceptance: hosmc-nna, weights and gains, 20 particles x 20 iterations."""
    return [
        "tune",
        "--robot",
        robot,
        "--controller",
        "hosmc-nna",
        "--what",
        "all",
        "--particles",
        "20",
        "--iters",
        "20",
        "--out",
        str(out),
        "--no-progress",
    ]


@pytest.mark.slow
def test_tune_the_whole_controller_on_ur5(tmp_path, capsys):
    """The acceptance run: strictly better than the designed controller, and its file runs."""
    from hoctl.cli import main

    out = tmp_path / "ur5"
    argv = [*whole_controller_argv("ur5", out), "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["improved"] and summary["best_fitness"] < summary["baseline_fitness"]
    params = out / "hosmc-nna-ipso.json"
    data = json.loads(params.read_text())
    assert data["problem"]["robot"]["name"] == "ur5" and data["problem"]["what"] == "all"
    assert len(data["params"]["a1"]) == 6 and np.asarray(data["params"]["W0"]).shape == (6, 7)
    sim = [
        "simulate",
        "--robot",
        "ur5",
        "--controller",
        "hosmc-nna",
        "--params",
        str(params),
        "--T",
        "5",
        "--json",
    ]
    assert main(sim) == 0
    assert max(json.loads(capsys.readouterr().out)["metrics"]["max_error_late"]) < 1e-3
    # a file tuned for UR5 is refused on another robot, and for another controller
    assert (
        main(
            [
                "simulate",
                "--robot",
                "ur10",
                "--controller",
                "hosmc-nna",
                "--params",
                str(params),
                "--T",
                "0.5",
            ]
        )
        == 2
    )
    assert "tuned for robot 'ur5'" in capsys.readouterr().err
    assert (
        main(
            [
                "simulate",
                "--robot",
                "ur5",
                "--controller",
                "smc",
                "--params",
                str(params),
                "--T",
                "0.5",
            ]
        )
        == 2
    )
    assert "tuned for controller 'hosmc-nna'" in capsys.readouterr().err


@pytest.mark.slow
def test_tune_the_whole_controller_on_a_urdf_of_its_own(tmp_path, capsys):
    from test_any_arm import PLANAR

    from hoctl.cli import main

    urdf = tmp_path / "planar2.urdf"
    urdf.write_text(PLANAR)
    out = tmp_path / "planar"
    argv = whole_controller_argv(str(urdf), out)
    assert main(argv) == 0
    text = capsys.readouterr().out
    params = out / "hosmc-nna-ipso.json"
    data = json.loads(params.read_text())
    assert data["problem"]["robot"]["sha256"] and data["problem"]["robot"]["urdf"] == str(urdf)
    assert data["best_fitness"] < data["baseline_fitness"]
    assert "use it: hoctl simulate --robot" in text
    sim = [
        "simulate",
        "--robot",
        str(urdf),
        "--controller",
        "hosmc-nna",
        "--params",
        str(params),
        "--T",
        "5",
        "--json",
    ]
    assert main(sim) == 0
    assert max(json.loads(capsys.readouterr().out)["metrics"]["max_error_late"]) < 1e-3


def test_a_tuning_that_does_not_beat_the_design_says_so(tmp_path, capsys, monkeypatch):
    from test_any_arm import PLANAR

    import hoctl.tuning
    from hoctl.cli import main

    urdf = tmp_path / "planar2.urdf"
    urdf.write_text(PLANAR)
    real = hoctl.tuning.tune

    def no_better(*args, **kwargs):  # a run whose best is the designed particle itself
        res = real(*args, **kwargs)
        res.best_fitness = res.baseline_fitness
        return res

    monkeypatch.setattr("hoctl.tuning.tune", no_better)
    argv = [
        "tune",
        "--robot",
        str(urdf),
        "--controller",
        "smc",
        "--what",
        "gains",
        "--particles",
        "4",
        "--iters",
        "1",
        "--horizon",
        "2",
        "--out",
        str(tmp_path / "o"),
        "--no-progress",
    ]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "did not beat the untuned controller" in text and "use it" not in text


def test_the_designed_controller_is_particle_zero(tmp_path):
    from hoctl.scenario import Scenario
    from hoctl.tuning import TuningProblem, tune

    problem = TuningProblem(
        scenario=Scenario.for_robot("double_pendulum", T=2.0),
        controller="hosmc",
        what="gains",
        late_start=1.0,
    )
    assert problem.dim == 5 and np.all(problem.default_vector() == 0.0)
    res = tune(problem, n_particles=4, max_iter=1, seed=3)
    assert res.best_fitness <= res.baseline_fitness  # the design is evaluated: never worse
    with_it = tune(problem, n_particles=4, max_iter=1, seed=3)
    assert with_it.history == res.history  # deterministic


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--what", "everything"], "unknown --what"),
        (["--controller", "smc", "--what", "weights"], "has no RBF network"),
        (
            ["--controller", "pd", "--what", "gains", "--robot", "ur5", "--fixed-base"],
            "fixed base already",
        ),
    ],
)
def test_tune_bad_input(tmp_path, capsys, argv, match):
    from hoctl.cli import main

    code = main(
        [
            "tune",
            *argv,
            "--particles",
            "2",
            "--iters",
            "1",
            "--out",
            str(tmp_path / "x"),
            "--no-progress",
        ]
    )
    assert code == 2 and match in capsys.readouterr().err


def test_auto_backend_uses_processes_for_large_runs_on_several_cpus(short_problem, monkeypatch):
    from hoctl.tuning import backends

    assert 1 <= backends.available_cpus() <= (os.cpu_count() or 1)
    steps = round(short_problem.scenario.T / short_problem.scenario.dt) + 1
    large = -(-backends.AUTO_PROCESS_STEPS // steps)  # particles for one iteration at the limit
    monkeypatch.setattr(backends, "available_cpus", lambda: 2)
    assert backends.auto_backend(short_problem, large) == ("process", {"workers": 2})
    assert backends.auto_backend(short_problem, large - 1) == ("batched", {})
    monkeypatch.setattr(backends, "available_cpus", lambda: 1)
    assert backends.auto_backend(short_problem, 10 * large) == ("batched", {})
    monkeypatch.setattr(backends, "available_cpus", lambda: 64)
    assert backends.auto_backend(short_problem, large) == ("process", {"workers": min(64, large)})
