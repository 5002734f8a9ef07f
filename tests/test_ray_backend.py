"""The Ray backend: a local instance listens on loopback only; a dead address fails fast."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import time

import pytest

import hoctl
from hoctl.tuning import make_backend

pytestmark = pytest.mark.slow  # each test starts a local Ray instance

pytest.importorskip("ray")

_PROBE = textwrap.dedent(
    """
    import ipaddress, json, os
    import numpy as np, psutil
    from hoctl.paper import paper_scenario
    from hoctl.tuning import TuningProblem, make_backend

    problem = TuningProblem(scenario=paper_scenario(T=0.3), late_start=0.1)
    backend = make_backend("ray")
    X = np.zeros((3, problem.bounds.shape[0]))
    fitness = backend.evaluate(problem, X).fitness.tolist()
    me = psutil.Process()
    pids = {me.pid} | {p.pid for p in me.children(recursive=True)}
    listening = []
    for c in psutil.net_connections(kind="inet"):
        if c.status == psutil.CONN_LISTEN and c.pid in pids:
            listening.append([psutil.Process(c.pid).name(), c.laddr.ip, c.laddr.port])
    backend.close()
    print(json.dumps({"fitness": fitness, "processes": len(pids), "listening": listening}))
    """
)


def _loopback(ip: str) -> bool:
    import ipaddress

    addr = ipaddress.ip_address(ip)
    mapped = getattr(addr, "ipv4_mapped", None)
    return (mapped or addr).is_loopback


def test_local_ray_listens_on_loopback_only(tmp_path):
    """Every socket the local Ray instance opens (GCS, raylet, workers, agents, the driver)
    listens on a loopback address, read from the OS socket table."""
    run = subprocess.run(
        [sys.executable, "-c", _PROBE],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    report = json.loads(run.stdout.strip().splitlines()[-1])
    assert len(report["fitness"]) == 3
    assert report["processes"] >= 3  # the driver and Ray's own processes were inspected
    assert len(report["listening"]) >= 3, report  # GCS, raylet, workers: sockets were seen
    exposed = [s for s in report["listening"] if not _loopback(s[1])]
    assert exposed == [], f"listening beyond loopback: {exposed}"


@pytest.mark.parametrize("address", ["127.0.0.1:1", "ray://127.0.0.1:1"])
def test_unreachable_address_fails_fast_with_a_clear_error(address):
    backend = make_backend("ray", address=address, connect_timeout=2.0)
    t0 = time.perf_counter()
    with pytest.raises(hoctl.HoctlError, match="no Ray cluster answers at"):
        backend.connect()
    assert time.perf_counter() - t0 < 30.0  # far below Ray's own (unbounded) wait


@pytest.mark.parametrize("address", ["nonsense", "host:", ":6379", "host:port"])
def test_malformed_address_is_refused(address):
    with pytest.raises(hoctl.HoctlError, match="is not host:port"):
        make_backend("ray", address=address).connect()


@pytest.mark.parametrize("backend", ["ray", "process"])
def test_json_output_is_the_only_thing_on_stdout(tmp_path, backend):
    """Whatever Ray, its workers or a process pool print, ``--json`` stdout is one JSON object."""
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "hoctl.cli",
            "tune",
            "--backend",
            backend,
            "--json",
            "--particles",
            "4",
            "--iters",
            "1",
            "--horizon",
            "0.2",
            "--no-progress",
            "--robot",
            "ur5",
            "--controller",
            "hosmc",
            "--what",
            "gains",
            "--out",
            "o",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    summary = json.loads(run.stdout)  # the whole of stdout, nothing before or after
    assert summary["backend"] == backend and summary["nit"] == 1
    assert (tmp_path / "o" / "checkpoint.npz").is_file()
