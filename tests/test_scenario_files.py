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


def test_shipped_robustness_scenario_equals_the_builtin():
    from hoctl.paper import robustness_scenario

    s = load_scenario(ROOT / "scenarios" / "robustness.toml")
    p = robustness_scenario()
    assert s.describe() == p.describe()
    assert s.controller_params == p.controller_params and s.controllers == p.controllers
    assert s.friction == p.friction and s.sensor == p.sensor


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
        (
            {"reference": {"amplitude": "big"}},
            "reference.amplitude must be a number or an array, got a string",
        ),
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
        ({"initial": {"error": "big"}}, "initial.error must be a number or an array"),
        ({"robot": "ur5"}, "robot must be a table, got a string"),
        ({"plant": {"type": "bullet"}}, r"\[plant\] the plant must be one of pinocchio, mujoco"),
        ({"plant": {"mjcf": "arm.xml"}}, "need the MuJoCo plant"),
        ({"plant": {"type": "mujoco", "joint_offset": "sometimes"}}, "plant.joint_offset must be"),
        ({"plant": {"type": "mujoco", "joint_map": {"a": 1}}}, "plant.joint_map.a must be"),
        ({"plant": {"type": "mujoco", "timestep": -1}}, "plant.timestep must be > 0"),
        ({"plant": {"type": "mujoco", "integrator": "verlet"}}, "integrator must be one of"),
        ({"plant": {"type": "mujoco", "joint_offset": float("inf")}}, "must be finite"),
        ({"plant": {"type": "mujoco", "contact": True}}, "unknown key 'plant.contact'"),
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


# ---------------------------------------------------------------- every documented key
_TOP_SAMPLES = {
    "name": "all keys", "T": 1.0, "dt": 0.001, "control_dt": 0.002, "integrator": "euler",
    "uncertainty": "exact", "late_start": 0.5, "design": False, "controllers": ["pd"],
    "check_limits": False,
    "import": [], "robot.name": "three_joint_arm", "robot.joints": ["joint1", "joint2", "joint3"],
    "robot.fixed_base": False, "robot.armature": {"joint1": 0.01}, "disturbance.scale": 0.02,
    "reference.type": "sinusoid", "reference.offset": "zero", "initial.error": 0.05,
    "disturbance.type": "none", "params.NAME": {"kp": 100.0},
    "sensor.encoder_counts": 4096, "sensor.quantization": 0.001, "sensor.delay": 2,
    "sensor.velocity": "difference", "sensor.cutoff": 30.0, "actuator.delay": 1,
    "actuator.lag": 0.005, "payload.t": 0.5, "payload.mass": 0.3, "payload.offset": [0, 0, 0.01],
    "friction.model": "stick-slip", "friction.damping": {"joint2": 0.1},
    "friction.coulomb": [0.1, 0.2, 0.3], "friction.velocity_scale": 0.02,
    "friction.compensation": "off", "plant.type": "mujoco", "plant.mjcf": "arm.xml",
    "plant.joint_map": {"joint1": "j1"}, "plant.joint_offset": {"joint2": 0.5},
    "plant.contacts": True, "plant.integrator": "implicitfast", "plant.timestep": 5e-4,
}  # fmt: skip
_REFERENCE_SAMPLES = {
    "sinusoid": {"amplitude": 0.05, "omega": 2.0, "offset": "home"},
    "quintic": {"start": 0.0, "goal": [0.1, 0.2, 0.3], "t_start": 0.1, "t_end": 0.8},
    "via_points": {"times": [0.0, 0.5], "points": [[0, 0, 0], [0.1, 0.1, 0.1]], "offset": "zero"},
    "circle": {
        "radius": 0.05, "centre": [0.3, 0.0, 0.35], "plane": "xz", "period": 2.0, "ramp": 0.2,
        "start_angle": 0.5, "frame": "tool", "orientation": "free",
    },
    "line": {
        "displacement": [0.0, 0.02, 0.0], "duration": 0.5, "t_start": 0.1, "frame": "tool",
        "orientation": "free",
    },
}  # fmt: skip


def _documented_keys():
    """The keys of docs/scenarios.md's two tables: top-level ones as key paths, and the
    reference keys of each type."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    top, per_type = [], {}
    for line in text.splitlines():
        m = re.match(r"\| `(\[[\w.]+\] )?([\w.]+)`", line)
        cells = line.replace("\\|", "/").split("|")
        if m and len(cells) == 6:  # the key table: key | type | default | meaning
            table = (m.group(1) or "").strip("[] ")
            top.append(f"{table}.{m.group(2)}" if table else m.group(2))
        elif m and len(cells) == 4 and m.group(2) in _REFERENCE_SAMPLES:  # type | keys
            words = set(re.findall(r"`(\w+)`", cells[2])) - set(_REFERENCE_SAMPLES)
            per_type[m.group(2)] = words
    return top, per_type


def test_every_documented_key_is_read():
    from hoctl.scenario import scenario_from_dict

    top, per_type = _documented_keys()
    assert len(top) >= 15 and set(per_type) == set(_REFERENCE_SAMPLES)
    for key in top:
        assert key in _TOP_SAMPLES, f"docs/scenarios.md documents {key!r}: add a sample here"
        table, _, name = key.rpartition(".")
        data = {"T": 1.0}
        if table == "params":
            data["params"] = {"pd": _TOP_SAMPLES[key]}
        elif table == "payload":  # a payload change needs both its time and its mass
            data[table] = {"t": 0.5, "mass": 0.3, name: _TOP_SAMPLES[key]}
        elif key == "disturbance.scale":  # the effort disturbance's
            data[table] = {"type": "effort", name: _TOP_SAMPLES[key]}
        elif table == "plant":  # the MuJoCo plant's options need the MuJoCo plant
            data[table] = {"type": "mujoco", name: _TOP_SAMPLES[key]}
        elif table:
            data[table] = {name: _TOP_SAMPLES[key]}
        else:
            data[name] = _TOP_SAMPLES[key]
        scenario_from_dict(data, source=f"{key}.toml")
    for kind, keys in per_type.items():
        sample = _REFERENCE_SAMPLES[kind]
        assert keys <= set(sample), f"{kind}: documented keys {keys - set(sample)} have no sample"
        sc = scenario_from_dict({"T": 1.0, "reference": {"type": kind, **sample}}, source="r.toml")
        assert sc.reference.kind == kind
        robot = sc.load_robot()
        q, _, _ = sc.build_reference(robot)(np.array([0.0, 0.5]))
        assert np.all(np.isfinite(q))


def test_plant_table_reaches_the_runs(tmp_path):
    pytest.importorskip("mujoco")
    mjcf = Path(__file__).parent / "data" / "mujoco" / "ur5_offsets.xml"
    (tmp_path / "m.xml").write_bytes(mjcf.read_bytes())
    (tmp_path / "s.toml").write_text(
        'T = 0.2\n[robot]\nname = "ur5"\n[plant]\ntype = "mujoco"\nmjcf = "m.xml"\n'
        'joint_offset = "auto"\n'
    )
    sc = load_scenario(tmp_path / "s.toml")
    assert sc.plant.kind == "mujoco" and sc.plant.mjcf == str((tmp_path / "m.xml").resolve())
    result = sc.run("pd")
    assert result.meta["plant"]["type"] == "mujoco"
    assert result.meta["plant"]["joint_map"]["how"] == "order"
    assert sc.describe()["plant"]["mjcf"] == sc.plant.mjcf


def test_friction_table_reaches_the_plant():
    from hoctl.scenario import scenario_from_dict

    sc = scenario_from_dict(
        {"T": 0.02, "friction": {"model": "stick-slip", "damping": {"joint2": 0.1},
                                 "coulomb": [0.1, 0.2, 0.3]}},
        source="f.toml",
    )  # fmt: skip
    fr = sc.run("smc").meta["friction"]
    assert fr["model"] == "stick-slip"
    assert fr["damping"] == [0.0, 0.1, 0.0] and fr["coulomb"] == [0.1, 0.2, 0.3]
    assert scenario_from_dict({"friction": {"model": "none"}}, source="f.toml").friction == "none"
    with pytest.raises(hoctl.InvalidParameterError, match="takes no damping"):
        scenario_from_dict({"friction": {"model": "none", "damping": 1.0}}, source="f.toml")
    with pytest.raises(hoctl.InvalidParameterError, match=r"friction.model must be 'urdf'"):
        scenario_from_dict({"friction": {"model": "dry"}}, source="f.toml")
    with pytest.raises(hoctl.InvalidParameterError, match=r"friction.damping.joint2 must be"):
        scenario_from_dict({"friction": {"damping": {"joint2": "high"}}}, source="f.toml")


def test_a_typo_names_the_key_path_and_a_suggestion():
    from hoctl.scenario import scenario_from_dict

    data = {"reference": {"type": "via_points", "time": [0, 1], "points": [[0, 0, 0]] * 2}}
    with pytest.raises(hoctl.InvalidParameterError) as info:
        scenario_from_dict(data, source="s.toml")
    assert "unknown key 'reference.time'; did you mean 'reference.times'?" in str(info.value)
    with pytest.raises(hoctl.InvalidParameterError, match="did you mean 'late_start'"):
        scenario_from_dict({"late_strat": 1.0}, source="s.toml")
