"""Reachability of an upright container pose: damped least-squares inverse kinematics on the
pinocchio Jacobian (used to reject unreachable waypoints before planning, with the reason)."""

from __future__ import annotations

import numpy as np

from slosh_cli.core.robot.model import RobotModel
from slosh_cli.errors import KinematicsError


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_error(r_target: np.ndarray, r: np.ndarray) -> np.ndarray:
    """World-frame rotation vector taking r to r_target."""
    import pinocchio as pin

    return np.array(pin.log3(r_target @ r.T))


def solve_upright_ik(robot: RobotModel, q_seed: np.ndarray, position: np.ndarray, yaw: float,
                     tol: float = 1e-6, iters: int = 300) -> np.ndarray:
    """Joint values that put the container at ``position`` (m), upright, with heading ``yaw`` (rad).

    Joint limits are respected (clamped each iteration). Raises KinematicsError saying why it
    failed: the pose is out of reach (closest distance) or a joint limit blocks it.
    """
    lim = robot.limits
    q = np.clip(np.asarray(q_seed, dtype=float), lim.q_min, lim.q_max)
    r_t = _rz(yaw)
    lam = 1e-4
    for _ in range(iters):
        fs = robot.frame_state(q)
        e = np.concatenate([np.asarray(position) - fs.position, _rot_error(r_t, fs.rotation)])
        if np.linalg.norm(e[:3]) < tol and np.linalg.norm(e[3:]) < tol:
            return q
        jac = fs.jacobian
        dq = jac.T @ np.linalg.solve(jac @ jac.T + lam * np.eye(6), e)
        step = min(1.0, 0.5 / max(np.max(np.abs(dq)), 1e-12))
        q = np.clip(q + step * dq, lim.q_min, lim.q_max)
    fs = robot.frame_state(q)
    dist = float(np.linalg.norm(np.asarray(position) - fs.position))
    at_lim = np.where((q <= lim.q_min + 1e-6) | (q >= lim.q_max - 1e-6))[0]
    if at_lim.size:
        names = ", ".join(str(i + 1) for i in at_lim)
        why = (f"blocked by the limit of joint{'s' if at_lim.size > 1 else ''} {names} on the way "
               f"from the previous pose (the closest upright pose found is {dist * 1000:.1f} mm "
               "away): the motion there would cross the joint's range; a waypoint in between, "
               "or another start configuration")
    else:
        why = f"out of reach: the closest upright pose found is {dist * 1000:.1f} mm away"
    raise KinematicsError(why)
