"""Reference trajectories: each gives q_d(t), q̇_d(t), q̈_d(t) for every joint."""

from hoctl.trajectories.base import Constant, FunctionReference, Reference
from hoctl.trajectories.quintic import Quintic
from hoctl.trajectories.sinusoid import Sinusoid, paper_reference
from hoctl.trajectories.via_points import ViaPoints

__all__ = [
    "Constant",
    "FunctionReference",
    "Quintic",
    "Reference",
    "Sinusoid",
    "ViaPoints",
    "paper_reference",
]
