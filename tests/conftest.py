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
