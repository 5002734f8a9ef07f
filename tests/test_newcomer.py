"""What a newcomer meets in the first hour: output that stays once written, units per joint
type, model knowledge that cannot be mistaken, and clear divergence output."""

from __future__ import annotations

import json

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
