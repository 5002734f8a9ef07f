"""Sensors and actuators between the controller and the plant: a delay shifts by exactly k
periods, quantisation rounds to its step, velocity from positions, the actuators' delay and lag;
nothing changes without them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

import hoctl
from hoctl.controllers import Controller, ControllerParams, gain_field
from hoctl.paper import paper_scenario
from hoctl.sim import Actuator, Sensor


@dataclass(frozen=True, eq=False)
class _Gains(ControllerParams):
    kp: float = gain_field(100.0)
    kd: float = gain_field(20.0)


class Recorder(Controller):
    """A PD with gravity that keeps what it measured."""

    name = "recorder"
    Params = _Gains

    def _reset(self, t, q, dq, ref):
        self.seen_q, self.seen_dq = [], []

    def compute(self, t, q, dq, ref):
        self.seen_q.append(np.array(q))
        self.seen_dq.append(np.array(dq))
        p = self.params
        return -p.kp * (q - ref.q) - p.kd * (dq - ref.dq) + self.knowledge.gravity(q)


def _run(arm, **kwargs):
    sc = paper_scenario(T=0.5)
    ctrl = Recorder(arm, uncertainty="exact")
    r = sc.run(ctrl, arm, **kwargs)
    return r, np.array(ctrl.seen_q), np.array(ctrl.seen_dq)


def test_a_measurement_delay_shifts_by_exactly_k_periods(arm):
    r, seen, seen_dq = _run(arm, sensor=Sensor(delay=3))
    np.testing.assert_array_equal(seen[3:], r.q[:-3])
    np.testing.assert_array_equal(seen_dq[3:], r.dq[:-3])
    np.testing.assert_array_equal(seen[:3], np.broadcast_to(r.q[0], (3, 3)))  # the first, held
    assert r.meta["sensor"]["delay"] == 3


def test_quantisation_rounds_to_its_step(arm):
    step = 2 * math.pi / 4096
    r, seen, _ = _run(arm, sensor=Sensor.encoder(4096))
    counts = seen / step
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert np.abs(seen - r.q).max() <= step / 2 + 1e-12
    assert np.abs(seen - r.q).max() > 0.1 * step  # it did round


def test_velocity_from_filtered_differences(arm):
    cutoff = 30.0
    r, seen, seen_dq = _run(arm, sensor=Sensor(velocity="difference", cutoff=cutoff))
    dt = r.dt
    a = 1 - math.exp(-2 * math.pi * cutoff * dt)
    v = r.dq[0].copy()
    expected = [v.copy()]
    for k in range(1, len(seen)):
        v = v + a * ((seen[k] - seen[k - 1]) / dt - v)
        expected.append(v.copy())
    np.testing.assert_allclose(seen_dq, np.array(expected), rtol=0, atol=1e-12)
    late = r.t >= 0.25  # a filtered estimate: close to the true velocity, lagging it
    assert np.abs(seen_dq[late] - r.dq[late]).max() < 0.05


def test_actuator_delay_and_lag(arm):
    r, _, _ = _run(arm, actuator=Actuator(delay=2), saturate=False)
    np.testing.assert_array_equal(r.tau[2:], r.tau_cmd[:-2])
    np.testing.assert_array_equal(r.tau[:2], 0.0)
    lag = 0.01
    r, _, _ = _run(arm, actuator=Actuator(lag=lag), saturate=False)
    alpha = 1 - math.exp(-r.dt / lag)
    tau = np.zeros(3)
    for k in range(r.t.size):
        tau = tau + alpha * (r.tau_cmd[k] - tau)
        np.testing.assert_allclose(r.tau[k], tau, rtol=1e-12, atol=1e-12)


def test_without_effects_nothing_changes(arm):
    sc = paper_scenario(T=0.5)
    a = sc.run("smc", arm)
    b = sc.run("smc", arm, sensor=Sensor(), actuator=Actuator())  # identity effects, NumPy loop
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau, b.tau)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Sensor(delay=-1), "Sensor.delay must be a whole number"),
        (lambda: Sensor(velocity="kalman"), "Sensor.velocity must be one of"),
        (lambda: Sensor(quantization=0.0), "quantization must be > 0"),
        (lambda: Sensor.encoder(0), "counts must be a whole number >= 1"),
        (lambda: Actuator(lag=-0.1), "Actuator.lag must be >= 0"),
        (lambda: Actuator(delay=1.5), "Actuator.delay must be a whole number"),
    ],
)
def test_bad_effects(make, message):
    with pytest.raises(hoctl.InvalidParameterError, match=message):
        make()


def test_effects_must_be_effects(arm):
    with pytest.raises(hoctl.InvalidParameterError, match=r"sensor must be a hoctl\.sim\.Sensor"):
        paper_scenario(T=0.1).run("smc", arm, sensor={"delay": 1})


class Hold(Controller):
    """τ = Ĝ(q): gravity compensation with the controller's model, nothing else."""

    name = "hold"
    Params = _Gains

    def compute(self, t, q, dq, ref):
        return self.knowledge.gravity(q)


def test_a_payload_change_takes_effect_at_its_time(arm):
    from hoctl.sim import PayloadChange
    from hoctl.trajectories import Constant

    q0 = np.array([0.3, 0.4, -0.6])
    change = PayloadChange(t=0.5, mass=1.0)
    r = hoctl.simulate(
        arm, Hold(arm, uncertainty="exact"), Constant(q0), T=1.0, q0=q0, dq0=np.zeros(3),
        payload_change=change,
    )  # fmt: skip
    k = int(np.searchsorted(r.t, 0.5))
    np.testing.assert_allclose(r.q[: k + 1], np.broadcast_to(q0, (k + 1, 3)), atol=1e-12)
    heavier = change.plant(arm)
    jump = heavier.gravity(q0) - arm.gravity(q0)  # the payload's gravity torque [N·m]
    assert np.abs(jump).max() > 1.0
    # from t = 0.5 s the compensation is short by exactly that: q̈ = M_new⁻¹ (−jump)
    expected = heavier.forward_dynamics(q0, np.zeros(3), arm.gravity(q0))
    np.testing.assert_allclose(expected, -np.linalg.solve(heavier.mass_matrix(q0), jump))
    measured = (r.dq[k + 1] - r.dq[k]) / r.dt
    np.testing.assert_allclose(measured, expected, rtol=2e-2, atol=1e-3)
    assert r.meta["payload_change"]["mass"] == 1.0
    with pytest.raises(hoctl.InvalidParameterError, match=r"PayloadChange\.mass must be > 0"):
        PayloadChange(t=0.1, mass=0.0)


def test_sensors_and_actuators_from_scenario_files_and_flags(tmp_path, capsys):
    import json

    from hoctl.cli import main
    from hoctl.scenario import scenario_from_dict

    sc = scenario_from_dict(
        {"T": 0.5, "sensor": {"encoder_counts": 4096, "delay": 2}, "actuator": {"lag": 0.01}},
        source="s.toml",
    )
    assert sc.sensor == Sensor.encoder(4096, delay=2) and sc.actuator == Actuator(lag=0.01)
    r = sc.run("smc")
    assert r.meta["sensor"]["delay"] == 2 and r.meta["actuator"]["lag"] == 0.01
    with pytest.raises(hoctl.InvalidParameterError, match=r"\[sensor\] Sensor\.delay"):
        scenario_from_dict({"sensor": {"delay": -1}}, source="s.toml")
    with pytest.raises(hoctl.InvalidParameterError, match="give one of them"):
        scenario_from_dict({"sensor": {"encoder_counts": 10, "quantization": 0.1}})
    args = ["simulate", "--T", "0.5", "--controller", "smc", "--encoder", "1024",
            "--sensor-delay", "1", "--actuator-lag", "0.005", "--out", str(tmp_path), "--json"]  # fmt: skip
    assert main(args) == 0
    json.loads(capsys.readouterr().out)
    r = hoctl.SimResult.load(tmp_path / "smc.npz")
    assert r.meta["sensor"]["quantization"] == pytest.approx(2 * math.pi / 1024)
    assert r.meta["sensor"]["delay"] == 1 and r.meta["actuator"]["lag"] == 0.005


def test_a_payload_change_from_a_scenario_file_and_the_cli(tmp_path, capsys):
    import json

    from hoctl.cli import main
    from hoctl.scenario import scenario_from_dict
    from hoctl.sim import PayloadChange

    sc = scenario_from_dict({"T": 0.5, "payload": {"t": 0.2, "mass": 0.5}}, source="s.toml")
    assert sc.payload_change == PayloadChange(t=0.2, mass=0.5)
    assert sc.run("pd").meta["payload_change"]["t"] == 0.2
    with pytest.raises(hoctl.InvalidParameterError, match=r"payload\.mass are required"):
        scenario_from_dict({"payload": {"t": 0.2}}, source="s.toml")
    args = ["simulate", "--T", "0.5", "--controller", "pd", "--payload-change", "0.25:1.0",
            "--out", str(tmp_path), "--json"]  # fmt: skip
    assert main(args) == 0
    json.loads(capsys.readouterr().out)
    r = hoctl.SimResult.load(tmp_path / "pd.npz")
    assert r.meta["payload_change"] == {"t": 0.25, "mass": 1.0, "offset": None}
    assert main(["simulate", "--payload-change", "soon"]) == 2
    assert "--payload-change needs T:MASS" in capsys.readouterr().err
