"""Reference trajectories: each gives q_d(t), q̇_d(t), q̈_d(t) for every joint; Cartesian ones come
from a task-space path of the tool by inverse kinematics."""

from hoctl.trajectories.base import Constant, FunctionReference, Reference
from hoctl.trajectories.cartesian import (
    CartesianReference,
    IKError,
    IKOptions,
    ready_posture,
    solve_pose,
)
from hoctl.trajectories.quintic import Quintic
from hoctl.trajectories.sinusoid import Sinusoid, paper_reference
from hoctl.trajectories.task_paths import Circle, Line, TaskPath, TaskSample, ViaPoses
from hoctl.trajectories.via_points import ViaPoints

__all__ = [
    "CartesianReference",
    "Circle",
    "Constant",
    "FunctionReference",
    "IKError",
    "IKOptions",
    "Line",
    "Quintic",
    "Reference",
    "Sinusoid",
    "TaskPath",
    "TaskSample",
    "ViaPoints",
    "ViaPoses",
    "paper_reference",
    "ready_posture",
    "solve_pose",
]
