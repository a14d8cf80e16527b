"""``slosh rapid``: a RAPID module for a trajectory CSV (a cell-ready MoveAbsJ replay, or with
``--egm`` the robot side of ``slosh stream``); also what ``slosh plan --rapid`` writes."""

from __future__ import annotations

import math
from dataclasses import dataclass

import click

from slosh_cli.cli.common import EXIT_OK, emit_json, info, warn
from slosh_cli.cli.options import NON_NEGATIVE, POSITIVE, OutputFile
from slosh_cli.errors import InputError
from slosh_cli.io.csv_table import parse_number, parse_numbers

IRC5_AXES = 6
"""Robot axes of an IRC5 jointtarget (robax rax_1 ... rax_6) and of its EGM joints: a RAPID
module, an EGM stream and the ROS export are of six joint columns."""
STREAM_HOLDS_S = 0.1 + 2.0
"""The default start and end holds of 'slosh stream' (s), covered by the EGM module's run time."""


@dataclass(frozen=True)
class ModuleSpec:
    """What to write: replay or EGM, the procedure name, point spacing and shortest move (s)."""

    egm: bool = False
    name: str | None = None
    spacing: float | None = None
    min_segment: float | None = None
    flags: str = "--spacing/--min-segment"


def tooldata(tf):
    """The tooldata of the trajectory file's tool (``tool``, ``tool_mass_kg``, ``tool_cog_m``
    metadata); InputError naming the file's line."""
    from slosh_cli.io.rapid import DEFAULT_TOOL_MASS_KG, ToolData, payload_problem
    from slosh_cli.io.robot_file import parse_tool

    meta, where = tf.meta, tf.path
    try:
        tool = parse_tool(meta.get("tool", "0,0,0"))
    except InputError as exc:
        raise InputError(exc.message, path=where, line=tf.meta_lines.get("tool"),
                         field="tool") from exc
    cog = None
    if "tool_cog_m" in meta:
        cog = tuple(parse_numbers(meta["tool_cog_m"]) or ())
        if len(cog) != 3:
            raise InputError(f"tool_cog_m must be x,y,z in m, got '{meta['tool_cog_m']}'", path=where, field="tool_cog_m")
    if "tool_mass_kg" in meta:
        mass = parse_number(meta["tool_mass_kg"].strip())
        if mass is None or not mass > 0 or not math.isfinite(mass):
            raise InputError(f"tool_mass_kg must be a mass > 0 kg, got '{meta['tool_mass_kg']}'",
                             path=where, field="tool_mass_kg")
    else:
        mass = None
    if (why := payload_problem(mass, cog, meta.get("robot", "irb140").strip())) is not None:
        key = "tool_mass_kg" if "mass" in why else "tool_cog_m"
        raise InputError(why, path=where, line=tf.meta_lines.get(key), field=key)
    if mass is not None:
        return ToolData(tool=tool, mass=mass, cog=cog, assumed=False)
    return ToolData(tool=tool, mass=DEFAULT_TOOL_MASS_KG, cog=cog, assumed=True)


def certificate_lines(tf, says: str = "the module says so") -> list[str]:
    """The certificate of ``tf`` as comment lines, with a warning on stderr when it does not pass
    (a limit exceeded, joints beyond the robot's limits, or nothing to certify with)."""
    from slosh_cli.cli.options import resolve_liquid
    from slosh_cli.cli.file_certificate import certify_file

    try:
        mf, _ = resolve_liquid(None, None, None, tf.meta_float("omega_n"), tf.meta_float("xi"), where=tf.path)
        lim = tf.meta_float("alpha_lim_deg")
        fc = certify_file(tf, mf.model, None if lim is None else math.radians(lim))
        cert, violations = fc.cert, fc.violations
    except InputError as exc:
        warn(f"{tf.path}: not certified ({exc.message}); {says}")
        return ["NOT CERTIFIED: " + exc.message]
    lin, non = (math.degrees(cert.models[m].alpha_max) for m in ("linear", "nonlinear"))
    verdict = {True: "PASS", False: "FAIL", None: "no limit given"}[cert.passed]
    if violations:
        verdict = "FAIL (joints beyond the robot's limits)"
    if cert.passed is not True or violations:
        warn(f"{tf.path}: the trajectory is not certified ({verdict}); {says}")
    return [f"certified (slosh verify) for the sampled trajectory of {tf.path}:",
            f"  liquid omega_n {mf.model.omega_n:.6g} rad/s, xi {mf.model.xi:.4g} (linear and nonlinear pendulum)",
            f"  alpha_max {lin:.3f} deg (linear), {non:.3f} deg (nonlinear) for all time; limit "
            f"{tf.meta.get('alpha_lim_deg', 'none')} deg: {verdict}"]


def module_text(tf, out_path: str, spec: ModuleSpec, source: str) -> tuple[str, dict]:
    """The module for a read trajectory file, and a summary of it."""
    import numpy as np

    from slosh_cli.core.execute.replay_points import (
        DEFAULT_SPACING,
        MIN_SEGMENT,
        ReplayOptions,
        replay_points,
    )
    from slosh_cli.errors import ModelError
    from slosh_cli.io.rapid import check_name, name_from_file, replay_module
    from slosh_cli.io.rapid_egm import egm_module

    traj = tf.traj
    tf.require_joints(IRC5_AXES, "a RAPID module")
    name = check_name(spec.name or name_from_file(out_path))
    tool = tooldata(tf)
    if tool.assumed:
        where = ("at the centre of gravity given" if tool.cog is not None
                 else "at the container frame origin")
        warn(f"no tool mass for {tf.path} (tool.mass_kg and tool.cog_m of the path file "
             f"planned): the tooldata assumes {tool.mass:g} kg {where}; a wrong payload "
             "degrades the controller's accuracy and may overload the axes")
    header = [f"generated by {source}", f"robot {tf.meta.get('robot', '?')}, tool {tf.meta.get('tool', '0,0,0')} "
              "(container frame on tool0: m, deg)",
              f"tooldata {name}_tool: mass {tool.mass:g} kg" + (" (ASSUMED: no tool.mass_kg in the path file)"
                                                              if tool.assumed else "")]
    header += certificate_lines(tf)
    q_deg = np.degrees(traj.q)
    if spec.egm:
        qd = traj.qd if traj.qd is not None else np.gradient(traj.q, traj.t, axis=0)
        text = egm_module(q_deg, np.degrees(qd), float(traj.t[-1] - traj.t[0]), name, tool, header, STREAM_HOLDS_S)
        return text, {"kind": "egm", "name": name, "module": f"{name}_mod", "tool_mass_assumed": tool.assumed}
    t_end = tf.meta_float("motion_end_s")
    end = None if t_end is None else int(np.argmin(np.abs(traj.t - (traj.t[0] + t_end))))
    try:
        spacing = DEFAULT_SPACING if spec.spacing is None else spec.spacing
        # a spacing below the default shortest move keeps every point: the shortest move follows it
        min_segment = min(MIN_SEGMENT, spacing) if spec.min_segment is None else spec.min_segment
        opts = ReplayOptions(spacing=spacing, min_segment=min_segment)
        pts = replay_points(traj.t, traj.q, traj.qd, opts, end=end)
    except ModelError as exc:
        raise InputError(str(exc), field=spec.flags) from exc
    moved = float(np.max(np.abs(traj.q - traj.q[0]))) if traj.n else 0.0
    if pts.n < 2 and moved < opts.min_move:
        raise InputError(f"the trajectory does not move (no joint leaves its first value by "
                         f"{np.degrees(opts.min_move):g} deg or more in its {traj.n} rows): there "
                         "is nothing to replay; the robot is where the trajectory holds it",
                         path=tf.path)
    if pts.n < 2:
        raise InputError(f"a RAPID replay needs at least 2 points, and the trajectory's {traj.n} "
                         f"rows ({float(traj.t[-1] - traj.t[0]):.3g} s) give {pts.n}: the robot "
                         f"moves too little or too briefly between them (--spacing {spacing:g} s)",
                         path=tf.path)
    header += ["the replay is NOT the certified motion: MoveAbsJ \\T gives each move its time, but the",
               "controller chooses the profile inside it and blends in the zones; 'slosh stream' (EGM)",
               "executes the sampled trajectory itself"]
    for note in pts.notes:
        info(f"rapid: {note}")
    shortest = float(pts.dur[1:].min())
    if shortest < MIN_SEGMENT - 1e-9:
        warn(f"the replay has moves of {shortest:.3g} s ({pts.n} points): below "
             f"{MIN_SEGMENT:g} s the IRC5's path planner may not keep up (error 50078, too many "
             "close points); for the sampled rate stream the CSV over EGM (slosh stream)")
    text = replay_module(q_deg, pts, name, tool, header)
    return text, {"kind": "replay", "name": name, "module": f"{name}_mod", "points": pts.n,
                  "stops": int(pts.fine.sum()), "shortest_move_s": float(pts.dur[1:].min()),
                  "notes": list(pts.notes), "tool_mass_assumed": tool.assumed}


def rapid_for_plan(traj, meta: dict, path_file: str, out_path: str, spacing: float | None) -> str:
    """The replay module 'slosh plan --rapid' writes, for the planned trajectory."""
    from slosh_cli.io.traj_csv import TrajectoryFile

    tf = TrajectoryFile(traj=traj, meta={k: str(v) for k, v in meta.items()}, path=str(path_file))
    text, _ = module_text(tf, out_path, ModuleSpec(spacing=spacing, flags="--rapid-spacing"),
                          f"slosh plan {path_file}")
    return text


@click.command()
@click.argument("traj", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", required=True, type=OutputFile(), help="RAPID module to write (.mod).")
@click.option("--egm", is_flag=True, help="The EGM module that hands the robot to 'slosh stream' (instead of a MoveAbsJ replay).")
@click.option("--name", default=None, help="Procedure name (default: slosh_ + the output file's stem).")
@click.option("--spacing", type=POSITIVE, default=None, help="s between replayed points (default 0.048).")
@click.option("--min-segment", type=NON_NEGATIVE, default=None,
              help="s, the shortest move emitted (default 0.024, or the spacing if shorter).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress lines on stderr.")
def rapid(traj, out, egm, name, spacing, min_segment, as_json, quiet):
    """Write a RAPID module for the joint trajectory TRAJ (CSV).

    Default: a MoveAbsJ \\T replay that slots into a cell (fine at every planned stop, a zone only
    between moving points, the path file's tool as tooldata, LOCAL data and one named procedure
    that refuses to start away from the first point). --egm: the EGM joint-streaming module for
    'slosh stream' (RobotWare option 689-1).
    """
    from slosh_cli.io import outputs
    from slosh_cli.io.atomic import atomic_write_text
    from slosh_cli.io.traj_csv import read_trajectory

    tf = read_trajectory(traj)
    text, summary = module_text(tf, out, ModuleSpec(egm=egm, name=name, spacing=spacing, min_segment=min_segment),
                                f"slosh rapid {traj}" + (" --egm" if egm else ""))
    atomic_write_text(out, text)
    outputs.commit()
    summary["output"] = out
    if as_json:
        emit_json(summary)
    else:
        info(f"wrote {out}: PROC {summary['name']}() in MODULE {summary['module']}"
             + (f", {summary['points']} points, {summary['stops']} stops (fine)" if not egm else ""), quiet)
    return EXIT_OK
