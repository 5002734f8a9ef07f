"""Shared fixtures: robots loaded once per session, matplotlib without a display."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


@pytest.fixture(scope="session")
def arm():
    """The paper's three-joint arm."""
    import hoctl

    return hoctl.load_robot("three_joint_arm")


@pytest.fixture(scope="session")
def ur5():
    import hoctl

    return hoctl.load_robot("ur5")


@pytest.fixture(scope="session")
def panda7():
    import hoctl

    return hoctl.load_robot("panda", joints=PANDA_ARM)


@pytest.fixture(scope="session")
def continuous_arm():
    """An arm whose joints are URDF ``continuous`` joints."""
    import hoctl

    return hoctl.load_robot("double_pendulum_continuous")


@pytest.fixture(scope="session")
def robots(arm, ur5, panda7, continuous_arm):
    return {"three_joint_arm": arm, "ur5": ur5, "panda7": panda7, "continuous": continuous_arm}


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


def wait_for_port(port: int, timeout: float = 30.0, poll: float = 0.05) -> bool:
    """Wait until something listens on 127.0.0.1:``port``; whether it did within ``timeout``
    (the live-viewer tests import it: ``from conftest import wait_for_port``)."""
    import socket
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return True
        time.sleep(poll)
    return False
