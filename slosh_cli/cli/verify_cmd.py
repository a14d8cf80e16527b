"""``slosh verify``: certify the maximum sloshing angle of a trajectory."""

from __future__ import annotations

import math

import click
import numpy as np

from slosh_cli.cli.common import EXIT_FAILED, EXIT_OK, emit_json, fmt, warn
from slosh_cli.cli.options import resolve_liquid, robot_options
from slosh_cli.cli.robust_opts import (
    liquid_range_options,
    print_robust,
    resolve_box,
    robust_dict,
    split_ranges,
)
from slosh_cli.errors import InputError

FK_MISMATCH_WARN = 1e-3
"""Position columns that differ from the joints' forward kinematics by more than this (m) warn."""


@click.command()
@click.argument("traj", type=click.Path(dir_okay=False))
@liquid_range_options
@click.option("--alpha-lim", "alpha_lim", type=float, default=None,
              help="Sloshing angle limit, deg (default: the file's alpha_lim_deg; none: no pass/fail).")
@robot_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Write alpha(t) of both models against the limit as PNG.")
@click.option("--measured", "measured_path", type=click.Path(dir_okay=False), default=None,
              help="A measured alpha CSV (t_s, alpha_deg; as 'slosh identify --alpha-out' writes) for the plot.")
@click.option("--points-per-period", default=50, show_default=True, type=click.IntRange(8, 10000),
              help="Evaluation points per natural period (the samples are always included).")
def verify(traj, model_path, omega_n, xi, robust_k, alpha_lim, robot, flange, tool, as_json, plot_path,
           measured_path, points_per_period):
    """Certify the maximum sloshing angle of the trajectory TRAJ (CSV).

    Both the linear model (paper eq. 10) and the nonlinear spherical pendulum are simulated over
    the trajectory, then bounded for all time after the container comes to rest. Exit code 1 if
    a model exceeds --alpha-lim.
    """
    from slosh_cli.core.certify.verify import certify
    from slosh_cli.io.robot_file import load_robot, parse_tool
    from slosh_cli.io.traj_csv import read_trajectory

    tf = read_trajectory(traj)
    omega_n, xi, ranges = split_ranges(omega_n, xi)
    mf, model_source = resolve_liquid(model_path, omega_n, xi, tf.meta_float("omega_n"),
                                      tf.meta_float("xi"), where=traj)
    box = resolve_box(mf, ranges, robust_k)
    if alpha_lim is None:
        alpha_lim = tf.meta_float("alpha_lim_deg")
        lim_source = "metadata" if alpha_lim is not None else None
    else:
        lim_source = "flag"
    if alpha_lim is not None and not (math.isfinite(alpha_lim) and 0 < alpha_lim < 90):
        raise InputError(f"alpha limit must be between 0 and 90 deg, got {alpha_lim}", field="alpha_lim")
    measured = None
    if measured_path is not None:
        from slosh_cli.io.alpha_csv import read_alpha_csv
        measured = read_alpha_csv(measured_path)
    t = tf.traj
    positions = t.position
    rotations = None
    robot_spec = robot or tf.meta.get("robot")
    if t.q is not None and robot_spec:
        tool_obj = parse_tool(tool or tf.meta.get("tool", "0,0,0"))
        rob = load_robot(robot_spec, tool_obj, flange or tf.meta.get("flange"))
        if rob.nq != t.q.shape[1]:
            raise InputError(f"the file has {t.q.shape[1]} joint columns, robot '{robot_spec}' has {rob.nq} joints",
                             path=traj, field="q")
        fk_pos, rotations = rob.positions(t.q)
        if positions is None:
            positions = fk_pos
        else:
            err = float(np.max(np.linalg.norm(fk_pos - positions, axis=1)))
            if err > FK_MISMATCH_WARN:
                warn(f"{traj}: the position columns differ from the joints' forward kinematics by up to "
                     f"{err * 1000:.1f} mm (check --robot/--tool); verifying the position columns")
    elif positions is None:
        raise InputError("joint-only trajectory: give --robot (irb140 or FILE.urdf) and --tool, or "
                         "'# robot:' and '# tool:' metadata lines", path=traj, field="robot")
    lim_rad = None if alpha_lim is None else math.radians(alpha_lim)
    cert = certify(t, mf.model, lim_rad, positions=positions, rotations=rotations,
                   points_per_period=points_per_period)
    for w in cert.warnings:
        warn(f"{traj}: {w}")
    if plot_path is not None:
        from slosh_cli.plots.verify_plot import plot_verify
        plot_verify(cert, plot_path, measured=measured, title=str(traj))
    result = _result_dict(cert, traj, mf, model_source, alpha_lim)
    rc = None
    if box is not None:
        from slosh_cli.core.certify.robust import robust_certify
        rc = robust_certify(t, box, lim_rad, positions=positions, rotations=rotations,
                            points_per_period=points_per_period)
        result["robust"] = robust_dict(rc)
    if as_json:
        emit_json(result)
    else:
        _print_table(result, lim_source)
        if rc is not None:
            print_robust(result["robust"])
    return EXIT_FAILED if cert.passed is False or (rc is not None and rc.passed is False) else EXIT_OK


def _result_dict(cert, traj, mf, model_source, alpha_lim_deg) -> dict:
    deg = math.degrees
    models = {}
    for name, m in cert.models.items():
        models[name] = {
            "alpha_max_deg": deg(m.alpha_max),
            "t_max_s": m.t_max,
            "phase": m.phase,
            "during_motion_max_deg": deg(m.during_bound),
            "after_motion_bound_deg": None if m.after_bound is None else deg(m.after_bound),
            "interpolation_margin_deg": deg(m.margin),
            "pass": cert.model_passed(name),
        }
    return {
        "file": str(traj),
        "model": {"omega_n": mf.model.omega_n, "xi": mf.model.xi, "source": model_source},
        "models": models,
        "alpha_lim_deg": alpha_lim_deg,
        "pass": cert.passed,
        "motion_start_s": cert.motion_start,
        "motion_end_s": cert.motion_end,
        "ends_at_rest": cert.ends_at_rest,
        "max_tilt_deg": None if cert.max_tilt is None else deg(cert.max_tilt),
        "warnings": list(cert.warnings),
    }


def _print_table(r: dict, lim_source) -> None:
    m = r["model"]
    click.echo(f"{r['file']}")
    click.echo(f"  liquid: omega_n {m['omega_n']:.3f} rad/s ({m['omega_n'] / (2 * math.pi):.3f} Hz), "
               f"xi {m['xi']:.4f} ({m['source']})")
    rest = "at rest after it" if r["ends_at_rest"] else "NOT at rest at the end"
    click.echo(f"  motion: {r['motion_start_s']:.3f} s to {r['motion_end_s']:.3f} s, container {rest}")
    if r["max_tilt_deg"] is not None:
        click.echo(f"  container tilt from vertical: max {r['max_tilt_deg']:.3f} deg")
    lim = r["alpha_lim_deg"]
    click.echo("")
    click.echo(f"  {'model':<10} {'alpha_max':>10} {'at t':>9} {'phase':>7} {'after-rest':>11} {'limit':>7}  result")
    click.echo(f"  {'':<10} {'(deg)':>10} {'(s)':>9} {'':>7} {'bound (deg)':>11} {'(deg)':>7}")
    for name, x in r["models"].items():
        res = {True: "pass", False: "FAIL", None: "-"}[x["pass"]]
        click.echo(f"  {name:<10} {fmt(x['alpha_max_deg'], '.3f'):>10} {fmt(x['t_max_s'], '.3f'):>9} "
                   f"{x['phase']:>7} {fmt(x['after_motion_bound_deg'], '.3f'):>11} {fmt(lim, '.2f'):>7}  {res}")
    click.echo("")
    if lim is None:
        click.echo("  no limit given (--alpha-lim): nothing to pass or fail")
    elif r["pass"]:
        click.echo(f"  PASS: both models stay below {lim:g} deg for all time (limit from {lim_source})")
    else:
        click.echo(f"  FAIL: the sloshing angle can exceed {lim:g} deg (limit from {lim_source})")
