"""Benchmark functions f1-f5: minima, known points, textbook formulas, shapes, domains."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.optim import (
    BENCHMARKS,
    ackley,
    get_benchmark,
    noncontinuous_rastrigin,
    rastrigin,
    rosenbrock,
    sphere,
)

KEYS = [b.key for b in BENCHMARKS]


def textbook(key: str, x: np.ndarray) -> np.ndarray:
    """The formulas exactly as printed in Table 1 (no numerical rewriting)."""
    d = x.shape[-1]
    if key == "f1":
        return np.sum(x**2, axis=-1)
    if key == "f2":
        return np.sum(100 * (x[..., 1:] - x[..., :-1] ** 2) ** 2 + (1 - x[..., :-1]) ** 2, axis=-1)
    if key == "f3":
        return (
            -20 * np.exp(-0.2 * np.sqrt(np.sum(x**2, axis=-1) / d))
            - np.exp(np.sum(np.cos(2 * np.pi * x), axis=-1) / d)
            + 20
            + math.e
        )
    y = x
    if key == "f5":
        y = np.where(np.abs(x) < 0.5, x, np.sign(x) * np.floor(np.abs(2 * x) + 0.5) / 2)
    return np.sum(y**2 - 10 * np.cos(2 * np.pi * y) + 10, axis=-1)


@pytest.mark.parametrize("key", KEYS)
@pytest.mark.parametrize("dim", [2, 10, 30])
def test_value_at_the_minimum_is_exactly_zero(key, dim):
    b = get_benchmark(key)
    assert b(b.argmin(dim)) == 0.0
    assert b.f_min == 0.0
    assert np.all(b.lower < b.argmin(dim)) and np.all(b.argmin(dim) < b.upper)


@pytest.mark.parametrize("key", KEYS)
def test_matches_textbook_formula_at_random_points(key):
    b = get_benchmark(key)
    gen = np.random.default_rng(7)
    x = b.lower + gen.random((200, 10)) * (b.upper - b.lower)
    assert_allclose(b(x), textbook(key, x), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("fun", "x", "expected"),
    [
        (sphere, [1.0, 2.0, 3.0], 14.0),
        (sphere, [-100.0] * 10, 1e5),
        (rosenbrock, [0.0, 0.0], 1.0),
        (rosenbrock, [1.0, 2.0], 100.0),
        (rosenbrock, [-1.0, 1.0, 1.0], 4.0),
        # Ackley at (1, ..., 1): cos(2 pi) = 1, so f = 20 (1 - exp(-0.2)) in every dimension.
        (ackley, [1.0] * 10, 20.0 * (1.0 - math.exp(-0.2))),
        (ackley, [1.0, 1.0], 20.0 * (1.0 - math.exp(-0.2))),
        (rastrigin, [1.0] * 10, 10.0),
        (rastrigin, [0.5] * 4, 4 * 20.25),
        (rastrigin, [5.12], 5.12**2 - 10 * math.cos(2 * math.pi * 5.12) + 10),
        # f5: |x| < 0.5 is left alone, else rounded to halves (half away from zero).
        (noncontinuous_rastrigin, [0.4], 0.16 - 10 * math.cos(0.8 * math.pi) + 10),
        (noncontinuous_rastrigin, [0.6] * 10, 10 * 20.25),
        (noncontinuous_rastrigin, [0.74, -0.76], 20.25 + 1.0),  # y = 0.5, -1
        (noncontinuous_rastrigin, [1.25, -1.25], 2 * 22.25),
    ],
)
def test_known_points(fun, x, expected):
    assert_allclose(fun(np.array(x)), expected, rtol=1e-12, atol=1e-12)


def test_precision_near_the_minimum():
    # The rewritten forms keep relative precision where the textbook forms round to noise.
    x = np.full(10, 1e-10)
    assert_allclose(sphere(x), 1e-19, rtol=1e-12)
    # Ackley ~ 4 sqrt(mean x^2) + 2 pi^2 e mean x^2 for small x.
    assert_allclose(ackley(x), 4e-10 + 2 * math.pi**2 * math.e * 1e-20, rtol=1e-6)
    assert_allclose(rastrigin(x), 10 * (1e-20 + 20 * (math.pi * 1e-10) ** 2), rtol=1e-9)
    assert_allclose(
        rosenbrock(np.ones(10) + 1e-9), 9 * 100 * (1e-9 + 1e-18) ** 2 + 9e-18, rtol=1e-3
    )


@pytest.mark.parametrize("key", KEYS)
def test_vectorised_shapes_and_row_independence(key):
    b = get_benchmark(key)
    gen = np.random.default_rng(3)
    x = b.lower + gen.random((4, 5, 6)) * (b.upper - b.lower)
    out = b(x)
    assert out.shape == (4, 5)
    flat = b(x.reshape(20, 6))
    assert flat.shape == (20,)
    # Evaluating a row alone or among others gives the identical value.
    assert np.array_equal(flat, out.reshape(20))
    assert np.array_equal(np.array([b(row) for row in x.reshape(20, 6)]), flat)
    assert np.shape(b(x[0, 0])) == ()


@pytest.mark.parametrize("key", KEYS)
def test_domain_and_bounds(key):
    b = get_benchmark(key)
    box = b.bounds(7)
    assert box.shape == (7, 2)
    assert np.all(box[:, 0] == b.lower) and np.all(box[:, 1] == b.upper)
    assert b.lower < b.upper


def test_domains_of_the_paper():
    assert [(b.lower, b.upper) for b in BENCHMARKS] == [
        (-100.0, 100.0),
        (-4.0, 4.0),
        (-32.0, 32.0),
        (-5.12, 5.12),
        (-5.12, 5.12),
    ]
    # The paper prints 5.21 for the Rastrigin domains; hoctl uses the standard 5.12.
    assert get_benchmark("f4").paper_domain == (-5.21, 5.21)


def test_lookup_by_key_or_name():
    assert get_benchmark("F3") is get_benchmark("ackley")
    assert get_benchmark("noncontinuous_rastrigin").key == "f5"
    with pytest.raises(InvalidParameterError, match="unknown benchmark"):
        get_benchmark("griewank")


@pytest.mark.parametrize("bad", [np.float64(1.0), np.zeros((3, 0))])
def test_bad_shapes(bad):
    with pytest.raises(ShapeError):
        sphere(bad)


def test_rosenbrock_needs_two_dimensions():
    with pytest.raises(ShapeError, match="d >= 2"):
        rosenbrock(np.zeros((3, 1)))
    with pytest.raises(HoctlError):
        get_benchmark("f2").bounds(1)
    with pytest.raises(InvalidParameterError):
        get_benchmark("f1").bounds(2.5)
