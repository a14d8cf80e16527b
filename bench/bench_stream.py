"""EGM streaming of the sample plan to the SIMULATED IRC5 (loopback): what the executed motion's
certificate becomes, against the plan's own (the baseline, certified in the same run).

Run: .venv/bin/python bench/bench_stream.py
Prints, per link condition (ideal link with 0-5 % of the messages lost each way, seeded; and the
real-time link of this machine): messages lost/late, the largest joint deviation from the plan
(same time, and after the best constant delay), and the certified alpha_max (linear, nonlinear)
of the logged motion as 'slosh verify' gives it, against the plan's. The simulated controller is
a model (first-order position loop, speed feed-forward, 100 Hz filter, IRB 140 speed limits):
these figures describe the streaming, not an IRB 140.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from slosh_cli.cli.file_certificate import certify_file
from slosh_cli.core.execute import JointPlan, StreamOptions, deviation
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.net.egm_endpoint import EgmEndpoint
from slosh_cli.io.net.egm_sim import LOOPBACK, SimOptions, SimulatedIrc5
from slosh_cli.io.net.egm_stream import LinkOptions, run_stream
from slosh_cli.io.traj_csv import TrajectoryFile, read_trajectory

CONDITIONS = [("ideal link", 0.0, 0.5), ("ideal link, 1 % lost", 0.01, 0.5), ("ideal link, 2 % lost", 0.02, 0.5),
              ("ideal link, 5 % lost", 0.05, 0.5), ("real time, this machine", 0.0, 0.0)]


def alphas(tf: TrajectoryFile, model: LiquidModel, lim: float) -> tuple[float, float, bool]:
    c = certify_file(tf, model, lim).cert
    return math.degrees(c.models["linear"].alpha_max), math.degrees(c.models["nonlinear"].alpha_max), bool(c.passed)


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        traj = Path(d) / "traj.csv"
        subprocess.run([sys.executable, "-m", "slosh_cli", "plan", str(ROOT / "data" / "sample_path.yaml"), "-o",
                        str(traj), "--quiet"], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        tf = read_trajectory(traj)
    model = LiquidModel(omega_n=tf.meta_float("omega_n"), xi=tf.meta_float("xi"))
    lim = math.radians(tf.meta_float("alpha_lim_deg"))
    plan = JointPlan.from_trajectory(tf.traj)
    meta = {k: tf.meta[k] for k in ("robot", "tool", "omega_n", "xi", "alpha_lim_deg")}
    lin0, non0, ok0 = alphas(tf, model, lim)
    print(f"sample plan (data/sample_path.yaml): {plan.duration:.3f} s, limit {tf.meta['alpha_lim_deg']} deg")
    print(f"baseline, the plan itself: alpha_max {lin0:.3f} deg linear, {non0:.3f} deg nonlinear, "
          f"{'PASS' if ok0 else 'FAIL'}\n")
    print(f"{'link (SIMULATED IRC5)':<26} {'lost':>5} {'stale':>5} {'dev':>7} {'dev*':>7} {'delay':>6} "
          f"{'a_lin':>7} {'a_non':>7} {'vs plan':>8}  verify")
    print(f"{'':<26} {'':>5} {'':>5} {'(deg)':>7} {'(deg)':>7} {'(ms)':>6} {'(deg)':>7} {'(deg)':>7} {'':>8}")
    for label, drop, wait in CONDITIONS:
        t0 = time.monotonic()
        with EgmEndpoint(LOOPBACK, 0) as ep:
            opts = SimOptions(q0_deg=tuple(np.degrees(plan.q[0])), drop=drop, seed=1, reply_wait=wait, max_time=20)
            with SimulatedIrc5(ep.address[1], opts) as sim:
                res = run_stream(ep, plan, StreamOptions(end_hold=0.5), LinkOptions())
                missed = sim.missed
        log = TrajectoryFile(traj=Trajectory(t=res.t, q=res.q), meta=meta, path=f"log ({label})")
        dv = deviation(plan, res.t, res.q)
        lin, non, ok = alphas(log, model, lim)
        print(f"{label:<26} {res.stats.lost:>5} {missed:>5} {math.degrees(dv.max_abs):>7.3f} "
              f"{math.degrees(dv.shifted):>7.3f} {1000 * dv.delay:>6.1f} {lin:>7.3f} {non:>7.3f} "
              f"{100 * (non / non0 - 1):>+7.1f}%  {'PASS' if ok else 'FAIL'}"
              + ("" if res.state.ok else f"  (stream: {res.state.reason})") + f"  [{time.monotonic() - t0:.1f} s]")
    print("\nlost: robot messages the PC never got; stale: controller cycles that began without a new answer"
          "\n(lost either way, or late). dev: largest joint deviation from the plan at the same time; dev*:"
          "\nafter the best constant delay."
          "\nideal link: the simulated controller waits for each answer, so only the deliberate losses make it"
          "\nkeep a stale reference; real time: it never waits, the answers that miss its 4 ms cycle count too.")


if __name__ == "__main__":
    main()
