"""Reference trajectories: derivatives consistent, boundary conditions, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hoctl
from hoctl.trajectories import (
    Constant,
    FunctionReference,
    Quintic,
    Sinusoid,
    ViaPoints,
    paper_reference,
)

REFS = {
    "paper": paper_reference(3),
    "sinusoid": Sinusoid([0.1, 0.2], [1.0, 2.5], phase=[0.0, 0.3], offset=[0.5, -1.0]),
    "quintic": Quintic([0.0, 1.0, -0.5], [1.0, -1.0, 0.5], t_end=2.0, t_start=0.5),
    "via": ViaPoints([0.0, 1.0, 2.5, 4.0], [[0.0, 0.0], [0.5, -0.2], [0.2, 0.4], [-0.3, 0.0]]),
}


@pytest.mark.parametrize("name", REFS)
def test_derivatives_match_finite_differences(name):
    ref = REFS[name]
    t = np.linspace(0.05, 3.9, 200)
    h = 1e-5
    q_p, dq_p, _ = ref(t + h)
    q_m, dq_m, _ = ref(t - h)
    _, dq, ddq = ref(t)
    assert_allclose((q_p - q_m) / (2 * h), dq, atol=1e-6)
    assert_allclose((dq_p - dq_m) / (2 * h), ddq, atol=1e-4)


def test_paper_reference_values():
    q, dq, ddq = paper_reference()(np.pi / 2)
    assert_allclose(q, 0.1)
    assert_allclose(dq, 0.0, atol=1e-15)
    assert_allclose(ddq, -0.1)


def test_quintic_rest_to_rest():
    ref = REFS["quintic"]
    for t, goal in ((0.0, ref.q0), (0.5, ref.q0), (2.0, ref.q1), (5.0, ref.q1)):
        q, dq, ddq = ref(t)
        assert_allclose(q, goal, atol=1e-12)
        assert_allclose(dq, 0.0, atol=1e-12)
        assert_allclose(ddq, 0.0, atol=1e-9)
    q_mid, _, _ = ref(1.25)
    assert_allclose(q_mid, 0.5 * (ref.q0 + ref.q1), atol=1e-12)


def test_via_points_pass_through_and_rest():
    ref = REFS["via"]
    q, dq, _ = ref(ref.times)
    assert_allclose(q, ref.points, atol=1e-12)
    assert_allclose(dq[[0, -1]], 0.0, atol=1e-12)
    q_after, dq_after, ddq_after = ref(10.0)
    assert_allclose(q_after, ref.points[-1])
    assert_allclose(dq_after, 0.0)
    assert_allclose(ddq_after, 0.0)


def test_scalar_and_array_time_shapes():
    ref = REFS["sinusoid"]
    q, dq, ddq = ref(0.3)
    assert q.shape == dq.shape == ddq.shape == (2,)
    q, _, _ = ref(np.zeros(5))
    assert q.shape == (5, 2)


def test_constant_and_function_reference():
    c = Constant([0.2, -0.1])
    q, dq, ddq = c(1.0)
    assert_allclose(q, [0.2, -0.1])
    assert_allclose(dq, 0) and np.all(ddq == 0)
    f = FunctionReference(lambda t: (np.array([t]), np.array([1.0]), np.array([0.0])), n=1)
    assert_allclose(f(np.array([0.5, 2.0]))[0][:, 0], [0.5, 2.0])


@pytest.mark.parametrize(
    "build",
    [
        lambda: Sinusoid(0.1, 1.0),  # n unknown
        lambda: Sinusoid([0.1, 0.2], [1.0, 2.0, 3.0]),
        lambda: Sinusoid([0.1, np.nan], 1.0),
        lambda: Quintic([0, 0], [1, 1], t_end=1.0, t_start=1.0),
        lambda: Quintic([0, 0], [1, 1, 1], t_end=1.0),
        lambda: ViaPoints([0.0, 0.0], [[0.0], [1.0]]),
        lambda: ViaPoints([0.0, 1.0], [[0.0], [1.0], [2.0]]),
        lambda: ViaPoints([0.0], [[0.0]]),
        lambda: FunctionReference("not callable", n=2),
    ],
)
def test_bad_references(build):
    with pytest.raises(hoctl.HoctlError):
        build()


def test_reference_size_mismatch_is_refused(arm):
    with pytest.raises(hoctl.ShapeError, match="reference has 2 joints"):
        REFS["sinusoid"].check_size(arm.nv)


def test_via_points_end_at_rest_without_an_error_spike():
    """q̇_d and q̈_d go to zero continuously at the last via point: HOSMC-NNA's error after the
    end stays at its level before it (a clamped cubic spline, whose q̈_d steps to zero there,
    made it jump 3 900 times, to 1.8e-6 rad)."""
    from hoctl.paper import paper_scenario
    from hoctl.scenario import ViaPointsSection
    from hoctl.trajectories import ViaPoints

    points = [[0, 0, 0], [0.2, -0.1, 0.15], [0.1, 0.05, -0.1]]
    ref = ViaPoints([0.0, 1.5, 3.0], points)
    _, dq, ddq = ref(np.array([3.0 - 1e-4, 3.0, 3.0 + 1e-4]))
    np.testing.assert_allclose(dq, 0.0, atol=1e-6)
    np.testing.assert_allclose(ddq, 0.0, atol=2e-3)  # continuous: O(1e-4) from the end
    sc = paper_scenario(T=4.5).replace(
        reference=ViaPointsSection(times=[0, 1.5, 3.0], points=points)
    )
    r = sc.run("hosmc-nna")
    e = np.abs(r.e).max(axis=1)
    before = e[(r.t >= 2.0) & (r.t < 3.0)].max()
    after = e[(r.t >= 3.0) & (r.t <= 4.0)].max()
    assert after <= 10 * before and after < 1e-8, (before, after)
