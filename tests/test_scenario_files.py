"""TOML scenario files: the shipped paper scenario, every reference kind, refused keys and types."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hoctl
from hoctl.paper import paper_scenario
from hoctl.scenario import load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]


def test_shipped_paper_scenario_equals_the_builtin():
    s = load_scenario(ROOT / "scenarios" / "paper.toml")
    p = paper_scenario()
    assert s.describe() == p.describe()
    assert s.controller_params == p.controller_params
    assert s.controllers == ("smc", "hosmc-nna", "hosmc-nn-pso", "hosmc-nn-ipso")


def test_reference_kinds(arm):
    q = scenario_from_dict(
        {
            "reference": {"type": "quintic", "start": 0.0, "goal": [0.2, -0.1, 0.3], "t_end": 2.0},
            "T": 3.0,
        }
    )
    ref = q.build_reference(arm)
    assert np.allclose(ref(3.0)[0], [0.2, -0.1, 0.3])
    v = scenario_from_dict(
        {
            "reference": {
                "type": "via_points",
                "times": [0, 1, 2],
                "points": [[0, 0, 0], [0.1, 0.2, 0.0], [0, 0, 0.1]],
            }
        }
    )
    assert np.allclose(v.build_reference(arm)(1.0)[0], [0.1, 0.2, 0.0])
    result = q.replace(T=1.0).run("computed-torque")
    assert not result.diverged


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"TT": 1.0}, "unknown key 'TT'"),
        ({"robot": {"nam": "ur5"}}, "unknown key 'robot.nam'"),
        ({"reference": {"amplitude": "big"}}, "reference.amplitude must be a number, got a string"),
        ({"reference": {"type": "spiral"}}, "reference.type must be"),
        ({"reference": {"type": "via_points", "times": [0, 1]}}, "reference.times"),
        ({"T": -1.0}, "T must be > 0"),
        ({"T": True}, "T must be a number, got a boolean"),
        ({"uncertainty": "psychic"}, "uncertainty must be one of"),
        ({"controllers": ["smc", "magic"]}, "controllers names unknown controller 'magic'"),
        ({"params": {"magic": {"a": 1}}}, "params.magic is not a controller"),
        ({"params": {"smc": 3}}, "params.smc must be a table"),
        ({"robot": {"joints": [1, 2]}}, "robot.joints must be an array of joint names"),
        ({"disturbance": {"type": "storm"}}, "disturbance.type must be"),
        ({"initial": {"error": [0.1]}}, "initial.error must be a number"),
        ({"robot": "ur5"}, "robot must be a table, got a string"),
    ],
)
def test_bad_scenarios_name_the_key(data, match):
    with pytest.raises(hoctl.InvalidParameterError, match=match):
        scenario_from_dict(data, source="s.toml")


def test_bad_files(tmp_path):
    with pytest.raises(hoctl.HoctlError, match="does not exist"):
        load_scenario(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("T = = 3")
    with pytest.raises(hoctl.HoctlError, match="invalid TOML"):
        load_scenario(bad)


def test_quintic_end_points_of_the_wrong_length(arm):
    s = scenario_from_dict({"reference": {"type": "quintic", "goal": [0.2, 0.2]}, "T": 2.0})
    with pytest.raises(hoctl.InvalidParameterError, match=r"reference.goal must be a number or 3"):
        s.build_reference(arm)
