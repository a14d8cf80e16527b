"""``slosh bound``: the minimum rest-to-rest time of each segment of a path (a lower bound)."""

from __future__ import annotations

import math

import click
import numpy as np

from slosh_cli import budget
from slosh_cli.cli.common import EXIT_OK, emit_json, fmt, info, warn
from slosh_cli.cli.options import NUMBER, NUMBER_OR_INF
from slosh_cli.cli.robust_opts import bound_liquids, box_dict, box_options, spec_with_box
from slosh_cli.errors import InputError


SLOW_SAMPLES = 3000
"""Samples over all segments beyond which bound says that it will take minutes (a 3181-sample
segment took 41 s to solve on the 2-core machine of BENCHMARKS.md)."""


@click.command()
@click.argument("path_file", metavar="PATH.yaml", type=click.Path(dir_okay=False))
@click.option("--alpha-lim", "alpha_lim", type=NUMBER_OR_INF, default=None,
              help="Sloshing angle limit, deg (default: the file's alpha_lim_deg; 'inf': none).")
@click.option("--dt", type=NUMBER, default=0.01, show_default=True,
              help="Sample time of the bound's motions, s (the bound holds for motions sampled "
                   "at this step).")
@click.option("--terminal", type=click.Choice(["tight", "frobenius"]), default="tight",
              show_default=True,
              help="Arrival condition: the damped free oscillation within the limit (what every "
                   "motion within it meets) or the paper's sum of squares (conservative).")
@click.option("--jerk/--no-jerk", "use_jerk", default=True, show_default=True,
              help="Respect the path's jerk limit (the acceleration steps between samples; every "
                   "planner here obeys it). --no-jerk: velocity and acceleration only, a looser "
                   "bound that lets the acceleration jump.")
@click.option("--max-time", type=NUMBER, default=60.0, show_default=True,
              help="Give up on a segment that needs longer than this, s.")
@box_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
def bound(path_file, alpha_lim, dt, terminal, use_jerk, max_time, box_omega_n, box_xi, robust_k,
          as_json):
    """Minimum rest-to-rest time of each segment of PATH.yaml (stop to stop).

    For the container under the linear slosh model, the path's task velocity, acceleration and
    jerk limits (per axis; --no-jerk: without the jerk limit), alpha <= alpha_lim at every sample
    and the free-oscillation maximum <= alpha_lim at arrival: a convex SOCP per number of
    samples (clarabel), bisected. Joint limits and pass-through waypoints are left out, and a
    segment after the first may start with any slosh state whose free oscillation stays
    <= alpha_lim (what a previous segment may leave), so each time is a lower bound on any
    planner's time for that segment within the path's limits, the container upright (a tilted
    container, plan --orientation tilt, can be faster); "from rest" is the time with the
    liquid at rest at the segment's start. A segment's yaw change needs at least the yaw
    trapezoid time. See docs/bound.md.
    """
    from slosh_cli.core.min_time.path_bound import path_bounds
    from slosh_cli.core.paths import min_path_time, stop_distances
    from slosh_cli.io.path_file import read_path

    if not (math.isfinite(dt) and 0 < dt <= 1.0):
        raise InputError(f"--dt must be in (0, 1] s, got {dt}", field="--dt")
    if not (math.isfinite(max_time) and max_time > 0):
        raise InputError(f"--max-time must be a finite number > 0 s, got {max_time}",
                         field="--max-time")
    budget.check_segment_samples(max_time, dt)
    spec = read_path(path_file, alpha_lim_deg=alpha_lim)
    spec, box = spec_with_box(spec, None, box_omega_n, box_xi, robust_k)
    budget.check_pass_through(spec.waypoints, spec.path)
    budget.check_segments(spec.waypoints, spec.path)
    fs = spec.robot.frame_state(spec.q0)
    for d in stop_distances(spec.waypoints, np.asarray(fs.position)):
        budget.check_slosh_time([d], spec.liquid, spec.alpha_lim,
                                float(spec.limits.acceleration[2]), max_time, spec.path,
                                what="a segment", flag="--alpha-lim",
                                time_flag="--max-time")
    t_min = min_path_time(spec.waypoints, spec.start_task(), spec.limits)
    if math.isfinite(spec.alpha_lim) and dt > spec.liquid.period / 4:
        warn(f"--dt {dt:g} s samples the angle less than 4 times per slosh period "
             f"({spec.liquid.period:.3g} s): the bound holds for motions sampled so coarsely "
             "only, between samples the angle is free")
    if t_min / dt > SLOW_SAMPLES and t_min <= max_time:   # each SOCP grows with the samples
        info(f"bound: the segments need at least {t_min:.4g} s of motion ({t_min / dt:.0f} samples "
             f"at --dt {dt:g} s): this takes minutes (a larger --dt is faster)", quiet=as_json)
    lim = spec.alpha_lim
    vel, acc = np.asarray(spec.limits.velocity), np.asarray(spec.limits.acceleration)
    jerk = np.asarray(spec.limits.jerk)[:3] if use_jerk else None
    liquids = () if box is None else bound_liquids(box, spec, fs)
    solved = spec.with_reachable_limits(jerk_limited=use_jerk).limits   # the JSON: the file's
    segs = path_bounds(spec.start_task(), spec.waypoints, spec.liquid, solved,
                       lim, dt, terminal=terminal, use_jerk=use_jerk, max_time=max_time,
                       on_segment=lambda g: info(f"segment {g.start} -> {g.end}: {g.time:.3f} s "
                                                 f"({g.solve_time:.2f} s to solve)", quiet=as_json),
                       liquids=liquids)
    rows = [{
        "from": g.start, "to": g.end, "waypoint": g.waypoint, "distance_m": g.distance,
        "time_s": g.time, "translation_time_s": g.translation_time, "samples": g.samples,
        "yaw_time_s": g.yaw_time, "kinematic_time_s": g.kinematic_time,
        "alpha_max_deg": math.degrees(g.alpha_max),
        "alpha_between_samples_deg": math.degrees(g.alpha_between),
        "alpha_after_arrival_deg": math.degrees(g.alpha_after),
        "pass_through_ignored": g.pass_through, "solve_s": g.solve_time,
        "through_waypoints_time_s": g.through_waypoints_time,
        "initial_slosh": g.initial, "time_from_rest_s": g.time_from_rest,
    } for g in segs]
    total = float(sum(r["time_s"] for r in rows))
    total_rest = float(sum(r["time_from_rest_s"] for r in rows))
    total_via = float(sum(r["time_s"] if r["through_waypoints_time_s"] is None
                          else r["through_waypoints_time_s"] for r in rows))
    if as_json:
        emit_json({
            "path": str(path_file),
            "alpha_lim_deg": math.degrees(lim) if math.isfinite(lim) else None,
            "dt_s": dt, "terminal": terminal, "jerk_limited": use_jerk,
            "liquid": {"omega_n": spec.liquid.omega_n, "xi": spec.liquid.xi},
            "limits": {"velocity": vel[:3], "acceleration": acc[:3],
                       "yaw_velocity_deg": math.degrees(vel[3]),
                       "jerk": None if jerk is None else jerk,
                       "yaw_acceleration_deg": math.degrees(acc[3]), "semantics": "per axis"},
            "segments": rows, "total_time_s": total, "total_time_from_rest_s": total_rest,
            "total_through_waypoints_time_s": total_via,
            "robust": None if box is None else box_dict(box, liquids),
        })
        return EXIT_OK
    lim_txt = "none" if not math.isfinite(lim) else f"{math.degrees(lim):g} deg"
    click.echo(f"minimum rest-to-rest time per segment (lower bound), alpha_lim {lim_txt}, "
               f"dt {dt:g} s, {'jerk-limited' if use_jerk else 'no jerk limit'}, liquid omega_n {spec.liquid.omega_n:g} rad/s xi {spec.liquid.xi:g}")
    click.echo(f"{'segment':<28} {'dist m':>7} {'bound s':>8} {'from rest':>9} {'no-slosh s':>10} "
               f"{'yaw s':>6} {'alpha max':>9} {'after':>6}")
    for r in rows:
        seg = f"{r['from']} -> {r['to']}"
        click.echo(f"{seg:<28} {r['distance_m']:>7.3f} {r['time_s']:>8.3f} {r['time_from_rest_s']:>9.3f} "
                   f"{r['kinematic_time_s']:>10.3f} {r['yaw_time_s']:>6.3f} "
                   f"{fmt(r['alpha_max_deg'], '.2f'):>9} {fmt(r['alpha_after_arrival_deg'], '.2f'):>6}"
                   + (f"  ({r['pass_through_ignored']} pass-through ignored; through them "
                      f"{r['through_waypoints_time_s']:.3f} s)" if r["pass_through_ignored"] else ""))
    click.echo(f"{'total':<28} {'':>7} {total:>8.3f} {total_rest:>9.3f}")
    if box is not None:
        click.echo(f"robust: every liquid with omega_n in [{box.omega_lo:.3f}, {box.omega_hi:.3f}] "
                   f"rad/s, xi in [{box.xi_lo:.4f}, {box.xi_hi:.4f}] (constrained at "
                   f"{len(liquids) + 1} of them: a lower bound for any motion that passes the "
                   "robust certificate)")
    if len(rows) > 1 and math.isfinite(lim):
        click.echo("bound: a segment after the first starts from the best slosh state a previous "
                   "segment may leave (free oscillation <= alpha_lim); from rest: liquid at rest there")
    return EXIT_OK
