"""``slosh plan``: simulate the reactive anti-spilling controller along a path, write the joint
trajectory (CSV for ``slosh verify``, optional RAPID module and plot)."""

from __future__ import annotations

import math

import click
import numpy as np

from slosh_cli.cli.common import EXIT_OK, emit_json, fmt, info, warn
from slosh_cli.cli.options import NUMBER, NUMBER_OR_INF, OutputFile

OPTIMAL_MARGIN = 0.005
"""Planning margin of ``--method optimal`` (the QP's cone at alpha_lim (1 - 0.5 %)), unless the path sets one."""


def run_plan(spec, mode: str, cone: str, alpha_lim: float | None = None, method: str = "reactive"):
    """Plan a PathSpec (io.path_file) with the given mode/cone; alpha_lim (rad) overrides the spec's.

    ``method="optimal"``: the QP tracks the min-time container trajectory
    (core.optimal_reference); ``res.reference_deviation`` is then the largest distance (m)
    between the container and that reference."""
    from slosh_cli.core.reactive.planner import PlanOptions, plan

    settings = dict(spec.settings)
    if method == "optimal":
        # the reference is certified below alpha_plan (1 - 0.5 %): the QP's cone only needs a
        # small margin (the reactive generator's 5 % covers what it cannot predict)
        settings.setdefault("margin", OPTIMAL_MARGIN)
    opts = PlanOptions(dt=spec.dt, alpha_lim=spec.alpha_lim if alpha_lim is None else alpha_lim,
                       mode=mode, cone=cone, **settings)
    reference = None
    if method == "optimal":
        from slosh_cli.core.min_time.certified_reference import optimal_reference

        reference = optimal_reference(spec.robot, spec.q0, spec.waypoints, spec.limits, spec.liquid, opts)
    res = plan(spec.robot, spec.q0, spec.waypoints, spec.limits, spec.liquid, opts, reference=reference)
    res.reference_deviation = None if reference is None else reference.max_deviation
    res.reference = None
    if reference is not None:
        deg = math.degrees
        res.reference = {
            "planned_alpha_deg": deg(reference.planned_alpha),
            "certified_alpha_deg": deg(reference.certified) if math.isfinite(reference.certified) else None,
            "time_s": reference.planned_time,
            "legs": [{"to": spec.waypoints[leg.stop].name, "waypoint": leg.stop,
                      "duration_s": leg.n * spec.dt, "joint_time_scale": float(c),
                      "joint_limited": bool(c < 1.0)}
                     for leg, c in zip(reference.legs, reference.scales)],
        }
    return res


def summary(res, spec, mode: str, cone: str) -> dict:
    deg = math.degrees
    ct = res.cycle_times * 1e3
    st = res.solve_times * 1e3
    cpu = res.cycle_cpu_times * 1e3 if res.cycle_cpu_times is not None else ct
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
        "tilt_max_deg": deg(res.tilt_max),
        "stops": [{**s, "name": spec.waypoints[s["waypoint"]].name} for s in res.stops],
        "legs": res.leg_scales, "samples": res.trajectory.n, "sample_time_s": spec.dt,
    }


def _check_work(spec, method: str) -> None:
    """Refuse, before planning, a path that asks for more than the planner may do (budget.py)."""
    from slosh_cli import budget
    from slosh_cli.core.paths import min_travel_time
    from slosh_cli.core.reactive.planner import PlanOptions

    fs = spec.robot.frame_state(spec.q0)
    t_min = min_travel_time(spec.waypoints, np.array([*fs.position, fs.yaw]), spec.limits)
    budget.check_min_path_time(t_min, PlanOptions.max_time, "the path", spec.path)
    if method == "optimal":
        budget.check_pass_through(spec.waypoints, spec.path)


@click.command()
@click.argument("path_file", metavar="PATH.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", required=True, type=OutputFile(),
              help="Trajectory CSV to write (t_s, x_m.., yaw_deg, q1_deg.., qd1_degps.., alpha_deg).")
@click.option("--alpha-lim", "alpha_lim", type=NUMBER_OR_INF, default=None,
              help="Sloshing angle limit, deg (overrides the file's alpha_lim_deg).")
@click.option("--rapid", "rapid_path", type=OutputFile(), default=None,
              help="Also write a RAPID module (MoveAbsJ \\T:=) replaying the trajectory.")
@click.option("--rapid-spacing", type=NUMBER, default=None,
              help="Time between RAPID points, s (default 0.048).")
@click.option("--cone", type=click.Choice(["envelope", "tight"]), default=None,
              help="Anti-spill cone: the paper's envelope or the tight singular-value bound "
                   "(default: envelope for --method reactive, tight for --method optimal).")
@click.option("--mode", type=click.Choice(["consistent", "paper"]), default="consistent", show_default=True,
              help="consistent: generator limits made consistent with the slosh and joint limits "
                   "(arrives without overshoot); paper: exactly as published.")
@click.option("--method", type=click.Choice(["reactive", "optimal"]), default="reactive", show_default=True,
              help="optimal: track the minimum-time container trajectory (see 'slosh bound').")
@click.option("--plot", "plot_path", type=OutputFile(), default=None,
              help="PNG: alpha(t) with the limit and the joints, against the unconstrained run.")
@click.option("--model", "model_path", type=click.Path(dir_okay=False), default=None,
              help="Liquid model file (e.g. from slosh identify); overrides the path file's liquid/model.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress lines on stderr.")
def plan(path_file, out, alpha_lim, rapid_path, rapid_spacing, cone, mode, method, plot_path, model_path,
         as_json, quiet):
    """Plan an anti-spilling joint trajectory along the waypoints of PATH.yaml.

    Simulates the reactive controller (ruckig generator + clarabel QP with the anti-spill cone)
    every sample and writes the joint trajectory; `slosh verify OUT.csv` re-checks it with the
    same models. Nothing is written if the run fails or breaks a limit (exit 2).
    """
    from slosh_cli.io import outputs
    from slosh_cli.io.atomic import atomic_write_text
    from slosh_cli.io.path_file import read_path
    from slosh_cli.io.rapid import DEFAULT_SPACING, rapid_module
    from slosh_cli.io.traj_csv import trajectory_to_csv

    if cone is None:
        cone = "tight" if method == "optimal" else "envelope"
    spec = read_path(path_file, alpha_lim_deg=alpha_lim)
    if model_path is not None:
        import dataclasses

        from slosh_cli.io.model_file import read_model

        spec = dataclasses.replace(spec, liquid=read_model(model_path).model)
    _check_work(spec, method)
    spacing = DEFAULT_SPACING if rapid_spacing is None else rapid_spacing
    info(f"planning {path_file}: {len(spec.waypoints)} waypoints, mode {mode}, cone {cone}", quiet)
    res = run_plan(spec, mode, cone, method=method)
    from slosh_cli.core.reactive.checks import check_plan

    check_plan(res, spec.robot.limits, spec.dt, spec.alpha_lim,
               [w.name for w in spec.waypoints])
    meta = spec.meta()
    meta["source"] = f"slosh plan {path_file} (mode {mode}, cone {cone})"
    meta["motion_end_s"] = f"{res.motion_time:.6f}"
    csv_text = trajectory_to_csv(res.trajectory, meta)
    rapid_text = None
    if rapid_path is not None:
        k_end = int(round(res.motion_time / spec.dt))
        keep = [int(round(s["time_s"] / spec.dt)) for s in res.stops if "time_s" in s]
        rapid_text = rapid_module(res.trajectory, spacing=spacing, keep=keep, end=k_end, name="SloshTraj",
                                  comments=[f"generated by slosh plan from {path_file}",
                                            f"robot {spec.robot_label}, tool {meta['tool']}",
                                            f"mode {mode}, cone {cone}, alpha_lim_deg "
                                            f"{meta.get('alpha_lim_deg', 'none')}"])
    png = None
    if plot_path is not None:
        from slosh_cli.plots.plan_plot import plan_figure_png

        ref = res if not math.isfinite(spec.alpha_lim) else run_plan(spec, mode, cone, alpha_lim=math.inf)
        png = plan_figure_png(res, ref, spec, title=f"{path_file} ({mode}, {cone})")
    atomic_write_text(out, csv_text)
    if rapid_text is not None:
        atomic_write_text(rapid_path, rapid_text)
    if png is not None:
        from slosh_cli.io.atomic import atomic_write_bytes

        atomic_write_bytes(plot_path, png)
    outputs.commit()
    result = summary(res, spec, mode, cone)
    result["method"] = method
    if res.reference is not None:
        result["reference"] = res.reference
        slow = [leg for leg in res.reference["legs"] if leg["joint_limited"]]
        for leg in slow:
            warn(f"joint limits bind on the leg to {leg['to']}: the optimal reference is slowed to "
                 f"{leg['joint_time_scale']:.3f} of its speed there")
    if res.reference_deviation is not None:
        result["reference_deviation_m"] = res.reference_deviation
        if res.reference_deviation > 1e-3:
            warn(f"the QP deviated up to {1000 * res.reference_deviation:.1f} mm from the optimal "
                 "reference (joint limits or the cone bind)")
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
    for s in r["stops"]:
        click.echo(f"  {s['name']}: at {fmt(s.get('time_s'))} s, error {1000 * s.get('error_m', float('nan')):.3f} mm, "
                   f"overshoot {1000 * s.get('overshoot_m', float('nan')):.3f} mm")
