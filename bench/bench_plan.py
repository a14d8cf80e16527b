"""Benchmark of `slosh plan`: paths x alpha_lim x xi x planner variant.

For every run: motion time, arrival error and overshoot at the stops, predicted alpha_max (the
planner's linear ZOH model), verified alpha_max (`slosh verify`'s linear and nonlinear models,
core.verify.certify), the nonlinear bound after the motion, share of cycles with the cone active,
fallbacks, and the controller cycle time (generator + kinematics + QP build + clarabel solve +
integration; p50/p99 per run and over all runs).

Targets: cycle p99 <= 1 ms; overshoot <= 1 mm; verified (nonlinear) alpha_max <= alpha_lim.

    .venv/bin/python bench/bench_plan.py                 # all paths, all variants (~15 min)
    .venv/bin/python bench/bench_plan.py --variants consistent/envelope --paths straight,arc
    .venv/bin/python bench/bench_plan.py --json out/bench_plan.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from slosh_cli.core.certify.verify import certify  # noqa: E402
from slosh_cli.core.liquid.model import LiquidModel  # noqa: E402
from slosh_cli.core.reactive.planner import PlanOptions, plan  # noqa: E402
from slosh_cli.errors import InfeasibleError  # noqa: E402
from slosh_cli.io.path_file import read_path  # noqa: E402

PATHS = ["straight", "l_shape", "lift_move_lower", "arc", "diagonal"]
ALPHAS = [math.inf, 15.0, 10.0, 5.0]
XIS = [0.005, 0.02]
VARIANTS = ["consistent/envelope", "consistent/tight", "paper/envelope"]


def run_one(name: str, alpha_deg: float, xi: float, variant: str, max_time: float) -> dict:
    spec = read_path(ROOT / "bench" / "paths" / f"{name}.yaml", alpha_lim_deg=alpha_deg)
    liquid = LiquidModel(spec.liquid.omega_n, xi)
    mode, cone = variant.split("/")
    opts = PlanOptions(dt=spec.dt, alpha_lim=math.radians(alpha_deg), mode=mode, cone=cone,
                       max_time=max_time, **spec.settings)
    t0 = time.perf_counter()
    try:
        res = plan(spec.robot, spec.q0, spec.waypoints, spec.limits, liquid, opts)
    except InfeasibleError as exc:  # the documented failure: no trajectory
        return {"path": name, "alpha_lim_deg": alpha_deg if math.isfinite(alpha_deg) else None, "xi": xi,
                "variant": variant, "arrived": False, "infeasible": str(exc), "_cycles": np.zeros(0),
                "_cpu": np.zeros(0)}
    wall = time.perf_counter() - t0
    lim = None if not math.isfinite(alpha_deg) else math.radians(alpha_deg)
    cert = certify(res.trajectory, liquid, lim)
    stops = res.stops
    deg = math.degrees
    return {
        "path": name, "alpha_lim_deg": alpha_deg if math.isfinite(alpha_deg) else None, "xi": xi,
        "variant": variant, "arrived": res.arrived, "motion_time_s": res.motion_time if res.arrived else None,
        "overshoot_mm": 1e3 * max((math.inf if s.overshoot is None else s.overshoot for s in stops),
                                  default=math.inf),
        "arrival_error_mm": 1e3 * max((math.inf if s.error is None else s.error for s in stops),
                                      default=math.inf),
        "alpha_pred_deg": deg(res.alpha_max),
        "alpha_verify_linear_deg": deg(cert.linear.alpha_max),
        "alpha_verify_nonlinear_deg": deg(cert.nonlinear.alpha_max),
        "after_bound_nonlinear_deg": None if cert.nonlinear.after_bound is None else deg(cert.nonlinear.after_bound),
        "cone_active_share": res.cone_active_share, "fallbacks": res.fallbacks,
        "cycle_ms_p50": 1e3 * float(np.percentile(res.cycle_times, 50)),
        "cycle_ms_p99": 1e3 * float(np.percentile(res.cycle_times, 99)),
        "qp_ms_p50": 1e3 * float(np.percentile(res.solve_times, 50)),
        "qp_ms_p99": 1e3 * float(np.percentile(res.solve_times, 99)),
        "cpu_ms_p50": 1e3 * float(np.percentile(res.cycle_cpu_times, 50)),
        "cpu_ms_p99": 1e3 * float(np.percentile(res.cycle_cpu_times, 99)),
        "wall_s": wall, "_cycles": res.cycle_times, "_cpu": res.cycle_cpu_times,
    }


def fmtv(v, spec):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--paths", default=",".join(PATHS))
    ap.add_argument("--alphas", default="inf,15,10,5")
    ap.add_argument("--xis", default="0.005,0.02")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--max-time", type=float, default=20.0, help="simulated time before 'not arrived', s")
    ap.add_argument("--json", default=None, help="also write the rows as JSON")
    a = ap.parse_args()
    rows = []
    hdr = (f"{'path':16s} {'variant':20s} {'lim':>4s} {'xi':>6s} {'T_s':>6s} {'over_mm':>8s} {'err_mm':>7s} "
           f"{'a_pred':>6s} {'a_lin':>6s} {'a_nl':>6s} {'after':>6s} {'cone%':>5s} {'fb':>3s} "
           f"{'cyc50':>6s} {'cyc99':>6s} {'cpu50':>6s} {'cpu99':>6s} {'qp50':>5s}")
    print(hdr)
    for name in a.paths.split(","):
        for variant in a.variants.split(","):
            for alpha in [float(x) for x in a.alphas.split(",")]:
                for xi in [float(x) for x in a.xis.split(",")]:
                    r = run_one(name, alpha, xi, variant, a.max_time)
                    rows.append(r)
                    lim = f"{r['alpha_lim_deg']:4.0f}" if r["alpha_lim_deg"] else " inf"
                    if "infeasible" in r:
                        print(f"{name:16s} {variant:20s} {lim} {xi:6.3f} QP infeasible during the run "
                              f"(no trajectory): {r['infeasible'][:60]}", flush=True)
                        continue
                    print(f"{name:16s} {variant:20s} {lim} "
                          f"{xi:6.3f} {fmtv(r['motion_time_s'], '6.3f')} {fmtv(r['overshoot_mm'], '8.3f')} "
                          f"{fmtv(r['arrival_error_mm'], '7.3f')} {r['alpha_pred_deg']:6.2f} "
                          f"{r['alpha_verify_linear_deg']:6.2f} {r['alpha_verify_nonlinear_deg']:6.2f} "
                          f"{fmtv(r['after_bound_nonlinear_deg'], '6.2f')} {100 * r['cone_active_share']:5.1f} "
                          f"{r['fallbacks']:3d} {r['cycle_ms_p50']:6.3f} {r['cycle_ms_p99']:6.3f} "
                          f"{r['cpu_ms_p50']:6.3f} {r['cpu_ms_p99']:6.3f} {r['qp_ms_p50']:5.3f}", flush=True)
    allc = np.concatenate([r.pop("_cycles") for r in rows]) * 1e3
    allp = np.concatenate([r.pop("_cpu") for r in rows]) * 1e3
    print(f"\nall runs: {allc.size} controller cycles; wall clock p50 {np.percentile(allc, 50):.3f} ms, "
          f"p99 {np.percentile(allc, 99):.3f} ms, max {allc.max():.3f} ms; thread CPU time p50 "
          f"{np.percentile(allp, 50):.3f} ms, p99 {np.percentile(allp, 99):.3f} ms, max {allp.max():.3f} ms")
    import os
    print(f"load average during the run: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores "
          "(wall-clock percentiles include preemption by other processes)")
    for variant in a.variants.split(","):
        vr = [r for r in rows if r["variant"] == variant]
        ok_arr = sum(r["arrived"] for r in vr)
        ok_ov = sum(r["arrived"] and r["overshoot_mm"] <= 1.0 for r in vr)
        ok_a = sum("infeasible" not in r and (r["alpha_lim_deg"] is None
                                              or r["alpha_verify_nonlinear_deg"] <= r["alpha_lim_deg"]) for r in vr)
        print(f"{variant:20s}: arrived {ok_arr}/{len(vr)}, overshoot <= 1 mm {ok_ov}/{len(vr)}, "
              f"verified nonlinear alpha_max <= alpha_lim {ok_a}/{len(vr)}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
