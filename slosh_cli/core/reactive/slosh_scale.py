"""Slosh consistency of the generator (``consistent`` mode): per-leg acceleration and jerk limits
under which the generator's own profile keeps the cone's bound below the planning limit.

For each leg (the motion ending at a stop) a dry run of the generator, tracked perfectly and fed
through the exact ZOH slosh model from the predicted slosh state at the leg's start, must keep
the cone's bound (the free-oscillation bound after every sample, the quantity the QP constrains)
at or below the planning limit. The largest acceleration scale that passes is found by
bisection, for each jerk choice of :data:`JERK_MODES` (jerk scaled with the acceleration, or
ramps of a half or a whole damped period, which cancel the residual oscillation), and the
fastest dry run is kept. :mod:`slosh_cli.core.reactive.planner` explains why the QP needs such a
reference; :mod:`slosh_cli.core.reactive.kin_scale` does the same for the joint limits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.liquid.cone import coefficient_map, cone_kind
from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.core.paths import TaskLimits
from slosh_cli.core.reactive.reference import ArrivalTolerance, OtgReference

JERK_MODES = ("scaled", "half_period", "period")
"""Jerk choices tried per leg: jerk scaled with the acceleration, or jerk ramps lasting
RAMP_PERIODS damped periods."""
RAMP_PERIODS = {"half_period": 0.5, "period": 1.0, "1.5_periods": 1.5, "2_periods": 2.0}
BISECTION_STEPS = 12
"""Halvings of the acceleration scale's interval: resolves the scale to 1/4096 of the task limit,
far finer than the planning margin under alpha_lim it has to respect."""
FALLBACK_SCALE = 1e-3
"""Acceleration and jerk scale of a leg on which no scale passes (the dry run never gets below
the limit, e.g. a residual swing already above it): the slowest leg, which the cone then guards."""
DRY_RUN_TOL = ArrivalTolerance(1e-9, 1e-9, 1e-9)
"""Arrival of a perfectly tracked dry run: the generator's own state, so only rounding remains."""


@dataclass(frozen=True)
class DryRun:
    """A dry run of one leg.

    Attributes:
        bound: the largest cone bound over the leg, rad (inf: the leg did not end in time).
        steps: samples until the leg ended.
        slosh: the slosh state (2, 2) at the end (the next leg starts from it).
        position: the task position (4,) at the end.
    """

    bound: float
    steps: int
    slosh: np.ndarray
    position: np.ndarray


@dataclass(frozen=True)
class LegShaping:
    """What the shaping chose for one leg.

    Attributes:
        leg: the leg's index.
        limits: the generator's limits for the leg.
        acc_scale: the acceleration scale that passed (of the leg's base limits).
        jerk_mode: the jerk choice (one of JERK_MODES); None without a slosh limit (nothing
            shaped, ``limits`` are the base limits).
        dry_run_time: duration of the kept dry run, s (None without a slosh limit).
        dry_run_bound: its largest cone bound, rad (None without a slosh limit).
    """

    leg: int
    limits: TaskLimits
    acc_scale: float
    jerk_mode: str | None = None
    dry_run_time: float | None = None
    dry_run_bound: float | None = None


def bound_function(cone: str) -> Callable[[np.ndarray], float]:
    """The cone's scalar bound of the free-oscillation coefficients (``envelope`` or ``tight``)."""
    return cone_kind(cone).bound


def dry_run(src: OtgReference, x0: np.ndarray, s0: np.ndarray, liquid: LiquidModel, dt: float,
            bound: Callable[[np.ndarray], float], stop_leg: int, max_steps: int) -> DryRun:
    """Perfect tracking of the generator through the ZOH slosh model until leg ``stop_leg`` ends."""
    disc = discretise(liquid, dt)
    m = coefficient_map(liquid)
    x, xd, xdd = x0.copy(), np.zeros(4), np.zeros(4)
    s = s0.copy()
    worst = 0.0
    for k in range(max_steps):
        if src.leg > stop_leg or src.finished:
            return DryRun(worst, k, s, x)
        ref = src.next(x, xd, xdd)
        if ref.finished:
            return DryRun(worst, k, s, x)
        a = (ref.velocity[:2] - xd[:2]) / dt
        s = disc.phi @ s + np.outer(disc.gamma0, a)
        worst = max(worst, bound((m @ s).T))
        x, xd, xdd = ref.position, ref.velocity, ref.acceleration
    return DryRun(np.inf, max_steps, s, x)


def leg_ranges(pass_through: list[bool]) -> list[tuple[int, int]]:
    """(first, last) waypoint index of each leg; a leg ends at a stop."""
    out, begin = [], 0
    for i, p in enumerate(pass_through):
        if not p:
            out.append((begin, i))
            begin = i + 1
    return out


def _limits_of(limits: TaskLimits, jerk_mode: str, period: float) -> Callable[[float], TaskLimits]:
    """The leg's limits at an acceleration scale, with the jerk of ``jerk_mode``."""

    def lim_of(scale: float) -> TaskLimits:
        acc = limits.acceleration[0] * scale
        if jerk_mode == "scaled":
            jscale = scale
        else:
            ramp = period * RAMP_PERIODS[jerk_mode]
            jscale = min(scale, acc / ramp / limits.jerk[0])
        return limits.scaled(scale, jscale)

    return lim_of


def _largest_scale(run: Callable[[TaskLimits], DryRun], lim_of: Callable[[float], TaskLimits],
                   alpha_plan: float) -> tuple[float, DryRun] | None:
    """The largest acceleration scale in (0, 1] whose dry run stays at or below ``alpha_plan``
    (the full scale, else by bisection), with that dry run; None if no scale tried passes."""
    lo, hi = 0.0, 1.0
    res_hi = run(lim_of(hi))
    if res_hi.bound <= alpha_plan:
        return hi, res_hi
    lo_res = None
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        r = run(lim_of(mid))
        if r.bound <= alpha_plan:
            lo, lo_res = mid, r
        else:
            hi = mid
    return None if lo_res is None else (lo, lo_res)


def _shape_leg(leg: int, run: Callable[[TaskLimits], DryRun], limits: TaskLimits, period: float,
               alpha_plan: float, dt: float) -> tuple[LegShaping, DryRun]:
    """The fastest passing jerk choice for one leg (the first of equally fast ones)."""
    best: tuple[LegShaping, DryRun] | None = None
    for jerk_mode in JERK_MODES:
        lim_of = _limits_of(limits, jerk_mode, period)
        found = _largest_scale(run, lim_of, alpha_plan)
        if found is None:
            continue
        scale, r = found
        if best is None or r.steps < best[1].steps:
            best = (LegShaping(leg, lim_of(scale), float(scale), jerk_mode, r.steps * dt,
                               float(r.bound)), r)
    if best is None:  # nothing passes: the smallest scale, the cone will guard it
        lim = limits.scaled(FALLBACK_SCALE, FALLBACK_SCALE)
        r = run(lim)
        best = (LegShaping(leg, lim, FALLBACK_SCALE, "scaled", r.steps * dt, float(r.bound)), r)
    return best


def shape_limits(targets: np.ndarray, pass_through: list[bool], start: np.ndarray,
                 base: list[TaskLimits], liquid: LiquidModel, opts) -> list[LegShaping]:
    """Per-leg generator limits consistent with the slosh limit, from the per-leg base limits
    (already time-scaled for the joints); ``opts`` is the planner's PlanOptions (its cone, dt,
    planning limit, pass-through handling and max_time). Each leg's dry run starts from the slosh
    state the previous leg's leaves."""
    if not np.isfinite(opts.alpha_lim):
        return [LegShaping(i, lim, 1.0) for i, lim in enumerate(base)]
    bound = bound_function(opts.cone)
    period = 2 * np.pi / liquid.omega_d
    max_steps = int(opts.max_time / opts.dt)
    out: list[LegShaping] = []
    s_start = np.zeros((2, 2))
    x_start = np.asarray(start, dtype=float)
    for leg, (first, last) in enumerate(leg_ranges(pass_through)):
        sub_t = targets[first:last + 1]
        sub_p = pass_through[first:last + 1]

        def run(lim: TaskLimits, sub_t=sub_t, sub_p=sub_p, x_start=x_start, s_start=s_start):
            src = OtgReference(sub_t, sub_p, [lim], opts.dt, x_start, opts.pass_radius,
                               opts.pass_speed, DRY_RUN_TOL)
            return dry_run(src, x_start, s_start, liquid, opts.dt, bound, 0, max_steps)

        shaping, r = _shape_leg(leg, run, base[leg], period, opts.alpha_plan, opts.dt)
        out.append(shaping)
        s_start, x_start = r.slosh, targets[last]
    return out
