"""``slosh egm-sim``: a SIMULATED IRC5 EGM peer on 127.0.0.1, to try 'slosh stream' without a robot."""

from __future__ import annotations

import math

import click

from slosh_cli.cli.common import EXIT_OK, emit_json, info
from slosh_cli.cli.options import POSITIVE, SECONDS, SECONDS_OR_ZERO, SEED
from slosh_cli.errors import InputError
from slosh_cli.io.csv_table import parse_numbers


def _check_start(q0_deg: tuple[float, ...]) -> None:
    """The simulated controller is an IRB 140: six joints within its ranges (deg)."""
    import numpy as np

    from slosh_cli.io.robot_file import load_robot

    lim = load_robot("irb140").limits
    lo, hi = np.degrees(lim.q_min), np.degrees(lim.q_max)
    if len(q0_deg) != lo.size:
        raise InputError(f"--start-deg needs {lo.size} joint values in deg (the simulated IRB "
                         f"140), got {len(q0_deg)}", field="--start-deg")
    for j, (q, a, b) in enumerate(zip(q0_deg, lo, hi)):
        if not a <= q <= b:
            raise InputError(f"joint {j + 1} at {q:g} deg is outside the IRB 140's range "
                             f"[{a:g}, {b:g}] deg", field="--start-deg")


@click.command(name="egm-sim")
@click.option("--port", default=6510, show_default=True, type=click.IntRange(1, 65535),
              help="UDP port of 'slosh stream' on 127.0.0.1 (the only address it talks to).")
@click.option("--at-start-of", "traj", type=click.Path(dir_okay=False), default=None,
              help="Put the simulated robot at the first sample of this trajectory CSV.")
@click.option("--start-deg", default=None, metavar="Q1,..,Q6", help="Start joints, deg (instead of --at-start-of).")
@click.option("--duration", default=30.0, show_default=True, type=SECONDS,
              help="s after which it stops by itself; earlier, 1 s after the PC's answers stop "
                   "(as EGMSetupUC's \\CommTimeout ends a controller's session).")
@click.option("--drop", default=0.0, show_default=True, type=click.FloatRange(0.0, 0.99),
              help="Share of messages lost each way (seeded).")
@click.option("--seed", default=0, show_default=True, type=SEED)
@click.option("--silent-after", default=None, type=SECONDS_OR_ZERO, help="s after which it stops answering.")
@click.option("--kp", default=20.0, show_default=True, type=POSITIVE, help="Position correction gain, 1/s.")
@click.option("--lp-hz", default=100.0, show_default=True, type=POSITIVE, help="Speed command filter bandwidth, Hz.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout at the end.")
def egm_sim(port, traj, start_deg, duration, drop, seed, silent_after, kp, lp_hz, as_json):
    """Run a SIMULATED IRC5 EGM controller (joint mode) on 127.0.0.1 for --duration seconds
    (or until the PC has not answered for 1 s).

    Sends EgmRobot every 4 ms to 127.0.0.1:PORT and follows the EgmSensor answers with a
    first-order lag, speed feed-forward, a low-pass filter and the IRB 140's speed limits. It is a
    model for tests and demos, not a robot: its figures say nothing about a real IRB 140.
    """
    from slosh_cli.errors import ModelError
    from slosh_cli.io.net.egm_sim import SimOptions, SimulatedIrc5

    if (traj is None) == (start_deg is None):
        raise click.UsageError("give the start as --at-start-of TRAJ.csv or --start-deg Q1,..,Q6")
    if traj is not None:
        from slosh_cli.io.traj_csv import read_trajectory

        tf = read_trajectory(traj)
        if tf.traj.q is None:
            raise InputError("needs joint columns (q1_deg ...)", path=traj, field="q1_deg")
        q0 = tuple(math.degrees(v) for v in tf.traj.q[0])
    else:
        vals = parse_numbers(start_deg)
        if vals is None:
            raise InputError(f"--start-deg must be comma-separated numbers, got '{start_deg}'",
                             field="--start-deg")
        q0 = tuple(vals)
        _check_start(q0)
    try:
        opts = SimOptions(q0_deg=q0, v_max_deg=(200.0, 200.0, 260.0, 360.0, 360.0, 450.0)[:len(q0)] if len(q0) <= 6
                          else (), kp=kp, lp_hz=lp_hz, drop=drop, seed=seed, silent_after=silent_after,
                          max_time=duration)
    except ModelError as exc:
        raise click.UsageError(str(exc)) from exc
    info(f"SIMULATED IRC5 (a model, not a robot): EgmRobot to 127.0.0.1:{port} every 4 ms for {duration:g} s", False)
    sim = SimulatedIrc5(port, opts)
    sim.start()
    try:
        sim.join(duration + 5.0)
    except KeyboardInterrupt:
        pass
    finally:
        sim.stop()
    summary = {"simulated": True, "sent": sim.sent, "received": sim.received,
               "dropped_out": sim.dropped_out, "dropped_in": sim.dropped_in,
               "final_deg": [math.degrees(v) for v in sim.history[-1][1]] if sim.history else None}
    if as_json:
        emit_json(summary)
    else:
        click.echo(f"SIMULATED IRC5: {sim.sent} messages sent, {sim.received} answers received "
                   f"({sim.dropped_out} + {sim.dropped_in} dropped on purpose)")
    return EXIT_OK
