"""One contract over every registered controller."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hoctl
from hoctl.controllers import (
    REGISTRY,
    ControllerParams,
    RefSample,
    available_controllers,
    make_controller,
)
from hoctl.paper import paper_scenario
from hoctl.sim import simulate
from hoctl.trajectories import paper_reference

NAMES = sorted(REGISTRY)


@pytest.fixture(params=NAMES)
def name(request):
    return request.param


def ref_at(t, n=3):
    q, dq, ddq = paper_reference(n)(t)
    return RefSample(q, dq, ddq)


def test_registry_lists_the_paper_controllers():
    assert {"pd", "computed-torque", "smc", "hosmc", "hosmc-nna"} <= set(available_controllers())


def test_unknown_name_lists_the_names(arm):
    with pytest.raises(hoctl.InvalidParameterError, match=r"Available: .*hosmc-nna"):
        make_controller("hosmc-nn", arm)


@pytest.mark.parametrize("batch", [None, 4])
def test_compute_shapes_and_finite(arm, name, batch):
    c = make_controller(name, arm)
    shape = (3,) if batch is None else (batch, 3)
    q = np.full(shape, 0.09)
    dq = np.zeros(shape)
    c.reset(t=0.0, q=q, dq=dq, ref=ref_at(0.0), dt=1e-3)
    for k in range(5):
        tau = c.compute(k * 1e-3, q, dq, ref_at(k * 1e-3))
        assert tau.shape == shape
        assert np.all(np.isfinite(tau))
    for key, value in c.signals().items():
        assert np.all(np.isfinite(value)), key
        assert np.shape(value)[: len(shape)] == shape, key
    assert isinstance(c.params, ControllerParams) and isinstance(c.rebuild_kwargs(), dict)


def test_batch_rows_equal_single_runs(arm, name):
    """A batch of B identical controllers reproduces B single runs (different initial states)."""
    ref = paper_reference()
    q0 = np.array([[0.09, 0.05, -0.02], [0.0, 0.1, 0.03], [-0.05, 0.0, 0.08]])
    batched = simulate(
        arm,
        make_controller(name, arm),
        ref,
        T=0.3,
        q0=q0,
        dq0=np.zeros(3),
        batch=3,
        disturbance="paper",
    )
    for b in range(3):
        single = simulate(
            arm,
            make_controller(name, arm),
            ref,
            T=0.3,
            q0=q0[b],
            dq0=np.zeros(3),
            disturbance="paper",
        )
        assert_allclose(batched.q[:, b], single.q, atol=1e-10, rtol=0)
        assert_allclose(batched.tau[:, b], single.tau, atol=1e-8, rtol=0)


def test_same_knowledge_for_every_controller(arm, name):
    c = make_controller(name, arm, uncertainty="nominal")
    assert c.knowledge.mode == "nominal"
    assert c.knowledge.model is not arm and c.knowledge.model.nv == arm.nv


def test_reset_rejects_bad_period(arm, name):
    c = make_controller(name, arm)
    with pytest.raises(hoctl.InvalidParameterError, match="dt must be > 0"):
        c.reset(t=0.0, q=np.zeros(3), dq=np.zeros(3), ref=ref_at(0.0), dt=0.0)
    with pytest.raises(hoctl.ShapeError):
        c.reset(t=0.0, q=np.zeros(4), dq=np.zeros(4), ref=ref_at(0.0), dt=1e-3)


def test_tracks_the_paper_reference_in_exact_mode(name):
    """Every controller stabilises the paper's arm when it knows the model."""
    result = paper_scenario(T=4.0, uncertainty="exact", controller_params={}).run(name)
    assert not result.diverged
    assert np.abs(result.e[result.t >= 3.0]).max() < 0.02


@pytest.mark.parametrize(
    ("name_", "params", "match"),
    [
        ("smc", {"c": 0.0}, "c must be in"),
        ("smc", {"epsilon": -1.0}, "epsilon must be in"),
        ("hosmc", {"k1": 1.0}, "k1 must be in"),
        ("hosmc", {"k1": 0.0}, "k1 must be in"),
        ("hosmc", {"a1": -2.0}, "a1 must be in"),
        ("hosmc", {"variant": "magic"}, "unknown variant"),
        ("hosmc", {"adapt": "fast"}, "unknown adaptation law"),
        ("hosmc", {"alpha_bounds": (2.0, 1.0)}, "alpha_bounds"),
        ("hosmc-nna", {"gamma": 0.0}, "gamma must be in"),
        ("hosmc-nna", {"width": -0.2}, "width must be > 0"),
        ("hosmc-nna", {"centers": "nowhere"}, "unknown centres preset"),
        ("hosmc-nna", {"W0": np.zeros((3, 5))}, "W0 must have shape"),
        ("hosmc-nna", {"nn_signal": "x"}, "unknown nn_signal"),
        ("pd", {"kp": [1.0, 2.0]}, "kp must be"),
        ("computed-torque", {"kd": np.nan}, "kd must be in"),
        ("smc", {"uncertainty": "psychic"}, "unknown uncertainty mode"),
        ("hosmc", {"a1": True}, "a1 must be a number or an array of numbers"),
        ("smc", {"epsilon": [1.0, False, 2.0]}, "epsilon must be a number or an array of numbers"),
    ],
)
def test_bad_gains(arm, name_, params, match):
    with pytest.raises(hoctl.HoctlError, match=match):
        make_controller(name_, arm, **params)


def test_unknown_parameter_lists_the_accepted_ones(arm):
    with pytest.raises(
        hoctl.InvalidParameterError, match=r"unknown parameter\(s\) \['foo'\].*'gamma'"
    ):
        make_controller("hosmc-nna", arm, foo=1)
    with pytest.raises(hoctl.InvalidParameterError, match="unknown parameter"):
        make_controller("smc", arm, gamma=1.0)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"alpha_bounds": (1.0,)}, "alpha_bounds must be a pair"),
        ({"beta_bounds": 5.0}, "beta_bounds must be a pair"),
        ({"width": [0.1, 0.2]}, "one value per centre"),
        ({"sigma_nominal": "no"}, "sigma_nominal must be true or false"),
    ],
)
def test_badly_shaped_options(arm, params, match):
    with pytest.raises(hoctl.InvalidParameterError, match=match):
        make_controller("hosmc-nna", arm, **params)


@pytest.mark.parametrize("from_file", [False, True])
def test_metadata_rebuilds_the_controller(arm, name, from_file, tmp_path):
    """make_controller(meta["controller"], robot, **meta["params"]) rebuilds the controller of
    any result: re-simulating gives identical arrays (also after save/load through JSON)."""
    from hoctl.sim import SimResult

    scenario = paper_scenario(T=0.5)
    params = {"pd": {"kp": [300.0, 410.0, 200.0]}, "hosmc": {"variant": "sigma", "adapt": "moreno"}}
    first = scenario.run(scenario.controller(name, arm, **params.get(name, {})), robot=arm)
    meta = first.meta
    if from_file:
        meta = SimResult.load(first.save(tmp_path / "r.npz")).meta
    rebuilt = make_controller(meta["controller"], arm, **meta["params"])
    assert type(rebuilt).__name__ == meta["controller_class"]
    again = scenario.run(rebuilt, robot=arm)
    for key in ("q", "dq", "tau", "tau_cmd"):
        np.testing.assert_array_equal(getattr(again, key), getattr(first, key), err_msg=key)
    for key, value in first.signals.items():
        np.testing.assert_array_equal(again.signals[key], value, err_msg=key)


def test_custom_knowledge_is_not_rebuilt_by_name(arm):
    from hoctl.controllers import Knowledge

    ctrl = make_controller(
        "smc", arm, uncertainty=Knowledge(arm.perturbed(mass_scale=0.5), knows_bias=True)
    )
    kwargs = ctrl.rebuild_kwargs()
    assert kwargs["uncertainty"] == "custom"
    with pytest.raises(hoctl.InvalidParameterError, match="pass the Knowledge object"):
        make_controller("smc", arm, **kwargs)


def test_params_are_typed_and_frozen(arm):
    import dataclasses

    c = make_controller("hosmc", arm, a1=[30.0, 40.0, 50.0])
    assert isinstance(c.params, c.Params) and c.params.a1.tolist() == [30.0, 40.0, 50.0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.params.a1 = 1.0
    with pytest.raises(ValueError):
        c.params.a1[0] = 1.0  # read-only array
    p = c.params.replace(adapt="none")
    assert p.adapt == "none" and c.params.adapt == "shtessel"
    with pytest.raises(hoctl.InvalidParameterError, match="unknown parameter"):
        c.params.replace(bogus=1)
    assert make_controller("hosmc", arm, params=p).adaptation.name == "none"
