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
    The same controller (cone ``envelope`` or ``tight``), but the generator's translational
    acceleration and jerk limits are made *consistent with the slosh constraint* before the run:
    for each leg (the motion ending at a stop) a dry run of the generator, tracked perfectly and
    fed through the same exact ZOH slosh model from the predicted slosh state at the leg's start,
    must keep the cone's bound (the free-oscillation bound after every sample, the quantity the QP
    constrains) below the planning limit. The largest acceleration scale that passes is found by
    bisection, for three jerk choices (jerk scaled with the acceleration, or ramps of a half or
    a whole damped period, which cancel the residual oscillation), and the fastest is kept. With
    such a reference the cone is (almost) never active, the QP tracks exactly, the container
    arrives without overshoot, and the cone still guards every cycle.

Planning limit: ``alpha_plan = alpha_lim (1 - margin)`` (default margin 5 %), which covers the
difference between the planner's ZOH prediction and ``slosh verify``'s spline + nonlinear model.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from slosh_cli.core.liquid.cone import coefficient_map, cone_kind
from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.core.paths import TaskLimits, Waypoint, task_targets
from slosh_cli.core.reactive.controller import Controller, ControllerConfig
from slosh_cli.core.reactive.kin_scale import kinematic_leg, time_scaled
from slosh_cli.core.reactive.reference import (
    ArrivalTolerance,
    OtgReference,
    ReferenceSource,
)
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import KinematicsError, ModelError

MODES = ("consistent", "paper")
JERK_MODES = ("scaled", "half_period", "period")
"""Jerk choices tried per leg in ``consistent`` mode: jerk scaled with the acceleration, or jerk
ramps lasting RAMP_PERIODS damped periods."""
RAMP_PERIODS = {"half_period": 0.5, "period": 1.0, "1.5_periods": 1.5, "2_periods": 2.0}
RESYNC = (1e-4, 5e-3)
"""``consistent`` mode: deviation (m or rad, m/s or rad/s) below which the generator continues its
own profile instead of restarting from the actual state (see OtgReference)."""
KIN_PASSES = 3
"""Joint dry runs per leg in ``consistent`` mode (each re-scales the leg if a joint would not fit)."""
GEN_FILL = 0.98
"""Share of the task velocity/acceleration limits the generator uses in ``consistent`` mode."""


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

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ModelError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if not self.dt > 0 or not self.alpha_lim > 0 or not 0 <= self.margin < 1:
            raise ModelError("need dt > 0, alpha_lim > 0 and 0 <= margin < 1")

    @property
    def alpha_plan(self) -> float:
        return self.alpha_lim * (1.0 - self.margin)


@dataclass
class PlanResult:
    """The planned trajectory and its figures (SI; angles rad)."""

    trajectory: Trajectory
    motion_time: float
    alpha_max: float
    after_motion_bound: float
    cone_active_share: float
    solve_times: np.ndarray
    cycle_times: np.ndarray
    fallbacks: int
    arrived: bool
    stops: list[dict] = field(default_factory=list)
    leg_scales: list[dict] = field(default_factory=list)
    tilt_max: float = 0.0
    bound: np.ndarray | None = None
    cone_active: np.ndarray | None = None
    targets: np.ndarray | None = None
    reference: np.ndarray | None = None
    restarts: int = 0
    cycle_cpu_times: np.ndarray | None = None


def _bound_fn(cone: str):
    """The cone kind's scalar bound of the free-oscillation coefficients C (2, 2)."""
    return cone_kind(cone).bound


def _dry_run(src: OtgReference, x0: np.ndarray, s0: np.ndarray, liquid: LiquidModel, dt: float,
             bound, stop_leg: int, max_steps: int):
    """Perfect tracking of the generator through the ZOH slosh model until leg ``stop_leg`` ends.

    Returns (max bound, steps, slosh state at the end, position at the end)."""
    disc = discretise(liquid, dt)
    m = coefficient_map(liquid)
    x, xd, xdd = x0.copy(), np.zeros(4), np.zeros(4)
    s = s0.copy()
    worst = 0.0
    for k in range(max_steps):
        if src.leg > stop_leg or src.finished:
            return worst, k, s, x
        ref = src.next(x, xd, xdd)
        if ref.finished:
            return worst, k, s, x
        a = (ref.velocity[:2] - xd[:2]) / dt
        s = disc.phi @ s + np.outer(disc.gamma0, a)
        worst = max(worst, bound((m @ s).T))
        x, xd, xdd = ref.position, ref.velocity, ref.acceleration
    return np.inf, max_steps, s, x


def leg_ranges(pass_through: list[bool]) -> list[tuple[int, int]]:
    """(first, last) waypoint index of each leg; a leg ends at a stop."""
    out, begin = [], 0
    for i, p in enumerate(pass_through):
        if not p:
            out.append((begin, i))
            begin = i + 1
    return out


def shape_limits(targets: np.ndarray, pass_through: list[bool], start: np.ndarray,
                 base: list[TaskLimits], liquid: LiquidModel, opts: PlanOptions) -> tuple[list[TaskLimits], list[dict]]:
    """Per-leg generator limits consistent with the slosh limit (``consistent`` mode), from the
    per-leg base limits (already time-scaled for the joints)."""
    if not np.isfinite(opts.alpha_lim):
        return list(base), [{"leg": i, "acc_scale": 1.0} for i in range(len(base))]
    bound = _bound_fn(opts.cone)
    period = 2 * np.pi / liquid.omega_d
    max_steps = int(opts.max_time / opts.dt)
    chosen: list[TaskLimits] = []
    info: list[dict] = []
    s_start = np.zeros((2, 2))
    x_start = np.asarray(start, dtype=float)
    # the legs: waypoint index ranges
    ends = [i for i, p in enumerate(pass_through) if not p]
    begin = 0
    for leg, end in enumerate(ends):
        limits = base[leg]
        sub_t = targets[begin:end + 1]
        sub_p = pass_through[begin:end + 1]

        def run(lim: TaskLimits):
            src = OtgReference(sub_t, sub_p, [lim], opts.dt, x_start, opts.pass_radius,
                               opts.pass_speed, ArrivalTolerance(1e-9, 1e-9, 1e-9))
            return _dry_run(src, x_start, s_start, liquid, opts.dt, bound, 0, max_steps)

        best = None
        for jerk_mode in JERK_MODES:
            def lim_of(scale: float) -> TaskLimits:
                acc = limits.acceleration[0] * scale
                if jerk_mode == "scaled":
                    jscale = scale
                else:
                    ramp = period * RAMP_PERIODS[jerk_mode]
                    jscale = min(scale, acc / ramp / limits.jerk[0])
                return limits.scaled(scale, jscale)

            lo, hi = 0.0, 1.0
            res_hi = run(lim_of(hi))
            if res_hi[0] <= opts.alpha_plan:
                lo_res, lo = res_hi, hi
            else:
                lo_res = None
                for _ in range(12):
                    mid = 0.5 * (lo + hi)
                    r = run(lim_of(mid))
                    if r[0] <= opts.alpha_plan:
                        lo, lo_res = mid, r
                    else:
                        hi = mid
            if lo_res is None:
                continue
            cand = (lo_res[1], lo, jerk_mode, lim_of(lo), lo_res)
            if best is None or cand[0] < best[0]:
                best = cand
        if best is None:  # nothing passes: the smallest scale tried, the cone will guard it
            lim = limits.scaled(1e-3, 1e-3)
            r = run(lim)
            best = (r[1], 1e-3, "scaled", lim, r)
        steps, scale, jerk_mode, lim, r = best
        chosen.append(lim)
        info.append({"leg": leg, "acc_scale": float(scale), "jerk_mode": jerk_mode,
                     "acceleration": float(lim.acceleration[0]), "jerk": float(lim.jerk[0]),
                     "dry_run_time_s": steps * opts.dt, "dry_run_bound_deg": float(np.degrees(r[0]))})
        s_start, x_start = r[2], targets[end]
        begin = end + 1
    return chosen, info


def plan(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint], limits: TaskLimits,
         liquid: LiquidModel, opts: PlanOptions, reference: ReferenceSource | None = None) -> PlanResult:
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
    ctrl = Controller(robot, liquid, limits, ControllerConfig(dt=dt, alpha=opts.alpha_plan, cone=cone), q0)
    start = ctrl.task_position()
    targets = task_targets(waypoints, start)
    pass_through = [w.pass_through for w in waypoints]
    leg_info: list[dict] = []
    if reference is None:
        if opts.mode == "consistent":
            # the generator plans at GEN_FILL of the task limits the QP guards, so the QP's rows
            # (first-order predictions) never fight a reference that sits exactly on a limit
            gen = TaskLimits(limits.velocity * GEN_FILL, limits.acceleration * GEN_FILL, limits.jerk)
            base, q_leg = [], np.asarray(q0, dtype=float)
            kin_info = []
            for first, last in leg_ranges(pass_through):
                # dry-run again with the scaled limits until the joints fit (the c^2 rule for the
                # accelerations is exact for a time-scaled profile, not for the upright
                # correction; on the diagonal benchmark path one pass left joint 3 saturated)
                c, q_start = 1.0, q_leg
                for _ in range(KIN_PASSES):
                    try:
                        c_k, q_leg, ratios = kinematic_leg(
                            robot, q_start, targets[first:last + 1], pass_through[first:last + 1],
                            time_scaled(gen, c), dt, opts.pass_radius, opts.pass_speed,
                            int(opts.max_time / dt),
                            yaw0=float(start[3] if first == 0 else targets[first - 1, 3]))
                    except KinematicsError as exc:
                        raise KinematicsError(f"{waypoints[last].name}: {exc}") from exc
                    if c_k >= 0.999:
                        break
                    c *= c_k
                base.append(time_scaled(gen, c))
                kin_info.append({"time_scale": float(c), "joint_velocity_ratio": ratios[0],
                                 "joint_acceleration_ratio": ratios[1]})
            leg_limits, leg_info = shape_limits(targets, pass_through, start, base, liquid,
                                                PlanOptions(**{**opts.__dict__, "cone": cone}))
            for d, k in zip(leg_info, kin_info):
                d.update(k)
        else:
            leg_limits = [limits] * sum(1 for p in pass_through if not p)
        # paper: the generator restarts from the actual state every cycle, as published
        resync = (0.0, 0.0) if opts.mode == "paper" else RESYNC
        reference = OtgReference(targets, pass_through, leg_limits, dt, start, opts.pass_radius,
                                 opts.pass_speed, opts.tol, resync=resync)
    n_max = int(round(opts.max_time / dt))
    n_settle = int(round(opts.settle_time / dt))
    rec_q, rec_qd, rec_x, rec_a, rec_tilt, rec_b, rec_act, rec_tg = [], [], [], [], [], [], [], []
    rec_s, rec_ref, rec_v = [], [], []
    solve_t, cycle_t, cycle_cpu = [], [], []
    fallbacks = 0
    xdd = np.zeros(4)

    def record(target: int, bound: float, active: bool) -> None:
        rec_q.append(ctrl.q.copy())
        rec_qd.append(ctrl.qd.copy())
        rec_x.append(ctrl.task_position())
        rec_v.append(ctrl.task_velocity()[:3])
        rec_a.append(float(np.linalg.norm(ctrl.slosh[0])))
        rec_tilt.append(ctrl.tilt)
        rec_b.append(bound)
        rec_act.append(active)
        rec_tg.append(target)
        rec_s.append(ctrl.slosh.copy())

    record(0, 0.0, False)
    motion_end = None
    arrived = False
    k = 0
    while k < n_max:
        x, xd = ctrl.task_position(), ctrl.task_velocity()
        t0 = time.perf_counter()
        c0 = time.thread_time()
        ref = reference.next(x, xd, xdd)
        if ref.finished and motion_end is None:
            motion_end = k
            arrived = True
        if motion_end is not None and k - motion_end >= n_settle:
            break
        info = ctrl.step(ref.position, ref.velocity)
        cycle_t.append(time.perf_counter() - t0)
        cycle_cpu.append(time.thread_time() - c0)
        solve_t.append(info.solve_s)
        fallbacks += int(info.fallback)
        xd_new = ctrl.task_velocity()
        if np.max(np.abs(xd_new - ref.velocity)) < 1e-4:
            xdd = ref.acceleration
        else:
            xdd = (xd_new - xd) / dt
        record(ref.target, info.bound, info.cone_active)
        rec_ref.append(np.concatenate([ref.position, ref.velocity]))
        k += 1
    n = len(rec_q)
    t = np.arange(n) * dt
    xs = np.array(rec_x)
    alpha = np.array(rec_a)
    # container velocity at the samples and the ZOH acceleration between them (the mean over
    # each sample, the input the controller propagates the slosh model with): verify then
    # certifies the motion exactly as it was simulated, not a spline through the positions
    vs = np.array(rec_v)
    acc = np.vstack([np.diff(vs, axis=0) / dt, np.zeros((1, 3))])
    traj = Trajectory(t=t, position=xs[:, :3], yaw=xs[:, 3], q=np.array(rec_q), qd=np.array(rec_qd),
                      velocity=vs, acceleration=acc, acc_hold="zoh",
                      alpha=alpha, tilt=np.array(rec_tilt))
    m_end = motion_end if motion_end is not None else n - 1
    mmap = coefficient_map(liquid)
    bnd = _bound_fn(cone)
    after = bnd((mmap @ rec_s[m_end]).T)
    stops = stop_report(traj, targets, pass_through, np.array(rec_tg), start, opts.tol.position, motion_end)
    act = np.array(rec_act[1:], dtype=bool)
    return PlanResult(trajectory=traj, motion_time=m_end * dt, alpha_max=float(alpha.max()),
                      after_motion_bound=float(after),
                      cone_active_share=float(act[:m_end].mean()) if m_end > 0 else 0.0,
                      solve_times=np.array(solve_t), cycle_times=np.array(cycle_t),
                      fallbacks=fallbacks, arrived=arrived, stops=stops, leg_scales=leg_info,
                      tilt_max=float(np.max(rec_tilt)), bound=np.array(rec_b),
                      cone_active=np.array(rec_act), targets=targets,
                      reference=np.array(rec_ref), restarts=int(getattr(reference, 'restarts', 0)),
                      cycle_cpu_times=np.array(cycle_cpu))


def stop_report(traj: Trajectory, targets: np.ndarray, pass_through: list[bool], tg: np.ndarray,
                start: np.ndarray, tol: float, motion_end: int | None) -> list[dict]:
    """Per stop: arrival time, error there, overshoot along the approach direction (m).

    The overshoot is the largest excursion beyond the stop along the direction it was approached
    from (the previous waypoint to the stop), from the start of the leg until the next leg starts
    (for the last stop: until the end of the trajectory, settling included)."""
    out = []
    prev = np.asarray(start[:3], dtype=float)
    pos = traj.position
    n = len(pos)
    for i, wp in enumerate(targets):
        if pass_through[i]:
            prev = wp[:3]
            continue
        idx = np.where(tg == i)[0]
        last = i == len(targets) - 1
        if idx.size == 0 or (last and motion_end is None) or (not last and idx[-1] + 1 >= n - 1 and motion_end is None):
            out.append({"waypoint": i, "arrived": False})
            prev = wp[:3]
            continue
        k_arr = motion_end if last else int(idx[-1])
        seg = pos[idx[0]:(n if last else k_arr + 1)]
        d = wp[:3] - prev
        dn = np.linalg.norm(d)
        over = float(max(0.0, np.max((seg - wp[:3]) @ (d / dn)))) if dn > 1e-9 else 0.0
        err = float(np.linalg.norm(pos[k_arr] - wp[:3]))
        out.append({"waypoint": i, "arrived": bool(err <= max(tol, 1e-3)), "time_s": float(traj.t[k_arr]),
                    "error_m": err, "overshoot_m": over})
        prev = wp[:3]
    return out
