"""`slosh plan --orientation tilt` against the no-slosh kinematic time and the upright optimal
plan, per benchmark path and alpha_lim, every figure from the CLI's own output (in process).

Per path and alpha_lim:
* the tilt plan (`slosh plan PATH --alpha-lim A --orientation tilt -o t.csv --json`): motion
  time, per-segment times, largest tilt, joint velocity/acceleration ratios, stop error and
  overshoot, and which plan it kept (`kept`: `tilt/qp` or `tilt/flat` by the tilt planner that
  made it, or `upright` where no tilted one was
  faster: core/tilt_plan/fastest.py);
* `slosh verify t.csv --alpha-lim A --json` on that file: PASS/FAIL and alpha_rel max of both
  models (the certificate, after-rest included);
* `slosh bound PATH --json`: `kinematic_time_s` per segment (no slosh, no jerk, no joint limits;
  or the heading change where longer), and the ratio of each tilt segment to it;
* `slosh plan PATH --alpha-lim A --orientation upright --method optimal --json`: motion time,
  and the gain of the tilt plan over it;
* once per path, the tilt plan without an angle limit (`--alpha-lim none`): what the robot's
  joint limits and the task's jerk allow without any liquid, to tell them apart from the
  liquid's cost.

    .venv/bin/python bench/bench_plan_tilt.py                          # all paths, 5, 10, 15
    .venv/bin/python bench/bench_plan_tilt.py --paths straight --alphas 10 --plot docs/x.png

Planning wall-clock figures are not printed: the machine this ran on was shared.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from click.testing import CliRunner  # noqa: E402

from slosh_cli.cli.main import main as slosh  # noqa: E402

PATHS = ["straight", "diagonal", "l_shape", "lift_move_lower", "arc"]


def cli(*args) -> tuple[int, dict]:
    r = CliRunner().invoke(slosh, [str(a) for a in args], catch_exceptions=False)
    try:
        return r.exit_code, json.loads(r.stdout)
    except json.JSONDecodeError:
        return r.exit_code, {"error": (r.stderr or r.stdout).strip()}


def kinematic(path: Path) -> list[float]:
    code, b = cli("bound", path, "--json")   # kinematic_time_s does not depend on alpha_lim
    return [max(s["kinematic_time_s"], s["yaw_time_s"]) for s in b["segments"]]


def segments(tp: dict) -> list[float]:
    """Per stop-to-stop segment its duration, s: the tilt plan's own, or (the upright plan was
    kept) from the arrival times."""
    if "segment_times_s" in tp:
        return tp["segment_times_s"]
    times = [0.0] + [s["time_s"] for s in tp["stops"]]
    return [b - a for a, b in zip(times, times[1:])]


def joint_ratio(tp: dict, key: str) -> float:
    """The largest joint ratio (``joint_velocity_ratio`` or ``joint_acceleration_ratio``) of
    either plan's JSON (nan where an upright plan's JSON has no leg records: the optimal
    method's reference fits its legs to the joint limits before the controller runs)."""
    if key in tp:
        return max(tp[key])
    return max((leg[key] for leg in tp.get("legs", ())), default=float("nan"))


def one(path: Path, alpha: float, kin: list[float], work: Path) -> dict:
    t_csv, u_csv = work / f"{path.stem}_{alpha:g}_tilt.csv", work / f"{path.stem}_{alpha:g}_up.csv"
    code, tp = cli("plan", path, "--alpha-lim", alpha, "--orientation", "tilt", "-o", t_csv,
                   "--json", "--quiet")
    row = {"path": path.stem, "alpha_lim_deg": alpha, "tilt_exit": code}
    if code != 0:
        row["error"] = tp.get("error")
        return row
    vcode, v = cli("verify", t_csv, "--alpha-lim", alpha, "--json")
    ucode, up = cli("plan", path, "--alpha-lim", alpha, "--orientation", "upright", "--method",
                    "optimal", "-o", u_csv, "--json", "--quiet")
    seg = segments(tp)
    ratios = [s / k for s, k in zip(seg, kin)]
    row.update({
        "kept": (tp["plan_orientation"] if tp["plan_orientation"] == "upright"
                 else f"tilt/{tp.get('tilt_planner', 'qp')}"),
        "tilt_time_s": tp["motion_time_s"], "tilt_segments_s": seg, "kinematic_segments_s": kin,
        "segment_ratios": ratios, "max_ratio": max(ratios),
        "tilt_max_deg": tp["tilt_max_deg"],
        "joint_velocity_ratio": joint_ratio(tp, "joint_velocity_ratio"),
        "joint_acceleration_ratio": joint_ratio(tp, "joint_acceleration_ratio"),
        "stop_error_mm": max(1000 * s["error_m"] for s in tp["stops"]),
        "overshoot_mm": max(1000 * s["overshoot_m"] for s in tp["stops"]),
        "verify_exit": vcode,
        "verify_alpha_rel_deg": {m: v["models"][m]["alpha_rel_max_deg"] for m in v["models"]},
        "upright_exit": ucode, "upright_time_s": up.get("motion_time_s"),
        "gain": 1.0 - tp["motion_time_s"] / up["motion_time_s"] if ucode == 0 else None,
        "_tilt_csv": str(t_csv), "_upright_csv": str(u_csv),
    })
    return row


def plot(row: dict, out: Path) -> None:
    """alpha_rel against time of both orientations, as verify certifies them."""
    from slosh_cli.cli.file_certificate import certify_file
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.io.traj_csv import read_trajectory
    from slosh_cli.plots.orientation_compare import plot_orientations

    lim = math.radians(row["alpha_lim_deg"])
    certs = []
    for label, key in (("upright optimal", "_upright_csv"), ("tilt", "_tilt_csv")):
        tf = read_trajectory(row[key])
        model = LiquidModel(omega_n=tf.meta_float("omega_n"), xi=tf.meta_float("xi"))
        certs.append((f"{label} {tf.meta_float('motion_end_s') or 0:.3f} s",
                      certify_file(tf, model, lim).cert))
    plot_orientations(certs, out, lim, title=f"{row['path']}, alpha_lim {row['alpha_lim_deg']:g} "
                      "deg: alpha_rel certified by slosh verify")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--paths", default=",".join(PATHS))
    ap.add_argument("--alphas", default="5,10,15")
    ap.add_argument("--plot", type=Path, default=None, help="PNG of the first run's alpha_rel(t)")
    ap.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_plan_tilt_"))
    rows = []
    print(f"{'path':<16} {'a':>3} {'tilt s':>7} {'kin s':>6} {'ratio':>6} {'upright s':>9} "
          f"{'gain':>6} {'verify':>6} {'lin':>6} {'nonlin':>6} {'tilt':>5} {'jv':>5} {'ja':>5} "
          f"{'err mm':>7} {'over mm':>7} {'kept':>9}")
    for name in args.paths.split(","):
        path = ROOT / "bench" / "paths" / f"{name}.yaml"
        kin = kinematic(path)
        code, free = cli("plan", path, "--alpha-lim", "inf", "--orientation", "tilt", "-o",
                         work / f"{name}_free.csv", "--json", "--quiet")
        if code == 0:
            fr = [s / k for s, k in zip(segments(free), kin)]
            print(f"{name:<16} {'-':>3} {free['motion_time_s']:>7.3f} {sum(kin):>6.3f} "
                  f"{max(fr):>6.3f}   (no alpha limit: joints and jerk only; "
                  f"ja {joint_ratio(free, 'joint_acceleration_ratio'):.2f}; kept "
                  f"{free['plan_orientation']})", flush=True)
        rows.append({"path": name, "alpha_lim_deg": None, "tilt_exit": code,
                     "tilt_time_s": free.get("motion_time_s"), "kinematic_segments_s": kin})
        for alpha in (float(a) for a in args.alphas.split(",")):
            r = one(path, alpha, kin, work)
            rows.append(r)
            if r["tilt_exit"] != 0:
                print(f"{name:<16} {alpha:>3g} tilt plan exit {r['tilt_exit']}: {r['error']}")
                continue
            va = r["verify_alpha_rel_deg"]
            up = f"{r['upright_time_s']:>9.3f}" if r["upright_exit"] == 0 else f"{'exit ' + str(r['upright_exit']):>9}"
            gain = f"{100 * r['gain']:>5.1f}%" if r["gain"] is not None else f"{'-':>6}"
            print(f"{name:<16} {alpha:>3g} {r['tilt_time_s']:>7.3f} {sum(kin):>6.3f} "
                  f"{r['max_ratio']:>6.3f} {up} {gain} "
                  f"{'PASS' if r['verify_exit'] == 0 else 'FAIL':>6} {va['linear']:>6.2f} "
                  f"{va['nonlinear']:>6.2f} {r['tilt_max_deg']:>5.1f} "
                  f"{r['joint_velocity_ratio']:>5.2f} {r['joint_acceleration_ratio']:>5.2f} "
                  f"{r['stop_error_mm']:>7.4f} {r['overshoot_mm']:>7.4f} {r['kept']:>9}",
                  flush=True)
            if args.plot is not None and not args.plot.exists():
                plot(r, args.plot)
    if args.json is not None:
        clean = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
        args.json.write_text(json.dumps(clean, indent=1))


if __name__ == "__main__":
    main()
