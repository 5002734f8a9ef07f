"""What a newcomer meets in the first hour: output that stays once written, units per joint
type, model knowledge that cannot be mistaken, and clear divergence output."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hoctl.cli import main

#: PD with gains far too low for the paper's arm: it leaves its error bound at t ≈ 0.75 s.
DIVERGING = ["--controller", "pd", "--param", "kp=0.01", "--param", "kd=0.01", "--T", "3"]


def test_a_diverged_simulate_keeps_its_result_and_says_how_to_replay_it(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", *DIVERGING, "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["pd.npz", "pd_metrics.json"]
    assert f"replay: hoctl play {out / 'pd.npz'}" in text
    assert "** run DIVERGED **" in text and "the metrics below cover t <= 0.75 s" in text
    assert "late window t >= 0.375 s (half of the 0.75 s simulated" in text
    from hoctl.sim.result import SimResult

    r = SimResult.load(out / "pd.npz")
    assert r.diverged and abs(r.diverged_at - 0.75) < 0.01 and r.message.startswith("diverged")
    metrics = json.loads((out / "pd_metrics.json").read_text())
    assert metrics["diverged"] is True


def test_a_divergence_message_never_prints_two_equal_numbers(capsys):
    assert main(["simulate", *DIVERGING, "--json"]) == 1
    msg = json.loads(capsys.readouterr().out)["message"]
    e, bound = msg.split("|e| = ")[1].split(" rad > ")
    assert float(e) > float(bound.split()[0]), msg  # 1.092 > 1.09, not "1.09 > 1.09"


def test_a_diverged_compare_keeps_every_result_and_marks_the_row(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text('T = 3\ncontrollers = ["pd", "smc"]\n[params.pd]\nkp = 0.01\nkd = 0.01\n')
    out = tmp_path / "cmp"
    code = main(["compare", "--scenario", str(scenario), "--out", str(out), "--no-playback"])
    captured = capsys.readouterr()
    assert code == 1
    assert (out / "results" / "pd.npz").is_file() and (out / "results" / "smc.npz").is_file()
    assert "pd diverged (diverged at t = 0.75 s" in captured.err
    assert f"replay: hoctl play {out / 'results' / 'pd.npz'}" in captured.err
    table = (out / "metrics.md").read_text()
    assert "| pd **(diverged at t = 0.75 s)** |" in table and "| smc |" in table


def test_a_result_survives_a_later_failure_of_its_command(tmp_path):
    """Only derived files are removed when a command stops on an error; a result is kept."""
    from hoctl import _io
    from hoctl.paper import paper_scenario

    _io.forget_created()
    result = paper_scenario(T=0.05).run("pd")
    kept = result.save(tmp_path / "new" / "r.npz")
    derived = _io.write_text(tmp_path / "new" / "derived.txt", "x")
    _io.remove_created()
    assert kept.is_file() and not derived.exists()


def test_knowledge_refuses_what_its_mode_does_not_know():
    """In the paper's mode a controller knows M(q) only: gravity and the bias raise instead of
    returning zeros a "PD + gravity" would silently add; the other modes give the model's."""
    import numpy as np
    import pytest

    from hoctl import UnknownModelError, load_robot
    from hoctl.controllers import Knowledge

    arm = load_robot("three_joint_arm")
    q, dq = np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.2, -0.3])
    paper = Knowledge.paper(arm)
    with pytest.raises(UnknownModelError, match=r"'paper' uncertainty mode.*--uncertainty nominal"):
        paper.gravity(q)
    with pytest.raises(UnknownModelError, match="C q̇ \\+ G"):
        paper.bias(q, dq)
    np.testing.assert_array_equal(paper.holding_torque(q, dq), np.zeros(3))  # no friction here
    exact = Knowledge.exact(arm)
    np.testing.assert_allclose(exact.gravity(q), arm.gravity(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(exact.bias(q, dq), arm.nonlinear_effects(q, dq), atol=1e-12)
    assert np.abs(exact.gravity(q)).max() > 1.0  # a real gravity torque [N·m], not zeros
    nominal = Knowledge.nominal(arm)
    assert np.abs(nominal.gravity(q) - arm.gravity(q)).max() > 1e-3  # the nominal model's own


def test_a_gravity_compensating_controller_fails_loudly_in_the_paper_mode():
    from hoctl.controllers import Controller
    from hoctl.paper import paper_scenario

    class PG(Controller):
        """P + known gravity."""

        name = "pg-test"

        def compute(self, t, q, dq, ref):
            return -400.0 * (q - ref.q) - 40.0 * (dq - ref.dq) + self.knowledge.gravity(q)

    paper = paper_scenario(T=0.5)
    with pytest.raises(Exception, match="unknown in the 'paper' uncertainty mode"):
        paper.run(PG(paper.load_robot()))

    class P(PG):
        """P alone."""

        name = "p-test"

        def compute(self, t, q, dq, ref):
            return -400.0 * (q - ref.q) - 40.0 * (dq - ref.dq)

    nominal = paper_scenario(T=1.0, uncertainty="nominal")
    arm = nominal.load_robot()
    held = nominal.run(PG(arm, uncertainty="nominal"), arm)
    alone = nominal.run(P(arm, uncertainty="nominal"), arm)
    late = held.t >= 0.5
    e_held, e_alone = (np.abs(r.e[late]).max() for r in (held, alone))
    assert e_held < 0.5 * e_alone, (e_held, e_alone)  # the known gravity was really added


@pytest.fixture(scope="module")
def small_problem():
    from hoctl.paper import paper_scenario
    from hoctl.tuning import TuningProblem

    return TuningProblem(scenario=paper_scenario(T=0.3), late_start=0.1)


def test_extending_a_run_whose_schedules_ignore_the_horizon_equals_the_longer_run(
    small_problem, tmp_path
):
    from hoctl.optim import IPSOOptions
    from hoctl.tuning import tune

    opts = IPSOOptions(inertia="aiwf")  # no t/T anywhere: the horizon changes nothing
    kw = {"n_particles": 4, "seed": 3, "options": opts}
    ckpt = tmp_path / "c.npz"
    tune(small_problem, max_iter=3, checkpoint=ckpt, **kw)
    extended = tune(small_problem, max_iter=6, checkpoint=ckpt, resume=True, **kw)
    straight = tune(small_problem, max_iter=6, **kw)
    np.testing.assert_array_equal(extended.best_x, straight.best_x)
    assert extended.history == straight.history and extended.nit == 6
    assert extended.evaluations == straight.evaluations  # nothing scored twice
    assert extended.horizons == [[0, 3], [3, 6]] and straight.horizons == [[0, 6]]


def test_an_extension_is_reproducible_and_survives_an_interrupt(small_problem, tmp_path):
    from hoctl.tuning import load_checkpoint, tune

    kw = {"n_particles": 4, "seed": 5}

    def extend(folder, interrupt_at=None):
        ckpt = folder / "c.npz"
        folder.mkdir()
        tune(small_problem, max_iter=2, checkpoint=ckpt, **kw)
        if interrupt_at is not None:

            def stop(nit, best):
                if nit == interrupt_at:
                    raise KeyboardInterrupt

            with pytest.raises(KeyboardInterrupt):
                tune(small_problem, max_iter=5, checkpoint=ckpt, resume=True, callback=stop, **kw)
            state, meta = load_checkpoint(ckpt)
            assert state.nit == interrupt_at and meta["horizons"] == [[0, 2], [2, 5]]
        return tune(small_problem, max_iter=5, checkpoint=ckpt, resume=True, **kw)

    a, b = extend(tmp_path / "a"), extend(tmp_path / "b", interrupt_at=3)
    np.testing.assert_array_equal(a.best_x, b.best_x)
    assert a.history == b.history and a.horizons == b.horizons == [[0, 2], [2, 5]]
    assert a.nit == 5 and a.best_fitness <= a.history[2]


def test_tune_resume_names_what_differs_and_refuses_fewer_iterations(tmp_path, capsys):
    base = ["tune", "--particles", "4", "--horizon", "0.3", "--no-progress", "--out",
            str(tmp_path / "t")]  # fmt: skip
    assert main([*base, "--iters", "2"]) == 0
    capsys.readouterr()
    assert main([*base, "--iters", "3", "--resume", "--particles", "5"]) == 2
    err = capsys.readouterr().err.strip()
    assert "(--particles 4 there, 5 here)" in err and "left untouched" in err
    assert "{" not in err and "is saved in" not in err  # no dicts, no contradicting hint
    assert main([*base, "--iters", "1", "--resume"]) == 2
    assert "has done 2 iterations; --iters must be at least 2" in capsys.readouterr().err
    assert main([*base, "--iters", "3", "--resume"]) == 0
    data = json.loads((tmp_path / "t" / "hosmc-nn-ipso.json").read_text())
    assert data["nit"] == 3 and data["horizons"] == [[0, 2], [2, 3]]
