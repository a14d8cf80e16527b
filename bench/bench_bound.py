"""Speed and figures of the minimum-time bound (slosh_cli.core.min_time.segment), no path file needed.

Prints, for a few straight moves of the drinking-glass model (omega_n 22.7 rad/s, xi 0.008) and
task limits v 1 m/s, a 5 m/s^2 per axis and the jerk limit 100 m/s^3 (as `slosh bound` by
default; ``--no-jerk``: without it): the bound for alpha_lim in {inf, 15, 10, 5} deg, the
number of SOCPs, the solve wall time, the angle at the samples / between samples / after
arrival, and the TOPP-RA quasi-static time (|a_xy| <= g tan alpha_lim, no dynamics) for comparison.

    .venv/bin/python bench/bench_bound.py [--dt 0.01] [--no-jerk]
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from slosh_cli.core.baselines.toppra import toppra_segment
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.segment import SegmentOptions, min_time_segment

MOVES = {
    "straight 0.5 m (y)": ([0.45, 0.25, 0.40], [0.45, -0.25, 0.40]),
    "diagonal 0.5 m (xy)": ([0.30, 0.15, 0.40], [0.65, -0.20, 0.40]),
    "long 1.6 m, ~2 s (xyz)": ([0.0, 0.8, 0.40], [0.6, -0.7, 0.45]),
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--no-jerk", action="store_true")
    args = ap.parse_args()
    jerk = None if args.no_jerk else 100.0
    model = LiquidModel(22.7, 0.008)
    vel, acc = 1.0, 5.0
    print(f"# machine: {platform.machine()} {platform.processor() or ''} python {platform.python_version()}")
    print(f"# liquid omega_n {model.omega_n} rad/s xi {model.xi}; limits v {vel} m/s a {acc} m/s^2 "
          f"per axis; jerk {jerk or 'none'} m/s^3; dt {args.dt} s")
    print("| move | alpha_lim deg | bound s | SOCPs | solve s | alpha@samples deg | "
          "alpha between deg | alpha after deg | TOPP-RA qs s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, (p0, p1) in MOVES.items():
        for a_deg in (np.inf, 15.0, 10.0, 5.0):
            lim = np.radians(a_deg)
            t0 = time.perf_counter()
            r = min_time_segment(p0, p1, model, vel, acc, lim, args.dt, SegmentOptions(jerk=jerk))
            wall = time.perf_counter() - t0
            tp = toppra_segment([p0, p1], vel, acc, lim).time
            print(f"| {name} | {a_deg:g} | {r.time:.3f} | {r.n_solves} | {wall:.2f} | "
                  f"{np.degrees(r.alpha.max()):.3f} | {np.degrees(r.alpha_max_continuous):.3f} | "
                  f"{np.degrees(r.alpha_free_max):.3f} | {tp:.3f} |")


if __name__ == "__main__":
    main()
