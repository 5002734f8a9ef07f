"""Robot models: URDF → Pinocchio → :class:`Robot` with batched rigid-body dynamics."""

from hoctl.robot.loader import load_recorded, load_robot
from hoctl.robot.model import Robot
from hoctl.robot.sources import (
    BUNDLED_ROBOTS,
    RobotDescription,
    RobotInfo,
    list_robots,
    resolve_source,
)
from hoctl.robot.urdf import URDFDocument, read_urdf
from hoctl.robot.variants import gravity_vector

__all__ = [
    "BUNDLED_ROBOTS",
    "Robot",
    "RobotDescription",
    "RobotInfo",
    "URDFDocument",
    "gravity_vector",
    "list_robots",
    "load_recorded",
    "load_robot",
    "read_urdf",
    "resolve_source",
]
