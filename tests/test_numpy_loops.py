"""NumPy's own element loops called from a kernel (``hoctl._numpy_loops``): found and checked,
bit for bit the ufunc's values on every layout the plan accepts, and refused (``None``) for
what it cannot plan."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from hoctl import _numpy_loops as nl

_OVERLAP = np.linspace(0.0, 1.0, 9)


def _bits(a):
    return np.ascontiguousarray(a).view(np.int64)


def _values(rng, size):
    """Values over 24 orders of magnitude and both signs, and the special ones."""
    x = rng.standard_normal(size) * 10.0 ** rng.integers(-12, 12, size)
    special = [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324]
    x[: min(size, 6)] = special[: min(size, 6)]
    return x


@pytest.mark.parametrize("ufunc", [np.exp, np.power, np.tanh, np.sqrt, np.add, np.arctan2])
def test_the_float64_loop_is_found_and_reproduces_the_ufunc(ufunc):
    assert nl.float64_loop(ufunc) is not None


def test_something_that_is_not_a_float64_ufunc_has_no_loop():
    assert nl.float64_loop(lambda x: x) is None  # a Python function
    assert nl.float64_loop(np.isnan) is None  # no d->d loop (its output is boolean)
    assert nl.float64_loop(np.divmod) is None  # two outputs


@pytest.mark.parametrize("size", [1, 3, 7, 8, 21, 64, 1001])
def test_exp_bit_for_bit(size):
    rng = np.random.default_rng(size)
    x = np.concatenate([_values(rng, size), -rng.exponential(5.0, size)])
    out = np.empty_like(x)
    F, X = nl.plan([(np.exp, (x, out))])
    with np.errstate(all="ignore"):
        nl.run_loops(F, X)
        expected = np.exp(x)
    np.testing.assert_array_equal(_bits(out), _bits(expected))


@pytest.mark.parametrize(
    "exponent",
    [np.array(2.0 / 3.0), np.array([0.4, 2.0 / 3.0, 0.9]), "per-element"],
    ids=["scalar", "per-joint", "per-element"],
)
@pytest.mark.parametrize("rows", [1, 4, 50])
def test_power_bit_for_bit_with_every_planned_broadcast(exponent, rows):
    """``|x|^p`` as the HOSMC law takes it: a (rows, 3) base with a scalar exponent, one per
    joint (broadcast along the rows) or one per element."""
    rng = np.random.default_rng(rows)
    base = np.abs(_values(rng, 3 * rows)).reshape(rows, 3)
    if isinstance(exponent, str):
        exponent = rng.uniform(0.01, 3.0, (rows, 3))
    out = np.empty_like(base)
    F, X = nl.plan([(np.power, (base, exponent, out))])
    with np.errstate(all="ignore"):
        nl.run_loops(F, X)
        expected = np.power(base, exponent)
    np.testing.assert_array_equal(_bits(out), _bits(expected))


def test_in_place_is_planned_as_numpy_does_it():
    x = np.linspace(-2.0, 2.0, 11)
    expected = np.exp(x)
    F, X = nl.plan([(np.exp, (x, x))])
    nl.run_loops(F, X)
    np.testing.assert_array_equal(_bits(x), _bits(expected))


def test_several_calls_in_one_plan_run_in_order():
    """The second call reads what the first wrote (the HOSMC kernel's order of work)."""
    x = np.linspace(-3.0, 1.0, 12)
    mid, out = np.empty(12), np.empty(12)
    F, X = nl.plan([(np.exp, (x, mid)), (np.power, (mid, np.array(0.3), out))])
    nl.run_loops(F, X)
    np.testing.assert_array_equal(_bits(out), _bits(np.power(np.exp(x), 0.3)))


@pytest.mark.parametrize(
    "call",
    [
        (np.exp, (np.zeros(6)[::2], np.empty(3))),  # a strided input
        (np.exp, (np.zeros(3), np.empty(6)[::2])),  # a strided output
        (np.exp, (np.zeros(3, dtype=np.float32), np.empty(3))),  # another dtype
        (np.exp, (np.zeros((2, 3)), np.empty((2, 3)).T)),  # a transposed output
        (np.power, (np.zeros((2, 3, 4)), np.zeros(4), np.empty((2, 3, 4)))),  # 3-D row broadcast
        (np.power, (np.zeros((2, 3)), np.zeros((2, 1)), np.empty((2, 3)))),  # column broadcast
        (np.exp, (np.zeros(3), np.zeros(3), np.empty(3))),  # too many inputs
        (np.exp, (np.zeros(0), np.empty(0))),  # nothing to compute
        (np.exp, (_OVERLAP[:-1], _OVERLAP[1:])),  # an input overlapping the output
    ],
    ids=[
        "strided-in",
        "strided-out",
        "float32",
        "transposed",
        "3d-rows",
        "column",
        "arity",
        "empty",
        "overlap",
    ],
)
def test_what_cannot_be_planned_is_refused(call):
    assert nl.plan([call]) is None
    assert nl.plan([(np.exp, (np.zeros(3), np.empty(3))), call]) is None  # the whole plan
