"""The time-optimal container trajectory as the reference the reactive QP tracks (``--method optimal``).

This module plans the legs for one angle; :mod:`slosh_cli.core.min_time.certified_reference` picks the
angle so that the reference certifies below the limit (what ``slosh plan`` uses).

Built before the run, one *leg* per stop (the motion from one stop to the next, through its
pass-through waypoints): :func:`slosh_cli.core.min_time.segment.min_time_segment` with the planner's
task limits (velocity, acceleration and jerk per axis, x y z) and the planning angle limit
applied as the controller's own cone (the free-oscillation bound after every sample, which
implies the bound at arrival), plus ``substeps`` tilt checks inside each sample, and lowered
where the container accelerates downwards (``vertical=True``: the effective gravity g + a_z is
smaller there and the nonlinear pendulum tilts more than the linear model says). Each leg starts from the slosh state the previous
leg's prediction leaves (so a stop that still oscillates is planned for, not assumed at rest).
Pass-through waypoints are passed at a fixed share of the leg's time: the share at which the
time-optimal TOPP-RA timing along the spline through them (quasi-static tilt limit) passes them
(:func:`slosh_cli.core.baselines.toppra.passage_fractions`; shares of the polyline's length if
TOPP-RA fails). With the shares fixed the leg is the minimum for that timing, not over all. Yaw does not slosh: each leg's yaw is a trapezoid from the
leg's start heading to the stop's heading stretched to the leg's duration (the leg is made
longer if the yaw limits need it); headings given at pass-through waypoints are not followed.

At run time ``next`` returns the precomputed sample one step ahead. A leg follows the previous
one without waiting (it was planned from the slosh state the previous leg leaves at arrival;
waiting would change its phase); after the last leg the reference holds the last stop until the
actual container has arrived (``ArrivalTolerance``) and is then ``finished``. It records the largest distance
between the actual state and the sample it was asked to track (``max_deviation``): when joint
limits or the QP's cone bind, the QP deviates from the reference and this says by how much.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.baselines.toppra import passage_fractions
from slosh_cli.core.liquid.cone import cone_kind
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.segment import (
    MinTimeResult,
    SegmentOptions,
    min_time_segment,
    trapezoid_time,
)
from slosh_cli.core.paths import TaskLimits, Waypoint, task_targets, unwrap_near
from slosh_cli.core.reactive.controller import DW, UP
from slosh_cli.core.reactive.reference import ArrivalTolerance, Reference
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.errors import InfeasibleError, KinematicsError, ModelError


def yaw_profile(y0: float, y1: float, duration: float, v_max: float, a_max: float,
                t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest trapezoid from ``y0`` to ``y1`` lasting exactly ``duration`` (>= the minimum).

    Uses the full acceleration ``a_max`` and the cruise speed that makes it last ``duration``.
    Returns position, velocity, acceleration at the times ``t`` (clipped to [0, duration]).
    """
    d = float(y1 - y0)
    t = np.clip(np.asarray(t, dtype=float), 0.0, duration)
    if d == 0.0 or duration <= 0:
        z = np.zeros_like(t)
        return z + y0, z, z
    sgn, d = np.sign(d), abs(d)
    disc = (a_max * duration) ** 2 - 4.0 * a_max * d
    if disc < -1e-9 * (a_max * duration) ** 2:
        raise ModelError("yaw profile shorter than the yaw limits allow")
    v = 0.5 * (a_max * duration - np.sqrt(max(disc, 0.0)))
    v = min(v, v_max)
    ta = v / a_max
    tc = duration - 2 * ta
    pos = np.where(t < ta, 0.5 * a_max * t**2,
                   np.where(t < ta + tc, 0.5 * a_max * ta**2 + v * (t - ta),
                            d - 0.5 * a_max * (duration - t) ** 2))
    vel = np.where(t < ta, a_max * t, np.where(t < ta + tc, v, a_max * (duration - t)))
    acc = np.where(t < ta, a_max, np.where(t < ta + tc, 0.0, -a_max))
    return y0 + sgn * pos, sgn * vel, sgn * acc


@dataclass(frozen=True)
class Leg:
    """One precomputed leg: task samples (n+1, 4) of position, velocity, acceleration (ZOH),
    the waypoint index each sample heads for, and the min-time solution behind it."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    target: np.ndarray
    solution: MinTimeResult
    stop: int

    @property
    def n(self) -> int:
        return self.position.shape[0] - 1


class OptimalReference:
    """A :class:`slosh_cli.core.reactive.reference.ReferenceSource` replaying the min-time legs.

    Args:
        waypoints: the path (planner waypoints; the last one is a stop).
        start: task position (x, y, z, yaw) at the start, at rest.
        limits: the planner's task limits (velocity and acceleration used; jerk is not).
        liquid: the linear model the QP predicts with.
        dt: controller sample time, s.
        alpha: planning angle limit, rad (``inf``: none).
        substeps: tilt checks per sample in the SOCP (1 = samples only).
        cone: the controller's cone kind (``tight`` or ``envelope``): the reference keeps the
            same free-oscillation bound after every sample, so the QP never has to clip it.
        use_jerk: also respect the task jerk limits (on the held acceleration's steps), which
            keeps the reference trackable within the joint acceleration limits.
        tol: when the container counts as arrived at a stop.
        max_time: give up planning a leg longer than this, s.
        robot, q0: if given, each leg is dry-run in joint space (the controller's unconstrained
            tracking, as ``core.kin_scale`` does for the generator) and, if a joint would use
            more than ``fill`` of its velocity or acceleration limit, re-planned with what
            binds lowered (the peak task velocity by fill / velocity ratio, the peak
            acceleration by fill / acceleration ratio, jerk with it), at most 4 times, then
            with the whole leg time-scaled (c, c^2, c^3), at most 4 more; ``scales`` lists
            per leg the product of min(c_v, sqrt(c_a)), the time scale of what bound).
        start_limits: per leg, the task limits and scale to start from (``leg_limits`` of an
            earlier build, e.g. for a smaller angle: the joint scaling found there carries over).
    """

    def __init__(self, waypoints: list[Waypoint], start: np.ndarray, limits: TaskLimits,
                 liquid: LiquidModel, dt: float, alpha: float, *, substeps: int = 2,
                 use_jerk: bool = True, cone: str = "tight",
                 tol: ArrivalTolerance = ArrivalTolerance(), max_time: float = 60.0,
                 robot: RobotModel | None = None, q0: np.ndarray | None = None,
                 fill: float = 0.97,
                 start_limits: list[tuple[TaskLimits, float]] | None = None) -> None:
        if not waypoints or waypoints[-1].pass_through:
            raise ModelError("a path needs waypoints and its last one must be a stop")
        start = np.asarray(start, dtype=float)
        self.targets = task_targets(waypoints, start)
        self.tol = tol
        self.dt = float(dt)
        self.legs: list[Leg] = []
        self.scales: list[float] = []
        self.leg_limits: list[tuple[TaskLimits, float]] = []
        q = None if q0 is None else np.asarray(q0, dtype=float)
        if robot is not None and q is None:
            raise ModelError("a joint-consistent optimal reference needs q0 with the robot")
        s0 = np.zeros((2, 2))
        prev = start
        vias: list[int] = []
        for i, wp in enumerate(self.targets):
            if waypoints[i].pass_through:
                vias.append(i)
                continue
            carried = start_limits is not None and start_limits[len(self.legs)][1] < 1.0
            lim_c, scale = start_limits[len(self.legs)] if carried else (limits, 1.0)
            attempt = 0
            while attempt < 8:
                leg = self._leg(prev, wp, i, vias, lim_c, liquid, alpha, substeps, s0, max_time,
                                use_jerk, cone)
                if robot is None:
                    break
                r_v, r_a, q_end = _joint_ratios(robot, q, leg, self.dt)
                c_v = min(1.0, fill / r_v if r_v > 0 else 1.0)
                c_a = min(1.0, fill / r_a if r_a > 0 else 1.0)
                if c_v >= 0.999 and c_a >= 0.999:
                    if carried and max(r_v, r_a) < 0.9 * fill:
                        # the carried-over scaling is more than this build needs (another
                        # residual swing, a smaller angle): start again from the task limits
                        lim_c, scale, carried = limits, 1.0, False
                        continue
                    break
                # lower what the leg actually uses (a slosh-limited leg stays below the task
                # limits, so scaling the limits alone would change nothing): first only what
                # binds (the peak velocity by c_v, the peak acceleration by c_a), then, if that
                # does not converge, the whole leg as a time scaling (c, c^2, c^3)
                if attempt < 4:
                    c_v = 0.98 * c_v if c_v < 0.999 else 1.0
                    c_a = 0.98 * c_a if c_a < 0.999 else 1.0
                else:
                    c_v = 0.98 * min(c_v, np.sqrt(c_a))
                    c_a = c_v * c_v
                scale *= min(c_v, np.sqrt(c_a))
                lim_c = _scaled_peaks(limits, leg, c_v, c_a, self.dt)
                attempt += 1
            else:
                raise InfeasibleError(f"the optimal reference to {waypoints[i].name} cannot be made "
                                      "to respect the joint limits")
            if robot is not None:
                q = q_end
            self.scales.append(scale)
            self.leg_limits.append((lim_c, scale))
            self.legs.append(leg)
            sol = leg.solution
            s0 = np.array([sol.tilt[-1], sol.tilt_rate[-1]])
            prev = wp
            vias = []
        self.leg = 0
        self.k = 0
        self.finished = False
        self.max_deviation = 0.0
        self._last: np.ndarray | None = None
        self.planned_alpha = float(alpha)
        self.certified = float("nan")

    def _leg(self, prev, wp, i, vias, limits, liquid, alpha, substeps, s0, max_time, use_jerk, cone):
        vel, acc, jerk = (np.asarray(limits.velocity), np.asarray(limits.acceleration),
                          np.asarray(limits.jerk))
        t_yaw = trapezoid_time(wp[3] - prev[3], vel[3], acc[3])
        fractions = None
        if vias:
            fractions = passage_fractions(np.vstack([prev[:3], self.targets[vias, :3], wp[:3]]),
                                          vel[:3], acc[:3], alpha)
        opts = SegmentOptions(via=self.targets[vias, :3] if vias else None,
                              via_fractions=fractions, substeps=substeps, s0=s0,
                              min_samples=int(np.ceil(t_yaw / self.dt - 1e-9)),
                              max_time=max_time, jerk=jerk[:3] if use_jerk else None,
                              sample_bound=cone_kind(cone), vertical=True)
        sol = min_time_segment(prev[:3], wp[:3], liquid, vel[:3], acc[:3], alpha, self.dt, opts)
        yp, yv, _ = yaw_profile(prev[3], wp[3], sol.time, vel[3], acc[3], sol.t)
        # ZOH yaw acceleration of each sample interval: mean acceleration over it
        ya_zoh = np.append(np.diff(yv) / self.dt, 0.0)
        target = np.full(sol.n + 1, i)  # a sample heads for the first waypoint not yet passed
        for j, k in reversed(list(zip(vias, _via_samples(sol, self.targets[vias, :3])))):
            target[: k + 1] = j
        return Leg(position=np.column_stack([sol.position, yp]),
                   velocity=np.column_stack([sol.velocity, yv]),
                   acceleration=np.column_stack([sol.acceleration, ya_zoh]),
                   target=target, solution=sol, stop=i)

    @property
    def planned_time(self) -> float:
        """Sum of the legs' durations (the reference's motion time if tracked exactly), s."""
        return float(sum(leg.n for leg in self.legs) * self.dt)

    def _arrived(self, x: np.ndarray, xd: np.ndarray, wp: np.ndarray) -> bool:
        t = self.tol
        return (np.linalg.norm(x[:3] - wp[:3]) <= t.position and abs(x[3] - wp[3]) <= t.yaw
                and np.linalg.norm(xd[:3]) <= t.speed and abs(xd[3]) <= t.speed)

    def next(self, x: np.ndarray, xd: np.ndarray, xdd: np.ndarray) -> Reference:
        x = np.asarray(x, dtype=float)
        if self._last is not None:
            self.max_deviation = max(self.max_deviation, float(np.linalg.norm(x[:3] - self._last)))
        leg = self.legs[self.leg]
        if self.k >= leg.n and not self.finished:
            if self.leg + 1 < len(self.legs):
                # next leg right away: it was planned from this leg's slosh state at arrival,
                # which waiting would change (the QP tracks the stop within its tolerance)
                self.leg += 1
                self.k = 0
                leg = self.legs[self.leg]
            elif self._arrived(x, np.asarray(xd, dtype=float), self.targets[leg.stop]):
                self.finished = True
        if self.finished:
            wp = self.targets[-1]
            z = np.zeros(4)
            self._last = wp[:3].copy()
            return Reference(wp.copy(), z, z, len(self.targets) - 1, True)
        self.k = min(self.k + 1, leg.n)
        k = self.k
        self._last = leg.position[k, :3].copy()
        acc = leg.acceleration[k] if k < leg.n else np.zeros(4)
        return Reference(leg.position[k].copy(), leg.velocity[k].copy(), acc.copy(),
                         int(leg.target[k]), False)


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
        out.append(np.minimum(lim, np.maximum(peak * c, 1e-3 * lim)))
    return TaskLimits(*out)


def _joint_ratios(robot: RobotModel, q0: np.ndarray, leg: Leg, dt: float,
                  tilt_time_constant: float = 0.08) -> tuple[float, float, np.ndarray]:
    """Replay a leg in joint space with the controller's unconstrained tracking step (the same
    square system as ``core.kin_scale.kinematic_leg``) and return the largest joint velocity and
    acceleration ratios (value / limit) and the joints at the end."""
    lim = robot.limits
    q = np.asarray(q0, dtype=float).copy()
    qd = np.zeros_like(q)
    fs = robot.frame_state(q, qd)
    yaw = unwrap_near(fs.yaw, leg.position[0, 3])
    x = np.array([*fs.position, yaw])
    r_v = r_a = 0.0
    for k in range(1, leg.n + 1):
        xd = fs.velocity[UP]
        jac, jdq = fs.jacobian, fs.jdot_qdot
        r_p = leg.position[k] - x - dt * xd - 0.5 * dt * dt * jdq[UP]
        r_vel = leg.velocity[k] - xd - dt * jdq[UP]
        y = (0.5 * r_p + r_vel) / (1.25 * dt)
        zc = fs.rotation[:, 2]
        w_des = np.array([zc[1], -zc[0]]) / tilt_time_constant
        rhs = np.concatenate([y, (w_des - jac[DW] @ qd) / dt - jdq[DW]])
        mat = np.vstack([jac[UP], jac[DW]])
        if np.linalg.cond(mat) > 1e6:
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


def _via_samples(sol: MinTimeResult, vias: np.ndarray) -> list[int]:
    """Sample index at which the solution passes each via point (the closest sample, in order)."""
    out = []
    start = 0
    for v in vias:
        d = np.linalg.norm(sol.position[start:] - v, axis=1)
        k = start + int(np.argmin(d))
        out.append(k)
        start = k
    return out
