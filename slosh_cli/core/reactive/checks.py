"""The last check of a planned trajectory before anything is written: arrival and every limit.

A plan that fails it is refused, never written with a broken limit: InfeasibleError where the
request cannot be met (no arrival, a tilt or sloshing limit exceeded), InternalCheckError where
the controller broke a limit it enforces by construction (the joint limits are rows of its QP):
that is a bug.
"""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.core.reactive.planner import PlanResult
from slosh_cli.core.robot.model import JointLimits
from slosh_cli.errors import InfeasibleError, InternalCheckError

TILT_LIMIT_DEG = 0.1
"""Largest container tilt a planned trajectory may have, deg."""


def check_plan(res: PlanResult, limits: JointLimits, dt: float, alpha_lim: float,
               waypoint_names: list[str], mode: str = "consistent") -> None:
    """Raise if ``res`` did not arrive or breaks a limit (which error: see the module docstring).

    Args:
        limits: the robot's joint limits (rad, rad/s, rad/s^2).
        dt: sample time, s (joint accelerations are checked as velocity steps).
        alpha_lim: the sloshing limit, rad (inf: none).
        waypoint_names: names of the path's waypoints, for the message.
        mode: the generator's mode ("consistent" or "paper"), for the message's advice.
    """
    if not res.arrived:
        missing = [s for s in res.stops if not s.arrived]
        which = waypoint_names[missing[0].waypoint] if missing else "the last stop"
        raise InfeasibleError(f"the controller did not reach {which} within the simulated time "
                              f"({res.trajectory.duration:.1f} s); "
                              + ("try --mode consistent or lower limits" if mode == "paper" else
                                 "check the path's limits and joint_acceleration_deg (SI units, "
                                 "joints in deg/s^2)"))
    traj = res.trajectory
    tol = 1e-9
    if np.any(traj.q < limits.q_min - tol) or np.any(traj.q > limits.q_max + tol):
        raise InternalCheckError("the planned trajectory leaves a joint's range (internal check)")
    if np.any(np.abs(traj.qd) > limits.v_max * (1 + 1e-6)):
        raise InternalCheckError("the planned trajectory exceeds a joint velocity limit "
                                 "(internal check)")
    if np.any(np.abs(np.diff(traj.qd, axis=0)) > limits.a_max * dt * (1 + 1e-6)):
        raise InternalCheckError("the planned trajectory exceeds a joint acceleration limit "
                                 "(internal check)")
    if math.degrees(res.tilt_max) > TILT_LIMIT_DEG:
        raise InfeasibleError(f"the container tilts {math.degrees(res.tilt_max):.3f} deg "
                              f"(> {TILT_LIMIT_DEG} deg) on the planned trajectory")
    if math.isfinite(alpha_lim) and res.alpha_max > alpha_lim:
        raise InfeasibleError(f"the predicted sloshing angle {math.degrees(res.alpha_max):.2f} deg exceeds "
                              f"the limit {math.degrees(alpha_lim):g} deg")
