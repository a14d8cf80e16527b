"""What robustness costs in motion time: `slosh plan/bound --omega-n LO:HI --xi LO:HI` against the
nominal plan and a ZVD shaper designed for the same box, every row certified by `slosh verify`.

Per benchmark path, alpha_lim and box (omega_n +-2/5/10 % x xi +-30 % around the path's liquid):

* ``bound``: `slosh bound PATH --dt <sample_time> --json` (the nominal liquid; a lower bound) and
  the same with the box (constrained at the plan's first grid of liquids: a lower bound for any
  motion that passes the robust certificate);
* ``plan``: `slosh plan PATH --json` (optimal method) nominal and with the box; its motion time,
  the time the plan took (wall clock and CPU time of this process), and `slosh verify CSV
  --omega-n LO:HI --xi LO:HI` (the robust certificate over the whole box);
* ``zvd``: the path's ruckig reference (the task limits, tracked perfectly) convolved with a ZVD
  shaper of the box's centre (the classic robust shaper), its acceleration and jerk scaled down
  (bisection, as bench/bench_baselines.py does) until the predicted linear angle of every liquid
  of the box's grid (corners and interior omegas, core/min_time/liquid_grid.py) is <= alpha_lim
  (1 - 5 %); its motion time and the robust certificate at the box (`slosh verify`).

    .venv/bin/python bench/bench_robust_plan.py                        # straight, lift-move-lower, 10 deg
    .venv/bin/python bench/bench_robust_plan.py --paths bench/paths/straight.yaml --alphas 5 10 15

Writes bench/results/robust_plan.json and prints the table (markdown).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from click.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))
from bench_baselines import generator_reference, predicted_alpha  # noqa: E402

from slosh_cli.cli.main import main as slosh  # noqa: E402
from slosh_cli.core.baselines.shaping import shape_trajectory, zvd  # noqa: E402
from slosh_cli.core.certify.robust import ParamBox  # noqa: E402
from slosh_cli.core.min_time.liquid_grid import liquid_grid  # noqa: E402
from slosh_cli.io.path_file import read_path  # noqa: E402
from slosh_cli.io.traj_csv import write_trajectory  # noqa: E402

MARGIN = 0.05
XI_REL = 0.30


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run_cli(args: list[str]) -> tuple[int, dict | None, str, float, float]:
    t0, c0 = time.perf_counter(), cpu()
    r = CliRunner().invoke(slosh, [str(a) for a in args])
    doc = json.loads(r.stdout) if r.stdout.strip().startswith("{") else None
    err = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""
    return r.exit_code, doc, err, time.perf_counter() - t0, cpu() - c0


def box_flags(box: ParamBox) -> list[str]:
    return ["--omega-n", f"{box.omega_lo:.9g}:{box.omega_hi:.9g}",
            "--xi", f"{box.xi_lo:.9g}:{box.xi_hi:.9g}"]


def robust_verify(csv: Path, box: ParamBox) -> dict:
    code, doc, err, wall, c = run_cli(["verify", csv, *box_flags(box), "--json"])
    if doc is None:
        return {"verify_exit": code, "error": err}
    r = doc["robust"]
    return {"verify_exit": code, "motion_time_s": doc["motion_end_s"] - doc["motion_start_s"],
            "point_pass": all(m["pass"] for m in doc["models"].values()),
            "robust_pass": r["pass"], "robust_bound_deg": r["linear_bound_deg"],
            "robust_worst_deg": r["linear_worst_deg"], "worst_omega_n": r["worst_omega_n"],
            "worst_xi": r["worst_xi"], "corner_worst_deg": r["corner_worst_deg"],
            "robust_nonlinear_deg": r["nonlinear_at_worst_deg"], "converged": r["converged"],
            "verify_cpu_s": c}


def zvd_for_box(spec, box: ParamBox, alpha: float):
    """The ZVD-shaped reference of the box's centre, scaled until every grid liquid of the box
    predicts <= alpha (1 - MARGIN); (trajectory, acceleration scale)."""
    from slosh_cli.core.liquid.model import LiquidModel

    centre = LiquidModel(0.5 * (box.omega_lo + box.omega_hi), 0.5 * (box.xi_lo + box.xi_hi))
    shaper = zvd(centre)
    horizon = 2.0
    grid = (centre, *liquid_grid(box, horizon))

    def build(scale):
        lim = spec.limits if scale >= 1 else spec.limits.scaled(scale, scale)
        ref, _ = generator_reference(spec, lim)
        return shape_trajectory(shaper, ref)

    def ok(traj):
        return max(predicted_alpha(m, traj) for m in grid) <= alpha * (1 - MARGIN)

    out = build(1.0)
    if ok(out):
        return out, 1.0
    lo, hi, best = 0.0, 1.0, None
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        cand = build(mid)
        if ok(cand):
            lo, best = mid, cand
        else:
            hi = mid
    return best, lo


def variant(path: str, alpha: float, tmp: Path) -> Path:
    doc = yaml.safe_load(Path(path).read_text())
    doc["alpha_lim_deg"] = alpha
    out = tmp / f"{Path(path).stem}_a{alpha:g}.yaml"
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    return out


def run_path(path: str, alpha: float, rels: list[float], tmp: Path) -> list[dict]:
    yml = variant(path, alpha, tmp)
    spec = read_path(str(yml))
    dt = spec.dt
    name = Path(path).stem
    code, b_nom, err, _, _ = run_cli(["bound", yml, "--dt", dt, "--json"])
    nominal_csv = tmp / f"{yml.stem}_nominal.csv"
    code, p_nom, err_p, w_nom, c_nom = run_cli(["plan", yml, "-o", nominal_csv, "--json", "--quiet"])
    rows = []
    for rel in rels:
        box = ParamBox.around(spec.liquid, rel, XI_REL)
        row = {"path": name, "alpha_lim_deg": alpha, "omega_rel": rel, "xi_rel": XI_REL,
               "bound_nominal_s": b_nom["total_time_s"] if b_nom else None,
               "plan_nominal_s": p_nom["motion_time_s"] if p_nom else None,
               "plan_nominal_cpu_s": c_nom, "plan_nominal_wall_s": w_nom}
        if p_nom:
            row["nominal_verify"] = robust_verify(nominal_csv, box)
        code, b_rob, err, _, _ = run_cli(["bound", yml, "--dt", dt, "--json", *box_flags(box)])
        row["bound_robust_s"] = b_rob["total_time_s"] if b_rob else None
        csv = tmp / f"{yml.stem}_robust{rel:g}.csv"
        code, p_rob, err, wall, c = run_cli(["plan", yml, "-o", csv, "--json", "--quiet",
                                             *box_flags(box)])
        row.update(plan_robust_s=p_rob["motion_time_s"] if p_rob else None,
                   plan_robust_wall_s=wall, plan_robust_cpu_s=c,
                   plan_error=None if p_rob else err,
                   liquids=len(p_rob["robust"]["liquids"]) + 1 if p_rob else None)
        if p_rob:
            row["robust_verify"] = robust_verify(csv, box)
        traj, scale = zvd_for_box(spec, box, math.radians(alpha))
        zcsv = tmp / f"{yml.stem}_zvd{rel:g}.csv"
        meta = spec.meta()
        for k in ("robot", "tool", "flange"):
            meta.pop(k, None)
        meta["source"] = "bench_robust_plan zvd (container trajectory, no robot)"
        write_trajectory(zcsv, traj, meta)
        row["zvd_acc_scale"] = scale
        row["zvd_verify"] = robust_verify(zcsv, box)
        rows.append(row)
        print(f"  {name} {alpha:g} deg +-{100 * rel:g} %: plan {row['plan_robust_s']} s "
              f"(nominal {row['plan_nominal_s']}), bound {row['bound_robust_s']} "
              f"(nominal {row['bound_nominal_s']}), zvd {row['zvd_verify'].get('motion_time_s')} "
              f"[{wall:.0f} s wall, {c:.0f} s CPU for the plan]", file=sys.stderr, flush=True)
    return rows


def table(rows: list[dict]) -> str:
    """The markdown table: per row the motion times and, from `slosh verify --omega-n/--xi`,
    the linear bound over the box / the nonlinear model at its worst liquid and the result."""
    def f(v, spec=".3f"):
        return "-" if v is None else format(v, spec)

    def cert(v: dict) -> str:
        res = {True: "pass", False: "FAIL", None: "-"}[v.get("robust_pass")]
        return (f"{f(v.get('robust_bound_deg'), '.2f')} / {f(v.get('robust_nonlinear_deg'), '.2f')} "
                f"{res}")

    def ratio(a, b):
        return None if not a or not b else a / b

    out = ["| path | α_lim ° | box ω_n, ξ | bound nominal / robust s | plan nominal s "
           "| its robust cert. ° | plan robust s | its robust cert. ° | robust ÷ nominal "
           "| ZVD s | its robust cert. ° | ZVD ÷ plan robust | plan robust CPU s (liquids) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        nv, rv, zv_ = r.get("nominal_verify", {}), r.get("robust_verify", {}), r["zvd_verify"]
        name = r["path"] + ("" if r.get("method", "optimal") == "optimal" else f" ({r['method']})")
        out.append(
            f"| {name} | {r['alpha_lim_deg']:g} | ±{100 * r['omega_rel']:g} %, "
            f"±{100 * r['xi_rel']:g} % | {f(r['bound_nominal_s'])} / {f(r['bound_robust_s'])} "
            f"| {f(r['plan_nominal_s'])} | {cert(nv)} | {f(r['plan_robust_s'])} | {cert(rv)} "
            f"| {f(ratio(r['plan_robust_s'], r['plan_nominal_s']))} "
            f"| {f(zv_.get('motion_time_s'))} | {cert(zv_)} "
            f"| {f(ratio(zv_.get('motion_time_s'), r['plan_robust_s']))} "
            f"| {r['plan_robust_cpu_s']:.0f} ({r['liquids']}) |")
    return "\n".join(out)


def save(out: str, rows: list[dict], t0: float, c0: float) -> None:
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(json.dumps({"rows": rows, "load_average": os.getloadavg(),
                                     "wall_s": time.perf_counter() - t0, "cpu_s": cpu() - c0},
                                    indent=1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", nargs="+", default=[str(ROOT / "bench/paths/straight.yaml"),
                                                   str(ROOT / "bench/paths/lift_move_lower.yaml")])
    ap.add_argument("--alphas", nargs="+", type=float, default=[10.0])
    ap.add_argument("--rels", nargs="+", type=float, default=[0.02, 0.05, 0.10])
    ap.add_argument("--out", default=str(ROOT / "bench/results/robust_plan.json"))
    ap.add_argument("--table", metavar="JSON", help="only print the table of an earlier run")
    a = ap.parse_args()
    if a.table:
        print(table(json.loads(Path(a.table).read_text())["rows"]))
        return
    print("command: " + " ".join(["bench/bench_robust_plan.py", *sys.argv[1:]]), flush=True)
    rows = []
    t0, c0 = time.perf_counter(), cpu()
    with tempfile.TemporaryDirectory() as tmp:
        for p in a.paths:
            for alpha in a.alphas:
                rows += run_path(p, alpha, a.rels, Path(tmp))
                save(a.out, rows, t0, c0)  # after each path: a partial run keeps its rows
    print(table(rows))
    print(f"\ntotal {time.perf_counter() - t0:.0f} s wall, {cpu() - c0:.0f} s CPU; load average "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
