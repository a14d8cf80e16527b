"""``slosh plan --orientation tilt``: the fastest of the tilt-compensated plans
(slosh_cli.core.tilt_plan) and the upright one (core/tilt_plan/fastest.py). The tilt plan is
written here as the same trajectory CSV (plus the orientation columns qw, qx, qy, qz), RAPID
module and plot as the upright plan; an upright plan that wins is written by ``plan_cmd`` as
usual, with the orientation columns too."""

from __future__ import annotations

import math

import click
import numpy as np

from slosh_cli.cli.common import EXIT_OK, StatusLine, emit_json, fmt, info, is_terminal


def _trajectory(plan):
    from slosh_cli.core.trajectory import Trajectory

    return Trajectory(t=plan.t, position=plan.position, yaw=plan.yaw, q=plan.q, qd=plan.qd,
                      velocity=plan.velocity, acceleration=plan.acceleration,
                      alpha=plan.alpha_rel, tilt=plan.tilt, rotation=plan.rotation)


def _stops(plan, spec) -> list[dict]:
    """Per stop: arrival time, error and overshoot (m), as the upright plans report them
    (core/reactive/plan_result.py stop_report): the largest excursion beyond the stop along the
    direction from the waypoint before it (a pass-through one too), from where the leg passes that
    waypoint until the arrival (the last stop: to the end, settling included). Until the *next*
    stop, a path that goes on in the same direction counted the next leg's travel as overshoot
    (135 mm on a collinear path)."""
    out = []
    ends = sorted(plan.stop_samples.items())
    starts = [0] + [k for _, k in ends[:-1]]
    for j, ((i, k), k0) in enumerate(zip(ends, starts)):
        wp = np.asarray(spec.waypoints[i].position)
        prev = (np.asarray(spec.waypoints[i - 1].position) if i > 0
                else np.asarray(plan.position[0]))
        last = j == len(ends) - 1
        k0 = min(k0, k)
        if i > 0:   # from where the leg passes the waypoint before (a pass-through one)
            k0 += int(np.argmin(np.linalg.norm(plan.position[k0:k + 1] - prev, axis=1)))
        seg = plan.position[k0:(len(plan.t) if last else k + 1)]
        d = wp - prev
        dn = float(np.linalg.norm(d))
        over = float(max(0.0, np.max((seg - wp) @ (d / dn)))) if dn > 1e-9 else 0.0
        err = float(np.linalg.norm(plan.position[k] - wp))
        out.append({"waypoint": i, "name": spec.waypoints[i].name, "arrived": err <= 1e-3,
                    "time_s": float(plan.t[k]), "error_m": err, "overshoot_m": over})
    return out


def _planner_text(plan) -> str:
    if plan.planner == "flat":
        return (f"the flat reference (virtual quadrotor, core/tilt_plan/flat.py), "
                f"{plan.time_scale:.3f}x the time law at the task limits")
    return "the segment QP (core/tilt_plan/planner.py)"


def tilt_options(spec):
    """The tilt planner's options from the path file."""
    from slosh_cli.core.tilt_plan.planner import TiltOptions

    settings = spec.settings
    return TiltOptions(dt=spec.dt, alpha_lim=spec.alpha_lim, tilt_max=spec.tilt_max,
                       settle_time=settings.get("settle_time", TiltOptions.settle_time),
                       pass_radius=settings.get("pass_radius", TiltOptions.pass_radius),
                       margin=settings.get("margin", TiltOptions.margin))


def choose_orientation(spec, path_file: str, quiet: bool, run_opts):
    """The upright plan (``run_opts``: the plan command's mode and cone) and the tilt plan
    (core/tilt_plan/fastest.py); InfeasibleError or KinematicsError if neither exists."""
    from slosh_cli.core.tilt_plan.fastest import fastest_orientation

    info(f"planning {path_file}: {len(spec.waypoints)} waypoints, orientation tilt "
         f"(at most {math.degrees(spec.tilt_max):g} deg; the upright plan first, kept unless a "
         "tilted one is faster)", quiet or not is_terminal())   # progress: a terminal's
    status = StatusLine("planning: ", quiet)
    try:   # no plan in either orientation: an InfeasibleError, exit 2 as for an upright plan
        return fastest_orientation(spec, tilt_options(spec), run_opts, progress=status)
    finally:
        status.clear()


def write_tilted(choice, spec, path_file: str, out: str, rapid_path, rapid_spacing, plot_path,
                 as_json: bool) -> int:
    """Check and write the tilt plan of ``choice`` (the faster one)."""
    from slosh_cli.io import outputs
    from slosh_cli.io.atomic import atomic_write_all
    from slosh_cli.io.traj_csv import trajectory_to_csv

    plan = choice.tilt
    stops = _stops(plan, spec)
    traj = _trajectory(plan)
    meta = spec.meta()
    meta["source"] = f"slosh plan {path_file} (orientation tilt)"
    meta["orientation"] = "tilt"
    meta["tilt_planner"] = _planner_text(plan)
    meta["tilt_limit_deg"] = f"{math.degrees(spec.tilt_max):.9g}"
    meta["motion_end_s"] = f"{plan.motion_time:.6f}"
    csv_text = trajectory_to_csv(traj, meta)
    rapid_text = plot_bytes = None
    if rapid_path is not None:
        from slosh_cli.cli.rapid_cmd import rapid_for_plan

        rapid_text = rapid_for_plan(traj, meta, path_file, rapid_path, rapid_spacing)
    if plot_path is not None:
        from slosh_cli.plots.tilt_plot import tilt_figure

        plot_bytes = tilt_figure(plan.t, plan.alpha_rel, plan.tilt, spec.alpha_lim,
                                 plan.motion_time, title=f"{path_file} (tilt)", path=plot_path)
    atomic_write_all([(out, csv_text), (rapid_path, rapid_text), (plot_path, plot_bytes)])
    outputs.commit()
    deg = math.degrees
    result = {
        "path": spec.path, "method": "optimal", "orientation": "tilt",
        "alpha_lim_deg": deg(spec.alpha_lim) if math.isfinite(spec.alpha_lim) else None,
        "tilt_limit_deg": deg(spec.tilt_max), "motion_time_s": plan.motion_time,
        "segment_times_s": list(plan.segment_times),
        "alpha_max_deg": deg(float(plan.alpha_rel.max())), "alpha_relative_to": "container_axis",
        "alpha_rel_max_deg": deg(float(plan.alpha_rel.max())),
        "tilt_max_deg": deg(float(plan.tilt.max())),
        "joint_velocity_ratio": plan.joint_velocity_ratio,
        "joint_acceleration_ratio": plan.joint_acceleration_ratio,
        "rounds": plan.iterations, "planning_time_s": plan.planning_time,
        "plan_orientation": "tilt", "tilt_planner": plan.planner,
        "time_scale": plan.time_scale, "tilt_plan_note": choice.tilt_note,
        "upright_motion_time_s": None if math.isnan(choice.upright_time) else choice.upright_time,
        "stops": stops, "samples": len(plan.t), "sample_time_s": spec.dt,
        "outputs": {"csv": out, "rapid": rapid_path, "plot": plot_path},
    }
    if as_json:
        emit_json(result)
        return EXIT_OK
    click.echo(f"motion time        {fmt(plan.motion_time)} s (segments "
               f"{', '.join(f'{s:.3f}' for s in plan.segment_times)} s)")
    click.echo(f"alpha_rel max      {result['alpha_rel_max_deg']:.2f} deg (the larger of the "
               f"linear and nonlinear models, liquid to container axis; limit "
               f"{fmt(result['alpha_lim_deg'], 'g', 'none')})")
    click.echo(f"tilt max           {result['tilt_max_deg']:.2f} deg (limit {deg(spec.tilt_max):g})")
    click.echo(f"joints             velocity <= {plan.joint_velocity_ratio.max():.2f}, "
               f"acceleration <= {plan.joint_acceleration_ratio.max():.2f} of the limits")
    click.echo(f"planned by         {_planner_text(plan)}, in {plan.planning_time:.1f} s "
               f"({plan.iterations} {'rounds' if plan.planner == 'qp' else 'time scales tried'})")
    if not math.isnan(choice.upright_time):
        click.echo(f"upright plan       {fmt(choice.upright_time)} s (slower: the tilted one is kept)")
    for s in stops:
        click.echo(f"  {s['name']}: at {s['time_s']:.3f} s, error {1000 * s['error_m']:.3f} mm, "
                   f"overshoot {1000 * s['overshoot_m']:.3f} mm")
    return EXIT_OK
