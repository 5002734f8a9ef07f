"""The plant interface: a user-written Plant in closed form under a built-in controller matches
an independent SciPy integration of the same closed loop; integrators registered by a user are
used (or refused) with friction on, never silently replaced; the plant's options and bad plants
give clear errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hoctl
from hoctl.paper import arm as closed_form
from hoctl.sim import Integrator, PinocchioPlant, Plant, integrators, register_integrator
from hoctl.trajectories import Sinusoid


def _acc(q, dq, tau):
    rhs = tau - closed_form.coriolis_times_velocity(q, dq) - closed_form.gravity(q)
    return np.linalg.solve(closed_form.mass_matrix(q), rhs)


class ClosedForm(Plant):
    """The paper's arm in closed form, semi-implicit Euler (a step unlike hoctl's RK4)."""

    joint_names = ("joint1", "joint2", "joint3")
    integrator = "semi-implicit-euler"

    def __init__(self) -> None:
        self.steps = 0

    def reset(self, q0, dq0):
        self.q, self.dq = np.array(q0, float), np.array(dq0, float)

    @property
    def state(self):
        return self.q, self.dq

    def step(self, dt, tau, td, active=None):
        self.steps += 1
        self.dq = self.dq + dt * _acc(self.q, self.dq, tau - td[0])
        self.q = self.q + dt * self.dq
        return True


def test_a_user_plant_matches_scipy_on_the_same_closed_loop(arm):
    """PD with exact gravity (a built-in controller) on the closed-form plant: hoctl's loop with
    the zero-order hold and the plant's own step, against solve_ivp of the same equations
    period by period (rtol 1e-11) with the controller's torque held."""
    ref = Sinusoid(0.1, 1.0, n=3)
    ctrl = hoctl.make_controller("pd", arm, uncertainty="exact", kp=400.0, kd=40.0)
    plant = ClosedForm()
    q0 = np.array([0.05, -0.04, 0.08])
    T, dt, cdt = 1.0, 1e-4, 2e-3
    r = hoctl.simulate(plant, ctrl, ref, T=T, dt=dt, control_dt=cdt, q0=q0, dq0=np.zeros(3))
    assert plant.steps == round(T / dt) and r.meta["integrator"] == "semi-implicit-euler"
    assert r.meta["plant"]["type"] == "ClosedForm" and r.meta["robot_source"] is None
    # the independent integration: the same controller (stateless PD) at every control instant
    twin = hoctl.make_controller("pd", arm, uncertainty="exact", kp=400.0, kd=40.0)
    x = np.concatenate([q0, np.zeros(3)])
    from hoctl.controllers.base import RefSample

    twin.reset(t=0.0, q=q0, dq=np.zeros(3), ref=RefSample(*(a[0] for a in ref.evaluate([0.0]))),
               dt=cdt)  # fmt: skip
    expected = [x[:3].copy()]
    for k in range(round(T / cdt)):
        t0 = k * cdt
        qd, dqd, ddqd = (a[0] for a in ref.evaluate(np.array([t0])))
        tau = np.clip(twin.compute(t0, x[:3], x[3:], RefSample(qd, dqd, ddqd)), -150, 150)
        sol = solve_ivp(lambda t, y, tau=tau: np.concatenate([y[3:], _acc(y[:3], y[3:], tau)]),
                        (t0, t0 + cdt), x, rtol=1e-11, atol=1e-13, method="DOP853")  # fmt: skip
        x = sol.y[:, -1]
        expected.append(x[:3].copy())
    gap = np.abs(r.q - np.array(expected)).max()
    assert gap < 2e-5, gap  # semi-implicit Euler at 0.1 ms: first order
    assert np.abs(r.q[-1] - ref.evaluate([T])[0][0]).max() < 0.03  # and it tracks
    # halving the step halves the gap (the plant's own first-order step, nothing else)
    r2 = hoctl.simulate(ClosedForm(), ctrl, ref, T=T, dt=dt / 2, control_dt=cdt, q0=q0,
                        dq0=np.zeros(3))  # fmt: skip
    gap2 = np.abs(r2.q - np.array(expected)).max()
    assert 1.6 < gap / gap2 < 2.4, (gap, gap2)


def test_the_closed_form_plant_and_pinocchio_agree(arm):
    """The example's closed-form RK4 plant and hoctl's Pinocchio plant of the URDF: the same
    run to round-off (hosmc-nna, the paper's scenario)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "own_plant.py"
    spec = importlib.util.spec_from_file_location("own_plant", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    from hoctl.paper import paper_scenario

    sc = paper_scenario(T=1.0)
    a = sc.run(sc.controller("smc", arm), arm)
    b = sc.run(sc.controller("smc", arm), module.ClosedFormArm())
    assert np.abs(a.q - b.q).max() < 1e-10


def test_plant_options_belong_to_the_plant(arm):
    ctrl = hoctl.make_controller("pd", arm)
    ref = Sinusoid(0.1, 1.0, n=3)
    with pytest.raises(
        hoctl.InvalidParameterError, match="friction, integrator belong to the plant"
    ):
        hoctl.simulate(ClosedForm(), ctrl, ref, T=0.1, integrator="euler", friction="none")
    with pytest.raises(hoctl.InvalidParameterError, match="steps one run at a time"):
        hoctl.simulate(ClosedForm(), ctrl, ref, T=0.1, batch=2)
    with pytest.raises(hoctl.InvalidParameterError, match=r"a hoctl\.Robot or a hoctl\.Plant"):
        hoctl.simulate("three_joint_arm", ctrl, ref, T=0.1)
    with pytest.raises(hoctl.InvalidParameterError, match=r"PinocchioPlant needs a hoctl\.Robot"):
        PinocchioPlant(ClosedForm())


def test_a_failing_plant_step_ends_the_run(arm):
    class Failing(ClosedForm):
        def step(self, dt, tau, td, active=None):
            super().step(dt, tau, td)
            return self.steps < 50

    ctrl = hoctl.make_controller("pd", arm)
    r = hoctl.simulate(Failing(), ctrl, Sinusoid(0.1, 1.0, n=3), T=0.2)
    assert r.diverged and "the plant's step failed" in r.message
    assert r.t.size == 50


@pytest.fixture
def registry(monkeypatch):
    """A private copy of the integrator registry for one test."""
    monkeypatch.setattr(integrators, "INTEGRATORS", dict(integrators.INTEGRATORS))
    return integrators.INTEGRATORS


class Midpoint(Integrator):
    """The explicit midpoint rule (second order, two ABA calls), friction unaware."""

    name = "midpoint"

    def step(self, dyn, q, dq, tau, td0, td_mid, td1):
        h = self.h
        a1 = dyn.aba(q, dq, tau - td0)
        vm = dq + 0.5 * h * a1
        am = dyn.aba(q + 0.5 * h * dq, vm, tau - td_mid)
        return q + h * vm, dq + h * am


def _z1_run(integrator, **kwargs):
    robot = hoctl.load_robot("z1")
    sc = hoctl.Scenario.for_robot(robot, T=0.3, integrator=integrator)
    return sc.run("pd", robot, **kwargs)


def test_a_registered_integrator_runs_and_is_recorded(registry, arm):
    register_integrator(Midpoint)
    sc = hoctl.paper_scenario(T=0.5).replace(integrator="midpoint")
    r = sc.run("smc", arm)
    ref = sc.replace(integrator="rk4").run("smc", arm)
    assert r.meta["integrator"] == "midpoint" and ref.meta["integrator"] == "rk4"
    gap = np.abs(r.q - ref.q).max()
    assert 0 < gap < 1e-5  # a second-order step at 1 ms: close to RK4, not equal


def test_a_friction_unaware_integrator_is_refused_with_friction(registry):
    register_integrator(Midpoint)
    with pytest.raises(
        hoctl.InvalidParameterError, match="'midpoint' cannot integrate the plant's joint friction"
    ):
        _z1_run("midpoint")
    assert _z1_run("midpoint", friction="none").meta["integrator"] == "midpoint"


def test_a_registered_integrator_with_a_friction_counterpart(registry):
    class MidpointOrIMEX(Midpoint):
        name = "midpoint-imex"
        with_friction = "imex-ars222"

    register_integrator(MidpointOrIMEX)
    r = _z1_run("midpoint-imex")
    assert r.meta["integrator"] == "imex-ars222" and r.meta["friction"] is not None
    np.testing.assert_array_equal(r.q, _z1_run("rk4").q)  # the same step: the IMEX one


def test_a_registered_integrator_that_handles_friction_is_used(registry):
    calls = []

    class MyTimeStepping(Integrator):
        name = "my-time-stepping"
        handles_friction = True

        def step(self, dyn, q, dq, tau, td0, td_mid, td1):
            calls.append(1)
            v = np.array(dq + self.h * dyn.aba(q, dq, tau - td0))  # its own (contiguous) array
            dyn.solve_friction(q, v, self.h)
            return q + self.h * v, v

    register_integrator(MyTimeStepping)
    r = _z1_run("my-time-stepping")
    assert calls and r.meta["integrator"] == "my-time-stepping"
    # the same operations as hoctl's time-stepping: the same numbers, to round-off
    np.testing.assert_allclose(r.q, _z1_run("euler").q, rtol=0, atol=1e-12)


def test_registering_bad_integrators(registry):
    with pytest.raises(hoctl.InvalidParameterError, match=r"subclass of hoctl\.sim\.Integrator"):
        register_integrator(object)

    class Clash(Midpoint):
        name = "rk4"

    with pytest.raises(hoctl.InvalidParameterError, match="built-in integrator's name"):
        register_integrator(Clash)

    class Nowhere(Midpoint):
        name = "nowhere"
        with_friction = "midpoint"

    with pytest.raises(hoctl.InvalidParameterError, match="names no registered integrator"):
        register_integrator(Nowhere)
    with pytest.raises(hoctl.InvalidParameterError, match="unknown integrator 'leapfrog'"):
        _z1_run("leapfrog")
