"""Speed and tightness of `slosh verify` (issue: 60 s of a 250 Hz trajectory, both models, <= 2 s).

Run: .venv/bin/python bench/bench_verify.py
Prints: the time to certify 60 s at 250 Hz (core, and the whole CLI on a CSV file), the same
problem with a plain adaptive solve_ivp across the samples as a baseline (on 6 s, in the same
process), and how tight the certified maximum is against a 20x denser evaluation.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from slosh_cli.core.certify.pivot import pivot_motion  # noqa: E402
from slosh_cli.core.certify.verify import certify  # noqa: E402
from slosh_cli.core.liquid.model import LiquidModel  # noqa: E402
from slosh_cli.core.liquid.nonlinear import acceleration_rhs  # noqa: E402
from slosh_cli.core.trajectory import Trajectory  # noqa: E402
from slosh_cli.io.traj_csv import write_trajectory  # noqa: E402


def workload(duration: float, dt: float = 0.004) -> Trajectory:
    """Back-and-forth container moves in 3-D with rests in between (rest-to-rest overall)."""
    t = np.arange(0.0, duration + dt / 2, dt)
    s = (t % 3.0) / 2.0
    prof = np.where(s < 1, 10 * s**3 - 15 * s**4 + 6 * s**5, 1.0)
    sign = np.where((t // 3.0) % 2 == 0, 1.0, -1.0)
    base = np.where(sign > 0, prof, 1.0 - prof)
    pos = np.column_stack([0.3 * base, 0.15 * base**2, 0.4 + 0.05 * base])
    return Trajectory(t=t, position=pos)


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    model = LiquidModel(22.7, 0.008)
    lim = np.radians(15.0)
    traj60 = workload(60.0)
    t_core, cert = best_of(lambda: certify(traj60, model, lim))
    print(f"certify, 60 s at 250 Hz ({traj60.n} samples), both models: {t_core:.3f} s  (target <= 2 s)")
    print(f"  alpha_max linear {np.degrees(cert.linear.alpha_max):.3f} deg, nonlinear "
          f"{np.degrees(cert.nonlinear.alpha_max):.3f} deg")

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "t.csv"
        write_trajectory(p, traj60, {"omega_n": 22.7, "xi": 0.008, "alpha_lim_deg": 15})
        from click.testing import CliRunner

        from slosh_cli.cli.main import main as cli
        t_cli, res = best_of(lambda: CliRunner().invoke(cli, ["verify", str(p), "--json"]))
        print(f"slosh verify t.csv --json (read CSV + certify + print), same 60 s: {t_cli:.3f} s, exit {res.exit_code}")

    # Baseline in the same process: the nonlinear model by plain adaptive DOP853 across the
    # samples (what one would write first), on 6 s, against our evaluation of the same 6 s.
    traj6 = workload(6.0)
    motion = pivot_motion(traj6, traj6.position)

    def naive():
        acc = motion.acc
        rhs = lambda t, y: np.concatenate([y[3:], acceleration_rhs(model, y[:3], y[3:], acc(t))])
        return solve_ivp(rhs, (traj6.t[0], traj6.t[-1]), [0, 0, 1, 0, 0, 0], method="DOP853",
                         t_eval=traj6.t, rtol=1e-9, atol=1e-11)

    t_naive, _ = best_of(naive, repeat=1)
    t_ours6, _ = best_of(lambda: certify(traj6, model, lim, after_periods=0.0))
    print(f"6 s: certify {t_ours6:.3f} s vs plain solve_ivp(DOP853) nonlinear only {t_naive:.3f} s "
          f"-> {t_naive / t_ours6:.1f}x faster")

    # Tightness: the certified maximum against a 20x denser evaluation (1000 points/period).
    traj = workload(6.0)
    c50 = certify(traj, model, None, points_per_period=50)
    c1000 = certify(traj, model, None, points_per_period=1000)
    for name in ("linear", "nonlinear"):
        a, b = c50.models[name], c1000.models[name]
        print(f"tightness {name}: certified {np.degrees(a.alpha_max):.4f} deg, dense max "
              f"{np.degrees(np.max(b.alpha)):.4f} deg (+{100 * (a.alpha_max / np.max(b.alpha) - 1):.2f} %), "
              f"between-samples margin {np.degrees(a.margin):.4f} deg")


if __name__ == "__main__":
    main()
