"""The flat candidate of ``slosh plan --orientation tilt``: the virtual-quadrotor reference of
Arrizabalaga et al., ICRA 2024 (:mod:`slosh_cli.core.baselines.gsft`: a least jerk-and-snap
polynomial per segment, the container's axis along the specific force ``a + g e_z``), on the
robot by pose IK, slowed by the least factor that ``verify``'s certificate passes.

Why a second tilt planner: the segment QP (:mod:`slosh_cli.core.tilt_plan.planner`) handles the
joints by outer rounds that scale its limits, and where the joints bind hardest a 3-4x excess
in the first round leaves it well inside the limits after the correction; the flat reference
has one knob (its time scale) on which the joints and the liquid both depend smoothly, and was
up to 10 % faster there (BENCHMARKS.md, "Motion time against the minimum-time bound": diagonal
and l_shape at 5-10 deg), while the QP is faster on every other benchmark row. So
:func:`slosh_cli.core.tilt_plan.fastest.fastest_orientation` keeps the fastest of the upright
plan, this one and the QP's.

Accepted only if :func:`slosh_cli.core.certify.verify.certify` passes on the joints' own poses
(forward kinematics of the IK, ``alpha_rel`` of both models for all time, within ``alpha_lim
(1 - margin)``), every joint keeps its range, velocity and acceleration limits (as the QP's
planner measures them) and the tilt its limit. The time scale is searched by doubling, then
geometric bisection to 0.2 %, taking the certificate as monotone in it (a scale found is
certified either way; a smaller certified one may be missed where it is not).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from slosh_cli.core.baselines.gsft import gsft_trajectory
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.paths import TaskLimits, Waypoint
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.core.robot.pose_ik import track_poses
from slosh_cli.core.tilt_plan.pendulum import angular_velocity, simulate_relative
from slosh_cli.core.tilt_plan.planner import (
    NotFaster,
    TiltOptions,
    TiltPlan,
    joint_rates,
    joint_use,
)
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InfeasibleError, KinematicsError, ModelError

MAX_SLOW = 16.0
"""The slowest time scale tried without a cap."""
RESOLUTION = 1.002
"""The bisection stops when the bracket's ratio is below this."""


def plan_flat(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint], limits: TaskLimits,
              liquid: LiquidModel, opts: TiltOptions,
              progress: Callable[[str], None] | None = None) -> TiltPlan:
    """The flat reference at the least certified time scale (module docstring).

    Raises:
        NotFaster: no certified scale arrives before ``opts.time_cap``.
        InfeasibleError: none up to :data:`MAX_SLOW`.
        KinematicsError: a pose out of the robot's reach.
    """
    if progress is not None:
        progress("searching its time scale")
    try:
        return _search(robot, q0, waypoints, limits, liquid, opts)
    except (np.linalg.LinAlgError, ModelError) as exc:   # e.g. a polynomial through points
        raise InfeasibleError(f"no flat reference: {exc}") from exc   # it cannot be fitted to


def _search(robot, q0, waypoints, limits, liquid, opts: TiltOptions) -> TiltPlan:
    wall = time.perf_counter()
    fs = robot.frame_state(q0)
    start = np.array([*fs.position, fs.yaw])
    tries = [0]

    def attempt(slow: float) -> TiltPlan | None:
        tries[0] += 1
        return _certified(robot, q0, start, waypoints, limits, liquid, opts, slow)

    first_time = _motion_time(start, waypoints, limits, opts, 1.0)
    hi = min(MAX_SLOW, opts.time_cap / first_time) if math.isfinite(opts.time_cap) else MAX_SLOW
    if hi <= 1.0:
        raise NotFaster(f"the flat reference takes {first_time:.3f} s at the task limits")
    best = attempt(1.0)
    lo = 1.0
    if best is None:
        best = attempt(hi)
        if best is None:
            if math.isfinite(opts.time_cap) and hi < MAX_SLOW:
                raise NotFaster(f"the flat reference is not certified before {opts.time_cap:.3f} s")
            raise InfeasibleError(f"the flat reference is not certified even {MAX_SLOW:g}x slower")
        while hi / lo > RESOLUTION:
            mid = math.sqrt(lo * hi)
            got = attempt(mid)
            if got is None:
                lo = mid
            else:
                hi, best = mid, got
    return _with_cost(best, tries[0], time.perf_counter() - wall)


def _motion_time(start, waypoints, limits, opts: TiltOptions, slow: float) -> float:
    """The arrival at the last stop; a time law the container cannot follow (falling faster
    than g) still has one: the task limits' (the search then tries it slower)."""
    try:
        traj, stops = gsft_trajectory(start, waypoints, limits, opts.dt, slow, opts.settle_time)
    except ModelError:
        traj, stops = gsft_trajectory(start, waypoints, limits, opts.dt, slow, opts.settle_time,
                                      oriented=False)
    return float(traj.t[max(stops.values())])


@dataclass(frozen=True)
class FlatOnRobot:
    """The flat reference at one time scale as joints (SI): the container motion ``ideal``
    (its stops: waypoint index -> sample), the joints ``q``, ``qd``, their largest velocity and
    acceleration over the limits per joint, whether they stay in range, and the container's
    poses from the joints' kinematics (``position``, ``rotation``, ``tilt``)."""

    ideal: Trajectory
    stops: dict[int, int]
    q: np.ndarray
    qd: np.ndarray
    velocity_ratio: np.ndarray
    acceleration_ratio: np.ndarray
    in_range: bool
    position: np.ndarray
    rotation: np.ndarray
    tilt: np.ndarray

    @property
    def within_joint_limits(self) -> bool:
        return bool(self.in_range and self.velocity_ratio.max() <= 1.0
                    and self.acceleration_ratio.max() <= 1.0)


def flat_on_robot(robot: RobotModel, q0, start, waypoints, limits: TaskLimits, dt: float,
                  slow: float, settle: float) -> FlatOnRobot:
    """The flat reference slowed by ``slow``, tracked by the pose IK from ``q0``.

    Raises:
        KinematicsError: a pose out of reach. ModelError: falling faster than g.
    """
    ideal, stops = gsft_trajectory(start, waypoints, limits, dt, slow, settle)
    q = track_poses(robot, q0, ideal.position, ideal.rotation)
    wl = robot.limits
    qd = joint_rates(q, dt)
    r_v, r_a = joint_use(qd, wl, dt)
    pos, rot = robot.positions(q)
    return FlatOnRobot(ideal=ideal, stops=stops, q=q, qd=qd, velocity_ratio=r_v.max(axis=0),
                       acceleration_ratio=r_a.max(axis=0),
                       in_range=bool(np.all(q >= wl.q_min) and np.all(q <= wl.q_max)),
                       position=pos, rotation=rot,
                       tilt=np.arccos(np.clip(rot[:, 2, 2], -1.0, 1.0)))


def _certified(robot: RobotModel, q0, start, waypoints, limits, liquid: LiquidModel,
               opts: TiltOptions, slow: float) -> TiltPlan | None:
    """The plan at time scale ``slow`` if every check passes, else None."""
    try:
        fr = flat_on_robot(robot, q0, start, waypoints, limits, opts.dt, slow, opts.settle_time)
    except (KinematicsError, ModelError):     # out of reach, or falling faster than g
        return None
    if not (fr.within_joint_limits and fr.tilt.max() <= opts.tilt_max):
        return None
    ideal, rot = fr.ideal, fr.rotation
    lim = opts.alpha_lim * (1.0 - opts.margin) if math.isfinite(opts.alpha_lim) else None
    traj = Trajectory(t=ideal.t, position=fr.position, velocity=ideal.velocity,
                      acceleration=ideal.acceleration, rotation=rot)
    cert = certify(traj, liquid, lim, rotations=rot)
    if cert.passed is False or not cert.ends_at_rest:
        return None
    _, alpha = simulate_relative(liquid, ideal.t, ideal.acceleration, rot[:, :, 2],
                                 angular_velocity(ideal.t, rot))
    ends = [0, *sorted(fr.stops.values())]
    return TiltPlan(t=ideal.t, position=fr.position, rotation=rot, q=fr.q, qd=fr.qd,
                    velocity=ideal.velocity, acceleration=ideal.acceleration, yaw=ideal.yaw,
                    alpha_rel=alpha, tilt=fr.tilt, stop_samples=fr.stops,
                    segment_times=tuple(float(ideal.t[b] - ideal.t[a]) for a, b in zip(ends, ends[1:])),
                    motion_time=float(ideal.t[ends[-1]]), joint_velocity_ratio=fr.velocity_ratio,
                    joint_acceleration_ratio=fr.acceleration_ratio, iterations=0,
                    planning_time=0.0, planner="flat", time_scale=slow)


def _with_cost(plan: TiltPlan, tries: int, seconds: float) -> TiltPlan:
    return replace(plan, iterations=tries, planning_time=seconds)


__all__ = ["plan_flat", "flat_on_robot", "FlatOnRobot", "MAX_SLOW"]
