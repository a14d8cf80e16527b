"""The benchmark suite against baselines: every row is a real run, certified by `slosh verify`.

For each benchmark path (bench/paths/*.yaml), damping ratio xi and angle limit alpha_lim:

* ``bound``: `slosh bound PATH --dt <sample_time> --json`, summed over the segments (a lower bound:
  linear model, the path's velocity, acceleration and jerk limits, no joints, pass-through
  waypoints left out); every ratio ("÷ bound") is to this row;
* ``bound_no_jerk``: the same with `--no-jerk` (velocity and acceleration only: looser; the
  column "÷ no-jerk" divides by it);
* ``zv`` / ``zvd``: the generator's reference (ruckig with the path's task limits, tracked
  perfectly) convolved with a ZV / ZVD shaper of the liquid mode (complete suppression of the
  residual oscillation). A shaper does not bound the angle *during* the motion, so for a finite
  alpha_lim the generator's translational acceleration and jerk are scaled down (bisection) until
  the shaped motion's predicted linear angle is <= alpha_lim (1 - 5 %), the planner's margin;
* ``toppra``: TOPP-RA along the spline through each stop-to-stop segment's waypoints with the
  task limits and the quasi-static rule |a_xy| <= g tan(alpha_lim);
* ``paper``: `slosh plan --mode paper` (generator + the one-sample envelope cone, as published);
* ``reactive``: `slosh plan --method reactive` (consistent generator limits, envelope cone);
* ``reactive_tight``: `slosh plan --cone tight`;
* ``optimal``: `slosh plan --method optimal` (the QP tracks the min-time container trajectory);
* ``tilt``: `slosh plan --orientation tilt` (the tilt-compensated plan, or the upright optimal
  one where that is faster: the row's ``kept``); verify certifies alpha_rel.
* ``gsft``: the virtual-quadrotor reference of Arrizabalaga et al., ICRA 2024
  (core/baselines/gsft.py: a least jerk-and-snap polynomial per segment at the task limits,
  the container's axis along a + g e_z), tracked on the IRB 140 by this tool's pose IK; verify
  certifies its alpha_rel as it is (gsft has no angle bound);
* ``gsft_certified``: the same reference slowed (one factor on every segment's time law, gsft's
  navigation time, by bisection to 0.2 %) until the certificate passes alpha_lim (1 - 0.5 %)
  and the IRB 140's joints keep their range, velocity and acceleration limits: gsft made safe
  by the one knob it has (core/tilt_plan/flat.py, as `--orientation tilt` tries it, without a
  tilt limit).

The container baselines (zv, zvd, toppra) are container trajectories (no robot: joint limits are
not considered); the plan rows are joint trajectories of the IRB 140. Every trajectory is written
as CSV and certified with `slosh verify FILE --json` (motion time = its motion_end - motion_start;
alpha_max = the nonlinear model's certified maximum, during the motion and for all time after).
Overshoot: the largest excursion beyond each stop along its approach direction.

    .venv/bin/python bench/bench_baselines.py            # everything (~1 h on 2 cores, 5 paths)
    .venv/bin/python bench/bench_baselines.py --paths bench/paths/straight.yaml --xis 0.02 --alphas 10

Writes bench/results/baselines.json, bench/results/baselines.md (the table) and
bench/results/baselines.png (motion time against alpha_lim per method), and prints the table.
``--merge`` replaces only the rows it re-runs in an existing baselines.json.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from click.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from slosh_cli.cli.main import main as slosh  # noqa: E402
from slosh_cli.core.baselines.shaping import shape_trajectory, zv, zvd  # noqa: E402
from slosh_cli.core.tilt_plan.flat import flat_on_robot, plan_flat  # noqa: E402
from slosh_cli.core.tilt_plan.planner import TiltOptions  # noqa: E402
from slosh_cli.core.baselines.toppra import toppra_segment  # noqa: E402
from slosh_cli.core.liquid.bounds import linear_after_rest_bound  # noqa: E402
from slosh_cli.core.liquid.model import simulate_linear  # noqa: E402
from slosh_cli.core.reactive.planner import task_targets  # noqa: E402
from slosh_cli.core.reactive.reference import ArrivalTolerance, OtgReference  # noqa: E402
from slosh_cli.core.trajectory import Trajectory  # noqa: E402
from slosh_cli.errors import SloshError  # noqa: E402
from slosh_cli.io.path_file import read_path  # noqa: E402
from slosh_cli.io.traj_csv import write_trajectory  # noqa: E402

METHODS = ("bound", "bound_no_jerk", "zv", "zvd", "toppra", "paper", "reactive", "reactive_tight", "optimal",
           "tilt", "gsft", "gsft_certified")
PLAN_ARGS = {"paper": ["--method", "reactive", "--mode", "paper"], "reactive": ["--method", "reactive"],
             "reactive_tight": ["--method", "reactive", "--cone", "tight"],
             "optimal": ["--method", "optimal"], "tilt": ["--orientation", "tilt"]}
MARGIN = 0.05


def run_cli(args: list[str]) -> tuple[int, dict | None, str]:
    r = CliRunner().invoke(slosh, args)
    doc = None
    if r.stdout.strip().startswith("{"):
        doc = json.loads(r.stdout)
    return r.exit_code, doc, r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""


def variant(path: str, xi: float, alpha: float, tmp: Path) -> Path:
    doc = yaml.safe_load(Path(path).read_text())
    doc["liquid"] = {**doc.get("liquid", {}), "xi": xi}
    doc.pop("alpha_lim_deg", None)
    if math.isfinite(alpha):
        doc["alpha_lim_deg"] = alpha
    out = tmp / f"{Path(path).stem}_xi{xi}_a{alpha}.yaml"
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    return out


def start_of(spec) -> np.ndarray:
    fs = spec.robot.frame_state(spec.q0)
    return np.array([*fs.position, fs.yaw])


def generator_reference(spec, limits) -> tuple[Trajectory, np.ndarray]:
    """The ruckig generator's motion along the path, tracked perfectly (its own state fed back)."""
    start = start_of(spec)
    targets = task_targets(spec.waypoints, start)
    pt = [w.pass_through for w in spec.waypoints]
    n_legs = sum(1 for p in pt if not p)
    src = OtgReference(targets, pt, [limits] * n_legs, spec.dt, start,
                       spec.settings.get("pass_radius", 0.005), spec.settings.get("pass_speed", 0.5),
                       ArrivalTolerance(1e-6, 1e-5, 1e-4))
    x, xd, xdd = start.copy(), np.zeros(4), np.zeros(4)
    xs, vs, as_, tg = [x], [xd], [xdd], [0]
    for _ in range(int(60 / spec.dt)):
        ref = src.next(x, xd, xdd)
        if ref.finished:
            break
        x, xd, xdd = ref.position, ref.velocity, ref.acceleration
        xs.append(x); vs.append(xd); as_.append(xdd); tg.append(ref.target)
    xs, vs, as_ = np.array(xs), np.array(vs), np.array(as_)
    t = np.arange(len(xs)) * spec.dt
    return (Trajectory(t=t, position=xs[:, :3], yaw=xs[:, 3], velocity=vs[:, :3],
                       acceleration=as_[:, :3]), np.array(tg))


def predicted_alpha(model, traj: Trajectory) -> float:
    """Linear-model maximum over the motion and the free oscillation after it (tight bound)."""
    st = simulate_linear(model, traj.t, traj.acceleration[:, :2], hold="linear")
    s = st[-1]
    return max(float(np.linalg.norm(st[:, 0, :], axis=1).max()),
               linear_after_rest_bound(model, s[0], s[1]))


def shaped(spec, make, alpha: float):
    """Shaped generator reference; for a finite alpha, the largest acceleration scale that keeps
    the predicted angle under alpha (1 - margin)."""
    shaper = make(spec.liquid)

    def build(scale: float):
        lim = spec.limits if scale >= 1 else spec.limits.scaled(scale, scale)
        ref, tg = generator_reference(spec, lim)
        out = shape_trajectory(shaper, ref)
        tg = np.concatenate([tg, np.full(out.n - tg.size, tg[-1])])
        return out, tg

    out, tg = build(1.0)
    scale = 1.0
    if math.isfinite(alpha) and predicted_alpha(spec.liquid, out) > alpha * (1 - MARGIN):
        lo, hi = 0.0, 1.0
        best = None
        for _ in range(14):
            mid = 0.5 * (lo + hi)
            cand = build(mid)
            if predicted_alpha(spec.liquid, cand[0]) <= alpha * (1 - MARGIN):
                lo, best = mid, cand
            else:
                hi = mid
        if best is None:
            raise SloshError("no acceleration scale keeps the shaped motion under the limit")
        out, tg = best
        scale = lo
    return out, tg, scale


def toppra_path(spec, alpha: float):
    start = start_of(spec)
    targets = task_targets(spec.waypoints, start)
    vel, acc = spec.limits.velocity, spec.limits.acceleration
    pieces, tgs, t0 = [], [], 0.0
    seg = [start]
    for i, (wp, tgt) in enumerate(zip(spec.waypoints, targets)):
        seg.append(tgt)
        if wp.pass_through:
            continue
        r = toppra_segment(np.array(seg), vel, acc, alpha, dt=spec.dt)
        tt = r.to_trajectory()
        keep = slice(0 if not pieces else 1, None)
        pieces.append((tt.t[keep] + t0, tt.position[keep], tt.yaw[keep], tt.velocity[keep],
                       tt.acceleration[keep]))
        tgs.append(np.full(tt.t[keep].size, i))
        t0 += r.time
        seg = [tgt]
    cat = [np.concatenate([p[k] for p in pieces]) for k in range(5)]
    # toppra's own samples (each segment on its grid of steps <= dt): positions, velocities and
    # accelerations of one motion. Resampled at dt by linear interpolation the positions were a
    # polyline whose second differences contradict the acceleration columns (verify refuses that)
    # Without its accelerations: TOPP-RA's are constant between its gridpoints and jump there,
    # inside the sample steps, so at a sharp corner (l_shape) the value at a sample is not what
    # the positions' second difference shows and verify refuses the columns; the positions'
    # spline is the motion verify certifies, as for any position-only file
    traj = Trajectory(t=cat[0], position=cat[1], yaw=cat[2], velocity=cat[3])
    return traj, np.concatenate(tgs)


def gsft_on_robot(spec, slow: float = 1.0):
    """The gsft reference slowed by ``slow`` as joints of the robot
    (:func:`slosh_cli.core.tilt_plan.flat.flat_on_robot`), its target per sample (for the
    overshoot) and the largest joint velocity and acceleration over their limits (inf if a
    joint leaves its range)."""
    fr = flat_on_robot(spec.robot, spec.q0, start_of(spec), spec.waypoints, spec.limits, spec.dt,
                       slow, 0.5)
    return (_joint_trajectory(fr.ideal, fr.q, fr.qd, fr.position, fr.rotation), _targets(fr.stops, fr.ideal.n),
            float(fr.velocity_ratio.max()) if fr.in_range else math.inf,
            float(fr.acceleration_ratio.max()))


def gsft_certified(spec):
    """The least slow-down of the gsft reference that the certificate passes (alpha_lim
    (1 - 0.5 %), both models, for all time) with the joints within their range and limits:
    :func:`slosh_cli.core.tilt_plan.flat.plan_flat` (to 0.2 %) without a tilt limit (gsft has
    none; 79.9 deg is the largest the planner accepts) and without a cap; (trajectory,
    targets, slow, joint ratios)."""
    opts = TiltOptions(dt=spec.dt, alpha_lim=spec.alpha_lim, tilt_max=math.radians(79.9))
    try:
        p = plan_flat(spec.robot, spec.q0, spec.waypoints, spec.limits, spec.liquid, opts)
    except SloshError as exc:
        raise SloshError(f"gsft: {exc}") from exc
    return (_joint_trajectory(p, p.q, p.qd, p.position, p.rotation), _targets(p.stop_samples, len(p.t)),
            p.time_scale, float(p.joint_velocity_ratio.max()), float(p.joint_acceleration_ratio.max()))


def _joint_trajectory(motion, q, qd, position, rotation) -> Trajectory:
    """A joint trajectory with the container's planned velocity and acceleration."""
    return Trajectory(t=motion.t, position=position, yaw=motion.yaw, q=q, qd=qd,
                      velocity=motion.velocity, acceleration=motion.acceleration, rotation=rotation)


def _targets(stops: dict[int, int], n: int) -> np.ndarray:
    """The waypoint each sample heads for or waits at (the last stop's through the hold)."""
    tg = np.full(n, max(stops))
    k0 = 0
    for idx in sorted(stops, key=stops.get):
        tg[k0:stops[idx] + 1] = idx
        k0 = stops[idx] + 1
    return tg


def overshoot(positions: np.ndarray, tg: np.ndarray, spec) -> float:
    """Largest excursion beyond a stop along its approach direction while heading for it or
    waiting there (until the next target starts), m."""
    start = start_of(spec)
    targets = task_targets(spec.waypoints, start)
    prev = start[:3]
    worst = 0.0
    for i, (wp, tgt) in enumerate(zip(spec.waypoints, targets)):
        if wp.pass_through:
            prev = tgt[:3]
            continue
        idx = np.nonzero(tg == i)[0]
        if idx.size:
            d = tgt[:3] - prev
            if np.linalg.norm(d) > 1e-9:
                seg = positions[idx[0]: idx[-1] + 1]
                worst = max(worst, float(np.max((seg - tgt[:3]) @ (d / np.linalg.norm(d)))))
        prev = tgt[:3]
    return worst


def verify(csv: Path) -> dict:
    code, doc, err = run_cli(["verify", str(csv), "--json"])
    if doc is None:
        raise SloshError(f"verify failed: {err}")
    nl = doc["models"]["nonlinear"]
    return {"motion_time_s": doc["motion_end_s"] - doc["motion_start_s"],
            "alpha_max_deg": nl["alpha_max_deg"], "alpha_after_deg": nl["after_motion_bound_deg"],
            "alpha_max_linear_deg": doc["models"]["linear"]["alpha_max_deg"],
            "verify_pass": doc["pass"], "verify_exit": code}


def run_one(path: str, xi: float, alpha: float, methods, tmp: Path) -> list[dict]:
    yml = variant(path, xi, alpha, tmp)
    spec = read_path(str(yml))
    rows = []
    base = {"path": Path(path).stem, "xi": xi, "alpha_lim_deg": alpha if math.isfinite(alpha) else None}
    bound = bound_nj = None
    bound_doc = None
    for m in methods:
        t0 = time.perf_counter()
        row = {**base, "method": m}
        try:
            if m in ("bound", "bound_no_jerk"):
                code, doc, err = run_cli(["bound", str(yml), "--dt", str(spec.dt), "--json",
                                          *(["--no-jerk"] if m == "bound_no_jerk" else [])])
                if code != 0:
                    raise SloshError(err)
                if m == "bound":
                    bound, bound_doc = doc["total_time_s"], doc
                else:
                    bound_nj = doc["total_time_s"]
                row.update(motion_time_s=doc["total_time_s"],
                           through_waypoints_time_s=doc["total_through_waypoints_time_s"],
                           segments=[{"to": sg["to"], "time_s": sg["time_s"],
                                      "time_from_rest_s": sg["time_from_rest_s"],
                                      "through_waypoints_time_s": sg["through_waypoints_time_s"],
                                      "pass_through_ignored": sg["pass_through_ignored"]}
                                     for sg in doc["segments"]])
            else:
                csv = tmp / f"{yml.stem}_{m}.csv"
                meta = spec.meta()
                if m in PLAN_ARGS:
                    code, doc, err = run_cli(["plan", str(yml), "-o", str(csv), "--json", "--quiet",
                                              *PLAN_ARGS[m]])
                    if code != 0:
                        raise SloshError(err)
                    row.update(plan_motion_time_s=doc["motion_time_s"],
                               overshoot_mm=1e3 * max([s.get("overshoot_m", 0.0) for s in doc["stops"]] or [0.0]),
                               cone_active_share=doc.get("cone_active_share"),
                               cycle_p99_ms=doc.get("cycle_ms", {}).get("p99"),
                               kept=doc.get("plan_orientation"),
                               reference_deviation_mm=(1e3 * doc["reference_deviation_m"]
                                                       if "reference_deviation_m" in doc else None))
                    if "reference" in doc and bound_doc is not None:
                        row["segments"] = segment_ratios(doc, bound_doc)
                else:
                    if m in ("zv", "zvd"):
                        traj, tg, scale = shaped(spec, zv if m == "zv" else zvd, spec.alpha_lim)
                        row["acc_scale"] = scale
                    elif m == "toppra":
                        traj, tg = toppra_path(spec, spec.alpha_lim)
                    elif m == "gsft":
                        traj, tg, r_v, r_a = gsft_on_robot(spec, 1.0)
                        row.update(slow=1.0, joint_velocity_ratio=r_v, joint_acceleration_ratio=r_a)
                    else:
                        traj, tg, slow, r_v, r_a = gsft_certified(spec)
                        row.update(slow=slow, joint_velocity_ratio=r_v, joint_acceleration_ratio=r_a)
                    if m.startswith("gsft"):
                        meta["source"] = f"bench_baselines {m} (IRB 140, pose IK)"
                    else:
                        for k in ("robot", "tool", "flange"):
                            meta.pop(k, None)
                        meta["source"] = f"bench_baselines {m} (container trajectory, no robot)"
                    write_trajectory(csv, traj, meta)
                    row["overshoot_mm"] = 1e3 * overshoot(traj.position, tg, spec)
                row.update(verify(csv))
            if bound and row.get("motion_time_s") is not None:
                row["ratio"] = row["motion_time_s"] / bound
            if bound_nj and row.get("motion_time_s") is not None:
                row["ratio_no_jerk"] = row["motion_time_s"] / bound_nj
            row["status"] = "ok"
        except SloshError as exc:
            row["status"] = f"failed: {exc}"
        row["wall_s"] = time.perf_counter() - t0
        rows.append(row)
        print(f"  {row['path']:<16} xi {xi:<6} alpha {base['alpha_lim_deg']!s:<5} {m:<15} "
              f"{row.get('motion_time_s', float('nan')):7.3f} s  {row['status'][:60]}  "
              f"({row['wall_s']:.1f} s)", file=sys.stderr, flush=True)
    return rows


def segment_ratios(plan_doc: dict, bound_doc: dict) -> list[dict]:
    """Per stop-to-stop segment of an optimal plan: its time (between the arrivals at the stops)
    against the bound's segment, whether joint limits slowed the reference there, and how many
    pass-through waypoints the bound left out (where the ratio also measures the detour)."""
    out, t_prev = [], 0.0
    stops = {s["waypoint"]: s for s in plan_doc["stops"]}
    legs = {leg["waypoint"]: leg for leg in plan_doc["reference"]["legs"]}
    for seg in bound_doc["segments"]:
        st, leg = stops.get(seg["waypoint"]), legs.get(seg["waypoint"])
        if st is None or leg is None or st.get("time_s") is None:
            continue
        t = st["time_s"] - t_prev
        t_prev = st["time_s"]
        via = seg.get("through_waypoints_time_s")
        out.append({"to": seg["to"], "time_s": t, "bound_s": seg["time_s"],
                    "ratio": t / seg["time_s"] if seg["time_s"] > 0 else None,
                    "ratio_from_rest": t / seg["time_from_rest_s"] if seg["time_from_rest_s"] > 0 else None,
                    "ratio_through_waypoints": t / via if via else None,
                    "joint_limited": leg["joint_limited"],
                    "pass_through_ignored": seg["pass_through_ignored"]})
    return out


def target_summary(rows: list[dict]) -> str:
    """The target for the optimal mode: <= 1.02 x the bound where joint limits do not
    bind, per stop-to-stop segment, in three groups: no pass-through waypoint and joint limits
    not binding (the target's case); joint limits binding; with pass-through waypoints (the bound
    goes straight from stop to stop, so the ratio to the timing through the waypoints is given
    too). For a segment after the first the bound may start from any swing the previous segment
    leaves; "from rest" divides by the bound with the liquid at rest there."""
    groups: dict[str, list] = {"free": [], "joint": [], "via": []}
    for r in rows:
        if r["method"] != "optimal" or r["status"] != "ok" or r["alpha_lim_deg"] is None:
            continue
        for sg in r.get("segments", []):
            label = f"{r['path']} ξ {r['xi']} α {r['alpha_lim_deg']:g}° → {sg['to']}"
            key = "joint" if sg["joint_limited"] else "via" if sg["pass_through_ignored"] else "free"
            groups[key].append((sg, label))
    names = {"free": "joint limits do not bind, no pass-through waypoint (the target)",
             "joint": "joint limits bind (the reference is slowed by the joint dry run)",
             "via": "with pass-through waypoints"}
    lines = ["Optimal mode per stop-to-stop segment, limited α (segment time between arrivals ÷ the "
             "bound's segment):", ""]
    for key, items in groups.items():
        if not items:
            continue
        parts = []
        for field, what in (("ratio", "÷ bound"), ("ratio_from_rest", "÷ bound from rest"),
                            ("ratio_through_waypoints", "÷ through the waypoints")):
            vals = [(sg[field], lab) for sg, lab in items if sg.get(field) is not None]
            if not vals or (field == "ratio_from_rest" and all(
                    abs(sg["ratio_from_rest"] - sg["ratio"]) < 1e-12 for sg, _ in items)):
                continue
            arr = np.array([v for v, _ in vals])
            worst = max(vals)
            parts.append(f"{what}: min {arr.min():.3f}, median {np.median(arr):.3f}, max {worst[0]:.3f} ({worst[1]}), "
                         f"≤ 1.02 in {int(np.sum(arr <= 1.02))}/{len(arr)}")
        lines.append(f"* {names[key]}, {len(items)} segments — " + "; ".join(parts))
    return "\n".join(lines)


def per_path_summary(rows: list[dict]) -> str:
    """Per path, finite limits: the range of motion time / bound per method (toppra: and its
    largest certified alpha / alpha_lim), and how much faster the optimal mode is than the
    default reactive plan (the figures BENCHMARKS.md quotes)."""
    meths = ["optimal", "tilt", "gsft_certified", "reactive", "zv", "zvd", "toppra"]
    out = ["| path | " + " | ".join(meths) + " |", "|---|" + "---|" * len(meths)]
    for p in sorted({r["path"] for r in rows}):
        cells = []
        for m in meths:
            sel = [r for r in rows if r["path"] == p and r["method"] == m and r["status"] == "ok"
                   and r["alpha_lim_deg"] is not None and r.get("ratio") is not None]
            if not sel:
                cells.append("-")
                continue
            rat = [r["ratio"] for r in sel]
            cell = f"{min(rat):.2f}-{max(rat):.2f}"
            if m == "toppra":
                cell += f" (α up to {max(r['alpha_max_deg'] / r['alpha_lim_deg'] for r in sel):.1f} x)"
            cells.append(cell)
        out.append(f"| {p} | " + " | ".join(cells) + " |")
    gain = []
    for o in rows:
        if o["method"] != "optimal" or o["status"] != "ok" or o["alpha_lim_deg"] is None:
            continue
        re_ = [r for r in rows if r["method"] == "reactive" and r["status"] == "ok"
               and (r["path"], r["xi"], r["alpha_lim_deg"]) == (o["path"], o["xi"], o["alpha_lim_deg"])]
        if re_:
            gain.append(1.0 - o["motion_time_s"] / re_[0]["motion_time_s"])
    if gain:
        out += ["", f"Optimal vs reactive, limited α: {100 * min(gain):.0f}-{100 * max(gain):.0f} % "
                    f"faster (median {100 * float(np.median(gain)):.0f} %, {len(gain)} runs)."]
    plans = [r for r in rows if r["method"] in ("reactive", "reactive_tight", "optimal")
             and r["status"] == "ok"]
    if plans:
        over = max(r.get("overshoot_mm") or 0.0 for r in plans)
        dev = max((r.get("reference_deviation_mm") or 0.0) for r in plans)
        out.append(f"Largest overshoot of a reactive, reactive_tight or optimal run: {1000 * over:.2f} µm; "
                   f"largest deviation of the optimal QP from its reference: {1000 * dev:.2f} µm.")
    return "\n".join(out)


def table(rows: list[dict]) -> str:
    def f(v, spec=".3f"):
        return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)

    out = ["| path | ξ | α_lim ° | method | motion s | ÷ bound | ÷ no-jerk | overshoot mm | α_max ° (verify, nonlinear) | pass | note |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        note = "" if r["status"] == "ok" else r["status"]
        if r.get("kept"):
            note = (note + " " if note else "") + f"kept {r['kept']}"
        if r.get("acc_scale") is not None and r["acc_scale"] < 1:
            note = (note + " " if note else "") + f"acc × {r['acc_scale']:.2f}"
        if r.get("slow") is not None:
            note = (note + " " if note else "") + (
                f"time × {r['slow']:.3f}, joints v × {r['joint_velocity_ratio']:.2f} "
                f"a × {r['joint_acceleration_ratio']:.2f} of their limits")
        out.append(f"| {r['path']} | {r['xi']} | {f(r['alpha_lim_deg'], 'g')} | {r['method']} | "
                   f"{f(r.get('motion_time_s'))} | {f(r.get('ratio'), '.3f')} | {f(r.get('ratio_no_jerk'), '.3f')} | "
                   f"{f(r.get('overshoot_mm'), '.2f')} | {f(r.get('alpha_max_deg'), '.2f')} | "
                   f"{ {True: 'yes', False: 'NO', None: '-'}.get(r.get('verify_pass'), '-') } | {note} |")
    return "\n".join(out)


def summary(rows: list[dict]) -> str:
    """Per method and alpha_lim: runs that finished, verified passes, median ratio to the bound,
    largest overshoot (over all paths and both xi)."""
    alphas = sorted({r["alpha_lim_deg"] for r in rows}, key=lambda a: -(a or 1e9))
    head = "| method | " + " | ".join(f"α_lim {a if a is not None else 'none'}" + ("°" if a else "")
                                    for a in alphas) + " |"
    out = [head, "|---|" + "---|" * len(alphas)]
    for m in METHODS:
        cells = []
        for a in alphas:
            sel = [r for r in rows if r["method"] == m and r["alpha_lim_deg"] == a]
            if not sel:
                cells.append("-")
                continue
            ok = [r for r in sel if r["status"] == "ok"]
            if m in ("bound", "bound_no_jerk"):
                rat = [r["ratio"] for r in ok if r.get("ratio") is not None]
                cells.append(f"{len(ok)}/{len(sel)} solved" +
                             (f", ×{np.median(rat):.3f} (median)" if m != "bound" and rat else ""))
                continue
            if not ok:
                cells.append(f"0/{len(sel)} finished")
                continue
            ratios = [r["ratio"] for r in ok if r.get("ratio") is not None]
            passed = sum(1 for r in ok if r.get("verify_pass"))
            over = max([r.get("overshoot_mm") or 0.0 for r in ok] or [0.0])
            med = f"{np.median(ratios):.2f}" if ratios else "-"
            ver = "no limit" if a is None else f"{passed}/{len(sel)} pass verify"
            fin = "" if len(ok) == len(sel) else f"{len(ok)}/{len(sel)} finished, "
            cells.append(f"{fin}×{med} (median), {ver}, overshoot ≤ {over:.1f} mm")
        out.append(f"| {m} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def plot(rows: list[dict], png: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = sorted({r["path"] for r in rows})
    xis = sorted({r["xi"] for r in rows})
    fig, axes = plt.subplots(len(xis), len(paths), figsize=(3.6 * len(paths), 3.0 * len(xis)),
                             squeeze=False, sharey=False)
    for i, xi in enumerate(xis):
        for j, p in enumerate(paths):
            ax = axes[i][j]
            for m in METHODS:
                pts = [(r["alpha_lim_deg"] or 20.0, r["motion_time_s"]) for r in rows
                       if r["path"] == p and r["xi"] == xi and r["method"] == m and r["status"] == "ok"]
                if pts:
                    pts.sort()
                    style = {"bound": "k--", "bound_no_jerk": "k:"}.get(m, "o-")
                    line, = ax.plot(*zip(*pts), style, label=m, ms=3)
                    bad = [(r["alpha_lim_deg"], r["motion_time_s"]) for r in rows
                           if r["path"] == p and r["xi"] == xi and r["method"] == m
                           and r.get("verify_pass") is False]
                    if bad:  # fails `slosh verify` (alpha exceeds the limit)
                        ax.plot(*zip(*bad), "x", color=line.get_color(), ms=9, mew=2)
            ax.set_title(f"{p}, ξ = {xi}", fontsize=9)
            ax.set_xlabel("α_lim (deg; 20 = none); x = fails verify", fontsize=8)
            ax.set_ylabel("motion time (s)", fontsize=8)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--paths", nargs="*", default=sorted(glob.glob(str(ROOT / "bench/paths/*.yaml"))))
    ap.add_argument("--xis", default="0.005,0.02")
    ap.add_argument("--alphas", default="inf,15,10,5")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--out", default=str(ROOT / "bench/results"))
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite baselines.md and baselines.png from baselines.json, run nothing")
    ap.add_argument("--merge", action="store_true",
                    help="replace these rows in an existing baselines.json (re-run some methods)")
    args = ap.parse_args()
    xis = [float(v) for v in args.xis.split(",")]
    alphas = [float(v) for v in args.alphas.split(",")]
    methods = [m for m in args.methods.split(",") if m]
    unknown = set(methods) - set(METHODS)
    if unknown:
        raise SystemExit(f"unknown methods {sorted(unknown)}; known: {', '.join(METHODS)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.report_only:
        doc = json.loads((out / "baselines.json").read_text())
        md = "\n\n".join([summary(doc["rows"]), target_summary(doc["rows"]),
                           per_path_summary(doc["rows"]), table(doc["rows"])])
        (out / "baselines.md").write_text(md + "\n")
        plot(doc["rows"], out / "baselines.png")
        print(md)
        return
    rows = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as td:
        for p in args.paths:
            for xi in xis:
                for a in alphas:
                    rows.extend(run_one(p, xi, a, methods, Path(td)))
    wall = time.perf_counter() - t0
    commands = ["bench/bench_baselines.py " + " ".join(sys.argv[1:])]
    if args.merge and (out / "baselines.json").exists():
        old = json.loads((out / "baselines.json").read_text())
        key = lambda r: (r["path"], r["xi"], r["alpha_lim_deg"], r["method"])  # noqa: E731
        new_keys = {key(r) for r in rows}
        order = {m: i for i, m in enumerate(METHODS)}
        rows = [r for r in old["rows"] if key(r) not in new_keys] + rows
        rows.sort(key=lambda r: (r["path"], r["xi"], -(r["alpha_lim_deg"] or 1e9), order[r["method"]]))
        wall += old.get("wall_s", 0.0)
        commands = old.get("commands", [old.get("command", "")]) + commands
    machine = f"{platform.machine()} {platform.processor() or ''}, {platform.system()} " \
              f"{platform.release()}, python {platform.python_version()}"
    doc = {"machine": machine, "cpus": __import__("os").cpu_count(), "wall_s": wall, "rows": rows,
           "commands": commands}
    (out / "baselines.json").write_text(json.dumps(doc, indent=1, default=float))
    md = "\n\n".join([summary(rows), target_summary(rows), per_path_summary(rows), table(rows)])
    (out / "baselines.md").write_text(md + "\n")
    plot(rows, out / "baselines.png")
    print(f"# machine: {machine}; total {doc['wall_s']:.0f} s")
    print(md)


if __name__ == "__main__":
    main()
