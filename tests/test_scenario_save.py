"""A scenario written to a file reads back equal, and the file runs with the same numbers
(``--save-scenario``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hoctl.cli import main
from hoctl.scenario import Scenario, load_scenario
from hoctl.scenario.save import save_scenario, scenario_toml

SCARA = str(Path(__file__).parent / "data" / "scara" / "scara_rrpr.urdf")


def _scenarios():
    from hoctl.paper import paper_scenario
    from hoctl.scenario.cartesian import CircleSection
    from hoctl.sim import Actuator, Friction, PayloadChange, Sensor

    yield "paper", paper_scenario(T=0.4)
    yield "robot-aware ur5", Scenario.for_robot("ur5", T=0.4)
    yield "robot-aware scara", Scenario.for_robot(SCARA, T=0.4)
    yield "everything", paper_scenario(
        T=0.4, dt=5e-4, control_dt=1e-3, integrator="euler", uncertainty="nominal",
        initial_error=[0.01, -0.02, 0.03], disturbance="none", late_start=0.1,
        sensor=Sensor(quantization=[1e-4, 2e-4, 3e-4], delay=2, velocity="difference",
                      cutoff=40.0),
        actuator=Actuator(delay=1, lag=0.003), payload_change=PayloadChange(t=0.2, mass=0.4),
        friction=Friction(damping={"joint1": 0.5}, coulomb=0.1, velocity_scale=0.02),
        friction_compensation="off", controller_params={"smc": {"epsilon": [5.0, 6.0, 7.0]}},
        controllers=("smc", "pd"), name='a "quoted" name', check_limits=False,
    )  # fmt: skip
    yield (
        "a circle on the panda",
        Scenario.for_robot(
            "panda", T=0.4, reference=CircleSection(radius=0.05, plane="xz", period=2.0)
        ),
    )


@pytest.mark.parametrize(("label", "scenario"), list(_scenarios()), ids=lambda x: str(x)[:20])
def test_a_saved_scenario_reads_back_equal(label, scenario, tmp_path):
    path = save_scenario(scenario, tmp_path / "s.toml")
    again = load_scenario(path)
    assert scenario_toml(again) == path.read_text(), label  # a fixed point: nothing lost
    a, b = scenario.describe(), again.describe()
    assert a == b, label
    np.testing.assert_array_equal(
        np.asarray(again.initial_error), np.asarray(scenario.initial_error)
    )


@pytest.mark.parametrize(("label", "scenario"), list(_scenarios())[:4], ids=lambda x: str(x)[:20])
def test_a_saved_scenario_runs_bit_for_bit(label, scenario, tmp_path):
    again = load_scenario(save_scenario(scenario, tmp_path / "s.toml"))
    name = scenario.controllers[0]
    a, b = scenario.run(name), again.run(name)
    for key in ("q", "dq", "tau"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=f"{label} {key}")


def test_simulate_save_scenario_then_scenario_gives_the_same_result(tmp_path, capsys):
    args = ["simulate", "--robot", SCARA, "--controller", "smc", "--T", "0.5", "--param",
            "epsilon=7", "--initial-error", "0.02", "--json"]  # fmt: skip
    assert main([*args, "--save-scenario", str(tmp_path / "ran.toml")]) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["files"]["scenario"] == str(tmp_path / "ran.toml")
    assert main(["simulate", "--scenario", str(tmp_path / "ran.toml"), "--controller", "smc",
                 "--json"]) == 0  # fmt: skip
    again = json.loads(capsys.readouterr().out)
    assert again["metrics"] == first["metrics"]  # bit for bit: the same JSON numbers


def test_compare_save_scenario_then_scenario_gives_the_same_metrics(tmp_path, capsys):
    out1, out2 = tmp_path / "a", tmp_path / "b"
    args = ["compare", "--robot", "ur5", "--T", "0.5", "--controllers", "pd", "hosmc",
            "--no-playback"]  # fmt: skip
    assert main([*args, "--out", str(out1), "--save-scenario", str(tmp_path / "c.toml")]) == 0
    assert main(["compare", "--scenario", str(tmp_path / "c.toml"), "--out", str(out2),
                 "--no-playback"]) == 0  # fmt: skip
    capsys.readouterr()
    m1 = json.loads((out1 / "metrics.json").read_text())["metrics"]
    m2 = json.loads((out2 / "metrics.json").read_text())["metrics"]
    assert m1 == m2


def test_what_a_scenario_file_cannot_hold_is_refused_in_one_line(tmp_path):
    from hoctl.errors import InvalidParameterError
    from hoctl.paper import paper_scenario

    bad = paper_scenario(controller_params={"smc": {"epsilon": float("nan")}})
    with pytest.raises(InvalidParameterError, match="finite numbers"):
        scenario_toml(bad)
    assert not (tmp_path / "x.toml").exists()
