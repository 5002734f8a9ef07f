"""MuJoCo as a second, independent plant (optional dependency: ``pip install 'hoctl[mujoco]'``).

:class:`MujocoPlant` steps MuJoCo's model of an arm — read from the robot's URDF by MuJoCo's own
reader, or from an MJCF file of the same arm — under hoctl's controllers. Importing this package
does not import ``mujoco``; building a plant does.
"""

from hoctl.sim.mujoco.build import require_mujoco
from hoctl.sim.mujoco.mapping import JointMap
from hoctl.sim.mujoco.plant import MUJOCO_INTEGRATORS, MujocoPlant

__all__ = ["MUJOCO_INTEGRATORS", "JointMap", "MujocoPlant", "require_mujoco"]
