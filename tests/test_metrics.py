"""Metrics on synthetic results with known values."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hoctl
from hoctl import metrics
from hoctl.sim import SimResult


def make(t, e, tau=None):
    e = np.asarray(e, dtype=float).reshape(len(t), -1)
    n = e.shape[1]
    z = np.zeros_like(e)
    tau = z if tau is None else np.asarray(tau, dtype=float).reshape(len(t), n)
    return SimResult(
        t=t,
        q=e,
        dq=z,
        q_ref=z,
        dq_ref=z,
        ddq_ref=z,
        tau=tau,
        tau_cmd=tau,
        tau_d=z,
        meta={"control_dt": float(t[1] - t[0])},
    )


T = np.linspace(0.0, 4.0, 4001)


def test_constant_error():
    r = make(T, np.full((T.size, 2), 0.2))
    assert_allclose(metrics.rmse(r), 0.2)
    assert_allclose(metrics.iae(r), 0.2 * 4.0)
    assert_allclose(metrics.ise(r), 0.04 * 4.0)
    assert_allclose(metrics.itae(r), 0.2 * 4.0**2 / 2)
    assert_allclose(metrics.max_abs_error(r), 0.2)
    assert np.all(np.isinf(metrics.settling_time(r)))


def test_exponential_error_settling_and_itae():
    e = 0.1 * np.exp(-3.0 * T)
    r = make(T, e)
    ts = metrics.settling_time(r, tol=1e-3)[0]
    assert ts == pytest.approx(np.log(100) / 3.0, abs=1e-3)
    assert metrics.itae(r)[0] == pytest.approx(0.1 / 9.0 * (1 - np.exp(-12) * 13), rel=1e-5)
    assert metrics.overshoot(r)[0] == 0.0
    r2 = make(T, np.where(T > 1, -0.01, 0.1))
    assert metrics.overshoot(r2)[0] == pytest.approx(0.01)


def test_window_restricts_metrics():
    e = np.where(T < 2.0, 1.0, 0.001)
    r = make(T, e)
    assert metrics.max_abs_error(r, 2.0)[0] == pytest.approx(0.001)
    assert metrics.rmse(r, start=2.0)[0] == pytest.approx(0.001)
    with pytest.raises(hoctl.InvalidParameterError, match="fewer than 2 samples"):
        metrics.rmse(r, start=10.0)


def test_total_variation_and_frequency_content():
    smooth = np.sin(2 * np.pi * 0.5 * T)
    chatter = smooth + 0.1 * np.sign(np.sin(2 * np.pi * 100 * T + 0.1))
    rs, rc = make(T, 0 * T, smooth), make(T, 0 * T, chatter)
    # TV rate of sin(2π f t) is 4 A f per second
    assert metrics.tv_rate(rs, start=0.0)[0] == pytest.approx(4 * 0.5, rel=1e-3)
    assert metrics.tv_rate(rc, start=0.0)[0] == pytest.approx(2.0 + 2 * 0.1 * 2 * 100, rel=0.02)
    assert metrics.hf_energy_ratio(rs, start=0.0)[0] < 0.02  # leakage of an unwindowed FFT
    # a 0.1-amplitude square wave on a unit sine: 0.01 / (0.5 + 0.01) of the energy above 5 Hz
    assert metrics.hf_energy_ratio(rc, start=0.0)[0] == pytest.approx(0.01 / 0.51, abs=0.01)
    assert metrics.hf_energy_ratio(make(T, 0 * T, chatter - smooth), start=0.0)[0] > 0.99
    assert metrics.sign_change_rate(rs, start=0.0)[0] == pytest.approx(1.0, abs=0.3)
    assert metrics.sign_change_rate(rc, start=0.0)[0] > 100
    assert metrics.mean_squared_derivative(rc)[0] > 100 * metrics.mean_squared_derivative(rs)[0]


def test_control_effort():
    r = make(T, 0 * T, np.full(T.size, 3.0))
    assert_allclose(metrics.control_effort(r), 9.0 * 4.0)


def test_batched_results_give_per_run_values():
    e = np.stack([np.full(T.size, 0.1), np.full(T.size, 0.3)], axis=1)[:, :, None]  # (K, 2, 1)
    z = np.zeros_like(e)
    zr = np.zeros((T.size, 1))
    r = SimResult(t=T, q=e, dq=z, q_ref=zr, dq_ref=zr, ddq_ref=zr, tau=z, tau_cmd=z, tau_d=zr)
    assert metrics.rmse(r).shape == (2, 1)
    assert_allclose(metrics.rmse(r)[:, 0], [0.1, 0.3])


def test_summary_has_every_metric():
    s = metrics.summary(make(T, 0.01 * np.exp(-T)))
    for key in (
        "rmse",
        "iae",
        "itae",
        "max_error_late",
        "settling_time",
        "tv_rate_late",
        "effort",
        "dt",
    ):
        assert key in s


def test_convergence_time_known_answers():
    x = np.stack([0.1 * np.exp(-2.0 * T), np.full(T.size, 0.01), 0.1 * np.cos(T)], axis=1)
    ct = metrics.convergence_time(T, x, [0.05, 0.05, 0.07])  # a band per column
    assert ct[0] == pytest.approx(np.log(2.0) / 2.0, abs=1e-3)  # 0.1 e^{-2t} = 0.05
    assert ct[1] == 0.0  # always inside: the first instant
    # |0.1 cos t| <= 0.07 on [acos 0.7, π − acos 0.7] and from π + acos 0.7 to the end (4 s)
    assert ct[2] == pytest.approx(np.pi + np.arccos(0.7), abs=1e-3)
    assert np.isinf(metrics.convergence_time(T, x, 0.05)[2])  # |0.1 cos 4| = 0.065: outside
    assert np.isinf(metrics.convergence_time(T, np.where(T > 3.999, 1.0, 0.0), 0.5))
    nan = np.where(T > 3.0, np.nan, 0.0)
    assert np.isinf(metrics.convergence_time(T, nan, 0.5))  # NaN is never inside
    with pytest.raises(hoctl.InvalidParameterError, match="band must be > 0"):
        metrics.convergence_time(T, x, 0.0)


def test_overshoot_of_an_error_that_swings_through_zero():
    r = make(T, np.stack([0.09 * np.cos(T), -0.05 * np.cos(2 * T)], axis=1))
    assert_allclose(metrics.overshoot(r), [0.09, 0.05], rtol=1e-6)  # cos reaches −1 on [0, 4]


def test_input_convergence_time_against_the_reference_torque():
    from dataclasses import replace

    sc = hoctl.paper_scenario(T=2.0)
    robot = sc.load_robot()
    res = sc.run("hosmc-nna", robot)
    ref = metrics.reference_torque(res, robot)
    # on the reference, at rest on it, the torque is exactly the inverse dynamics plus τ_d
    k = 700
    expected = robot.inverse_dynamics(res.q_ref[k], res.dq_ref[k], res.ddq_ref[k]) + res.tau_d[k]
    assert_allclose(ref[k], expected, rtol=1e-12, atol=1e-12)
    # a torque that deviates by A e^{−t/τ₀}: it enters the 5 % band at τ₀ ln(A / (0.05 · scale))
    scale = float(np.max(np.abs(ref)))
    A, tau0 = 10.0, 0.3
    fake = replace(res, tau=ref + A * np.exp(-res.t / tau0)[:, None])
    expected_t = tau0 * np.log(A / (0.05 * scale))
    assert_allclose(metrics.input_convergence_time(fake, robot), expected_t, atol=1e-3)
    chattering = replace(res, tau=ref + 5.0 * np.sign(np.sin(500 * res.t))[:, None])
    assert np.all(np.isinf(metrics.input_convergence_time(chattering, robot)))
    with pytest.raises(hoctl.InvalidParameterError, match="band must be > 0"):
        metrics.input_convergence_time(res, robot, band=-1.0)
