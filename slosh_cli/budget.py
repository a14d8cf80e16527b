"""The work a file or a flag may ask of a command, checked before the work starts.

A wrong unit or a typo (``omega_n: 1e6``, ``sample_time: 1e-6``, two samples 10^6 s apart, a
thousand pass-through waypoints) can ask for hours of computation or gigabytes of memory. Each
command estimates what its inputs imply, from the same formulas the work uses, and refuses
beyond a limit with the reason, the figure and what would be accepted. The limits are far above
what a motion of a real robot needs and keep the work at a limit to minutes, not hours.
"""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.errors import InputError

MAX_PLAN_CYCLES = 250_000
"""Controller cycles ``plan`` may simulate (1000 s of motion at the IRC5's 4 ms)."""

MAX_SEGMENT_SAMPLES = 30_000
"""Samples of one minimum-time SOCP (``bound``): the default 60 s at 10 ms is 6000."""

MAX_PASS_THROUGH = 10
"""Pass-through waypoints between two stops for the minimum-time problems (``bound``, ``plan
--method optimal``): each adds a constraint block to every SOCP of the search, and passed at
fixed shares of the leg's samples, dense ones make the leg long and its search slow (measured,
BENCHMARKS.md "Planning time": 10 evenly spaced on a 60 deg arc plan in about 10-18 s of CPU
time, 20 in 17-31 s, 50 in 19-39 s)."""

MAX_MIN_TIME_SEGMENTS = 50
"""Stop-to-stop segments of one path for the minimum-time problems (``bound``, ``plan --method
optimal``): each is its own search of SOCPs (about a second of CPU each), so the work grows with
their number; the reactive planner (one QP per cycle) has only the cycle limit."""

MAX_EVAL_POINTS = 2_000_000
"""Evaluation points of ``verify`` (16 MB per array of them; 60 s of a 250 Hz trajectory needs
about 26 000)."""

MAX_FRAMES = 200_000
"""Frames of a recording (``identify`` reads, ``synth`` renders): 110 minutes at 30 Hz."""


def _refuse(message: str, field: str | None, path: str | None = None,
            line: int | None = None) -> InputError:
    return InputError(message, path=path, line=line, field=field)


def check_plan_cycles(dt: float, max_time: float, settle_time: float, path: str | None = None,
                      line: int | None = None) -> None:
    """``plan`` simulates up to ``max_time + settle_time`` seconds at ``dt``."""
    cycles = (max_time + settle_time) / dt
    if cycles > MAX_PLAN_CYCLES:
        raise _refuse(f"sample_time {dt:g} s would let the planner simulate up to "
                      f"{cycles:.3g} controller cycles ({max_time:g} s of motion + "
                      f"{settle_time:g} s settle); the limit is {MAX_PLAN_CYCLES}: use "
                      f"sample_time >= {(max_time + settle_time) / MAX_PLAN_CYCLES:.2g} s "
                      "(the IRC5/EGM cycle is 0.004 s)", "sample_time", path, line)


def check_min_path_time(t_min: float, max_time: float, what: str, path: str | None = None,
                        line: int | None = None, field: str = "limits") -> None:
    """A path whose limits alone need longer than the command simulates."""
    if t_min > max_time:
        raise _refuse(f"{what} needs at least {t_min:.4g} s with the path's velocity, "
                      f"acceleration and jerk limits, more than the {max_time:g} s simulated: "
                      "check the limits (m/s, m/s^2, m/s^3; yaw in deg/s, deg/s^2, deg/s^3)",
                      field, path, line)


def check_slosh_time(distances, liquid, alpha_lim: float, max_up_acc: float, max_time: float,
                     path: str | None = None, what: str = "the path",
                     flag: str = "alpha_lim_deg", time_flag: str | None = None) -> None:
    """A sloshing limit so small that the liquid itself cannot travel the stops' distances
    within ``max_time`` (core/liquid/bounds.py min_move_time: its pendulum accelerates at about
    g tan(alpha_lim) at most). ``time_flag``: the flag that set ``max_time``, if the user can
    (then either may be what to change)."""
    from slosh_cli.core.liquid.bounds import min_move_time

    g_eff = liquid.g + max(0.0, max_up_acc)
    t_min = sum(min_move_time(liquid, d, alpha_lim, g_eff) for d in distances)
    if t_min > max_time:
        raise _refuse(f"alpha limit {math.degrees(alpha_lim):.3g} deg: the liquid cannot travel "
                      f"{what} in less than {t_min:.4g} s (its pendulum accelerates at most at "
                      f"about g tan(alpha_lim)), more than the {max_time:g} s planned"
                      + (f" ({time_flag}): raise {time_flag} or the limit (--alpha-lim, deg)"
                         if time_flag else ": raise the limit (--alpha-lim, deg)"),
                      flag if time_flag is None else f"{flag}/{time_flag}", path)


def check_segment_samples(max_time: float, dt: float) -> None:
    """``bound`` searches up to ``max_time / dt`` samples per segment."""
    n = max_time / dt
    if n > MAX_SEGMENT_SAMPLES:
        raise _refuse(f"--max-time {max_time:g} s at --dt {dt:g} s allows {n:.3g} samples per "
                      f"segment; the minimum-time problems are limited to {MAX_SEGMENT_SAMPLES} "
                      f"samples (each problem is solved several times in the search): "
                      + (f"raise --dt (>= {max_time / MAX_SEGMENT_SAMPLES:.2g} s) or lower "
                         "--max-time" if max_time / MAX_SEGMENT_SAMPLES <= 1.0 else
                         f"lower --max-time (<= {MAX_SEGMENT_SAMPLES * dt:.3g} s at this --dt)"),
                      "--max-time/--dt")


def check_pass_through(waypoints, path: str | None = None) -> None:
    """The most pass-through waypoints between two stops, for the minimum-time problems."""
    run = worst = 0
    for w in waypoints:
        run = run + 1 if w.pass_through else 0
        worst = max(worst, run)
    if worst > MAX_PASS_THROUGH:
        raise _refuse(f"{worst} pass-through waypoints between two stops; the minimum-time "
                      f"problems take at most {MAX_PASS_THROUGH} (each adds constraints to every "
                      "problem of the search): make some of them stops, thin them out, or plan "
                      "with --method reactive",
                      "waypoints", path)


def check_segments(waypoints, path: str | None = None, alternative: str = "") -> None:
    """The number of stop-to-stop segments, for the minimum-time problems."""
    n = sum(1 for w in waypoints if not w.pass_through)
    if n > MAX_MIN_TIME_SEGMENTS:
        raise _refuse(f"{n} stops; the minimum-time problems take at most "
                      f"{MAX_MIN_TIME_SEGMENTS} stop-to-stop segments per path (each is a search "
                      f"of its own, about a second of CPU): split the path into several files, "
                      f"or make some of the waypoints pass-through (pass: true){alternative}",
                      "waypoints", path)


def check_eval_points(t: np.ndarray, period: float, points_per_period: int, after_periods: float,
                      path: str | None = None) -> None:
    """``verify`` evaluates every sample and subdivides each interval to ``period /
    points_per_period`` (core/certify/pivot.py evaluation_grid), then simulates
    ``after_periods`` of free oscillation."""
    step = period / points_per_period
    h = np.diff(np.asarray(t, dtype=float))
    n = float(np.sum(np.maximum(1.0, np.ceil(h / step)))) + after_periods * points_per_period + 1
    if n > MAX_EVAL_POINTS:
        longest = float(h.max()) if h.size else 0.0
        raise _refuse(f"the certificate needs {n:.3g} evaluation points ({t[-1] - t[0]:.4g} s, "
                      f"longest gap {longest:.4g} s, at {points_per_period} points per natural "
                      f"period of {period:.3g} s); the limit is {MAX_EVAL_POINTS}: check the "
                      "time column (units, gaps) and omega_n (rad/s), or lower "
                      "--points-per-period", "t", path)


def check_frames(n: float, what: str, field: str | None = None, path: str | None = None) -> None:
    """A recording of ``n`` frames (listed, or ``duration x fps`` to render)."""
    if not math.isfinite(n) or n > MAX_FRAMES:
        raise _refuse(f"{what} has {n:.3g} frames; the limit is {MAX_FRAMES} "
                      f"(110 minutes at 30 Hz)", field, path)
