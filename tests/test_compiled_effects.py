"""The compiled loop with what lies between the controller and the plant — measurement noise,
sensors (quantisation, delay, filtered velocity), actuators (delay, lag) and a payload change —
gives the NumPy loop's numbers to the last bit, single runs and batches, with and without the
plant's joint friction; and it is the compiled loop that ran."""

from __future__ import annotations

import numpy as np
import pytest

import hoctl
from hoctl.paper import paper_scenario
from hoctl.scenario import Scenario
from hoctl.sim import Actuator, PayloadChange, Sensor

FIELDS = ("q", "dq", "tau", "tau_cmd")

EFFECTS = {
    "encoder": {"sensor": Sensor.encoder(2**16)},
    "encoder-delay-difference": {
        "sensor": Sensor(
            quantization=[1e-4, 2e-4, 5e-5], delay=2, velocity="difference", cutoff=40.0
        )
    },
    "noise": {"noise": (1e-4, 1e-3), "rng": 7},
    "noise-and-sensor": {"noise": (1e-4, 1e-3), "rng": 3, "sensor": Sensor(delay=1)},
    "actuator-delay": {"actuator": Actuator(delay=2)},
    "actuator-lag": {"actuator": Actuator(delay=1, lag=0.004)},
    "payload": {"payload_change": PayloadChange(t=0.3, mass=0.8)},
    "everything": {
        "sensor": Sensor.encoder(4096, delay=1, velocity="difference"),
        "actuator": Actuator(lag=0.002),
        "noise": (5e-5, 5e-4),
        "rng": 11,
        "payload_change": PayloadChange(t=0.25, mass=0.5),
    },
}


def _ran_compiled(monkeypatch):
    """Record every run of the compiled loop (that it really was the compiled one)."""
    import hoctl.sim.compiled as compiled_mod

    runs = []
    real = compiled_mod._single_loop, compiled_mod._batch_loop
    monkeypatch.setattr(compiled_mod, "_single_loop", lambda *a: runs.append(1) or real[0](*a))
    monkeypatch.setattr(compiled_mod, "_batch_loop", lambda *a: runs.append(2) or real[1](*a))
    return runs


def _same(a, b):
    for key in FIELDS:
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    for key in a.signals:
        np.testing.assert_array_equal(a.signals[key], b.signals[key], err_msg=key)
    np.testing.assert_array_equal(a.saturated_fraction, b.saturated_fraction)
    assert np.array_equal(a.diverged, b.diverged) and a.message == b.message


@pytest.mark.parametrize("effect", sorted(EFFECTS))
@pytest.mark.parametrize("name", ["smc", "hosmc-nna"])
def test_single_runs_with_effects(arm, name, effect, monkeypatch):
    sc = paper_scenario(T=0.6)
    runs = _ran_compiled(monkeypatch)
    a = sc.run(name, arm, compiled=True, **EFFECTS[effect])
    assert runs == [1], "the compiled loop did not run"
    b = sc.run(name, arm, compiled=False, **EFFECTS[effect])
    _same(a, b)
    base = sc.run(name, arm)
    assert not np.array_equal(a.tau_cmd, base.tau_cmd)  # the effect did act


@pytest.mark.parametrize(
    "effect", ["encoder-delay-difference", "noise", "actuator-lag", "everything"]
)
def test_batches_with_effects(arm, effect, monkeypatch):
    sc = paper_scenario(T=0.4)
    ctrl = sc.controller("hosmc", arm)
    ref = sc.build_reference(arm)
    q0 = ref.evaluate(np.zeros(1))[0][0] + np.array([[0.05], [-0.08], [0.1]])
    runs = _ran_compiled(monkeypatch)
    kwargs = {"T": 0.4, "q0": q0, "batch": 3, "friction": "none", **EFFECTS[effect]}
    a = hoctl.simulate(arm, ctrl, ref, compiled=True, **kwargs)
    assert runs == [2]
    b = hoctl.simulate(arm, ctrl, ref, compiled=False, **kwargs)
    _same(a, b)


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
@pytest.mark.parametrize("effect", ["encoder", "everything"])
def test_effects_with_friction(effect, integrator, monkeypatch):
    robot = hoctl.load_robot("z1")
    sc = Scenario.for_robot(robot, T=0.4, integrator=integrator)
    runs = _ran_compiled(monkeypatch)
    a = sc.run("hosmc-nna", robot, compiled=True, **EFFECTS[effect])
    b = sc.run("hosmc-nna", robot, compiled=False, **EFFECTS[effect])
    assert runs == [1]
    assert a.meta["friction"] is not None
    assert a.meta["integrator"] == ("imex-ars222" if integrator == "rk4" else "time-stepping")
    _same(a, b)


def test_a_diverging_run_with_a_sensor_and_an_actuator_ends_alike(arm):
    """A divergence inside the compiled loop with effects: the same step, message and log."""
    sc = paper_scenario(T=1.5)
    kwargs = {"sensor": Sensor(delay=100), "actuator": Actuator(delay=50)}  # 0.15 s late
    a = sc.run("hosmc", arm, compiled=True, **kwargs)
    b = sc.run("hosmc", arm, compiled=False, **kwargs)
    assert a.diverged and "diverged at t = 0.79 s" in a.message
    _same(a, b)


def test_a_batch_with_effects_and_friction(monkeypatch):
    robot = hoctl.load_robot("z1")
    sc = Scenario.for_robot(robot, T=0.3)
    ctrl = sc.controller("hosmc", robot)
    ref = sc.build_reference(robot)
    q0 = ref.evaluate(np.zeros(1))[0][0] + np.array([[0.04], [-0.03]]) * np.ones(robot.nv)
    runs = _ran_compiled(monkeypatch)
    kwargs = {"T": 0.3, "q0": q0, "batch": 2, **EFFECTS["everything"]}
    a = hoctl.simulate(robot, ctrl, ref, compiled=True, **kwargs)
    b = hoctl.simulate(robot, ctrl, ref, compiled=False, **kwargs)
    assert runs == [2] and a.meta["integrator"] == "imex-ars222"
    _same(a, b)
