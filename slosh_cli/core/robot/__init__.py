"""The robot arm: kinematics of the container frame, joint limits, reach.

Contract: a :class:`RobotModel` gives, for joints (q, q-dot), the container frame's pose, its
world-aligned Jacobian and J-dot q-dot (pinocchio); joint bounds keep the next state inside the
set from which every joint can still stop within its limits. Angles in rad, lengths in m.
"""

from slosh_cli.core.robot.joint_bounds import in_viable_set, joint_acc_bounds
from slosh_cli.core.robot.model import (
    DEFAULT_ACC_DEG,
    FrameState,
    JointLimits,
    RobotModel,
    Tool,
    rpy_matrix,
)
from slosh_cli.core.robot.reach import solve_upright_ik

__all__ = [
    "joint_acc_bounds",
    "in_viable_set",
    "rpy_matrix",
    "Tool",
    "JointLimits",
    "FrameState",
    "RobotModel",
    "DEFAULT_ACC_DEG",
    "solve_upright_ik",
]
