"""Joint consistency of the optimal reference's legs: re-plan a leg until the joints can follow.

The minimum-time legs (:mod:`slosh_cli.core.min_time.optimal_legs`) know only task limits. Each
leg is replayed in joint space with the controller's unconstrained tracking step (the square
system of :func:`slosh_cli.core.reactive.kin_scale.kinematic_leg`, which does the same for the
reactive generator); while a joint would use more than ``fill`` of its velocity or acceleration
limit the leg is re-planned with lower task limits (:func:`fit_leg`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from slosh_cli.core.paths import TaskLimits, unwrap_near
from slosh_cli.core.reactive.controller import DW, UP
from slosh_cli.core.robot.model import SINGULAR_CONDITION, RobotModel
from slosh_cli.errors import InfeasibleError, KinematicsError

if TYPE_CHECKING:
    from slosh_cli.core.min_time.optimal_legs import Leg

JOINT_FILL = 0.97
"""Share of a joint's velocity and acceleration limits a leg may use: the dry run's unconstrained
tracking is not exactly what the QP will do (its weights, its cone), so a small reserve stays."""
PEAK_PASSES = 4
"""Re-plans of a leg lowering only what binds (its peak velocity or its peak acceleration): a
slosh-limited leg stays below the task limits, so scaling the limits alone would change nothing."""
SCALE_PASSES = 4
"""Further re-plans with the whole leg time-scaled (c, c^2, c^3), if lowering the peaks alone did
not converge (the joint ratios are not exactly proportional to the task peaks)."""
REPLAN_UNDER = 0.98
"""Each re-plan aims this much under what the measured ratio asks for, so that the iteration
approaches the joint limit from below instead of oscillating around it."""
FITS = 0.999
"""A ratio scale above this fits: another re-plan would change the leg by less than 0.1 %."""
OVER_SCALED = 0.9
"""A carried-over joint scaling is dropped (the leg re-planned from the task limits) when the
leg then uses less than this share of ``fill``: it is more than this build needs."""
CARRY_STRETCH = 0.02
"""A leg planned with a carried-over joint scaling may last this share (and at least
CARRY_SAMPLES samples) longer than in the earlier build, else the scaling is dropped: a build for
a slightly smaller angle changes a leg by a fraction of a per cent, but the residual swing it
starts from may change more, and the carried per-axis limits (an axis the leg hardly used keeps
a small one) may then forbid damping it -- the leg only stops after waiting, twice as long."""
CARRY_SAMPLES = 2
GUESS_FILL = 0.97
"""A leg planned with guessed limits (``LegLimits.guessed``: the joint fit of the same leg on a
coarser sample step) is kept only if it uses at least this share of ``fill``; below, its limits
are raised by what the dry run leaves free (at most GUESS_RAISE) and the fit goes on from there:
the guess must not make the leg slower than fitting it on the fine step would."""
GUESS_RAISE = 1.25
UNUSED_SHARE = 1e-3
"""A DoF a leg does not use keeps this share of its task limit when the peaks are scaled (a
positive limit, which the SOCP needs)."""


@dataclass(frozen=True)
class LegLimits:
    """The task limits a leg was planned with and the time scale of what bound (1: none);
    ``guessed``: found on a coarser step (:data:`GUESS_FILL`), not by this leg's own dry run."""

    limits: TaskLimits
    scale: float
    guessed: bool = False


def carried_cap(n_earlier: int) -> int:
    """The most samples a leg planned with a carried-over scaling may have (CARRY_STRETCH)."""
    return n_earlier + max(CARRY_SAMPLES, int(np.ceil(CARRY_STRETCH * n_earlier)))


def fit_leg(plan_one: Callable[[TaskLimits, bool], Leg], limits: TaskLimits, carried: LegLimits | None,
            robot: RobotModel | None, q: np.ndarray | None, dt: float, fill: float,
            name: str, replay_dt: float | None = None) -> tuple[Leg, LegLimits, np.ndarray | None]:
    """Plan one leg (``plan_one`` of the task limits) and, with the robot at ``q``, re-plan it
    until a joint dry run fits within ``fill`` of the joint limits.

    The joint velocity and acceleration ratios r_v, r_a of the dry run give c_v = fill / r_v and
    c_a = fill / r_a; the leg is re-planned with what binds lowered (the peak task velocity by
    c_v, the peak acceleration by c_a, jerk with it) at most PEAK_PASSES times, then with the
    whole leg time-scaled (c, c^2, c^3) at most SCALE_PASSES more. Returns the leg, its limits and
    scale (the product of min(c_v, sqrt(c_a)), the time scale of what bound) and the joints at
    its end. ``carried`` is an earlier build's limits to start from: ``plan_one(lim, True)`` plans
    with them and may raise InfeasibleError when the leg would last longer than
    :func:`carried_cap` allows, and the leg is then planned from the task limits. Guessed
    limits (``carried.guessed``) that leave the joints more than :data:`GUESS_FILL` free are
    raised instead. ``name`` is the stop's, for the message. ``replay_dt``: the dry run's step
    (None: ``dt``; a leg planned on a coarser step is replayed on the controller's).

    Raises:
        InfeasibleError: no pass fits.
    """
    lim_c, scale = (limits, 1.0) if carried is None else (carried.limits, carried.scale)
    attempt = 0
    while attempt < PEAK_PASSES + SCALE_PASSES:
        try:
            leg = plan_one(lim_c, carried is not None and lim_c is carried.limits)
        except InfeasibleError:
            if carried is None or lim_c is not carried.limits:
                raise
            lim_c, scale, carried = limits, 1.0, None  # the carried scaling does not fit here
            continue
        if robot is None:
            return leg, LegLimits(lim_c, scale), q
        r_v, r_a, q_end = _joint_ratios(robot, q, leg, dt if replay_dt is None else replay_dt)
        c_v = min(1.0, fill / r_v if r_v > 0 else 1.0)
        c_a = min(1.0, fill / r_a if r_a > 0 else 1.0)
        if c_v >= FITS and c_a >= FITS:
            up_v, up_a = _raise(carried, limits, r_v, r_a, fill)
            if up_v > 1.0 or up_a > 1.0:
                # the coarse step's fit was more cautious than this leg needs: raise what it
                # lowered toward the joint limit and fit from there
                scale = min(1.0, scale * min(up_v, np.sqrt(up_a)))
                lim_c, carried = _scaled_peaks(limits, leg, up_v, up_a, dt), None
                attempt += 1
                continue
            if carried is not None and max(r_v, r_a) < OVER_SCALED * fill:
                # the carried-over scaling is more than this build needs (another residual
                # swing, a smaller angle): start again from the task limits
                lim_c, scale, carried = limits, 1.0, None
                continue
            return leg, LegLimits(lim_c, scale), q_end
        if attempt < PEAK_PASSES:
            c_v = REPLAN_UNDER * c_v if c_v < FITS else 1.0
            c_a = REPLAN_UNDER * c_a if c_a < FITS else 1.0
        else:
            c_v = REPLAN_UNDER * min(c_v, np.sqrt(c_a))
            c_a = c_v * c_v
        scale *= min(c_v, np.sqrt(c_a))
        lim_c = _scaled_peaks(limits, leg, c_v, c_a, dt)
        attempt += 1
    raise InfeasibleError(f"the optimal reference to {name} cannot be made to respect the joint "
                          "limits")


def _raise(carried: LegLimits | None, limits: TaskLimits, r_v: float, r_a: float,
           fill: float) -> tuple[float, float]:
    """For a leg planned with guessed limits that fits: the factors (>= 1) by which to raise
    its peak velocity and acceleration, each one that the guess lowered below the task limits
    while the dry run uses less than GUESS_FILL of ``fill`` for it (1: keep)."""
    if carried is None or not carried.guessed:
        return 1.0, 1.0

    def up(r: float, guess: np.ndarray, task: np.ndarray) -> float:
        lowered = bool(np.any(np.asarray(guess) < np.asarray(task)))
        if not lowered or r >= GUESS_FILL * fill:
            return 1.0
        return GUESS_RAISE if r <= 0 else min(GUESS_RAISE, REPLAN_UNDER * fill / r)

    g = carried.limits
    return (up(r_v, g.velocity, limits.velocity), up(r_a, g.acceleration, limits.acceleration))


def _scaled_peaks(limits: TaskLimits, leg: Leg, c_v: float, c_a: float, dt: float) -> TaskLimits:
    """Task limits: ``c_v`` times the leg's peak velocity and ``c_a`` times its peak acceleration
    per DoF, the peak jerk times ``c_a^1.5`` (the acceleration phases time-scaled by
    sqrt(c_a)); never above the given limits; a DoF the leg does not use keeps a small
    positive limit."""
    jerk = np.abs(np.diff(np.vstack([np.zeros(4), leg.acceleration]), axis=0)).max(axis=0) / dt
    out = []
    for peak, lim, c in ((np.abs(leg.velocity).max(axis=0), limits.velocity, c_v),
                         (np.abs(leg.acceleration).max(axis=0), limits.acceleration, c_a),
                         (jerk, limits.jerk, c_a**1.5)):
        out.append(np.minimum(lim, np.maximum(peak * c, UNUSED_SHARE * lim)))
    return TaskLimits(*out)


def _fine_samples(leg: Leg, sub: int) -> tuple[np.ndarray, np.ndarray]:
    """The leg's task positions and velocities at ``sub`` samples per sample (each sample's
    acceleration held over it, as the SOCP's motion is), for a dry run on the controller's step."""
    if sub == 1:
        return leg.position, leg.velocity
    u = np.arange(sub)[None, :, None] / sub  # share of a sample
    h = leg.solution.dt
    p, v, a = leg.position[:-1, None], leg.velocity[:-1, None], leg.acceleration[:-1, None]
    pos = p + v * u * h + 0.5 * a * (u * h) ** 2
    vel = v + a * u * h
    return (np.vstack([pos.reshape(-1, 4), leg.position[-1:]]),
            np.vstack([vel.reshape(-1, 4), leg.velocity[-1:]]))


def _joint_ratios(robot: RobotModel, q0: np.ndarray, leg: Leg, dt: float,
                  tilt_time_constant: float = 0.08) -> tuple[float, float, np.ndarray]:
    """Replay a leg in joint space with the controller's unconstrained tracking step (the same
    square system as :func:`slosh_cli.core.reactive.kin_scale.kinematic_leg`) on the step ``dt``
    (a leg planned on a multiple of it is replayed on ``dt``) and return the largest joint
    velocity and acceleration ratios (value / limit) and the joints at the end."""
    position, velocity = _fine_samples(leg, max(1, int(round(leg.solution.dt / dt))))
    lim = robot.limits
    q = np.asarray(q0, dtype=float).copy()
    qd = np.zeros_like(q)
    fs = robot.frame_state(q, qd)
    yaw = unwrap_near(fs.yaw, position[0, 3])
    x = np.array([*fs.position, yaw])
    r_v = r_a = 0.0
    for k in range(1, len(position)):
        xd = fs.velocity[UP]
        jac, jdq = fs.jacobian, fs.jdot_qdot
        r_p = position[k] - x - dt * xd - 0.5 * dt * dt * jdq[UP]
        r_vel = velocity[k] - xd - dt * jdq[UP]
        y = (0.5 * r_p + r_vel) / (1.25 * dt)
        zc = fs.rotation[:, 2]
        w_des = np.array([zc[1], -zc[0]]) / tilt_time_constant
        rhs = np.concatenate([y, (w_des - jac[DW] @ qd) / dt - jdq[DW]])
        mat = np.vstack([jac[UP], jac[DW]])
        if np.linalg.cond(mat) > SINGULAR_CONDITION:
            raise KinematicsError("the optimal reference crosses a singular pose of the robot")
        u = np.linalg.solve(mat, rhs)
        r_a = max(r_a, float(np.max(np.abs(u) / lim.a_max)))
        q = q + dt * qd + 0.5 * dt * dt * u
        qd = qd + dt * u
        r_v = max(r_v, float(np.max(np.abs(qd) / lim.v_max)))
        fs = robot.frame_state(q, qd)
        yaw = unwrap_near(fs.yaw, yaw)
        x = np.array([*fs.position, yaw])
    return r_v, r_a, q
