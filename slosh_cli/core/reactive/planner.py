"""Run the anti-spilling controller along a path of waypoints (paper Section II) and collect the
trajectory and its statistics.

Modes
-----
``paper``
    Exactly the published scheme: the generator with the user's task limits, the QP with the
    one-sample envelope cone (``cone`` is forced to ``envelope``). It overshoots stops when the
    limits are aggressive: near a stop the generator asks for braking that the one-sample cone
    forbids once the oscillation sits at the limit.
``consistent`` (default)
    The same controller (cone ``envelope`` or ``tight``), but the generator's limits are made
    consistent with the joint limits (:mod:`slosh_cli.core.reactive.kin_scale`: each leg
    time-scaled until a joint dry run fits) and then with the slosh constraint
    (:mod:`slosh_cli.core.reactive.slosh_scale`: the largest acceleration scale, with the fastest
    jerk choice, whose perfectly tracked dry run keeps the cone's bound below the planning limit).
    With such a reference the cone is (almost) never active, the QP tracks exactly, the
    container arrives without overshoot, and the cone still guards every cycle.

Planning limit: ``alpha_plan = alpha_lim (1 - margin)`` (default margin 5 %), which covers the
difference between the planner's ZOH prediction and ``slosh verify``'s spline + nonlinear model.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.liquid.cone import coefficient_map
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.paths import TaskLimits, Waypoint, task_targets
from slosh_cli.core.reactive.controller import Controller, ControllerConfig
from slosh_cli.core.reactive.kin_scale import JointFit, kinematic_leg, time_scaled
from slosh_cli.core.reactive.plan_result import LegRecord, PlanResult, stop_report
from slosh_cli.core.reactive.reference import (
    ArrivalTolerance,
    OtgReference,
    ReferenceSource,
)
from slosh_cli.core.reactive.slosh_scale import bound_function, leg_ranges, shape_limits
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InfeasibleError, KinematicsError, ModelError

MODES = ("consistent", "paper")
RESYNC = (1e-4, 5e-3)
"""``consistent`` mode: deviation (m or rad, m/s or rad/s) below which the generator continues its
own profile instead of restarting from the actual state (see OtgReference)."""
KIN_PASSES = 3
"""Joint dry runs per leg in ``consistent`` mode (each re-scales the leg if a joint would not
fit)."""
KIN_FITS = 0.999
"""A joint dry run whose time scale is above this fits: another pass would change the leg by
less than 0.1 %."""
GEN_FILL = 0.98
"""Share of the task velocity/acceleration limits a reference the QP tracks is planned with: the
``consistent`` generator and the ``optimal`` method's reference (:func:`tracked_limits`)."""


def tracked_limits(limits: TaskLimits) -> TaskLimits:
    """The task limits a tracked reference is planned with: GEN_FILL of the velocity and
    acceleration limits the QP guards (its rows are first-order predictions). A reference on a
    limit leaves the QP no room to correct its tracking error, which then grows: a vertical
    zig-zag whose reference ran at the full 0.4 m/s and 2 m/s^2 lagged 7 mm behind it and
    overshot its stop by 19 mm (tests/test_min_time_reference.py)."""
    return TaskLimits(limits.velocity * GEN_FILL, limits.acceleration * GEN_FILL, limits.jerk)


@dataclass(frozen=True)
class PlanOptions:
    """Everything except the robot, start and path (see the module docstring).

    Attributes:
        dt: controller sample time, s.
        alpha_lim: sloshing angle limit, rad (``inf``: none).
        mode: ``consistent`` or ``paper``.
        cone: ``envelope`` or ``tight``.
        margin: relative safety margin under alpha_lim used for planning.
        settle_time: simulated hold after the last stop, s (in the trajectory).
        max_time: give up (not arrived) after this simulated time, s.
        pass_radius, pass_speed: pass-through waypoint handling (see OtgReference).
        liquids: further liquids the QP's cone guards too (a robust plan's grid).
    """

    dt: float = 0.004
    alpha_lim: float = float("inf")
    mode: str = "consistent"
    cone: str = "envelope"
    margin: float = 0.05
    settle_time: float = 0.5
    max_time: float = 60.0
    pass_radius: float = 0.005
    pass_speed: float = 0.5
    tol: ArrivalTolerance = ArrivalTolerance()
    liquids: tuple[LiquidModel, ...] = ()

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ModelError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if not self.dt > 0 or not self.alpha_lim > 0 or not 0 <= self.margin < 1:
            raise ModelError("need dt > 0, alpha_lim > 0 and 0 <= margin < 1")

    @property
    def alpha_plan(self) -> float:
        return self.alpha_lim * (1.0 - self.margin)


def _joint_fit(robot: RobotModel, q_start: np.ndarray, targets: np.ndarray,
               pass_through: list[bool], gen: TaskLimits, opts: PlanOptions, yaw0: float,
               name: str) -> tuple[float, JointFit]:
    """The time scale of one leg after up to KIN_PASSES joint dry runs, and the last dry run.

    The dry run is repeated with the scaled limits until the joints fit: the c^2 rule for the
    accelerations is exact for a time-scaled profile, not for the upright correction (on the
    diagonal benchmark path, ``bench/paths/diagonal.yaml``, one pass left joint 3 saturated)."""
    c = 1.0
    for _ in range(KIN_PASSES):
        try:
            fit = kinematic_leg(robot, q_start, targets, pass_through, time_scaled(gen, c),
                                opts.dt, opts.pass_radius, opts.pass_speed,
                                int(opts.max_time / opts.dt), yaw0=yaw0)
        except KinematicsError as exc:
            raise KinematicsError(f"{name}: {exc}") from exc
        if fit.time_scale >= KIN_FITS:
            break
        c *= fit.time_scale
    return c, fit


def _consistent_legs(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint],
                     targets: np.ndarray, start: np.ndarray, limits: TaskLimits,
                     liquid: LiquidModel, opts: PlanOptions) -> tuple[LegRecord, ...]:
    """Per leg: the generator's limits made consistent with the joints, then with the slosh."""
    pass_through = [w.pass_through for w in waypoints]
    gen = tracked_limits(limits)
    base, fits, q_leg = [], [], np.asarray(q0, dtype=float)
    for first, last in leg_ranges(pass_through):
        yaw0 = float(start[3] if first == 0 else targets[first - 1, 3])
        c, fit = _joint_fit(robot, q_leg, targets[first:last + 1], pass_through[first:last + 1],
                            gen, opts, yaw0, waypoints[last].name)
        q_leg = fit.q_end
        base.append(time_scaled(gen, c))
        fits.append((c, fit))
    shaped = shape_limits(targets, pass_through, start, base, liquid, opts)
    return tuple(LegRecord(sh, float(c), fit.velocity_ratio, fit.acceleration_ratio)
                 for sh, (c, fit) in zip(shaped, fits, strict=True))


def _generator(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint], targets: np.ndarray,
               start: np.ndarray, limits: TaskLimits, liquid: LiquidModel,
               opts: PlanOptions) -> tuple[OtgReference, tuple[LegRecord, ...]]:
    """The default reference, the ruckig generator of ``opts.mode``, and its leg records."""
    pass_through = [w.pass_through for w in waypoints]
    legs: tuple[LegRecord, ...] = ()
    if opts.mode == "consistent":
        legs = _consistent_legs(robot, q0, waypoints, targets, start, limits, liquid, opts)
        leg_limits = [leg.shaping.limits for leg in legs]
    else:
        leg_limits = [limits] * sum(1 for p in pass_through if not p)
    # paper: the generator restarts from the actual state every cycle, as published
    resync = (0.0, 0.0) if opts.mode == "paper" else RESYNC
    reference = OtgReference(targets, pass_through, leg_limits, opts.dt, start, opts.pass_radius,
                             opts.pass_speed, opts.tol, resync=resync)
    return reference, legs


class _Recorder:
    """What the simulation keeps of every sample and cycle."""

    def __init__(self) -> None:
        self.q, self.qd, self.x, self.v, self.alpha, self.tilt = [], [], [], [], [], []
        self.bound, self.active, self.target, self.slosh, self.ref = [], [], [], [], []
        self.solve_t, self.cycle_t, self.cycle_cpu = [], [], []
        self.fallbacks = 0
        self.motion_end: int | None = None

    def sample(self, ctrl: Controller, target: int, bound: float, active: bool) -> None:
        self.q.append(ctrl.q.copy())
        self.qd.append(ctrl.qd.copy())
        self.x.append(ctrl.task_position())
        self.v.append(ctrl.task_velocity()[:3])
        self.alpha.append(float(np.linalg.norm(ctrl.slosh[0])))
        self.tilt.append(ctrl.tilt)
        self.bound.append(bound)
        self.active.append(active)
        self.target.append(target)
        self.slosh.append(ctrl.slosh.copy())


def _simulate(ctrl: Controller, reference: ReferenceSource, opts: PlanOptions) -> _Recorder:
    """Run the controller on the reference until the settling after arrival (or max_time)."""
    dt = opts.dt
    n_max = int(round(opts.max_time / dt))
    n_settle = int(round(opts.settle_time / dt))
    rec = _Recorder()
    xdd = np.zeros(4)
    rec.sample(ctrl, 0, 0.0, False)
    k = 0
    while k < n_max:
        x, xd = ctrl.task_position(), ctrl.task_velocity()
        t0 = time.perf_counter()
        c0 = time.thread_time()
        ref = reference.next(x, xd, xdd)
        if ref.finished and rec.motion_end is None:
            rec.motion_end = k
        if rec.motion_end is not None and k - rec.motion_end >= n_settle:
            break
        try:
            info = ctrl.step(ref.position, ref.velocity)
        except InfeasibleError as exc:   # say where on the path: the joints alone do not
            raise InfeasibleError(
                f"at t = {k * dt:.3f} s, on the way to waypoint {ref.target + 1} (container at "
                f"{np.round(x[:3], 4).tolist()} m): {exc}") from exc
        rec.cycle_t.append(time.perf_counter() - t0)
        rec.cycle_cpu.append(time.thread_time() - c0)
        rec.solve_t.append(info.solve_s)
        rec.fallbacks += int(info.fallback)
        xd_new = ctrl.task_velocity()
        if np.max(np.abs(xd_new - ref.velocity)) < 1e-4:
            xdd = ref.acceleration
        else:
            xdd = (xd_new - xd) / dt
        rec.sample(ctrl, ref.target, info.bound, info.cone_active)
        rec.ref.append(np.concatenate([ref.position, ref.velocity]))
        k += 1
    return rec


def plan(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint], limits: TaskLimits,
         liquid: LiquidModel, opts: PlanOptions,
         reference: ReferenceSource | None = None) -> PlanResult:
    """Simulate the controller along the waypoints (see the module docstring).

    Args:
        reference: a custom reference source (the seam for other generators); default: the ruckig
            generator of ``opts.mode``.
    """
    if not waypoints:
        raise ModelError("a path needs at least one waypoint")
    if waypoints[-1].pass_through:
        raise ModelError("the last waypoint must be a stop (pass: false)")
    dt = opts.dt
    cone = "envelope" if opts.mode == "paper" else opts.cone
    ctrl = Controller(robot, liquid, limits, ControllerConfig(dt=dt, alpha=opts.alpha_plan, cone=cone,
                                                              liquids=tuple(opts.liquids)), q0)
    start = ctrl.task_position()
    targets = task_targets(waypoints, start)
    pass_through = [w.pass_through for w in waypoints]
    legs: tuple[LegRecord, ...] = ()
    if reference is None:
        reference, legs = _generator(robot, q0, waypoints, targets, start, limits, liquid,
                                     dataclasses.replace(opts, cone=cone))
    rec = _simulate(ctrl, reference, opts)
    n = len(rec.q)
    t = np.arange(n) * dt
    xs = np.array(rec.x)
    alpha = np.array(rec.alpha)
    # container velocity at the samples and the ZOH acceleration between them (the mean over
    # each sample, the input the controller propagates the slosh model with): verify then
    # certifies the motion exactly as it was simulated, not a spline through the positions
    vs = np.array(rec.v)
    acc = np.vstack([np.diff(vs, axis=0) / dt, np.zeros((1, 3))])
    traj = Trajectory(t=t, position=xs[:, :3], yaw=xs[:, 3], q=np.array(rec.q), qd=np.array(rec.qd),
                      velocity=vs, acceleration=acc, acc_hold="zoh",
                      alpha=alpha, tilt=np.array(rec.tilt))
    m_end = rec.motion_end if rec.motion_end is not None else n - 1
    after = bound_function(cone)((coefficient_map(liquid) @ rec.slosh[m_end]).T)
    stops = stop_report(traj, targets, pass_through, np.array(rec.target), start,
                        opts.tol.position, rec.motion_end)
    act = np.array(rec.active[1:], dtype=bool)
    return PlanResult(trajectory=traj, motion_time=m_end * dt, alpha_max=float(alpha.max()),
                      after_motion_bound=float(after),
                      cone_active_share=float(act[:m_end].mean()) if m_end > 0 else 0.0,
                      solve_times=np.array(rec.solve_t), cycle_times=np.array(rec.cycle_t),
                      cycle_cpu_times=np.array(rec.cycle_cpu), fallbacks=rec.fallbacks,
                      restarts=int(getattr(reference, "restarts", 0)),
                      arrived=rec.motion_end is not None, stops=stops, legs=legs,
                      tilt_max=float(np.max(rec.tilt)), bound=np.array(rec.bound),
                      cone_active=np.array(rec.active), targets=targets,
                      reference_samples=np.array(rec.ref))
