"""The certified optimal reference of ``slosh plan --method optimal``.

:func:`slosh_cli.core.min_time.optimal_legs.plan_legs` plans the minimum-time legs for one angle;
this module picks that angle so that the legs' own container motion, run through the
certificate ``slosh verify`` issues (:func:`slosh_cli.core.certify.verify.certify`), stays below
the planning limit: the linear SOCP of the legs does not see the nonlinear pendulum's extra tilt
at large angles, nor its amplitude-dependent period over chained legs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.liquid_grid import grid_besides, unique
from slosh_cli.core.min_time.optimal_legs import LegOptions, OptimalPlan, plan_legs
from slosh_cli.core.min_time.optimal_reference import OptimalReference
from slosh_cli.core.paths import TaskLimits, Waypoint, min_travel_time
from slosh_cli.core.reactive.planner import PlanOptions
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InfeasibleError

REF_MARGIN = 0.005
"""The legs certify at or below the QP's planning angle times (1 - REF_MARGIN): the QP's cone
then sits above the reference and never has to clip it (a clipped reference near a stop cannot
brake in time and overshoots it)."""
ATTEMPTS = 6
"""Builds of the legs at most, each for a smaller angle, before giving up."""
AIM_UNDER = 0.999
"""Each next angle aims this much under what the rule predicts certifies at the target, so the
next build lands below it rather than on it."""
STEP_DOWN_MAX = 0.8
"""A secant step lowers the angle at most to this share of the last one (a flat secant would
otherwise jump far down)."""


ROBUST_ATTEMPTS = 10
"""Builds at most for a robust plan (each failed robust certificate adds a liquid or lowers the
angle)."""
HORIZON_FACTOR = 2.0
"""A robust plan's first grid is spaced for a motion this many times the path's kinematic
minimum time (a rebuild re-spaces it for the time planned)."""


@dataclass(frozen=True)
class CertifyOptions:
    """How the angle is picked (see :func:`certified_plan`).

    Attributes:
        margin: relative margin of the certified maximum under the planning angle.
        attempts: builds at most (a robust plan: at least ``ROBUST_ATTEMPTS``).
        box: a box of liquids (``slosh_cli.core.certify.robust.ParamBox``): plan for every
            liquid in it (a robust plan, docs/robust.md "Plans"); None: the model only.
    """

    margin: float = REF_MARGIN
    attempts: int = ATTEMPTS
    box: object | None = None


def reference_trajectory(plan: OptimalPlan) -> Trajectory:
    """The legs' container motion, back to back, as a ZOH :class:`Trajectory` (what the QP is
    asked to track; certified by :func:`slosh_cli.core.certify.verify.certify`)."""
    pos = [plan.legs[0].position[:1, :3]]
    vel = [plan.legs[0].velocity[:1, :3]]
    acc = []
    for leg in plan.legs:
        pos.append(leg.position[1:, :3])
        vel.append(leg.velocity[1:, :3])
        acc.append(leg.acceleration[:-1, :3])
    acc.append(np.zeros((1, 3)))
    p = np.vstack(pos)
    return Trajectory(t=np.arange(p.shape[0]) * plan.dt, position=p, velocity=np.vstack(vel),
                      acceleration=np.vstack(acc), acc_hold="zoh")


def _next_angle(tried: list[tuple[float, float]], target: float) -> float:
    """The next planning angle from the (planned, certified) pairs tried so far, all certified
    above ``target``: the ratio rule after one try, then the secant through the last two (within
    [STEP_DOWN_MAX, AIM_UNDER] x the last planned angle; the ratio rule squared if the secant is
    not sane)."""
    a1, c1 = tried[-1]
    ratio = target / c1
    if len(tried) == 1:
        return AIM_UNDER * a1 * ratio
    a0, c0 = tried[-2]
    nxt = a1 * ratio * ratio
    if c1 != c0 and (c1 - c0) * (a1 - a0) > 0:  # certified grows with the planned angle
        nxt = a1 + (target - c1) * (a1 - a0) / (c1 - c0)
    return float(np.clip(AIM_UNDER * nxt, STEP_DOWN_MAX * a1, AIM_UNDER * a1))


def certified_plan(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint],
                   limits: TaskLimits, liquid: LiquidModel, opts: PlanOptions,
                   certify_opts: CertifyOptions = CertifyOptions(),
                   progress: Callable[[str], None] | None = None) -> OptimalPlan:
    """Joint-consistent legs from the robot at ``q0`` with the planner options' ``dt``, cone and
    ``max_time``, for a *certified* angle: the legs' own container motion, run
    through the certificate ``slosh verify`` issues (:func:`slosh_cli.core.certify.verify.certify`:
    linear and nonlinear model, between samples, after arrival), stays at or below
    ``target = opts.alpha_plan (1 - margin)``.

    The legs are first planned for ``target`` itself (the SOCP constrains the linear model with
    and without the vertical acceleration at the samples and half-way); if the certificate
    exceeds it (the nonlinear pendulum tilts a little more at large angles), the legs are
    re-planned for a smaller angle (``alpha target / certified``, then the secant through the
    last two tries; at most ``attempts`` builds), starting from the joint scaling and the leg
    lengths the previous build found. The QP's own cone, ``opts.alpha_plan``, is then above the reference. The
    result's ``certified`` holds the certified maximum (rad; nan without an angle limit) and
    ``planned_alpha`` the angle the legs were planned for. ``progress`` (if given) is told each
    build and leg.

    Raises:
        InfeasibleError: no build certifies below the target.
    """
    fs = robot.frame_state(np.asarray(q0, dtype=float))
    start = np.array([*fs.position, fs.yaw])
    cone = "envelope" if opts.mode == "paper" else opts.cone
    box = certify_opts.box
    cuts: tuple[LiquidModel, ...] = ()
    liquids = () if box is None else grid_besides(box, liquid, HORIZON_FACTOR * min_travel_time(
        waypoints, start, limits))
    leg_opts = LegOptions(dt=opts.dt, cone=cone, max_time=opts.max_time, liquids=liquids)
    target = opts.alpha_plan * (1.0 - certify_opts.margin)
    alpha = target
    start_limits = None
    hints = None
    tried: list[tuple[float, float]] = []  # (planned, certified)
    attempts = certify_opts.attempts if box is None else max(certify_opts.attempts, ROBUST_ATTEMPTS)
    for build in range(attempts):
        said = _builder(progress, build, alpha)
        plan = plan_legs(waypoints, start, limits, liquid, alpha, leg_opts, robot=robot, q0=q0,
                         start_limits=start_limits, hints=hints, progress=said)
        if not np.isfinite(target):
            return plan
        if said is not None:
            said("certifying" + ("" if box is None else f" over the box ({len(liquids) + 1} "
                                 "liquids planned for)"))
        plan, worst = _certified(plan, liquid, box, target)
        if plan.certified <= target:
            return plan
        # the joint scaling found carries over (a smaller angle needs less)
        start_limits = plan.leg_limits
        hints = tuple(leg.n for leg in plan.legs)  # a smaller angle needs a little longer
        if worst is not None and unique([worst], without=(liquid, *liquids), rel=CUT_REL):
            # the box's worst liquid is off the grid: plan for it too (same angle)
            cuts = (*cuts, worst)
            liquids = grid_besides(box, liquid, plan.planned_time, cuts)
            leg_opts = dataclasses.replace(leg_opts, liquids=liquids)
            tried = []
            continue
        tried.append((alpha, plan.certified))
        alpha = _next_angle(tried, target)
    raise InfeasibleError(
        f"the optimal reference could not be made to certify below {np.degrees(target):.3f} deg "
        f"(last: {np.degrees(plan.certified):.3f} deg planned for {np.degrees(alpha):.3f} deg)")


CUT_EXCESS = 0.005
"""A robust plan adds the box's worst liquid to its grid when the angle attained there exceeds
the target by more than this (relative); below it, the excess is what the grid liquids
themselves show between samples, which a smaller angle removes."""
CUT_REL = 1e-3
"""A worst liquid within this (relative, in omega_n and xi) of a grid liquid is on the grid."""


def _certified(plan: OptimalPlan, liquid: LiquidModel, box, target: float):
    """The plan with its certified maximum (the point certificate, and with a box the robust
    one: its bound over the box and the nonlinear model at its worst liquid), and the box's
    worst liquid if the angle attained there exceeds ``target`` (else None: what exceeds is the
    bound's margin over the liquids evaluated, or the nonlinear model; a smaller angle helps)."""
    from slosh_cli.core.certify.verify import certify

    traj = reference_trajectory(plan)
    cert = certify(traj, liquid)
    value = max(cert.linear.alpha_max, cert.nonlinear.alpha_max)
    if box is None:
        return dataclasses.replace(plan, certified=value), None
    from slosh_cli.core.certify.robust import robust_certify

    rc = robust_certify(traj, box, target)
    value = max(value, rc.linear_bound, rc.at_worst.nonlinear.alpha_max)
    worst = (LiquidModel(rc.omega_worst, rc.xi_worst)
             if rc.linear_worst > target * (1.0 + CUT_EXCESS) else None)
    return dataclasses.replace(plan, certified=value, robust=rc), worst


def _builder(progress: Callable[[str], None] | None, build: int,
             alpha: float) -> Callable[[str], None] | None:
    """``progress`` with the build's number and angle in front (None stays None)."""
    if progress is None:
        return None
    head = f"optimal reference, build {build + 1}"
    if np.isfinite(alpha):
        head += f" (planned for {np.degrees(alpha):.3f} deg)"
    return lambda message: progress(f"{head}: {message}")


def optimal_reference(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint],
                      limits: TaskLimits, liquid: LiquidModel, opts: PlanOptions,
                      certify_opts: CertifyOptions = CertifyOptions(),
                      progress: Callable[[str], None] | None = None) -> OptimalReference:
    """The reference for ``plan(..., reference=...)``: a fresh replay of :func:`certified_plan`
    with the planner options' arrival tolerance."""
    return OptimalReference(certified_plan(robot, q0, waypoints, limits, liquid, opts,
                                           certify_opts, progress), opts.tol)
