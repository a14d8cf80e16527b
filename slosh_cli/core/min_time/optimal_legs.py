"""The minimum-time legs of the optimal reference (``slosh plan --method optimal``), for one angle.

:func:`plan_legs` plans one *leg* per stop (the motion from one stop to the next, through its
pass-through waypoints): :func:`slosh_cli.core.min_time.segment.min_time_segment` with the
planner's task limits (velocity, acceleration and jerk per axis, x y z) and the planning angle
limit applied as the controller's own cone (the free-oscillation bound after every sample, which
implies the bound at arrival), plus ``substeps`` tilt checks inside each sample, and lowered
where the container accelerates downwards (``vertical=True``: the effective gravity g + a_z is
smaller there and the nonlinear pendulum tilts more than the linear model says). Each leg starts
from the slosh state the previous leg's prediction leaves (so a stop that still oscillates is
planned for, not assumed at rest). Pass-through waypoints are passed at a fixed share of the
leg's time: the share at which the time-optimal TOPP-RA timing along the spline through them
(quasi-static tilt limit) passes them (:func:`slosh_cli.core.min_time.passage.passage_fractions`;
shares of the polyline's length if TOPP-RA fails). With the shares fixed the leg is the minimum
for that timing, not over all. Yaw does not slosh: each leg's yaw is a trapezoid from the leg's
start heading to the stop's heading stretched to the leg's duration (the leg is made longer if
the yaw limits need it); headings given at pass-through waypoints are not followed.

With the robot given, each leg is dry-run in joint space (the controller's unconstrained
tracking, as :mod:`slosh_cli.core.reactive.kin_scale` does for the generator) and re-planned
with lower limits while a joint would use more than ``fill`` of its velocity or acceleration
limit (:mod:`slosh_cli.core.min_time.joint_fit`). That fit is first done on ``COARSE`` times the
sample step (SOCPs a quarter the size, each coarse leg dry-run on the controller's step), and
the fine fit starts from the limits it found (:func:`_coarse_fit`): a joint-limited leg needs a
few re-plans, which were most of a first build's planning time.

:mod:`slosh_cli.core.min_time.certified_reference` picks the angle so that the legs certify below
the limit; :class:`slosh_cli.core.min_time.optimal_reference.OptimalReference` replays them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from slosh_cli.core.liquid.cone import cone_kind
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.joint_fit import (
    JOINT_FILL,
    UNUSED_SHARE,
    LegLimits,
    carried_cap,
    fit_leg,
)
from slosh_cli.core.min_time.passage import passage_fractions
from slosh_cli.core.min_time.rollout import rollout
from slosh_cli.core.min_time.segment import (
    MinTimeResult,
    SegmentOptions,
    min_time_segment,
    trapezoid_time,
)
from slosh_cli.core.paths import TaskLimits, Waypoint, task_targets
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.errors import InfeasibleError, KinematicsError, ModelError


@dataclass(frozen=True)
class LegOptions:
    """How the legs are planned (besides the angle).

    Attributes:
        dt: controller sample time, s.
        substeps: tilt checks per sample in the SOCP (1 = samples only).
        cone: the controller's cone kind (``tight`` or ``envelope``): the legs keep the same
            free-oscillation bound after every sample, so the QP never has to clip them.
        use_jerk: also respect the task jerk limits (on the held acceleration's steps), which
            keeps the reference trackable within the joint acceleration limits.
        max_time: give up planning a leg longer than this, s.
        fill: share of the joint limits a leg may use (with the robot given).
        liquids: further liquids every leg must keep within the angle too (a robust plan's
            grid, :mod:`slosh_cli.core.min_time.liquid_grid`), each starting a leg from the
            state the previous legs leave in it.
    """

    dt: float
    substeps: int = 2
    cone: str = "tight"
    use_jerk: bool = True
    max_time: float = 60.0
    fill: float = JOINT_FILL
    liquids: tuple[LiquidModel, ...] = ()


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


@dataclass(frozen=True)
class OptimalPlan:
    """The planned legs, back to back (SI; angles rad).

    Attributes:
        targets: the waypoints' task targets (N, 4), yaw unwrapped.
        dt: sample time, s.
        legs: one per stop.
        leg_limits: per leg, the limits it was planned with (an earlier build's, passed as
            ``start_limits``, lets a later one start from the joint scaling found).
        planned_alpha: the angle the legs were planned for.
        certified: the certified maximum of the legs' motion (nan: not certified); for a
            robust plan over every liquid of the box.
        liquids: the further liquids the legs were constrained at (a robust plan's grid).
        robust: the robust certificate of the legs' motion (a robust plan), else None.
    """

    targets: np.ndarray
    dt: float
    legs: tuple[Leg, ...]
    leg_limits: tuple[LegLimits, ...]
    planned_alpha: float
    certified: float = float("nan")
    liquids: tuple[LiquidModel, ...] = ()
    robust: object | None = None

    @property
    def scales(self) -> list[float]:
        """Per leg, the time scale of what bound in joint space, min(c_v, sqrt(c_a)) (1: none)."""
        return [ll.scale for ll in self.leg_limits]

    @property
    def planned_time(self) -> float:
        """Sum of the legs' durations (the reference's motion time if tracked exactly), s."""
        return float(sum(leg.n for leg in self.legs) * self.dt)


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


def plan_legs(waypoints: list[Waypoint], start: np.ndarray, limits: TaskLimits,
              liquid: LiquidModel, alpha: float, opts: LegOptions, *,
              robot: RobotModel | None = None, q0: np.ndarray | None = None,
              start_limits: tuple[LegLimits, ...] | None = None,
              hints: tuple[int, ...] | None = None,
              progress: Callable[[str], None] | None = None) -> OptimalPlan:
    """The legs along the waypoints for the planning angle ``alpha`` (rad, ``inf``: none).

    Args:
        waypoints: the path (planner waypoints; the last one is a stop).
        start: task position (x, y, z, yaw) at the start, at rest.
        limits: the planner's task limits.
        liquid: the linear model the QP predicts with.
        robot, q0: if given, every leg is made to respect the joint limits
            (:func:`slosh_cli.core.min_time.joint_fit.fit_leg`).
        start_limits: per leg, the limits to start from (``leg_limits`` of an earlier build,
            e.g. for a larger angle: the joint scaling found there carries over).
        hints: per leg, its number of samples in an earlier build: the segment search starts
            there (``SegmentOptions.n_hint``; the same legs, found with fewer SOCPs). Within a
            leg's joint re-plans, each starts from the previous one's.
        progress: told which leg is being planned (None: silent).

    Raises:
        InfeasibleError: a leg cannot be made to respect the joint limits.
    """
    if not waypoints or waypoints[-1].pass_through:
        raise ModelError("a path needs waypoints and its last one must be a stop")
    if robot is not None and q0 is None:
        raise ModelError("a joint-consistent optimal reference needs q0 with the robot")
    start = np.asarray(start, dtype=float)
    targets = task_targets(waypoints, start)
    q = None if q0 is None else np.asarray(q0, dtype=float)
    legs: list[Leg] = []
    leg_limits: list[LegLimits] = []
    s0 = np.zeros((2, 2))
    s_extra = tuple(np.zeros((2, 2)) for _ in opts.liquids)
    prev = start
    vias: list[int] = []
    n_legs = sum(1 for w in waypoints if not w.pass_through)
    for i, wp in enumerate(targets):
        if waypoints[i].pass_through:
            vias.append(i)
            continue
        carried = None
        if start_limits is not None and start_limits[len(legs)].scale < 1.0:
            carried = start_limits[len(legs)]

        built = None if hints is None else hints[len(legs)]
        last: list = [built, None]  # the previous re-plan's length and limits
        if progress is not None:
            progress(f"leg {len(legs) + 1} of {n_legs} (to {waypoints[i].name})")
        if carried is None and built is None and robot is not None:
            carried, last[0] = _coarse_fit(prev, wp, i, vias, targets, limits, liquid, alpha,
                                           s0, opts, s_extra, robot, q, waypoints[i].name)

        def plan_one(lim: TaskLimits, carried: bool = False, prev=prev, wp=wp, i=i, vias=vias,
                     s0=s0, last=last, built=built, s_extra=s_extra) -> Leg:
            # a re-plan with lower limits lasts a little longer than the previous one; one with
            # higher limits (a dropped joint scaling) is closer to the earlier build's leg, and
            # without one no longer than the previous re-plan (a search down from a feasible
            # length: the coarse step's guess was 2.7x too long for lift_move_lower's lowering
            # at 5 deg with raised limits)
            higher = last[1] is not None and not _not_higher(lim, last[1])
            hint = built if higher and built is not None else last[0]
            cap = carried_cap(built) if carried and built is not None else None
            leg = _plan_leg(prev, wp, i, vias, targets, lim, liquid, alpha, s0, opts, hint, cap,
                            s_extra)
            last[0], last[1] = leg.n, lim
            return leg

        leg, ll, q = fit_leg(plan_one, limits, carried, robot, q, opts.dt, opts.fill,
                             waypoints[i].name)
        legs.append(leg)
        leg_limits.append(ll)
        sol = leg.solution
        s0 = np.array([sol.tilt[-1], sol.tilt_rate[-1]])
        s_extra = tuple(rollout(m, sol.position[0], sol.acceleration[:-1], opts.dt, substeps=1,
                                s0=s)[4] for m, s in zip(opts.liquids, s_extra))
        prev = wp
        vias = []
    return OptimalPlan(targets=targets, dt=float(opts.dt), legs=tuple(legs),
                       leg_limits=tuple(leg_limits), planned_alpha=float(alpha),
                       liquids=tuple(opts.liquids))


def _coarse_fit(prev: np.ndarray, wp: np.ndarray, stop: int, vias: list[int],
                targets: np.ndarray, limits: TaskLimits, liquid: LiquidModel, alpha: float,
                s0: np.ndarray, opts: LegOptions, s_extra: tuple[np.ndarray, ...],
                robot: RobotModel, q: np.ndarray, name: str) -> tuple[LegLimits | None, int | None]:
    """The joint fit of a leg done on ``COARSE dt`` first (SOCPs a quarter the size; the
    re-plans of a joint-limited leg are most of a first build's time), each coarse leg dry-run
    on the controller's step: the limits it ends with, as a guess for the fine fit (None if no
    joint bound), and the leg's length in fine samples, where the fine search starts (None: the
    coarse plan failed, and the fine fit goes as it would without it)."""
    if not np.isfinite(alpha):
        return None, None
    coarse = replace(opts, dt=COARSE * opts.dt)
    last: list = [None]

    def plan_coarse(lim: TaskLimits, carried: bool = False) -> Leg:
        leg = _plan_leg(prev, wp, stop, vias, targets, lim, liquid, alpha, s0, coarse,
                        last[0], s_extra=s_extra, coarse_hint=False)
        last[0] = leg.n
        return leg

    try:
        leg, ll, _ = fit_leg(plan_coarse, limits, None, robot, q, coarse.dt, opts.fill, name,
                             replay_dt=opts.dt)
    except (InfeasibleError, KinematicsError):
        return None, None
    guess = None if ll.scale >= 1.0 else LegLimits(_unused_freed(ll.limits, limits), ll.scale,
                                                   guessed=True)
    return guess, leg.n * COARSE


def _unused_freed(guess: TaskLimits, task: TaskLimits) -> TaskLimits:
    """The guessed limits with every DoF the coarse leg did not use (kept at the joint fit's
    floor, ``joint_fit.UNUSED_SHARE`` of the task limit) given its task limit back: the fine leg
    may need it to damp a swing the coarse one did not see (what the leg uses there is still
    dry-run against the joint limits)."""
    def freed(g, t):
        g, t = np.asarray(g, dtype=float), np.asarray(t, dtype=float)
        return np.where(g <= UNUSED_SHARE * t * (1.0 + 1e-9), t, g)

    return TaskLimits(freed(guess.velocity, task.velocity),
                      freed(guess.acceleration, task.acceleration), freed(guess.jerk, task.jerk))


def _plan_leg(prev: np.ndarray, wp: np.ndarray, stop: int, vias: list[int], targets: np.ndarray,
              limits: TaskLimits, liquid: LiquidModel, alpha: float, s0: np.ndarray,
              opts: LegOptions, n_hint: int | None = None, max_n: int | None = None,
              s_extra: tuple[np.ndarray, ...] = (), coarse_hint: bool = True) -> Leg:
    """The min-time leg from ``prev`` to the stop ``wp`` through the waypoints ``vias``, its
    search started from ``n_hint`` samples (None: from the leg planned with ``COARSE dt``, or
    with ``coarse_hint`` False from the analytic minimum), given up (InfeasibleError) beyond
    ``max_n`` samples (None: ``opts.max_time``); ``s_extra``: the further liquids' slosh states
    at its start (a robust plan)."""
    vel, acc, jerk = (np.asarray(limits.velocity), np.asarray(limits.acceleration),
                      np.asarray(limits.jerk))
    dt = opts.dt
    t_yaw = trapezoid_time(wp[3] - prev[3], vel[3], acc[3])
    fractions = None
    if vias:
        fractions = passage_fractions(np.vstack([prev[:3], targets[vias, :3], wp[:3]]),
                                      vel[:3], acc[:3], alpha)
    seg = SegmentOptions(via=targets[vias, :3] if vias else None, via_fractions=fractions,
                         substeps=opts.substeps, s0=s0,
                         min_samples=int(np.ceil(t_yaw / dt - 1e-9)),
                         max_time=opts.max_time if max_n is None else min(opts.max_time,
                                                                         max_n * dt),
                         jerk=jerk[:3] if opts.use_jerk else None,
                         sample_bound=cone_kind(opts.cone), vertical=True,
                         liquids=opts.liquids, liquids_s0=s_extra)
    if n_hint is None and coarse_hint:
        n_hint = _coarse_hint(prev[:3], wp[:3], liquid, vel[:3], acc[:3], alpha, dt, seg)
    sol = min_time_segment(prev[:3], wp[:3], liquid, vel[:3], acc[:3], alpha, dt,
                           replace(seg, n_hint=n_hint))
    yp, yv, _ = yaw_profile(prev[3], wp[3], sol.time, vel[3], acc[3], sol.t)
    # ZOH yaw acceleration of each sample interval: mean acceleration over it
    ya_zoh = np.append(np.diff(yv) / dt, 0.0)
    target = np.full(sol.n + 1, stop)  # a sample heads for the first waypoint not yet passed
    for j, k in reversed(list(zip(vias, _via_samples(sol, targets[vias, :3])))):
        target[: k + 1] = j
    return Leg(position=np.column_stack([sol.position, yp]),
               velocity=np.column_stack([sol.velocity, yv]),
               acceleration=np.column_stack([sol.acceleration, ya_zoh]),
               target=target, solution=sol, stop=stop)


def _not_higher(a: TaskLimits, b: TaskLimits) -> bool:
    """No limit of ``a`` above the same limit of ``b``."""
    return all(np.all(np.asarray(x) <= np.asarray(y)) for x, y in
               ((a.velocity, b.velocity), (a.acceleration, b.acceleration), (a.jerk, b.jerk)))


COARSE = 4
"""The first search of a leg starts from the same leg planned with this many times the sample
time (a few cheap SOCPs a quarter the size): the fine search then brackets a few samples around
it instead of growing from the analytic minimum, which at small angles is far below."""


def _coarse_hint(p0, p1, liquid: LiquidModel, vel, acc, alpha: float, dt: float,
                 seg: SegmentOptions) -> int | None:
    """The leg's length in samples of ``dt`` as planned with ``COARSE dt`` (None: that failed;
    the fine search then starts from the analytic minimum). Only a starting point: the fine
    search finds its own smallest feasible N."""
    if not np.isfinite(alpha):
        return None
    coarse = replace(seg, min_samples=int(np.ceil(seg.min_samples / COARSE)))
    try:
        sol = min_time_segment(p0, p1, liquid, vel, acc, alpha, COARSE * dt, coarse)
    except InfeasibleError:
        return None
    return sol.n * COARSE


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
