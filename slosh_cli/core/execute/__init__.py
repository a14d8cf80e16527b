"""Executing a plan on a robot: the reference streamed each controller cycle, the streaming
session's rules, a model of the controller's joint mode (for the simulated controller), the
comparison of an executed motion with the plan, and the choice of points for a RAPID replay.

Contract: pure functions of numpy arrays and frozen dataclasses. The session never answers with a
reference away from the robot before the start condition holds, and every way out of it (end,
interrupt, deviation, silence) leaves a zero-speed reference in force.
"""

from slosh_cli.core.execute.compare import Deviation, deviation
from slosh_cli.core.execute.joint_mode import JointModeParams, JointModeState, joint_mode_step
from slosh_cli.core.execute.reference import JointPlan, JointReference
from slosh_cli.core.execute.session import (
    HOLDING,
    STOPPED,
    STREAMING,
    WAITING,
    SessionState,
    StreamOptions,
    on_feedback,
    on_silence,
    start_error,
    stop,
)

__all__ = [
    "HOLDING",
    "STOPPED",
    "STREAMING",
    "WAITING",
    "Deviation",
    "JointModeParams",
    "JointModeState",
    "JointPlan",
    "JointReference",
    "SessionState",
    "StreamOptions",
    "deviation",
    "joint_mode_step",
    "on_feedback",
    "on_silence",
    "start_error",
    "stop",
]
