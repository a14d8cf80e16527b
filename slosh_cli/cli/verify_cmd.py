"""``slosh verify``: certify the maximum sloshing angle of a trajectory."""

from __future__ import annotations

import math

import click

from slosh_cli.cli.common import EXIT_FAILED, EXIT_OK, emit_json, fmt, warn
from slosh_cli.cli.options import (
    NON_NEGATIVE,
    NUMBER_OR_INF,
    OutputFile,
    resolve_liquid,
    robot_options,
)
from slosh_cli.cli.robust_opts import (
    liquid_range_options,
    print_robust,
    resolve_box,
    robust_dict,
    split_ranges,
)
from slosh_cli.errors import InputError

ROBUST_TILT_TOL = 1e-6
"""Largest tilt (rad) for which --robust applies: the box bound is the upright linear model's,
which a tilt this small changes by at most that much (a turn about the vertical not at all)."""


@click.command()
@click.argument("traj", type=click.Path(dir_okay=False))
@liquid_range_options
@click.option("--alpha-lim", "alpha_lim", type=NUMBER_OR_INF, default=None,
              help="Sloshing angle limit, deg (default: the file's alpha_lim_deg; 'none' or "
                   "'inf': no pass/fail, whatever the file says).")
@robot_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--plot", "plot_path", type=OutputFile(), default=None,
              help="Write alpha(t) of both models against the limit as PNG.")
@click.option("--measured", "measured_path", type=click.Path(dir_okay=False), default=None,
              help="A measured alpha CSV (t_s, alpha_deg; as 'slosh identify --alpha-out' writes) for the plot.")
@click.option("--points-per-period", default=50, show_default=True, type=click.IntRange(8, 10000),
              help="Evaluation points per natural period (the samples are always included).")
@click.option("--joint-limits", "joint_limits", type=click.Choice(["fail", "warn"]), default="fail",
              show_default=True, help="A joint trajectory outside the robot's position or speed "
              "limits: fail (exit 1) or only warn.")
@click.option("--position-noise-m", "position_noise", type=NON_NEGATIVE, default=0.0,
              show_default=True, help="Standard deviation of the position columns' noise, m (widens "
              "the check of velocity/acceleration columns against them; default: exact to their "
              "printed digits).")
def verify(traj, model_path, omega_n, xi, robust_k, alpha_lim, robot, flange, tool, as_json, plot_path,
           measured_path, points_per_period, joint_limits, position_noise):
    """Certify the maximum sloshing angle of the trajectory TRAJ (CSV).

    Both the linear model (paper eq. 10) and the nonlinear spherical pendulum are simulated over
    the trajectory, then bounded for all time after the container comes to rest. Exit code 1 if
    a model exceeds --alpha-lim, if the trajectory does not end at rest (also without a limit),
    or if joints leave the robot's limits; 2 if the columns contradict each other.
    """
    from slosh_cli.io import outputs
    from slosh_cli.io.traj_csv import read_trajectory

    tf = read_trajectory(traj)
    omega_n, xi, ranges = split_ranges(omega_n, xi)
    mf, model_source = resolve_liquid(model_path, omega_n, xi, tf.meta_float("omega_n"),
                                      tf.meta_float("xi"), where=traj, meta_lines=tf.meta_lines)
    box = resolve_box(mf, ranges, robust_k)
    if alpha_lim is None:
        alpha_lim = tf.meta_float("alpha_lim_deg")
        lim_source = "metadata" if alpha_lim is not None else None
    elif math.isinf(alpha_lim):   # --alpha-lim none: no pass/fail
        alpha_lim, lim_source = None, None
    else:
        lim_source = "flag"
    if alpha_lim is not None and not (math.isfinite(alpha_lim) and 0 < alpha_lim < 90):
        msg = f"alpha limit must be between 0 and 90 deg, got {alpha_lim}"
        if lim_source == "flag":
            raise InputError(msg, field="--alpha-lim")
        raise InputError(msg, path=traj, line=tf.meta_lines.get("alpha_lim_deg"),
                         field="alpha_lim_deg")
    measured = None
    if measured_path is not None:
        from slosh_cli.io.alpha_csv import read_alpha_csv
        measured = read_alpha_csv(measured_path)
    from slosh_cli.cli.file_certificate import certify_file

    lim_rad = None if alpha_lim is None else math.radians(alpha_lim)
    fc = certify_file(tf, mf.model, lim_rad, robot, flange, tool, points_per_period, position_noise)
    cert, violations = fc.cert, fc.violations
    if tf.traj.q is not None and violations is None:
        warn("the joint columns are not checked against any joint limits: no robot is known "
             "(give --robot irb140 or FILE.urdf, or a '# robot:' line)")
    if box is not None and cert.relative and cert.max_tilt > ROBUST_TILT_TOL:
        # the robust bound (core/certify/robust.py) is proven for the upright linear model, which
        # a turn about the vertical does not change; a tilt would (|tau - tau_c|)
        raise InputError("the robust certificate (--robust, --omega-n LO:HI, --xi LO:HI) covers "
                         f"upright containers only; this one tilts up to {math.degrees(cert.max_tilt):.3f} "
                         "deg: certify it at one liquid (--omega-n W --xi Z), e.g. at the "
                         "box's corners", path=traj,
                         field="--robust" if robust_k is not None else "--omega-n")
    for w in cert.warnings:
        warn(f"{traj}: {w}")
    if fc.rotations is not None and fc.rotations[0][2, 2] < 0.0:
        start_tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(fc.rotations[0][2, 2])))))
        warn(f"{traj}: the container starts {start_tilt:.0f} deg from upright (its z axis points "
             "down): check the tool's rotation (--tool X,Y,Z,ROLL,PITCH,YAW or the '# tool:' "
             "line; for a flange pointing down, as the IRB 140's at rest, 180,0,0 turns z up)")
    for v in violations or ():
        warn(f"{traj}: {_violation_text(tf, v)}")
    if plot_path is not None:
        from slosh_cli.plots.verify_plot import plot_verify
        plot_verify(cert, plot_path, measured=measured, title=str(traj))
        outputs.commit()
    result = _result_dict(cert, traj, mf, model_source, alpha_lim, fc.t0)
    result["orientation_source"] = _orientation_source(tf, fc)
    result["joint_limits"] = {"checked": violations is not None, "action": joint_limits,
                              "violations": [_violation_dict(v) for v in violations or ()]}
    joints_fail = bool(violations) and joint_limits == "fail"
    if joints_fail:
        result["pass"] = False
    rc = None
    if box is not None:
        from slosh_cli.core.certify.robust import robust_certify
        rc = robust_certify(fc.traj, box, lim_rad, positions=fc.positions,
                            rotations=fc.rotations, points_per_period=points_per_period)
        if fc.other_positions is not None:   # the joints' reading too (certify_file)
            from slosh_cli.core.certify.robust import worse_robust

            rc = worse_robust(rc, robust_certify(fc.traj, box, lim_rad,
                                                 positions=fc.other_positions,
                                                 rotations=fc.rotations,
                                                 points_per_period=points_per_period))
        result["robust"] = robust_dict(rc)
        if rc.passed is False:
            result["pass"] = False
    if as_json:
        emit_json(result)
    else:
        _print_table(result, lim_source)
        if rc is not None:
            print_robust(result["robust"])
    robust_fail = rc is not None and rc.passed is False
    return EXIT_FAILED if (cert.passed is False or joints_fail or robust_fail) else EXIT_OK


def _violation_text(tf, v) -> str:
    unit, f = ("deg", math.degrees(v.value)) if v.kind == "position" else ("deg/s", math.degrees(v.value))
    col = tf.columns.get(f"qd{v.joint}" if v.kind == "speed" else f"q{v.joint}", f"q{v.joint}")
    where = f"at t = {tf.traj.t[v.index]:g} s" + (f" (line {tf.line_of(v.index)})" if tf.lines is not None else "")
    kind = {"position": "position", "speed": "speed", "mean speed": "speed between samples"}[v.kind]
    return (f"joint {v.joint} ({col}) {kind} {f:.3f} {unit} {where} is beyond the robot's limit "
            f"{math.degrees(v.limit):.3f} {unit}")


def _violation_dict(v) -> dict:
    return {"joint": v.joint, "kind": v.kind, "value": math.degrees(v.value),
            "limit": math.degrees(v.limit), "unit": "deg" if v.kind == "position" else "deg/s",
            "sample": v.index}


def _orientation_source(tf, fc) -> str | None:
    if fc.rotations is None:
        return None
    return "qw,qx,qy,qz columns" if fc.rotations is tf.traj.rotation else "forward kinematics"


def _result_dict(cert, traj, mf, model_source, alpha_lim_deg, t0: float = 0.0) -> dict:
    deg = math.degrees
    models = {}
    for name, m in cert.models.items():
        models[name] = {
            "alpha_max_deg": deg(m.alpha_max),
            "alpha_rel_max_deg": deg(m.alpha_max),
            "t_max_s": m.t_max + t0,
            "phase": m.phase,
            "during_motion_max_deg": deg(m.during_bound),
            "after_motion_bound_deg": None if m.after_bound is None else deg(m.after_bound),
            "interpolation_margin_deg": deg(m.margin),
            "after_rest_margin_deg": None if m.after_bound is None else deg(m.after_margin),
            "pass": cert.model_passed(name),
        }
    return {
        "file": str(traj),
        "model": {"omega_n": mf.model.omega_n, "xi": mf.model.xi, "source": model_source},
        "models": models,
        "alpha_lim_deg": alpha_lim_deg,
        "pass": cert.passed,
        "motion_start_s": cert.motion_start + t0,
        "motion_end_s": cert.motion_end + t0,
        "starts_at_rest": cert.starts_at_rest,
        "ends_at_rest": cert.ends_at_rest,
        "max_tilt_deg": None if cert.max_tilt is None else deg(cert.max_tilt),
        "end_tilt_deg": None if cert.end_tilt is None else deg(cert.end_tilt),
        "alpha_relative_to": "container_axis" if cert.relative else "vertical",
        "warnings": list(cert.warnings),
    }


def _print_table(r: dict, lim_source) -> None:
    m = r["model"]
    click.echo(f"{r['file']}")
    click.echo(f"  liquid: omega_n {m['omega_n']:.3f} rad/s ({m['omega_n'] / (2 * math.pi):.3f} Hz), "
               f"xi {m['xi']:.4f} ({m['source']})")
    rest = "at rest after it" if r["ends_at_rest"] else "NOT at rest at the end"
    click.echo(f"  motion: {r['motion_start_s']:.3f} s to {r['motion_end_s']:.3f} s, container {rest}"
               "; the liquid taken at rest at the first sample")
    if r["max_tilt_deg"] is not None:
        click.echo(f"  container tilt from vertical: max {r['max_tilt_deg']:.3f} deg, "
                   f"{r['end_tilt_deg']:.3f} deg at the end (orientation from the "
                   f"{r.get('orientation_source') or 'file'})")
    if r["alpha_relative_to"] == "container_axis":
        click.echo("  alpha: the angle between the liquid surface and the container's axis (alpha_rel)")
    lim = r["alpha_lim_deg"]
    click.echo("")
    click.echo(f"  {'model':<10} {'alpha_max':>10} {'at t':>9} {'phase':>7} {'after-rest':>11} "
               f"{'margins (deg)':>16} {'limit':>7}  result")
    click.echo(f"  {'':<10} {'(deg)':>10} {'(s)':>9} {'':>7} {'bound (deg)':>11} "
               f"{'interp.  rest':>16} {'(deg)':>7}")
    for name, x in r["models"].items():
        res = {True: "pass", False: "FAIL", None: "-"}[x["pass"]]
        click.echo(f"  {name:<10} {fmt(x['alpha_max_deg'], '.3f'):>10} {fmt(x['t_max_s'], '.3f'):>9} "
                   f"{x['phase']:>7} {fmt(x['after_motion_bound_deg'], '.3f'):>11} "
                   f"{fmt(x['interpolation_margin_deg'], '.4f'):>8} {fmt(x['after_rest_margin_deg'], '.4f'):>7} "
                   f"{fmt(lim, '.2f'):>7}  {res}")
    click.echo("")
    jl = r.get("joint_limits") or {}
    if jl.get("violations"):
        verdict = "FAIL" if jl["action"] == "fail" else "warning"
        click.echo(f"  {verdict}: {len(jl['violations'])} joint limit(s) exceeded, the robot cannot make "
                   "this motion (see the warnings); the sloshing verdict:")
    if not r["starts_at_rest"]:
        click.echo("  FAIL: the trajectory does not start at rest: the liquid's state at its first "
                   "sample is unknown, nothing is certified")
    elif not r["ends_at_rest"]:
        click.echo("  FAIL: the trajectory does not end at rest: nothing is certified after it")
    elif lim is None:
        click.echo("  no limit given (--alpha-lim): nothing to pass or fail")
    elif r["models"]["linear"]["pass"] and r["models"]["nonlinear"]["pass"]:
        at = " at this liquid (every liquid of the box: below)" if "robust" in r else ""
        click.echo(f"  PASS: both models stay below {lim:g} deg for all time{at} (limit from {lim_source})")
    else:
        which = [name for name, x in r["models"].items() if x["pass"] is False]
        click.echo(f"  FAIL: the sloshing angle can exceed {lim:g} deg ({' and '.join(which)}"
                   f" model{'s' if len(which) > 1 else ''}; limit from {lim_source})")
