"""robodyn: kinematics and dynamics of robot manipulators.

Conventions: SI units and radians; base frame z up, default gravity (0, 0, -9.81) m/s²;
H(q) q̈ + C(q, q̇) q̇ + G(q) = τ (+ Jᵀ F for a tool wrench F); geometric Jacobians are 6×n with
rows [v; ω]; wrenches are [f; m], exerted by the tool on its environment. Every function that
takes q, qd, qdd or tau also takes a batch (N, n) and returns (N, ...).

>>> import robodyn
>>> robot = robodyn.models.puma560()
>>> robot.gravity_torques(robodyn.models.PUMA560_QN).shape
(6,)
"""

from ._robodyn import (
    DHLink,
    FloatingRobot,
    IKResult,
    PhysicalConsistencyWarning,
    Robot,
    SimulationResult,
    __version__,
    cpu_features,
    get_num_threads,
    set_num_threads,
)
from . import control, lagrangian, models, sizing, trajectory
from .contact import Contact
from . import identification
from . import plot
from . import mujoco
from .mujoco import MujocoConversionWarning
from . import viewer

# Robot.from_mjcf, Robot.from_mujoco, Robot.to_mjcf and the state conversions (mujoco is
# imported at the first call).
mujoco._attach()
# Robot.plot, Robot.animate and SimulationResult.plot (matplotlib is imported at the first call).
plot._attach()
# Robot.show (viser is imported when a viewer starts); Robot.from_urdf records its file.
viewer._attach()

__all__ = [
    "Robot",
    "FloatingRobot",
    "Contact",
    "DHLink",
    "SimulationResult",
    "IKResult",
    "PhysicalConsistencyWarning",
    "MujocoConversionWarning",
    "models",
    "lagrangian",
    "trajectory",
    "control",
    "sizing",
    "plot",
    "mujoco",
    "viewer",
    "identification",
    "set_num_threads",
    "get_num_threads",
    "cpu_features",
    "__version__",
]
