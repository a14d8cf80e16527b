"""Kinematic consistency of the generator: time-scale a leg's task limits so the joints can follow.

The generator knows only task limits. On the IRB 140 a 5 m/s^2 task acceleration needs more than
the joints' acceleration limits in much of the workspace, and a joint-saturated robot cannot brake
in time: it overshoots the stop exactly like the slosh-limited one. So before the run each leg is
dry-run once with the generator at the given limits, tracked by the controller's unconstrained
solution (the cost's optimum for the tracked rows plus the upright equality, a square 6x6 system),
and the largest joint velocity and acceleration ratios r_v, r_a (joint value / joint limit) are
measured. Scaling time by ``c`` (limits v c, a c^2, j c^3 on all four task DoF) scales the same
profile's joint velocities by c and accelerations by about c^2 (exactly for the velocity-product
terms), so ``c = min(1, f / r_v, sqrt(f / r_a))`` with the fill factor ``f`` (default 0.9) makes
the leg trackable. Joint position limits met on the way, or a singular pose, are reported with
the leg's waypoint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.paths import TaskLimits, unwrap_near
from slosh_cli.core.reactive.controller import DW, UP
from slosh_cli.core.reactive.reference import ArrivalTolerance, OtgReference
from slosh_cli.core.robot.model import SINGULAR_CONDITION, RobotModel
from slosh_cli.errors import KinematicsError


@dataclass(frozen=True)
class JointFit:
    """A leg's joint dry run.

    Attributes:
        time_scale: c in (0, 1] that makes the leg trackable (1: it already is).
        q_end: the joints at the leg's end (rad).
        velocity_ratio, acceleration_ratio: the largest joint velocity and acceleration over
            their limits (r_v, r_a) at the limits dry-run.
    """

    time_scale: float
    q_end: np.ndarray
    velocity_ratio: float
    acceleration_ratio: float


def time_scaled(limits: TaskLimits, c: float) -> TaskLimits:
    return TaskLimits(limits.velocity * c, limits.acceleration * c * c, limits.jerk * c ** 3)


def kinematic_leg(robot: RobotModel, q_start: np.ndarray, targets: np.ndarray, pass_through: list[bool],
                  limits: TaskLimits, dt: float, pass_radius: float, pass_speed: float,
                  max_steps: int, fill: float = 0.9, tilt_time_constant: float = 0.08,
                  yaw0: float | None = None) -> JointFit:
    """Dry-run one leg in joint space.

    ``yaw0`` is the continuous (unwrapped) heading at the start, so that the targets' unwrapped
    yaw is approached the short way.

    Returns:
        the time scale c, the joints at the leg's end and the measured ratios (r_v, r_a).

    Raises:
        KinematicsError: a joint leaves its range or the pose is singular (message without the
            waypoint name: the caller adds it).
    """
    lim = robot.limits
    q = np.asarray(q_start, dtype=float).copy()
    qd = np.zeros_like(q)
    fs = robot.frame_state(q, qd)
    yaw = fs.yaw if yaw0 is None else unwrap_near(fs.yaw, yaw0)
    x = np.array([*fs.position, yaw])
    start = x.copy()
    src = OtgReference(targets, pass_through, [limits], dt, start, pass_radius, pass_speed,
                       ArrivalTolerance())
    xdd = np.zeros(4)
    r_v = r_a = 0.0
    step = 0
    for _ in range(max_steps):
        xd = fs.velocity[UP]
        ref = src.next(x, xd, xdd)
        if ref.finished:
            break
        jac, jdq = fs.jacobian, fs.jdot_qdot
        # unconstrained optimum of the cost (5) for the tracked rows (Q_p = 1/dt^2, Q_v = 1)
        r_p = ref.position - x - dt * xd - 0.5 * dt * dt * jdq[UP]
        r_v_ = ref.velocity - xd - dt * jdq[UP]
        y = (0.5 * r_p + r_v_) / (1.25 * dt)
        zc = fs.rotation[:, 2]
        w_des = np.array([zc[1], -zc[0]]) / tilt_time_constant
        rhs = np.concatenate([y, (w_des - jac[DW] @ qd) / dt - jdq[DW]])
        mat = np.vstack([jac[UP], jac[DW]])
        try:
            u = np.linalg.solve(mat, rhs)
        except np.linalg.LinAlgError as exc:
            raise KinematicsError("the path crosses a singular pose of the robot") from exc
        step += 1
        # the SVD is the costliest part: sample it
        if step % 10 == 0 and np.linalg.cond(mat) > SINGULAR_CONDITION:
            raise KinematicsError("the path crosses a singular pose of the robot")
        r_a = max(r_a, float(np.max(np.abs(u) / lim.a_max)))
        q = q + dt * qd + 0.5 * dt * dt * u
        qd = qd + dt * u
        r_v = max(r_v, float(np.max(np.abs(qd) / lim.v_max)))
        out = np.where((q < lim.q_min) | (q > lim.q_max))[0]
        if out.size:
            j = int(out[0])
            raise KinematicsError(
                f"on the way joint {j + 1} leaves its range [{np.degrees(lim.q_min[j]):.0f}, "
                f"{np.degrees(lim.q_max[j]):.0f}] deg")
        fs = robot.frame_state(q, qd)
        yaw = unwrap_near(fs.yaw, yaw)
        x = np.array([*fs.position, yaw])
        xdd = ref.acceleration
    else:
        raise KinematicsError(f"the reactive controller's joint dry run does not arrive there within "
                              f"{max_steps * dt:g} s of motion (its tracking does not settle at these "
                              "limits): lower the path's limits, or plan with --method optimal (the "
                              "default)")
    c = 1.0
    if r_v > fill:
        c = min(c, fill / r_v)
    if r_a > fill:
        c = min(c, np.sqrt(fill / r_a))
    return JointFit(c, q, r_v, r_a)
