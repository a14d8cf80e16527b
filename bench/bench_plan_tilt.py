"""Tilt compensation (`slosh plan --orientation tilt`) against the no-slosh kinematic time and
the upright optimal plan, per benchmark path and alpha_lim, in the same run.

Per path and alpha_lim: the tilt plan's motion time and per-segment times, the kinematic time
of each stop-to-stop segment (`kinematic_time_s` of `slosh bound`: the per-axis trapezoid
without slosh or jerk, or the yaw trapezoid where longer), their ratio, the upright optimal
plan's motion time (`slosh plan`, the default method, planned here), the gain, the largest
nonlinear alpha_rel (the planner's pendulum with damping relative to the container), the
largest tilt, and the planning wall clock and CPU time (``resource.getrusage``) of each mode.
Load averages are printed before and after (the machine is shared).

    .venv/bin/python bench/bench_plan_tilt.py                      # all paths, alpha 5, 10, 15
    .venv/bin/python bench/bench_plan_tilt.py --paths straight --alphas 10 --plot docs/tilt_alpha.png
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from slosh_cli.core.min_time.segment import trapezoid_time  # noqa: E402
from slosh_cli.core.paths import task_targets  # noqa: E402
from slosh_cli.core.plan_run import RunOptions, run_plan  # noqa: E402
from slosh_cli.core.tilt_plan.pendulum import simulate_relative  # noqa: E402
from slosh_cli.core.tilt_plan.planner import TiltOptions, plan_tilt  # noqa: E402
from slosh_cli.io.path_file import read_path  # noqa: E402

PATHS = ["straight", "diagonal", "l_shape", "lift_move_lower", "arc"]


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def kinematic_times(spec) -> list[float]:
    """Per stop-to-stop segment: the larger of the translation and the yaw trapezoid times."""
    fs = spec.robot.frame_state(spec.q0)
    start = np.array([*fs.position, fs.yaw])
    targets = task_targets(spec.waypoints, start)
    v, a = np.asarray(spec.limits.velocity), np.asarray(spec.limits.acceleration)
    out, prev = [], start
    for wp, tg in zip(spec.waypoints, targets):
        if wp.pass_through:
            continue
        d = tg - prev
        out.append(max(max(trapezoid_time(d[k], v[k], a[k]) for k in range(3)),
                       trapezoid_time(d[3], v[3], a[3])))
        prev = tg
    return out


def one(path: str, alpha: float) -> dict:
    spec = read_path(ROOT / "bench" / "paths" / f"{path}.yaml", alpha_lim_deg=alpha)
    w0, c0 = time.perf_counter(), _cpu()
    tp = plan_tilt(spec.robot, spec.q0, spec.waypoints, spec.limits, spec.liquid,
                   TiltOptions(dt=spec.dt, alpha_lim=spec.alpha_lim, tilt_max=spec.tilt_max))
    w1, c1 = time.perf_counter(), _cpu()
    up = run_plan(spec, RunOptions()).plan
    w2, c2 = time.perf_counter(), _cpu()
    kin = kinematic_times(spec)
    ratios = [s / k for s, k in zip(tp.segment_times, kin)]
    return {
        "path": path, "alpha_lim_deg": alpha, "tilt_time_s": tp.motion_time,
        "tilt_segments_s": list(tp.segment_times), "kinematic_segments_s": kin,
        "segment_ratios": ratios, "max_ratio": max(ratios),
        "upright_optimal_time_s": up.motion_time,
        "gain": 1.0 - tp.motion_time / up.motion_time,
        "alpha_rel_max_deg": math.degrees(float(tp.alpha_rel.max())),
        "tilt_max_deg": math.degrees(float(tp.tilt.max())),
        "joint_velocity_ratio": float(tp.joint_velocity_ratio.max()),
        "joint_acceleration_ratio": float(tp.joint_acceleration_ratio.max()),
        "tilt_rounds": tp.iterations,
        "tilt_wall_s": w1 - w0, "tilt_cpu_s": c1 - c0, "upright_wall_s": w2 - w1,
        "upright_cpu_s": c2 - c1, "_tilt": tp, "_upright": up, "_spec": spec,
    }


def plot(row: dict, out: Path) -> None:
    """alpha_rel against time, upright optimal and tilt plan, one path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec, tp, up = row["_spec"], row["_tilt"], row["_upright"]
    tr = up.trajectory
    acc = tr.acceleration if tr.acceleration is not None else np.gradient(
        np.gradient(tr.position, tr.t, axis=0), tr.t, axis=0)
    z = np.tile([0.0, 0.0, 1.0], (tr.n, 1))
    _, a_up = simulate_relative(spec.liquid, tr.t, acc, z, np.zeros((tr.n, 3)))
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(tr.t, np.degrees(a_up), color="0.4",
            label=f"upright optimal ({up.motion_time:.3f} s), max {np.degrees(a_up.max()):.2f} deg")
    ax.plot(tp.t, np.degrees(tp.alpha_rel), color="tab:blue",
            label=f"tilt ({tp.motion_time:.3f} s), max {np.degrees(tp.alpha_rel.max()):.2f} deg")
    ax.plot(tp.t, np.degrees(tp.tilt), color="tab:green", ls="--", lw=0.9,
            label=f"tilt plan: container tilt (max {np.degrees(tp.tilt.max()):.1f} deg)")
    ax.axhline(row["alpha_lim_deg"], color="goldenrod", label=f"limit {row['alpha_lim_deg']:g} deg")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("alpha_rel (deg, nonlinear)")
    ax.set_title(f"{row['path']}, alpha_lim {row['alpha_lim_deg']:g} deg: liquid to container axis")
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--paths", default=",".join(PATHS))
    ap.add_argument("--alphas", default="5,10,15")
    ap.add_argument("--plot", type=Path, default=None, help="PNG of the first run's alpha_rel(t)")
    ap.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()}")
    rows = []
    hdr = (f"{'path':<16} {'a':>3} {'tilt s':>7} {'kin s':>7} {'ratio':>6} {'upright s':>9} "
           f"{'gain':>6} {'a_rel':>6} {'tilt':>5} {'wall t/u s':>11} {'cpu t/u s':>11}")
    print(hdr)
    for path in args.paths.split(","):
        for alpha in (float(a) for a in args.alphas.split(",")):
            try:
                r = one(path, alpha)
            except Exception as exc:  # report and go on: one path's failure is a figure too
                print(f"{path:<16} {alpha:>3g} failed: {type(exc).__name__}: {exc}")
                rows.append({"path": path, "alpha_lim_deg": alpha, "error": str(exc)})
                continue
            rows.append(r)
            print(f"{path:<16} {alpha:>3g} {r['tilt_time_s']:>7.3f} {sum(r['kinematic_segments_s']):>7.3f} "
                  f"{r['max_ratio']:>6.3f} {r['upright_optimal_time_s']:>9.3f} {100 * r['gain']:>5.1f}% "
                  f"{r['alpha_rel_max_deg']:>6.2f} {r['tilt_max_deg']:>5.1f} "
                  f"{r['tilt_wall_s']:>5.1f}/{r['upright_wall_s']:<5.1f} "
                  f"{r['tilt_cpu_s']:>5.1f}/{r['upright_cpu_s']:<5.1f}", flush=True)
            if args.plot is not None and len([x for x in rows if "_tilt" in x]) == 1:
                plot(r, args.plot)
    print(f"load average after: {os.getloadavg()}")
    if args.json is not None:
        clean = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
        args.json.write_text(json.dumps(clean, indent=1))


if __name__ == "__main__":
    main()
