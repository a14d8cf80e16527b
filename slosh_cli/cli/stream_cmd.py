"""``slosh stream``: execute a certified joint trajectory on an IRC5 over EGM, and log what it did."""

from __future__ import annotations

import math
import signal
from pathlib import Path

import click

from slosh_cli.cli.common import EXIT_FAILED, EXIT_OK, emit_json, info, warn
from slosh_cli.cli.options import (
    MAX_WAIT_S,
    POSITIVE,
    SECONDS,
    SECONDS_OR_ZERO,
    Number,
    OutputFile,
)
from slosh_cli.errors import InputError

EXIT_INTERRUPTED = 130
"""Ctrl-C (128 + SIGINT), as the command group uses for an abort."""

_KEEP_META = ("robot", "flange", "tool", "tool_mass_kg", "tool_cog_m", "omega_n", "xi", "alpha_lim_deg")


@click.command()
@click.argument("traj", type=click.Path(dir_okay=False))
@click.option("--port", default=6510, show_default=True, type=click.IntRange(0, 65535),
              help="UDP port the robot's EGM transmission protocol sends to.")
@click.option("--bind", "host", default="0.0.0.0", show_default=True,
              help="Local address to listen on: the PC's address on the robot's network "
                   "(127.0.0.1 for a simulated controller on this machine).")
@click.option("--start-tol", "start_tol_deg", default=0.1, show_default=True, type=POSITIVE,
              help="deg: start only when every fed-back joint is this close to the first sample.")
@click.option("--start-hold", default=0.1, show_default=True, type=SECONDS_OR_ZERO,
              help="s the first sample is held once the robot matches it (covers EGMRunJoint \\RampInTime).")
@click.option("--end-hold", default=2.0, show_default=True, type=SECONDS_OR_ZERO,
              help="s the last sample is held after the motion, or until the robot ends the session.")
@click.option("--max-deviation", "max_dev_deg", default=3.0, show_default=True, type=POSITIVE,
              help="deg: stop (and hold) if a fed-back joint is farther than this from the reference.")
@click.option("--silence-ms", default=200.0, show_default=True, type=Number(minimum=0.0, open_min=True, maximum=1000 * MAX_WAIT_S),
              help="ms without a message after which the robot counts as having stopped answering.")
@click.option("--wait-robot", default=30.0, show_default=True, type=SECONDS,
              help="s to wait for the robot's first message.")
@click.option("--wait-start", default=10.0, show_default=True, type=SECONDS,
              help="s to wait for the robot to be at the first sample.")
@click.option("--log", "log_path", type=OutputFile(), default=None,
              help="Trajectory CSV of the fed-back joints (plan time t_s, q1_deg..): 'slosh verify' it.")
@click.option("--uncertified", is_flag=True,
              help="Stream even without a passing certificate (no model, no limit, or a failed verify).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress lines on stderr.")
def stream(traj, port, host, start_tol_deg, start_hold, end_hold, max_dev_deg, silence_ms, wait_robot,
           wait_start, log_path, uncertified, as_json, quiet):
    """Stream the joint trajectory TRAJ (CSV) to an ABB IRC5 over EGM, at the controller's cycle.

    Answers each EgmRobot message with the planned joints and speeds at the message's time; starts
    when the fed-back joints match the first sample; holds the last sample at the end. The robot
    side is the module of 'slosh rapid TRAJ.csv --egm'. Exit 0: streamed to the end; 1: not
    (the robot stopped answering, was not at the start, deviated, or the file fails verify);
    2: bad input; 130: Ctrl-C (the last reference is held at zero speed).
    """
    from slosh_cli.core.execute.reference import JointPlan
    from slosh_cli.core.execute.session import StreamOptions
    from slosh_cli.errors import ModelError
    from slosh_cli.io.traj_csv import read_trajectory

    tf = read_trajectory(traj)
    from slosh_cli.cli.rapid_cmd import IRC5_AXES

    tf.require_joints(IRC5_AXES, "streaming to an IRC5")
    try:
        opts = StreamOptions(start_tol=math.radians(start_tol_deg), start_hold=start_hold, end_hold=end_hold,
                             max_deviation=math.radians(max_dev_deg), wait_start=wait_start)
    except ModelError as exc:
        raise click.UsageError(str(exc)) from exc
    if not (silence_ms > 0 and wait_robot > 0):
        raise click.UsageError("--silence-ms and --wait-robot must be > 0")
    cert, model, lim = _certificate(tf, traj, uncertified, quiet)
    plan = JointPlan.from_trajectory(tf.traj)
    result = _run(plan, opts, host, port, silence_ms / 1000.0, wait_robot, quiet)
    report = _report(result, plan, traj, cert, tf.meta_float("motion_end_s"))
    log_text = _log_text(result, tf, traj)
    report["log"] = _write_log(result, log_text, log_path) if log_path else None
    executed = _executed(result, log_text, model, lim, quiet)
    report["executed"] = executed
    exceeded = executed is not None and executed["exceeds"]
    # ok: streamed to the end; pass: and the motion executed within the limit
    report["pass"] = result.state.ok and not exceeded
    if as_json:
        emit_json(report)
    else:
        _print(report)
    if result.state.ok and not exceeded:
        return EXIT_OK
    if result.state.ok:
        click.echo(f"error: the motion executed exceeds the limit: the fed-back joints certify at "
                   f"{executed['alpha_max_deg']:.3f} deg ({executed['model']} model), limit "
                   f"{executed['alpha_lim_deg']:g} deg; the plan certified at "
                   f"{report['certified_alpha_max_deg']:.3f} deg (tracking added the rest: plan "
                   "with a lower --alpha-lim, or give the PC a quiet, wired link)", err=True)
        return EXIT_FAILED
    click.echo(f"error: {result.state.reason}", err=True)
    return EXIT_INTERRUPTED if result.state.reason.startswith("interrupted") else EXIT_FAILED


def _certificate(tf, traj, uncertified: bool, quiet: bool):
    """The file's certificate (as 'slosh verify' gives it), its liquid model and limit (rad);
    refuses an uncertified file. (None, None, None) when streamed uncertified without a model."""
    from slosh_cli.cli.options import resolve_liquid
    from slosh_cli.cli.file_certificate import certify_file

    try:
        mf, _ = resolve_liquid(None, None, None, tf.meta_float("omega_n"), tf.meta_float("xi"), where=traj)
        lim = tf.meta_float("alpha_lim_deg")
        lim = None if lim is None else math.radians(lim)
        fc = certify_file(tf, mf.model, lim)
        cert, violations = fc.cert, fc.violations
    except InputError:
        if uncertified:
            warn(f"{traj}: streaming without a certificate (no model or robot in the metadata)")
            return None, None, None
        raise
    if violations and not uncertified:
        raise _Refused(f"{traj}: the joints leave the robot's limits ({len(violations)} samples; "
                       "see 'slosh verify'): nothing certified to execute (--uncertified streams it anyway)")
    if cert.passed is not True and not uncertified:
        why = "has no alpha_lim_deg" if cert.passed is None else "fails 'slosh verify'"
        raise _Refused(f"{traj} {why}: nothing certified to execute (--uncertified streams it anyway)")
    info(f"{traj}: certified alpha_max {math.degrees(cert.models['nonlinear'].alpha_max):.3f} deg "
         f"(nonlinear), limit {tf.meta.get('alpha_lim_deg', 'none')} deg", quiet)
    return cert, mf.model, lim


class _Refused(click.ClickException):
    exit_code = EXIT_FAILED


def _run(plan, opts, host, port, silence, wait_robot, quiet):
    from slosh_cli.io.net.egm_endpoint import EgmEndpoint
    from slosh_cli.io.net.egm_stream import LinkOptions, interrupt_flag, run_stream

    is_set, handler = interrupt_flag()
    with EgmEndpoint(host, port) as ep:
        info(f"listening on UDP {ep.address[0]}:{ep.address[1]}; waiting for the robot's EGM messages "
             f"({plan.duration:.3f} s of motion to stream)", quiet)
        previous = signal.signal(signal.SIGINT, handler)
        try:
            return run_stream(ep, plan, opts, LinkOptions(silence=silence, wait_robot=wait_robot), is_set)
        finally:
            signal.signal(signal.SIGINT, previous)


def _report(res, plan, traj, cert, motion_end: float | None = None) -> dict:
    from slosh_cli.core.execute.compare import deviation

    s, st = res.state, res.stats
    out = {"file": str(traj), "ok": s.ok, "reason": s.reason or None, "started": s.started,
           # the motion as planned (the CSV's motion_end_s), and all that was streamed (the
           # planned settling hold after it included)
           "motion_time_s": plan.duration if motion_end is None else motion_end,
           "streamed_s": plan.duration,
           "executed_until_s": float(res.t[-1]) if res.t.size else None,
           "robot": None if res.peer is None else f"{res.peer[0]}:{res.peer[1]}",
           "messages": {"received": st.received, "answered": st.answered, "lost": st.lost,
                        "skipped": st.skipped, "late": st.late, "malformed": st.malformed,
                        "stale": st.stale,
                        "max_gap_ms": 1000 * st.max_gap, "max_answer_ms": 1000 * st.max_answer},
           "max_tracking_deviation_deg": math.degrees(s.max_deviation),
           "certified_alpha_max_deg": None if cert is None else math.degrees(cert.models["nonlinear"].alpha_max)}
    if res.t.size >= 2:
        d = deviation(plan, res.t, res.q)
        out["deviation_from_plan"] = {"max_deg": math.degrees(d.max_abs), "joint": d.joint + 1, "t_s": d.t,
                                      "best_delay_ms": 1000 * d.delay, "after_delay_deg": math.degrees(d.shifted)}
    return out


def _log_text(res, tf, traj) -> str | None:
    """The fed-back joints as trajectory CSV text (None: the motion did not start)."""
    from slosh_cli.core.trajectory import Trajectory
    from slosh_cli.io.traj_csv import trajectory_to_csv

    if res.t.size < 2:
        return None
    meta = {k: tf.meta[k] for k in _KEEP_META if k in tf.meta}
    peer = "unknown" if res.peer is None else f"{res.peer[0]}:{res.peer[1]}"
    meta["source"] = f"slosh stream {traj}: joints fed back over EGM by {peer}, at the controller's time stamps"
    meta["planned"] = str(traj)
    return trajectory_to_csv(Trajectory(t=res.t, q=res.q), meta)


def _write_log(res, text: str | None, log_path) -> str | None:
    """The log at ``log_path``; a failed run's at NAME.partial.csv beside it (the first of
    NAME.partial.csv, NAME.partial-2.csv, ... not there: an earlier run's log is kept)."""
    from slosh_cli.io.atomic import atomic_write_text

    if text is None:
        warn("nothing to log: the motion did not start")
        return None
    path = Path(log_path)
    if not res.state.ok:
        path = next(p for k in range(1, 10 ** 6) if not (p := path.with_name(
            f"{path.stem}.partial{'' if k == 1 else f'-{k}'}{path.suffix}")).exists())
        warn(f"the motion was not completed: its log is in {path} ({path.name}, not {Path(log_path).name})")
    atomic_write_text(path, text)
    return str(path)


def _executed(res, text: str | None, model, lim, quiet: bool) -> dict | None:
    """The certificate of the motion executed, read from its log as 'slosh verify LOG' reads it
    (None: no model or limit, or the motion not completed). A controller's tracking moves the
    liquid's angle (README, "Margin for execution"): this is what was done, not what was planned."""
    from slosh_cli.cli.file_certificate import certify_file
    from slosh_cli.io.traj_csv import parse_trajectory

    if text is None or model is None or lim is None or not res.state.ok:
        return None
    info("certifying the motion executed (its log)", quiet)
    try:
        cert = certify_file(parse_trajectory(text, "the executed log"), model, lim).cert
    except InputError as exc:
        warn(f"the motion executed could not be certified from its log: {exc.message}")
        return None
    worst = max(cert.models, key=lambda k: cert.models[k].alpha_max)
    exceeds = not cert.models[worst].alpha_max <= lim     # a nan is no pass either
    reason = ("exceeds" if exceeds else None if cert.passed else
              "not_at_rest_end" if not cert.ends_at_rest else "not_at_rest_start")
    if reason in ("not_at_rest_end", "not_at_rest_start"):
        where = "end" if reason == "not_at_rest_end" else "start"
        warn(f"the motion executed stays within the limit, but its log does not {where} at rest "
             f"as slosh verify reads it (the fed-back joints still move by their digits there: "
             "feedback noise?): it is not certified for all time")
    return {"pass": bool(cert.passed), "exceeds": bool(exceeds), "reason": reason, "model": worst,
            "alpha_max_deg": math.degrees(cert.models[worst].alpha_max),
            "alpha_lim_deg": float(f"{math.degrees(lim):.12g}"),
            "ends_at_rest": bool(cert.ends_at_rest), "starts_at_rest": bool(cert.starts_at_rest),
            "linear_deg": math.degrees(cert.models["linear"].alpha_max),
            "nonlinear_deg": math.degrees(cert.models["nonlinear"].alpha_max)}


def _print(r: dict) -> None:
    m = r["messages"]
    click.echo(f"{r['file']} -> robot {r['robot'] or '-'}")
    state = "streamed to the end" if r["ok"] else f"NOT completed: {r['reason']}"
    click.echo(f"  motion      {r['motion_time_s']:.3f} s ({r['streamed_s']:.3f} s streamed), "
               f"{state}")
    click.echo(f"  messages    {m['received']} received, {m['answered']} answered, {m['lost']} lost, "
               f"{m['late']} late, {m['skipped']} skipped; longest gap {m['max_gap_ms']:.1f} ms, "
               f"slowest answer {m['max_answer_ms']:.2f} ms")
    click.echo(f"  tracking    fed-back joints within {r['max_tracking_deviation_deg']:.3f} deg of the previous reference")
    d = r.get("deviation_from_plan")
    if d is not None:
        click.echo(f"  vs plan     largest joint deviation {d['max_deg']:.3f} deg (joint {d['joint']} at "
                   f"{d['t_s']:.3f} s); {d['after_delay_deg']:.3f} deg after a {d['best_delay_ms']:.1f} ms delay")
    e = r.get("executed")
    if e is not None:
        verdict = ("PASS" if e["pass"] else "FAIL" if e["exceeds"] else
                   f"within it, {e['reason'].replace('_', ' ')}")
        click.echo(f"  executed    certified {e['linear_deg']:.3f} / {e['nonlinear_deg']:.3f} deg "
                   f"(linear / nonlinear) from the fed-back joints, limit {e['alpha_lim_deg']:g} "
                   f"deg: {verdict}")
    if r["log"]:
        click.echo(f"  log         {r['log']} (check it: slosh verify {r['log']})")


__all__ = ["stream"]
