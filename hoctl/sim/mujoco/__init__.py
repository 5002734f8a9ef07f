"""MuJoCo as a second, independent plant (optional dependency: ``pip install 'hoctl[mujoco]'``).

:class:`MujocoPlant` steps MuJoCo's model of an arm — read from the robot's URDF by MuJoCo's own
reader, or from an MJCF file of the same arm — under hoctl's controllers. Importing this package
does not import ``mujoco``; building a plant does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hoctl._lazy import lazy_names

#: MuJoCo's integrators a plant may use (the first is the default).
MUJOCO_INTEGRATORS = ("rk4", "implicitfast", "implicit", "euler")

__all__ = ["MUJOCO_INTEGRATORS", "JointMap", "MujocoPlant", "require_mujoco"]

#: Names and their modules, imported on first use (a run on hoctl's plant imports none).
_LAZY = {
    "JointMap": "hoctl.sim.mujoco.mapping",
    "MujocoPlant": "hoctl.sim.mujoco.plant",
    "require_mujoco": "hoctl.sim.mujoco.build",
}


__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)


if TYPE_CHECKING:  # pragma: no cover
    from hoctl.sim.mujoco.build import require_mujoco
    from hoctl.sim.mujoco.mapping import JointMap
    from hoctl.sim.mujoco.plant import MujocoPlant
