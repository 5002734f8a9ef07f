"""hoctl: model-driven control of robot arms.

Load any serial arm from a URDF (dynamics by Pinocchio), control it with classic and high-order
sliding-mode controllers with neural compensation, tune them with particle swarms, and compare::

    import hoctl

    arm = hoctl.load_robot("ur5")
    ctrl = hoctl.make_controller("hosmc", arm, uncertainty="exact")
    result = hoctl.Scenario(robot="ur5", uncertainty="exact", disturbance="none").run(ctrl, arm)
    result.plot("error")

``import hoctl`` is fast: the heavy dependencies (Pinocchio, SciPy, matplotlib, meshcat) are
imported only when the feature that needs them is first used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hoctl._lazy import lazy_names
from hoctl.errors import (
    HoctlError,
    HoctlWarning,
    InvalidParameterError,
    RobotNotFoundError,
    ShapeError,
    UnknownModelError,
    URDFError,
)

__version__ = "0.1.0"

# Public name -> module that defines it (imported on first access).
_LAZY: dict[str, str] = {
    "Robot": "hoctl.robot",
    "load_robot": "hoctl.robot",
    "list_robots": "hoctl.robot",
    "RobotInfo": "hoctl.robot",
    "make_controller": "hoctl.controllers",
    "ControllerStep": "hoctl.controllers",
    "simulate": "hoctl.sim",
    "SimResult": "hoctl.sim",
    "Plant": "hoctl.sim",
    "PinocchioPlant": "hoctl.sim",
    "MujocoPlant": "hoctl.sim.mujoco",
    "Scenario": "hoctl.scenario",
    "load_scenario": "hoctl.scenario",
    "paper_scenario": "hoctl.paper",
}

__all__ = [
    "ControllerStep",
    "HoctlError",
    "HoctlWarning",
    "InvalidParameterError",
    "MujocoPlant",
    "PinocchioPlant",
    "Plant",
    "Robot",
    "RobotInfo",
    "RobotNotFoundError",
    "Scenario",
    "ShapeError",
    "SimResult",
    "URDFError",
    "UnknownModelError",
    "__version__",
    "list_robots",
    "load_robot",
    "load_scenario",
    "make_controller",
    "paper_scenario",
    "simulate",
]


#: Subpackages reachable as attributes (``hoctl.metrics.rmse``), imported on first access.
_SUBMODULES = (
    "backends",
    "compare",
    "controllers",
    "crosscheck",
    "metrics",
    "optim",
    "paper",
    "robot",
    "robustness",
    "scenario",
    "sim",
    "trajectories",
    "tuning",
    "viz",
)


#: ``__dir__``: the public API and the subpackages (not this module's own imports).
__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__, _SUBMODULES)


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from hoctl.controllers import ControllerStep, make_controller
    from hoctl.paper import paper_scenario
    from hoctl.robot import Robot, RobotInfo, list_robots, load_robot
    from hoctl.scenario import Scenario, load_scenario
    from hoctl.sim import PinocchioPlant, Plant, SimResult, simulate
    from hoctl.sim.mujoco import MujocoPlant
