"""Speed and tightness of `slosh verify`: 10 min of a 250 Hz trajectory, both models, <= 2 s.

Run: .venv/bin/python bench/bench_verify.py [--baseline COMMIT] [--minutes M]
Prints, for the same workloads in the same run:
  * certify (core, both models) on 10 min at 250 Hz and on 120 s at 1 kHz, best of 3, in a
    warm process; and the first call in a fresh process (numba loading its cached machine code);
  * `slosh verify t.csv --json` end to end (CSV read + checks + certify + JSON) on the 10 min file;
  * the baseline: the same certify of the code at COMMIT (default: the commit before the
    certificate was rebuilt), extracted from this repository's history with `git archive` into
    a temporary folder and run in a subprocess on the same trajectory — and the ratio;
  * tightness: the certified maximum against a 20x denser evaluation (1000 points/period).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.traj_csv import write_trajectory

BASELINE = "ee2dfd2"
"""The certificate before it was rebuilt (one nonlinear integrator restart per evaluation point)."""

_TIMED = """
import sys, time, json, numpy as np
sys.path.insert(0, sys.argv[1])
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
d = np.load(sys.argv[2])
traj = Trajectory(t=d["t"], position=d["pos"])
t0 = time.perf_counter()
c = certify(traj, LiquidModel(22.7, 0.008), float(np.radians(15.0)))
print(json.dumps({"s": time.perf_counter() - t0, "lin": float(c.linear.alpha_max),
                  "nl": float(c.nonlinear.alpha_max)}))
"""


def workload(duration: float, dt: float) -> Trajectory:
    """Back-and-forth container moves in 3-D with rests in between (rest-to-rest overall)."""
    t = np.arange(0.0, duration + dt / 2, dt)
    s = (t % 3.0) / 2.0
    prof = np.where(s < 1, 10 * s**3 - 15 * s**4 + 6 * s**5, 1.0)
    sign = np.where((t // 3.0) % 2 == 0, 1.0, -1.0)
    base = np.where(sign > 0, prof, 1.0 - prof)
    pos = np.column_stack([0.3 * base, 0.15 * base**2, 0.4 + 0.05 * base])
    return Trajectory(t=t, position=pos)


def best_of(fn, repeat=3):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def subprocess_certify(code_root: Path, traj: Trajectory, tmp: Path) -> dict:
    data = tmp / "traj.npz"
    np.savez(data, t=traj.t, pos=traj.position)
    out = subprocess.run([sys.executable, "-c", _TIMED, str(code_root), str(data)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--minutes", type=float, default=10.0)
    args = ap.parse_args()
    model = LiquidModel(22.7, 0.008)
    lim = np.radians(15.0)
    long = workload(60.0 * args.minutes, 0.004)
    khz = workload(120.0, 0.001)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        first = subprocess_certify(ROOT, long, tmp)
        t_long, cert = best_of(lambda: certify(long, model, lim))
        t_khz, _ = best_of(lambda: certify(khz, model, lim))
        n = long.n
        print(f"certify, {args.minutes:g} min at 250 Hz ({n} samples), both models: {t_long:.3f} s "
              f"({1e6 * t_long / n:.1f} us/sample; target <= 2 s); first call in a fresh process "
              f"{first['s']:.3f} s")
        print(f"  alpha_max linear {np.degrees(cert.linear.alpha_max):.4f} deg, nonlinear "
              f"{np.degrees(cert.nonlinear.alpha_max):.4f} deg")
        print(f"certify, 120 s at 1 kHz ({khz.n} samples): {t_khz:.3f} s")

        p = tmp / "t.csv"
        write_trajectory(p, long, {"omega_n": 22.7, "xi": 0.008, "alpha_lim_deg": 15})
        from click.testing import CliRunner

        from slosh_cli.cli.main import main as cli
        t_cli, res = best_of(lambda: CliRunner().invoke(cli, ["verify", str(p), "--json"]), repeat=1)
        print(f"slosh verify t.csv --json (read CSV + checks + certify + JSON), same file: {t_cli:.3f} s, "
              f"exit {res.exit_code}")

        base = tmp / "baseline"
        base.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline], capture_output=True,
                                 check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(base)], input=archive, check=True)
        b = subprocess_certify(base, long, tmp)
        print(f"baseline {args.baseline} (the same certify, same trajectory, fresh process): {b['s']:.3f} s "
              f"-> {b['s'] / t_long:.1f}x faster now (fresh process: {b['s'] / first['s']:.1f}x); baseline "
              f"alpha_max linear {np.degrees(b['lin']):.4f}, nonlinear {np.degrees(b['nl']):.4f} deg")

    # tightness: the certified maximum against a 20x denser evaluation (1000 points/period)
    traj = workload(6.0, 0.004)
    c50 = certify(traj, model, None, points_per_period=50)
    c1000 = certify(traj, model, None, points_per_period=1000)
    for name in ("linear", "nonlinear"):
        a, bb = c50.models[name], c1000.models[name]
        print(f"tightness {name}: certified {np.degrees(a.alpha_max):.4f} deg, dense max "
              f"{np.degrees(np.max(bb.alpha)):.4f} deg (+{100 * (a.alpha_max / np.max(bb.alpha) - 1):.3f} %), "
              f"between-points margin {np.degrees(a.margin):.4f} deg, after-rest margin "
              f"{np.degrees(a.after_margin):.4f} deg")


if __name__ == "__main__":
    main()
