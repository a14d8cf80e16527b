"""The minimum-time bound of a whole path, segment by segment (``slosh bound``).

A segment runs from one stop to the next (the first from the start pose). Its bound is
:func:`slosh_cli.core.min_time.segment.min_time_segment` on the straight move between the stops (the
pass-through waypoints left out, so no path through them is faster), with the task velocity,
acceleration and (optionally) jerk limits, and for a segment after the first the initial swing
chosen freely inside the free-oscillation cone (what a previous segment may leave; a swing in
the right phase helps). Also per segment: the time with the liquid at rest at its start, and,
with pass-through waypoints, an achievable time through them (at TOPP-RA's passage shares, not a
lower bound). A heading change needs at least its yaw trapezoid time.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.passage import passage_fractions
from slosh_cli.core.min_time.segment import SegmentOptions, min_time_segment, trapezoid_time
from slosh_cli.core.paths import TaskLimits, Waypoint, task_targets


SAME_STOP_M = 1e-6
"""m: stops closer than this are one place (no translation, bound 0, a lower bound still): the
start pose is the forward kinematics of ``start_deg``, which misses a waypoint given at the same
place by ~1e-8 m, and gave one 10 ms sample where a later repeated stop gave 0."""


@dataclass(frozen=True)
class SegmentBound:
    """One segment's figures (SI: s, m, rad).

    Attributes:
        start, end: names of the stops ("start" for the start pose); ``waypoint``: index of the end.
        distance: straight-line distance between the stops.
        time: the bound (max of the translation and the yaw time).
        time_from_rest: the same with the liquid at rest at the segment's start.
        translation_time, samples: the SOCP's minimum time and its number of samples.
        yaw_time, kinematic_time: yaw trapezoid; translation trapezoid without slosh or jerk.
        alpha_max, alpha_between, alpha_after: the bound motion's angle at the samples, between
            them, and after arrival (free-oscillation maximum).
        pass_through: pass-through waypoints left out.
        through_waypoints_time: the time through them (None without any).
        initial: "rest" (the first segment) or "free".
        solve_time: wall time of the SOCPs, s.
    """

    start: str
    end: str
    waypoint: int
    distance: float
    time: float
    time_from_rest: float
    translation_time: float
    samples: int
    yaw_time: float
    kinematic_time: float
    alpha_max: float
    alpha_between: float
    alpha_after: float
    pass_through: int
    through_waypoints_time: float | None
    initial: str
    solve_time: float


def path_bounds(start: np.ndarray, waypoints: list[Waypoint], liquid: LiquidModel,
                limits: TaskLimits, alpha_lim: float, dt: float, *, terminal: str = "tight",
                use_jerk: bool = True, max_time: float = 60.0,
                on_segment: Callable[[SegmentBound], None] | None = None,
                liquids: tuple[LiquidModel, ...] = ()) -> list[SegmentBound]:
    """The bound of every segment of the path from ``start`` (x, y, z, yaw) through ``waypoints``.

    ``on_segment`` is called with each segment as soon as it is done (progress). ``liquids``:
    further liquids whose constraints must hold too (``slosh bound --robust``: a grid of the
    box, :mod:`slosh_cli.core.min_time.liquid_grid`). A motion that keeps every liquid of a box
    within the limit keeps these, so the time stays a lower bound for it; each liquid's initial
    swing of a later segment is chosen on its own (a relaxation: still a lower bound).
    """
    targets = task_targets(waypoints, np.asarray(start, dtype=float))
    vel, acc = np.asarray(limits.velocity), np.asarray(limits.acceleration)
    base = SegmentOptions(terminal=terminal, max_time=max_time,
                          jerk=np.asarray(limits.jerk)[:3] if use_jerk else None,
                          liquids=tuple(liquids))

    def solve(p0, p1, **changes):
        return min_time_segment(p0, p1, liquid, vel[:3], acc[:3], alpha_lim, dt,
                                replace(base, **changes))

    out: list[SegmentBound] = []
    prev, prev_name, vias = np.asarray(start, dtype=float), "start", []
    for i, (wp, tg) in enumerate(zip(waypoints, targets)):
        if wp.pass_through:
            vias.append(tg[:3])
            continue
        later = bool(out)
        d = tg[:3] - prev[:3]
        t_yaw = trapezoid_time(tg[3] - prev[3], vel[3], acc[3])
        t_tr = t_rest = 0.0
        n, a_max, a_after, a_cont, solve_s = 0, 0.0, 0.0, 0.0, 0.0
        if np.linalg.norm(d) > SAME_STOP_M:
            res = solve(prev[:3], tg[:3], s0_free=later)
            t_tr = t_rest = res.time
            n, solve_s = res.n, res.solve_time
            a_max, a_after, a_cont = float(res.alpha.max()), res.alpha_free_max, res.alpha_max_continuous
            if later and np.isfinite(alpha_lim):
                rest = solve(prev[:3], tg[:3])
                t_rest, solve_s = rest.time, solve_s + rest.solve_time
        t_via = None
        if vias:
            pts = np.vstack([prev[:3], *vias, tg[:3]])
            via_res = solve(prev[:3], tg[:3], via=pts[1:-1], s0_free=later,
                            via_fractions=passage_fractions(pts, vel[:3], acc[:3], alpha_lim))
            t_via, solve_s = max(via_res.time, t_yaw), solve_s + via_res.solve_time
        seg = SegmentBound(
            start=prev_name, end=wp.name, waypoint=i, distance=float(np.linalg.norm(d)),
            time=max(t_tr, t_yaw), time_from_rest=max(t_rest, t_yaw), translation_time=t_tr,
            samples=n, yaw_time=t_yaw,
            kinematic_time=max(trapezoid_time(d[k], vel[k], acc[k]) for k in range(3)),
            alpha_max=a_max, alpha_between=a_cont, alpha_after=a_after, pass_through=len(vias),
            through_waypoints_time=t_via, initial="free" if later else "rest", solve_time=solve_s)
        out.append(seg)
        if on_segment is not None:
            on_segment(seg)
        prev, prev_name, vias = tg, wp.name, []
    return out
