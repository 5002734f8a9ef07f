"""The compiled loop gives exactly the NumPy loop's numbers: trajectories, torques, signals,
saturation counts and divergence, for every controller that has a kernel, on the paper's arm and
on a 7-joint arm; a controller without a kernel (or a subclass with its own law) runs the NumPy
loop unchanged."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import hoctl
from hoctl.controllers import SMC
from hoctl.paper import paper_scenario
from hoctl.scenario import Scenario
from hoctl.sim.compiled import compiled_plan

pytest.importorskip("numba")

FIELDS = ("t", "q", "dq", "q_ref", "tau", "tau_cmd")

#: (controller, parameters): every law with a kernel, and its options.
LAWS = [
    ("pd", {}),
    ("pd", {"soft_start": 0.5, "kp0": 10.0, "kd0": 2.0}),
    ("computed-torque", {}),
    ("computed-torque", {"soft_start": 0.3}),
    ("smc", {}),
    ("smc", {"boundary_layer": 0.05}),
    ("smc", {"boundary_layer": [0.0, 0.05, 0.1]}),
    ("hosmc", {}),
    ("hosmc", {"variant": "sigma", "sigma_nominal": True}),
    ("hosmc", {"variant": "literal", "adapt": "moreno"}),
    ("hosmc", {"adapt": "none"}),
    ("hosmc", {"k1": 0.6}),
    ("hosmc", {"k1": [0.4, 0.5, 0.7]}),
    ("hosmc-nna", {}),
    ("hosmc-nna", {"variant": "sigma"}),
    ("hosmc-nna", {"variant": "literal"}),
    ("hosmc-nna", {"adapt": "moreno"}),
    ("hosmc-nna", {"adapt": "none", "nn_signal": "E"}),
    ("hosmc-nna", {"weight_bound": 0.5, "width_factor": "2b2"}),
    ("hosmc-nna", {"centers": "liu", "leakage": 0.0}),
    ("hosmc-nna", {"input_scale": [0.05, 0.2]}),
    ("hosmc-nna", {"k1": [0.7, 0.6, 0.5]}),
    ("hosmc-nn-ipso", {}),
    ("hosmc-nn-pso", {}),
]


def _assert_same(a, b):
    for key in FIELDS:
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert a.signals.keys() == b.signals.keys()
    for key in a.signals:
        np.testing.assert_array_equal(a.signals[key], b.signals[key], err_msg=key)
    np.testing.assert_array_equal(a.saturated_fraction, b.saturated_fraction)
    assert np.array_equal(a.diverged, b.diverged) and a.message == b.message
    np.testing.assert_array_equal(a.diverged_at, b.diverged_at)


def _controller(scenario, robot, name, params=None):
    """The scenario's controller ``name``, with ``params`` changed."""
    controller = scenario.controller(name, robot)
    if not params:
        return controller
    return hoctl.make_controller(name, robot, **{**controller.rebuild_kwargs(), **params})


def _both(scenario, robot, name, params=None, **kwargs):
    return [
        scenario.run(_controller(scenario, robot, name, params), robot, compiled=c, **kwargs)
        for c in (False, True)
    ]


@pytest.fixture(scope="module")
def paper():
    return paper_scenario(T=2.0)


@pytest.fixture(scope="module")
def panda_scenario(panda7):
    return Scenario.for_robot(panda7, T=2.0)


def _fit(params, n):
    return {
        k: (v + [v[-1]] * (n - len(v)))[:n] if isinstance(v, list) and k != "input_scale" else v
        for k, v in params.items()
    }


@pytest.mark.parametrize(("name", "params"), LAWS)
def test_paper_arm_identical(arm, paper, name, params):
    numpy_run, compiled_run = _both(paper, arm, name, params)
    _assert_same(numpy_run, compiled_run)


@pytest.mark.slow  # the any-arm matrix: the paper's arm above covers every law in the default run
@pytest.mark.parametrize(("name", "params"), [law for law in LAWS if "-nn-" not in law[0]])
def test_seven_joint_arm_identical(panda7, panda_scenario, name, params):
    """(The shipped tuned weights are the paper arm's: they refuse a 7-joint arm.)"""
    numpy_run, compiled_run = _both(panda_scenario, panda7, name, _fit(params, 7))
    _assert_same(numpy_run, compiled_run)


@pytest.mark.parametrize("name", ["pd", "computed-torque", "smc", "hosmc", "hosmc-nna"])
@pytest.mark.parametrize(
    "kwargs",
    [
        {"integrator": "euler"},
        {"control_dt": 5e-3},  # a control period of five plant steps
        {"max_error": 2e-3},  # diverges: flagged at the same step, same message
        {"saturate": False},
    ],
    ids=["euler", "zoh-5", "diverges", "no-saturation"],
)
def test_run_options_identical(arm, paper, name, kwargs):
    numpy_run, compiled_run = _both(paper, arm, name, **kwargs)
    _assert_same(numpy_run, compiled_run)
    if "max_error" in kwargs:
        assert numpy_run.diverged and compiled_run.t.size == numpy_run.t.size


def test_saturation_identical(arm, paper):
    numpy_run, compiled_run = _both(paper, arm, "pd", {"kp": 5e4, "kd": 2e3})
    assert np.max(numpy_run.saturated_fraction) > 0.0  # the limits were hit
    _assert_same(numpy_run, compiled_run)


def test_a_state_that_becomes_non_finite_is_flagged_at_the_same_step(arm, paper):
    """An unsaturated gain of 1e12 sends the state to infinity in three steps."""
    numpy_run, compiled_run = _both(
        paper, arm, "pd", {"kp": 1e12, "kd": 1e3}, saturate=False, max_error=1e300
    )
    assert numpy_run.diverged and "non-finite state" in numpy_run.message
    assert numpy_run.t.size == 3
    _assert_same(numpy_run, compiled_run)


@pytest.mark.parametrize("name", ["pd", "hosmc-nna"])
def test_without_views_of_pinocchio_data_the_loop_gives_the_same_numbers(
    arm, paper, name, monkeypatch
):
    """Where Pinocchio's results are not views of its ``Data`` the loop takes them as returned."""
    import pinocchio as pin

    from hoctl.robot import views
    from hoctl.sim import pinocchio_compiled

    assert views.live_view(lambda: np.zeros(2), np.zeros((1, 2))) is None  # a copy
    q, v, tau = np.full(arm.nv, 0.1), np.zeros(arm.nv), np.ones(arm.nv)
    live = arm.data.ddq.reshape(1, arm.nv)  # what the loop reads by default: a view
    assert views.live_view(lambda: pin.aba(arm.model, arm.data, q, v, tau), live) is live
    # the plant's ABA and the controller's RNEA both taken as returned
    monkeypatch.setattr(views, "live_view", lambda call, view: None)
    monkeypatch.setattr(pinocchio_compiled, "live_view", lambda call, view: None)
    numpy_run, compiled_run = _both(paper, arm, name)
    _assert_same(numpy_run, compiled_run)


def test_the_compiled_loop_is_used_only_where_it_applies(arm, paper):
    from hoctl.sim import simulate as sim_mod  # noqa: F401 - the module under test

    for name in ("pd", "computed-torque", "smc", "hosmc", "hosmc-nna", "hosmc-nn-ipso"):
        assert compiled_plan(_setup_for(arm, paper, name)) is not None, name
        assert compiled_plan(_setup_for(arm, paper, name, batch=2)) is not None, name

    class MySMC(SMC):  # a user's law on top of SMC: its own compute must run
        def compute(self, t, q, dq, ref):
            return 0.5 * super().compute(t, q, dq, ref)

    setup = _setup_for(arm, paper, MySMC(arm, uncertainty="paper"))
    assert compiled_plan(setup) is None
    mine = paper.run(MySMC(arm, uncertainty="paper"), arm)
    plain = paper.run(SMC(arm, uncertainty="paper"), arm)
    assert not np.array_equal(mine.tau_cmd, plain.tau_cmd)


def test_environment_variable_forces_the_numpy_loop(arm, paper, monkeypatch):
    import hoctl.sim.compiled as compiled_mod

    def refuse(*a, **k):
        raise AssertionError("the compiled loop ran")

    monkeypatch.setattr(compiled_mod, "run_compiled", refuse)
    monkeypatch.setenv("HOCTL_COMPILED", "0")
    paper.run("smc", arm)  # the NumPy loop
    monkeypatch.setenv("HOCTL_COMPILED", "1")
    with pytest.raises(AssertionError, match="compiled loop ran"):
        paper.run("smc", arm)
    paper.run("smc", arm, compiled=False)


def _setup_for(robot, scenario, controller, batch=None):
    from hoctl.sim import PinocchioPlant
    from hoctl.sim.simulate import _setup

    if isinstance(controller, str):
        controller = scenario.controller(controller, robot)
    ref = scenario.build_reference(robot)
    q0, dq0 = scenario.initial_state(robot, ref)
    if batch:
        q0, dq0 = np.tile(q0, (batch, 1)), np.tile(dq0, (batch, 1))
    return _setup(
        PinocchioPlant(robot, friction="none"), controller, ref, T=scenario.T, dt=scenario.dt,
        control_dt=None, disturbance=None, q0=q0, dq0=dq0, batch=batch, saturate=True,
        noise=None, rng=None, max_error=None, on_divergence="flag", record_signals=True,
        meta=None, check_limits=True,
    )  # fmt: skip


@pytest.mark.parametrize("batch", [None, 4])
@pytest.mark.parametrize("params", [{}, {"k1": [0.4, 0.5, 0.7]}], ids=["default", "k1-per-joint"])
def test_the_law_calls_numpys_loops_from_its_kernel_or_numpy_itself_alike(
    arm, paper, monkeypatch, batch, params
):
    """HOSMC-NNA's power and exp: NumPy's loops called from the fused kernel, or the ufuncs
    called from the loop between two kernels (when the loops cannot be planned) — the NumPy
    law's numbers either way."""
    import hoctl._numpy_loops as nl
    import hoctl.sim.compiled as compiled_mod

    used = []
    law_of = compiled_mod._law

    def spy(law, record):
        parts = law_of(law, record)
        used.append(parts[0].__name__)
        return parts

    monkeypatch.setattr(compiled_mod, "_law", spy)
    runs = (
        _batch(paper, arm, "hosmc-nna", params) if batch else _both(paper, arm, "hosmc-nna", params)
    )
    monkeypatch.setattr(nl, "plan", lambda calls: None)
    separate = _batch(paper, arm, "hosmc-nna", params)[1] if batch else _both(
        paper, arm, "hosmc-nna", params)[1]  # fmt: skip
    assert used == ["hosmc_fused", "hosmc"]
    _assert_same(runs[0], runs[1])
    _assert_same(runs[0], separate)


# ---------------------------------------------------------------- batches (tests/test_compiled_batch.py)
def _batch(scenario, robot, name, params=None, B=4, **kwargs):
    ref = scenario.build_reference(robot)
    q0, _ = scenario.initial_state(robot, ref)
    Q0 = np.tile(q0, (B, 1)) + np.linspace(-0.02, 0.02, B)[:, None]
    return [
        scenario.run(
            _controller(scenario, robot, name, params),
            robot,
            batch=B,
            q0=Q0,
            dq0=np.zeros_like(Q0),
            compiled=compiled,
            **kwargs,
        )
        for compiled in (False, True)
    ]


# ---------------------------------------------------------------- whole workflows
def test_paper_metrics_identical(arm):
    """The reproduction's numbers: the paper scenario's four controllers, 10 s, every metric."""
    from hoctl import metrics
    from hoctl.paper import PAPER_CONTROLLERS

    scenario = paper_scenario()
    for name in PAPER_CONTROLLERS:
        fast = metrics.summary(scenario.run(name, arm, compiled=True))
        slow = metrics.summary(scenario.run(name, arm, compiled=False))
        assert fast.keys() == slow.keys()
        for key in fast:
            np.testing.assert_array_equal(fast[key], slow[key], err_msg=f"{name} {key}")


def test_a_user_written_controller_runs_unchanged_single_and_batched(arm, paper):
    """examples/custom_controller.py's PID: no kernel, the NumPy loop, the same as before."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "custom_controller.py"
    spec = importlib.util.spec_from_file_location("custom_controller", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    pid = module.PIDGravity(arm, uncertainty="exact")
    setup = _setup_for(arm, paper, pid)
    assert compiled_plan(setup) is None
    single = paper.run(module.PIDGravity(arm, uncertainty="exact"), arm)
    assert not single.diverged and np.isfinite(single.tau).all()
    ref = paper.build_reference(arm)
    q0, _ = paper.initial_state(arm, ref)
    batch = paper.run(
        module.PIDGravity(arm, uncertainty="exact"), arm, batch=2, q0=np.tile(q0, (2, 1))
    )
    # (the batched Pinocchio calls differ from the plain ones in the last bits)
    np.testing.assert_allclose(batch.q[:, 0], single.q, rtol=1e-9, atol=1e-12)


def test_a_users_law_with_its_own_kernel_runs_compiled(arm, monkeypatch):
    """A law and its kernel in their own file (tests/data/damped_law.py), hoctl untouched: the
    compiled loop runs the kernel the LawKernel names and gives its compute's numbers."""
    import importlib
    from pathlib import Path

    from hoctl.sim.compiled import has_own_kernel

    monkeypatch.syspath_prepend(str(Path(__file__).parent / "data"))
    module = importlib.import_module("damped_law")  # an importable module: Numba caches it
    paper = paper_scenario(T=0.5)
    ctrl = module.Damped(arm, uncertainty="exact")
    assert has_own_kernel(ctrl)
    a, b = (paper.run(ctrl, arm, compiled=c) for c in (True, False))
    _assert_same(a, b)
    assert np.abs(a.signals["a"]).max() > 0


def test_the_hosmc_kernel_works_on_its_own_named_records(arm):
    """The kernel's parameters, scalars and states are named fields of records; the controller's
    own states are seeds, not views the kernel advances."""
    from hoctl.controllers.base import RefSample

    ctrl = hoctl.make_controller("hosmc-nna", arm, uncertainty="paper", a1=[30.0, 40.0, 50.0])
    q0 = np.array([0.1, -0.05, 0.02])
    ctrl.reset(t=0.0, q=q0, dq=np.zeros(3), ref=RefSample(np.zeros(3), np.zeros(3), np.zeros(3)),
               dt=1e-3)  # fmt: skip
    law = ctrl.kernel(20, True)
    G, C, S, W, _, _, L, _ = law.args
    assert {"a1", "a2", "lam", "gamma_alpha", "dead_zone", "gamma", "leakage"} <= set(G.dtype.names)
    np.testing.assert_array_equal(G[0]["a1"], [[30.0, 40.0, 50.0]])
    assert C[0]["ism"] and C[0]["shtessel"] and not (C[0]["linear_surface"] or C[0]["moreno"])
    assert C[0]["dt"] == 1e-3 and C[0]["network"] and C[0]["learn_sigma"]
    assert {"ds0", "z", "u_ast", "alpha", "beta", "pe", "pde"} <= set(S.dtype.names)
    np.testing.assert_array_equal(S[0]["alpha"][0], ctrl.kernel_states()[1])
    for state in (*ctrl.kernel_states(), ctrl.W, *ctrl.surface.kernel_states().values()):
        assert not any(np.shares_memory(state, x) for x in (S, W, L))
    assert set(law.logs) == {"sigma", "alpha", "beta", "u_ast", "u_nom", "fhat", "W_norm", "W"}
    assert all(x.flags.c_contiguous for _, ins, out in law.ufuncs for x in (*ins[:1], out))
