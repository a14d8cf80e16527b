"""Inverse kinematics of the container frame for a full pose (position and any orientation),
sample by sample along a trajectory: damped least squares on the pinocchio Jacobian
(as :func:`slosh_cli.core.robot.reach.solve_upright_ik`), each sample seeded from the one
before, so that the joints follow one continuous branch."""

from __future__ import annotations

import numpy as np

from slosh_cli.core.robot.model import RobotModel
from slosh_cli.errors import KinematicsError


def _rot_error(r_target: np.ndarray, r: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.array(pin.log3(r_target @ r.T))


def solve_pose_ik(robot: RobotModel, q_seed: np.ndarray, position: np.ndarray,
                  rotation: np.ndarray, tol: float = 1e-10, iters: int = 100) -> np.ndarray:
    """Joints that put the container frame at ``position`` (m) with ``rotation`` (3, 3).

    Raises:
        KinematicsError: no solution within ``tol`` (m, rad) inside the joint ranges.
    """
    lim = robot.limits
    q = np.clip(np.asarray(q_seed, dtype=float), lim.q_min, lim.q_max)
    lam = 1e-8
    err = np.inf
    for _ in range(iters):
        fs = robot.frame_state(q)
        e = np.concatenate([np.asarray(position) - fs.position, _rot_error(rotation, fs.rotation)])
        err = float(np.max(np.abs(e)))
        if err < tol:
            return q
        jac = fs.jacobian
        dq = jac.T @ np.linalg.solve(jac @ jac.T + lam * np.eye(6), e)
        step = min(1.0, 0.3 / max(np.max(np.abs(dq)), 1e-12))
        q = np.clip(q + step * dq, lim.q_min, lim.q_max)
    raise KinematicsError(f"the pose at ({', '.join(f'{v:.4f}' for v in position)}) m cannot be "
                          f"reached with the container tilted: closest {err:.2e} (m or rad) away")


def track_poses(robot: RobotModel, q0: np.ndarray, positions: np.ndarray,
                rotations: np.ndarray) -> np.ndarray:
    """Joints (N, nq) for the poses (N, 3), (N, 3, 3), each sample seeded from the previous one
    (the first from ``q0``)."""
    out = np.empty((len(positions), robot.nq))
    q = np.asarray(q0, dtype=float)
    for k, (p, r) in enumerate(zip(positions, rotations)):
        q = solve_pose_ik(robot, q, p, r)
        out[k] = q
    return out
