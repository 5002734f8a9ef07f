"""The closed-loop simulator: integration accuracy, ZOH, disturbance, saturation, noise,
divergence, batches, I/O and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hoctl
from hoctl.controllers import Controller, make_controller
from hoctl.sim import DivergenceError, SimResult, simulate
from hoctl.trajectories import Constant, Sinusoid, paper_reference


class Torque(Controller):
    """Open loop: a fixed torque (counts its calls)."""

    name = "test-torque"

    def __init__(self, model, tau=0.0, gravity=False):
        super().__init__(model, uncertainty="exact")
        self.tau, self.gravity, self.calls = tau, gravity, 0

    def compute(self, t, q, dq, ref):
        self.calls += 1
        out = np.broadcast_to(np.asarray(self.tau, dtype=float), q.shape).copy()
        return out + (self.knowledge.gravity(q) if self.gravity else 0.0)


def energy(robot, q, dq):
    import pinocchio as pin

    m, d = robot.model, robot.data
    kin = 0.5 * dq @ robot.mass_matrix(q) @ dq
    return kin + pin.computePotentialEnergy(m, d, q)


@pytest.mark.parametrize(("integrator", "tol"), [("rk4", 1e-8), ("euler", 5e-2)])
def test_free_motion_conserves_energy(arm, integrator, tol):
    q0, dq0 = np.array([0.0, 0.3, -0.5]), np.array([1.0, 0.0, 0.5])
    r = simulate(
        arm,
        Torque(arm),
        Constant(np.zeros(3)),
        T=2.0,
        dt=1e-3,
        q0=q0,
        dq0=dq0,
        integrator=integrator,
        max_error=100.0,
    )
    E = np.array([energy(arm, q, v) for q, v in zip(r.q, r.dq, strict=True)])
    assert np.abs(E - E[0]).max() <= tol * max(1.0, abs(E[0]))


def test_rk4_converges_at_fourth_order(arm):
    q0 = np.array([0.0, 0.3, -0.5])
    kw = {"T": 1.0, "q0": q0, "dq0": np.array([1.0, 0.0, 0.5]), "max_error": 100.0}
    ref = Constant(np.zeros(3))
    fine = simulate(arm, Torque(arm), ref, dt=1e-4, control_dt=4e-3, **kw).q[-1]
    e1 = np.abs(simulate(arm, Torque(arm), ref, dt=4e-3, control_dt=4e-3, **kw).q[-1] - fine).max()
    e2 = np.abs(simulate(arm, Torque(arm), ref, dt=2e-3, control_dt=4e-3, **kw).q[-1] - fine).max()
    assert 10 < e1 / e2 < 24  # 2⁴ = 16


def test_gravity_compensation_holds_still(arm):
    q0 = np.array([0.2, 0.4, -0.3])
    r = simulate(arm, Torque(arm, gravity=True), Constant(q0), T=1.0, q0=q0, dq0=np.zeros(3))
    assert_allclose(r.q[-1], q0, atol=1e-10)


def test_zero_order_hold_calls_controller_once_per_period(arm):
    c = Torque(arm)
    r = simulate(arm, c, Constant(np.zeros(3)), T=1.0, dt=1e-3, control_dt=5e-3, max_error=100.0)
    assert c.calls == 201 == r.t.size
    assert_allclose(np.diff(r.t), 5e-3)


def test_disturbance_enters_the_plant(arm):
    q0 = np.zeros(3)
    gravity = Torque(arm, gravity=True)
    r = simulate(arm, gravity, Constant(q0), T=1.0, q0=q0, dq0=np.zeros(3), disturbance="paper")
    assert_allclose(r.tau_d, 0.5 * np.sin(r.t)[:, None] * np.ones(3), atol=1e-12)
    # τ_d = +0.5 sin t opposes the torque: the arm accelerates along −τ_d
    assert np.all(r.q[-1] < -1e-4)
    const = simulate(
        arm,
        Torque(arm, gravity=True),
        Constant(q0),
        T=0.5,
        q0=q0,
        dq0=np.zeros(3),
        disturbance=np.array([0.0, 0.0, 0.1]),
    )
    assert const.q[-1][2] < 0 and abs(const.q[-1][0]) < 1e-12


def test_saturation_is_applied_and_reported(arm):
    r = simulate(
        arm, Torque(arm, tau=[500.0, 0.0, -900.0]), Constant(np.zeros(3)), T=0.05, max_error=100.0
    )
    assert np.all(np.abs(r.tau) <= arm.effort_limits + 1e-12)
    assert_allclose(r.tau[0], [150.0, 0.0, -150.0])
    assert_allclose(r.tau_cmd[0], [500.0, 0.0, -900.0])
    assert r.saturated and r.saturated_fraction[0] == 1.0 and r.saturated_fraction[1] == 0.0
    assert "saturated" in r.message and "joint1" in r.message
    free = simulate(
        arm,
        Torque(arm, tau=[500.0, 0.0, 0.0]),
        Constant(np.zeros(3)),
        T=0.05,
        max_error=100.0,
        saturate=False,
    )
    assert free.tau[0][0] == 500.0 and not free.saturated


def test_measurement_noise_is_seeded(arm):
    kw = {"T": 0.5, "noise": (1e-4, 1e-3), "disturbance": "paper"}
    c = lambda: make_controller("computed-torque", arm, uncertainty="exact")  # noqa: E731
    a = simulate(arm, c(), paper_reference(), rng=5, **kw)
    b = simulate(arm, c(), paper_reference(), rng=5, **kw)
    d = simulate(arm, c(), paper_reference(), rng=6, **kw)
    assert_allclose(a.q, b.q, rtol=0, atol=0)
    assert not np.allclose(a.tau, d.tau)
    with pytest.raises(hoctl.InvalidParameterError, match="rng"):
        simulate(arm, c(), paper_reference(), T=0.1, noise=(1e-4, 0.0))


def test_divergence_is_flagged_not_nan(arm):
    # SMC in the paper mode with a switching gain far below the unknown gravity: the arm falls
    smc = make_controller("smc", arm, epsilon=0.05)
    r = simulate(arm, smc, paper_reference(), T=10.0, disturbance="paper")
    assert r.diverged and np.isfinite(r.diverged_at) and r.t[-1] < 10.0
    assert "diverged" in r.message
    for arr in (r.q, r.dq, r.tau, r.tau_cmd):
        assert np.all(np.isfinite(arr))
    with pytest.raises(DivergenceError, match="diverged") as info:
        simulate(
            arm,
            make_controller("smc", arm, epsilon=0.05),
            paper_reference(),
            T=10.0,
            on_divergence="raise",
        )
    assert info.value.result is not None and info.value.result.diverged


def test_numerical_blow_up_is_flagged(arm):
    # huge gains at a coarse step make the discrete loop explode
    ct = make_controller("computed-torque", arm, kp=1e7, kd=1e4, uncertainty="exact")
    r = simulate(arm, ct, paper_reference(), T=1.0, dt=1e-2, q0=np.full(3, 0.09), saturate=False)
    assert r.diverged
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.tau))


def test_batch_freezes_only_the_diverged_runs(arm):
    eps = np.array([[0.05, 0.05, 0.05], [5.0, 5.0, 5.0]])  # (B, n): run 0 diverges
    smc = make_controller("smc", arm, epsilon=eps)
    r = simulate(
        arm, smc, paper_reference(), T=5.0, batch=2, q0=np.full(3, 0.09), disturbance="paper"
    )
    assert r.diverged.tolist() == [True, False]
    assert np.isfinite(r.diverged_at[0]) and np.isnan(r.diverged_at[1])
    assert np.all(np.isfinite(r.q))
    assert np.abs(r.select(1).e[-1]).max() < 1e-3


def test_plant_model_mismatch(arm):
    heavy_plant = arm.perturbed(mass_scale=1.3, payload=1.0)
    ct = make_controller("computed-torque", arm, uncertainty="exact")  # believes the nominal arm
    r_mismatch = simulate(heavy_plant, ct, paper_reference(), T=3.0)
    r_match = simulate(
        arm, make_controller("computed-torque", arm, uncertainty="exact"), paper_reference(), T=3.0
    )
    assert np.abs(r_mismatch.e[-1000:]).max() > 10 * np.abs(r_match.e[-1000:]).max()


def test_save_load_roundtrip(arm, tmp_path):
    r = simulate(
        arm,
        make_controller("hosmc-nna", arm),
        paper_reference(),
        T=0.2,
        disturbance="paper",
        q0=np.full(3, 0.09),
    )
    path = r.save(tmp_path / "run.npz")
    assert path.is_file() and not list(tmp_path.glob(".*tmp"))
    back = SimResult.load(path)
    assert_allclose(back.q, r.q)
    assert_allclose(back.signals["W"], r.signals["W"])
    assert back.meta["controller"] == "hosmc-nna" and back.meta["params"]["a1"] == 40.0
    assert back.diverged is False and back.message == r.message
    with pytest.raises(hoctl.HoctlError, match="does not exist"):
        SimResult.load(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(hoctl.HoctlError, match="not a readable hoctl simulation result"):
        SimResult.load(bad)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"T": 0.0}, "T must be > 0"),
        ({"T": -1.0}, "T must be > 0"),
        ({"T": 1.0, "dt": 0.0}, "dt must be > 0"),
        ({"T": 1.0, "dt": -1e-3}, "dt must be > 0"),
        ({"T": 1.0, "dt": 1e-3, "control_dt": 1.5e-3}, "multiple of dt"),
        ({"T": 1.0, "integrator": "verlet"}, "unknown integrator"),
        ({"T": 1.0, "q0": np.zeros(2)}, "q0 must have shape"),
        ({"T": 1.0, "q0": np.zeros((2, 3))}, "pass batch="),
        ({"T": 1.0, "batch": 0}, "batch must be"),
        ({"T": 1.0, "on_divergence": "ignore"}, "on_divergence"),
        ({"T": 1.0, "disturbance": "storm"}, "unknown disturbance"),
    ],
)
def test_bad_simulation_input(arm, kwargs, match):
    with pytest.raises(hoctl.HoctlError, match=match):
        simulate(arm, make_controller("pd", arm), paper_reference(), **kwargs)


def test_reference_of_wrong_size(arm):
    with pytest.raises(hoctl.ShapeError, match="reference has 2 joints"):
        simulate(arm, make_controller("pd", arm), Sinusoid(0.1, 1.0, n=2), T=1.0)


def test_controller_for_another_robot(arm, ur5):
    with pytest.raises(hoctl.ShapeError, match="built for 6 joints"):
        simulate(arm, make_controller("pd", ur5), paper_reference(), T=1.0)


def test_horizon_must_be_whole_control_periods(arm):
    with pytest.raises(hoctl.InvalidParameterError, match="whole number of control periods"):
        simulate(
            arm, make_controller("pd", arm), paper_reference(), T=0.05, dt=0.01, control_dt=0.02
        )
    r = simulate(
        arm, make_controller("pd", arm), paper_reference(), T=0.04, dt=0.01, control_dt=0.02
    )
    assert r.t[-1] == pytest.approx(r.meta["T"])


def test_batched_gains_in_a_single_run_are_a_shape_error(arm):
    c = make_controller("hosmc", arm, a1=np.full((2, 3), 40.0))
    with pytest.raises(hoctl.ShapeError, match=r"batch=B"):
        simulate(arm, c, paper_reference(), T=0.1)
    with pytest.raises(hoctl.ShapeError, match=r"batch=B"):
        simulate(arm, c, paper_reference(), T=0.1, batch=3)
    ok = simulate(arm, c, paper_reference(), T=0.1, batch=2)
    assert ok.q.shape == (101, 2, 3)
