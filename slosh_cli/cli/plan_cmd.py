"""``slosh plan``: plan an anti-spilling motion along a path (by default the certified
minimum-time reference tracked by the controller; ``--method reactive``: the paper's online
scheme), write the joint trajectory (CSV for ``slosh verify``, optional RAPID module and plot)."""

from __future__ import annotations

import contextlib
import dataclasses
import math
from typing import TYPE_CHECKING

import click
import numpy as np

from slosh_cli.cli.common import EXIT_OK, StatusLine, emit_json, fmt, info, is_terminal, warn
from slosh_cli.cli.options import NUMBER_OR_INF, POSITIVE, OutputFile
from slosh_cli.cli.robust_opts import box_options, plan_robust, print_plan_robust, spec_with_box
from slosh_cli.core.paths import VERTICAL_ACC_SHARE
from slosh_cli.errors import InfeasibleError, KinematicsError

if TYPE_CHECKING:
    from slosh_cli.core.plan_run import ReferenceReport
    from slosh_cli.core.reactive.plan_result import LegRecord, PlanResult, StopRecord


def _stop_dict(stop: StopRecord, names: list[str]) -> dict:
    """A stop record as the JSON object of ``--json``."""
    out = {"waypoint": stop.waypoint, "arrived": stop.arrived}
    if stop.time is not None:
        out.update(time_s=stop.time, error_m=stop.error, overshoot_m=stop.overshoot)
    out["name"] = names[stop.waypoint]
    return out


def _leg_dict(leg: LegRecord) -> dict:
    """A planner leg record (consistent mode) as the JSON object of ``--json``."""
    sh = leg.shaping
    out = {"leg": sh.leg, "acc_scale": sh.acc_scale}
    if sh.jerk_mode is not None:
        out.update(jerk_mode=sh.jerk_mode, acceleration=float(sh.limits.acceleration[0]),
                   jerk=float(sh.limits.jerk[0]), dry_run_time_s=sh.dry_run_time,
                   dry_run_bound_deg=float(np.degrees(sh.dry_run_bound)))
    out.update(time_scale=leg.time_scale, joint_velocity_ratio=leg.joint_velocity_ratio,
               joint_acceleration_ratio=leg.joint_acceleration_ratio)
    return out


def _reference_dict(ref: ReferenceReport, names: list[str]) -> dict:
    """The optimal reference's report as the JSON object of ``--json``."""
    deg = math.degrees
    return {
        "planned_alpha_deg": deg(ref.planned_alpha),
        "certified_alpha_deg": deg(ref.certified) if math.isfinite(ref.certified) else None,
        "time_s": ref.time,
        "legs": [{"to": names[leg.waypoint], "waypoint": leg.waypoint,
                  "duration_s": leg.duration, "joint_time_scale": leg.joint_time_scale,
                  "joint_limited": leg.joint_limited}
                 for leg in ref.legs],
    }


def summary(res: PlanResult, spec, mode: str, cone: str) -> dict:
    """The plan's figures as the JSON object of ``--json`` (without the method's parts)."""
    deg = math.degrees
    names = [w.name for w in spec.waypoints]
    ct = res.cycle_times * 1e3
    st = res.solve_times * 1e3
    cpu = res.cycle_cpu_times * 1e3
    return {
        "path": spec.path, "mode": mode, "cone": cone,
        "alpha_lim_deg": float(f"{deg(spec.alpha_lim):.9g}") if math.isfinite(spec.alpha_lim) else None,
        "motion_time_s": res.motion_time,
        "alpha_max_deg": deg(res.alpha_max),
        "after_motion_bound_deg": deg(res.after_motion_bound),
        "cone_active_share": res.cone_active_share,
        "cycle_ms": {"p50": float(np.percentile(ct, 50)), "p99": float(np.percentile(ct, 99)),
                     "max": float(ct.max())},
        "qp_ms": {"p50": float(np.percentile(st, 50)), "p99": float(np.percentile(st, 99)),
                  "max": float(st.max())},
        "cycle_cpu_ms": {"p50": float(np.percentile(cpu, 50)), "p99": float(np.percentile(cpu, 99)),
                         "max": float(cpu.max())},
        "fallbacks": res.fallbacks, "generator_restarts": res.restarts,
        "alpha_relative_to": "vertical", "tilt_max_deg": deg(res.tilt_max),
        "stops": [_stop_dict(s, names) for s in res.stops],
        "legs": [_leg_dict(leg) for leg in res.legs], "samples": res.trajectory.n,
        "sample_time_s": spec.dt,
    }


@contextlib.contextmanager
def _failure_named(path_file: str):
    """A path without a plan within its limits: the one error line names the path file."""
    try:
        yield
    except (InfeasibleError, KinematicsError) as exc:
        raise type(exc)(f"{path_file}: {exc}") from exc


def _check_work(spec, method: str) -> None:
    """Refuse, before planning, a path that asks for more than the planner may do (budget.py)."""
    from slosh_cli import budget
    from slosh_cli.core.paths import min_path_time, stop_distances
    from slosh_cli.core.reactive.planner import PlanOptions

    start = spec.start_task()
    t_min = min_path_time(spec.waypoints, start, spec.limits)
    budget.check_min_path_time(t_min, PlanOptions.max_time, "the path", spec.path)
    budget.check_slosh_time(stop_distances(spec.waypoints, start), spec.liquid, spec.alpha_lim,
                            float(spec.limits.acceleration[2]), PlanOptions.max_time, spec.path)
    if method == "optimal":
        budget.check_pass_through(spec.waypoints, spec.path)
        budget.check_segments(spec.waypoints, spec.path, alternative=", or --method reactive")


OVERSHOOT_WARN_M = 1e-3
"""A stop's overshoot above which plan warns (m): the consistent mode is meant to arrive without
(docs/plan.md); a fuzzed near-collinear path overshot 6.6 mm with --method reactive."""


def _check_certified(traj, spec, method: str):
    """What ``slosh verify`` will say of the trajectory about to be written (its certificate;
    None without a limit): a plan it does not certify is refused (nothing written). The
    reactive controller predicts with the linear model, which leaves out the vertical
    acceleration; on a fast lift the nonlinear model went
    11 % over the limit (a fuzzed path: 10.2 deg against 9.2) while the plan said 8.7."""
    if not math.isfinite(spec.alpha_lim):
        return None
    from slosh_cli.core.certify import certify

    cert = certify(traj, spec.liquid, spec.alpha_lim)
    if cert.passed:
        return cert
    worst = max(cert.models.values(), key=lambda m: m.alpha_max)
    hint = (" (--method reactive predicts with the linear model, without the vertical "
            "acceleration; the default --method optimal plans for it)" if method == "reactive"
            else "")
    why = (f"its {worst.name} sloshing angle is {math.degrees(worst.alpha_max):.2f} deg at "
           f"{worst.t_max:.3f} s, over the limit {math.degrees(spec.alpha_lim):g} deg"
           if worst.alpha_max > spec.alpha_lim else "it does not end at rest")
    raise InfeasibleError(f"slosh verify would not certify the planned trajectory: {why}{hint}")


@click.command()
@click.argument("path_file", metavar="PATH.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", required=True, type=OutputFile(),
              help="Trajectory CSV to write (t_s, x_m.., yaw_deg, q1_deg.., qd1_degps.., alpha_deg).")
@click.option("--alpha-lim", "alpha_lim", type=NUMBER_OR_INF, default=None,
              help="Sloshing angle limit, deg (overrides the file's alpha_lim_deg).")
@click.option("--rapid", "rapid_path", type=OutputFile(), default=None,
              help="Also write a RAPID module (MoveAbsJ \\T:=) replaying the trajectory.")
@click.option("--rapid-spacing", type=POSITIVE, default=None,
              help="Time between RAPID points, s (default 0.048).")
@click.option("--cone", type=click.Choice(["envelope", "tight"]), default=None,
              help="Anti-spill cone: the paper's envelope or the tight singular-value bound "
                   "(default: tight for --method optimal, envelope for --method reactive).")
@click.option("--mode", type=click.Choice(["consistent", "paper"]), default="consistent", show_default=True,
              help="consistent: generator limits made consistent with the slosh and joint limits "
                   "(arrives without overshoot); paper: exactly as published (with --method "
                   "optimal only its envelope cone, which bounds a diagonal move's oscillation "
                   "more loosely).")
@click.option("--method", type=click.Choice(["optimal", "reactive"]), default="optimal", show_default=True,
              help="optimal: the fastest plan 'slosh verify' certifies (the minimum-time container "
                   "trajectory, certified, then tracked; planned once before the robot moves). "
                   "reactive: the paper's online scheme (generator + QP re-planned every cycle from "
                   "the actual state; slower motions, for a controller that must react).")
@click.option("--orientation", type=click.Choice(["upright", "tilt"]), default="upright",
              show_default=True,
              help="upright: the container stays vertical. tilt: its axis may follow the liquid "
                   "(tilt compensation, at most the path's limits.tilt_deg, default 30 deg) and "
                   "the limit applies to the liquid's angle to the container axis; the upright "
                   "plan is kept where the tilted one is not faster; the CSV gets the orientation "
                   "columns qw,qx,qy,qz (docs/plan.md, Tilt compensation).")
@click.option("--plot", "plot_path", type=OutputFile(), default=None,
              help="PNG: alpha(t) with the limit and the joints, against the unconstrained run.")
@click.option("--model", "model_path", type=click.Path(dir_okay=False), default=None,
              help="Liquid model file (e.g. from slosh identify); overrides the path file's liquid/model.")
@box_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress lines on stderr.")
def plan(path_file, out, alpha_lim, rapid_path, rapid_spacing, cone, mode, method, orientation,
         plot_path, model_path, box_omega_n, box_xi, robust_k, as_json, quiet):
    """Plan an anti-spilling joint trajectory along the waypoints of PATH.yaml.

    By default (--method optimal) plans the minimum-time container motion, re-planned until
    `slosh verify`'s certificate passes, and simulates the controller (clarabel QP with the
    anti-spill cone) tracking it: the fastest certified plan, for a motion planned before it
    runs. --method reactive simulates the paper's online scheme (ruckig generator + the same QP
    every sample): pick it to study or run a controller that reacts to the actual state every
    cycle. Either way the joint trajectory is written and `slosh verify OUT.csv` re-checks it
    with the same models. Nothing is written if the run fails or breaks a limit (exit 2).
    """
    from slosh_cli.io import outputs
    from slosh_cli.io.atomic import atomic_write_all
    from slosh_cli.io.path_file import read_path
    from slosh_cli.io.traj_csv import trajectory_to_csv

    if cone is None:
        cone = "tight" if method == "optimal" else "envelope"
    spec = read_path(path_file, alpha_lim_deg=alpha_lim)
    mf = None
    if model_path is not None:
        from slosh_cli.io.model_file import read_model

        mf = read_model(model_path)
    spec, box = spec_with_box(spec, mf, box_omega_n, box_xi, robust_k)
    if box is not None and method != "optimal":
        raise click.UsageError("a plan for a box of liquids (--robust, --omega-n/--xi ranges) "
                               "needs --method optimal")
    if orientation == "tilt" and method != "optimal":
        raise click.UsageError("--orientation tilt is planned before the motion (the tilt plan, "
                               "or the optimal upright one where that is faster): drop "
                               "--method reactive")
    if box is not None and orientation == "tilt":
        raise click.UsageError("a plan for a box of liquids (--robust, --omega-n/--xi ranges) "
                               "is planned upright only: drop --orientation tilt")
    held = spec.with_vertical_held()
    if held is not spec:
        info(f"{spec.path}: limits.acceleration {spec.limits.acceleration[2]:g} m/s^2 is planned "
             f"as {held.limits.acceleration[2]:.3g} m/s^2 vertically ({VERTICAL_ACC_SHARE:g} g: "
             "accelerated downward at g or more, a container does not hold its liquid)", quiet)
    _check_work(held, method)
    spec = held.with_reachable_limits()
    from slosh_cli.core.certify import warm_up
    from slosh_cli.core.plan_run import RunOptions, run_plan

    if math.isfinite(spec.alpha_lim):
        warm_up.start()  # the certificate's compiled kernels load while the plan is solved
    from slosh_cli.core.reactive.checks import check_plan

    choice = None
    with _failure_named(path_file):
        if orientation == "tilt":
            from slosh_cli.cli.plan_tilt import choose_orientation, write_tilted

            choice = choose_orientation(spec, path_file, quiet, RunOptions(mode=mode, cone=cone))
            if choice.tilt is not None:
                return write_tilted(choice, spec, path_file, out, rapid_path, rapid_spacing,
                                    plot_path, as_json)
            info(f"the upright plan is kept ({choice.tilt_note})", quiet)
            run = choice.upright
        else:
            info(f"planning {path_file}: {len(spec.waypoints)} waypoints, method {method}, mode "
                 f"{mode}, cone {cone}", quiet or not is_terminal())   # progress: a terminal's
            status = StatusLine("planning: ", quiet)
            try:
                run = run_plan(spec, RunOptions(mode=mode, cone=cone, method=method,
                                                progress=status, box=box))
            finally:
                status.clear()
        res = run.plan
        check_plan(res, spec.robot.limits, spec.dt, spec.alpha_lim,
                   [w.name for w in spec.waypoints], mode)
        cert = _check_certified(res.trajectory, spec, method)
    meta = spec.meta()
    meta["source"] = f"slosh plan {path_file} (method {method}, mode {mode}, cone {cone})"
    if box is not None:
        meta["source"] += (f", for omega_n {box.omega_lo:.6g}:{box.omega_hi:.6g} xi "
                           f"{box.xi_lo:.6g}:{box.xi_hi:.6g}")
    traj = res.trajectory
    if choice is not None:   # --orientation tilt kept the upright plan: say so, and the columns
        meta["orientation"] = f"tilt (the upright plan is kept: {choice.tilt_note})"
        meta["tilt_limit_deg"] = f"{math.degrees(spec.tilt_max):.9g}"
        traj = dataclasses.replace(traj, rotation=spec.robot.positions(traj.q)[1])
    meta["motion_end_s"] = f"{res.motion_time:.6f}"
    csv_text = trajectory_to_csv(traj, meta)
    rapid_text = None
    if rapid_path is not None:
        from slosh_cli.cli.rapid_cmd import rapid_for_plan

        rapid_text = rapid_for_plan(traj, meta, path_file, rapid_path, rapid_spacing)
    plot_bytes = None
    if plot_path is not None:
        from slosh_cli.plots.plan_plot import plan_figure

        # the unconstrained comparison: the same method without an angle limit
        ref = res if not math.isfinite(spec.alpha_lim) else run_plan(
            spec, RunOptions(mode=mode, cone=cone, method=method, alpha_lim=math.inf)).plan
        plot_bytes = plan_figure(res, ref, spec, title=f"{path_file} ({mode}, {cone})", path=plot_path)
    atomic_write_all([(out, csv_text), (rapid_path, rapid_text), (plot_path, plot_bytes)])
    outputs.commit()
    result = summary(res, spec, mode, cone)
    result["method"] = method
    result["certified_deg"] = None if cert is None else {
        name: math.degrees(m.alpha_max) for name, m in cert.models.items()}
    for stop in result["stops"]:
        if (stop.get("overshoot_m") or 0.0) > OVERSHOOT_WARN_M:
            hint = "; --method optimal arrives without" if method == "reactive" else ""
            warn(f"the container overshoots {stop['name']} by {1000 * stop['overshoot_m']:.1f} mm "
                 f"before it arrives{hint}")
    if run.reference is not None:
        result["reference"] = _reference_dict(run.reference, [w.name for w in spec.waypoints])
        for leg in run.reference.legs:
            if leg.joint_limited:
                warn(f"joint limits bind on the leg to {spec.waypoints[leg.waypoint].name}: the "
                     f"optimal reference is slowed to {leg.joint_time_scale:.3f} of its speed there")
        result["reference_deviation_m"] = run.reference.deviation
        if run.reference.deviation > 1e-3:
            warn(f"the QP deviated up to {1000 * run.reference.deviation:.1f} mm from the optimal "
                 "reference (joint limits or the cone bind)")
    if box is not None:
        result["robust"] = plan_robust(box, run.reference)
    if choice is not None:
        result.update(orientation="tilt", plan_orientation="upright",
                      tilt_plan_note=choice.tilt_note, tilt_limit_deg=math.degrees(spec.tilt_max),
                      upright_motion_time_s=res.motion_time)
    result["outputs"] = {"csv": out, "rapid": rapid_path, "plot": plot_path}
    if as_json:
        emit_json(result)
    else:
        _print(result)
    return EXIT_OK


def _print(r: dict) -> None:
    lim = r["alpha_lim_deg"]
    click.echo(f"motion time        {fmt(r['motion_time_s'])} s")
    click.echo(f"alpha max          {fmt(r['alpha_max_deg'], '.2f')} deg (predicted, linear model; "
               f"limit {fmt(lim, 'g', 'none')})")
    click.echo(f"after the motion   <= {fmt(r['after_motion_bound_deg'], '.2f')} deg (free-oscillation bound)")
    if r.get("certified_deg"):
        c = r["certified_deg"]
        click.echo(f"certified          {c['linear']:.3f} / {c['nonlinear']:.3f} deg (linear / "
                   "nonlinear: what slosh verify says of the CSV)")
    click.echo(f"cone active        {100 * r['cone_active_share']:.1f} % of the cycles")
    click.echo(f"controller cycle   p50 {fmt(r['cycle_ms']['p50'])} ms, p99 {fmt(r['cycle_ms']['p99'])} ms, "
               f"worst {fmt(r['cycle_ms']['max'])} ms (wall clock; CPU time p99 {fmt(r['cycle_cpu_ms']['p99'])} ms)")
    click.echo(f"fallbacks          {r['fallbacks']}")
    ref = r.get("reference")
    if ref is not None:
        legs = ", ".join(f"{leg['to']} {fmt(leg['duration_s'])} s"
                         + (f" (joint-limited, x{leg['joint_time_scale']:.3f})" if leg["joint_limited"] else "")
                         for leg in ref["legs"])
        click.echo(f"optimal reference  {fmt(ref['time_s'])} s, planned for {fmt(ref['planned_alpha_deg'], '.3f')} deg, "
                   f"certified {fmt(ref['certified_alpha_deg'], '.3f')} deg; deviation "
                   f"{1000 * r.get('reference_deviation_m', float('nan')):.4f} mm")
        click.echo(f"  legs: {legs}")
    if r.get("robust") is not None:
        print_plan_robust(r["robust"])
    for s in r["stops"]:
        click.echo(f"  {s['name']}: at {fmt(s.get('time_s'))} s, error {1000 * s.get('error_m', float('nan')):.3f} mm, "
                   f"overshoot {1000 * s.get('overshoot_m', float('nan')):.3f} mm")
