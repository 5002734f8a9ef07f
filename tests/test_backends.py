"""One backend system: the executors of hoctl.backends give the same results in order, send the
shared object once per worker pool, keep a pool while it stays the same; the tuner's process and
Ray backends and robustness studies run on them."""

from __future__ import annotations

import os

import pytest

import hoctl
from hoctl.backends import (
    EXECUTORS,
    ProcessExecutor,
    RayExecutor,
    SerialExecutor,
    make_executor,
)


def _scaled(shared, item):
    return (shared["scale"] * item, os.getpid())


def test_serial_and_process_executors_agree_in_order():
    items = list(range(7))
    shared = {"scale": 3}
    serial = SerialExecutor().map(_scaled, items, shared)
    with ProcessExecutor(workers=2) as ex:
        first = ex.map(_scaled, items, shared)
        pool = ex.pool
        again = ex.map(_scaled, items[:3], shared)  # the same shared object: the same pool
        assert ex.pool is pool
        other = ex.map(_scaled, items[:2], {"scale": -1})  # another one: a new pool
        assert ex.pool is not pool
    assert [v for v, _ in first] == [v for v, _ in serial] == [3 * k for k in items]
    assert [v for v, _ in again] == [0, 3, 6] and [v for v, _ in other] == [0, -1]
    assert {pid for _, pid in first} - {os.getpid()}  # it ran in the workers
    assert ex.pool is None  # closed


def test_bad_executors():
    with pytest.raises(hoctl.InvalidParameterError, match="unknown backend 'gpu'"):
        make_executor("gpu")
    with pytest.raises(hoctl.InvalidParameterError, match="workers must be a whole number"):
        ProcessExecutor(workers=0)
    assert set(EXECUTORS) == {"serial", "process", "ray"}


def test_the_tuner_and_the_studies_run_on_the_same_executors(monkeypatch):
    from hoctl import backends
    from hoctl.paper import paper_scenario
    from hoctl.robustness import study
    from hoctl.tuning import ProcessBackend

    assert isinstance(ProcessBackend(workers=1).executor, ProcessExecutor)
    calls = []
    real = SerialExecutor.map

    def spy(self, fn, items, shared=None, **kwargs):
        calls.append((type(self).__name__, len(items)))
        return real(self, fn, items, shared, **kwargs)

    monkeypatch.setattr(backends.SerialExecutor, "map", spy)
    res = study(paper_scenario(T=0.2), controllers=["pd"], n=2, seed=0)
    assert calls == [("SerialExecutor", 1)] and len(res.outcomes["pd"]) == 2


def test_the_ray_backend_is_the_ray_executor():
    pytest.importorskip("ray")
    from hoctl.tuning import RayBackend

    backend = RayBackend(address="127.0.0.1:1", connect_timeout=0.2)
    assert isinstance(backend.executor, RayExecutor)
    with pytest.raises(hoctl.HoctlError, match="no Ray cluster answers"):
        backend.connect()
