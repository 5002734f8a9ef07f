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
