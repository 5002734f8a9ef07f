"""hoctl.ControllerStep: a controller one control period at a time in a loop hoctl does not own.
Driven by one's own loop over hoctl's plant, it gives hoctl.simulate's run to 1e-12, for every
registered controller, compiled law or not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hoctl
from hoctl.controllers import REGISTRY, ControllerStep, make_controller
from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.sim import PinocchioPlant, simulate
from hoctl.trajectories import paper_reference

CORPUS = Path(__file__).parent / "data" / "real_urdfs"


def own_loop(robot, controller, reference, q0, T, dt, compiled, friction="urdf"):
    """The plant stepped by hand, the controller called through a ControllerStep."""
    plant = PinocchioPlant(robot, friction=friction)
    n = robot.nv
    plant.reset(q0, np.zeros(n))
    step = ControllerStep(controller, reference, dt=dt, compiled=compiled)
    step.reset(q0, np.zeros(n))
    K = round(T / dt)
    Q, TAU = [q0.copy()], []
    td = np.zeros((3, n))
    for k in range(K):
        q, dq = plant.state
        tau = step.step(k * dt, q, dq).copy()
        TAU.append(tau)
        plant.step(dt, tau, td)
        Q.append(plant.state[0].copy())
    return np.array(Q), np.array(TAU), step


@pytest.mark.parametrize("compiled", [None, False])
@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_own_loop_equals_simulate(arm, name, compiled):
    ref = paper_reference()
    q0 = ref(0.0)[0] + 0.09
    res = simulate(
        arm, make_controller(name, arm), ref, T=0.5, q0=q0, dq0=np.zeros(3), compiled=compiled
    )
    Q, TAU, step = own_loop(arm, make_controller(name, arm), ref, q0, 0.5, 1e-3, compiled)
    np.testing.assert_allclose(Q, res.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(TAU, res.tau[:-1], rtol=0, atol=1e-9)
    if compiled is False:
        assert not step.compiled


def test_own_loop_with_known_friction_equals_simulate():
    xarm = hoctl.load_robot(str(CORPUS / "xarm7_gripper.urdf"), check_meshes="none")
    sc = hoctl.Scenario.for_robot(xarm, T=0.5, disturbance="none")
    ref = sc.build_reference(xarm)
    q0, _ = sc.initial_state(xarm, ref)
    res = sc.run("hosmc-nna", xarm)
    Q, _, step = own_loop(xarm, sc.controller("hosmc-nna", xarm), ref, q0, 0.5, sc.dt, None)
    assert step.compiled and step.controller.knowledge.friction is not None
    np.testing.assert_allclose(Q, res.q, rtol=0, atol=1e-12)


def test_reset_restarts_the_controller_states(arm):
    ref = paper_reference()
    q0 = ref(0.0)[0] + 0.05
    step = ControllerStep(make_controller("hosmc-nna", arm), ref, dt=1e-3)
    runs = []
    for _ in range(2):
        step.reset(q0, np.zeros(3))
        runs.append([step.step(k * 1e-3, q0, np.zeros(3)).copy() for k in range(50)])
    np.testing.assert_array_equal(runs[0], runs[1])
    assert step.steps == 50


def test_the_torque_is_one_buffer_saturated_at_the_limits(arm):
    ref = paper_reference()
    step = ControllerStep(make_controller("pd", arm, kp=1e6), ref, dt=1e-3)
    step.reset(ref(0.0)[0], np.zeros(3))
    a = step.step(0.0, ref(0.0)[0] + 1.0, np.zeros(3))
    b = step.step(1e-3, ref(0.0)[0] - 1.0, np.zeros(3))
    assert a is b  # rewritten in place
    np.testing.assert_array_equal(np.abs(b), arm.effort_limits)
    free = ControllerStep(make_controller("pd", arm, kp=1e6), ref, dt=1e-3, saturate=False)
    free.reset(ref(0.0)[0], np.zeros(3))
    assert np.abs(free.step(0.0, ref(0.0)[0] + 1.0, np.zeros(3))).max() > 1e5


def test_the_reference_is_sampled_on_the_loop_grid(arm):
    ref = paper_reference()
    q0 = ref(0.0)[0]
    exact = ControllerStep(make_controller("computed-torque", arm), ref, dt=1e-3)
    jitter = ControllerStep(make_controller("computed-torque", arm), ref, dt=1e-3)
    exact.reset(q0, np.zeros(3), t0=2.0)
    jitter.reset(q0, np.zeros(3), t0=2.0)
    for k in range(5000):  # past one chunk of samples
        t = 2.0 + k * 1e-3
        a = exact.step(t, q0, np.zeros(3)).copy()
        b = jitter.step(t + 3e-4, q0, np.zeros(3))
        np.testing.assert_array_equal(a, b)
    with pytest.raises(InvalidParameterError, match="before the reset"):
        exact.step(1.0, q0, np.zeros(3))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"dt": 0.0}, InvalidParameterError, "dt must be > 0"),
        ({"dt": "fast"}, InvalidParameterError, "dt must be a number"),
        ({"dt": 1e-3, "effort_limits": [1.0, 2.0]}, ShapeError, "effort_limits"),
    ],
)
def test_bad_arguments_are_refused(arm, kwargs, error, match):
    with pytest.raises(error, match=match):
        ControllerStep(make_controller("pd", arm), paper_reference(), **kwargs)


def test_bad_objects_and_states_are_refused(arm, ur5):
    with pytest.raises(InvalidParameterError, match="needs a hoctl Controller"):
        ControllerStep(object(), paper_reference(), dt=1e-3)
    with pytest.raises(InvalidParameterError, match="must be a hoctl Reference"):
        ControllerStep(make_controller("pd", arm), np.zeros(3), dt=1e-3)
    with pytest.raises(hoctl.HoctlError):
        ControllerStep(make_controller("pd", ur5), paper_reference(), dt=1e-3)  # 6 vs 3 joints
    step = ControllerStep(make_controller("pd", arm), paper_reference(), dt=1e-3)
    with pytest.raises(ShapeError, match=r"must be \(3,\)"):
        step.reset(np.zeros(6), np.zeros(6))
    with pytest.raises(ShapeError, match="finite"):
        step.reset(np.full(3, np.nan), np.zeros(3))
