"""Cost and tightness of the robust certificate (`slosh verify --omega-n LO:HI --xi LO:HI`).

Run: .venv/bin/python bench/bench_robust.py
Prints, for two 3 s trajectories (the sample move padded with rest, and a container shaken near
resonance) and boxes omega_n +-2/5/10 % x xi +-30 % around the glass of milk: the CPU and wall
time of one single-model certify (both models) measured in the same run, the robust
certificate's time and its ratio to it, the bound, the worst liquid found, the worst corner,
and a dense 20 x 20 grid of liquids (each simulated independently by simulate_linear on a 4x
finer time grid, padded with rest) that the bound must not be below and should be within 1 % of.
Both certificates are warmed up first (imports, numba's compiled kernels loaded from its cache
or compiled), so the timings are those of a warm process. The last line gives the load average.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from slosh_cli.core.certify.robust import ParamBox, robust_certify
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.traj_csv import read_trajectory

ROOT = Path(__file__).resolve().parents[1]
GLASS = LiquidModel(22.708, 0.007283)   # data/sample_model.yaml
DT = 0.004


def sample_move() -> Trajectory:
    t = read_trajectory(ROOT / "data" / "sample_traj.csv").traj
    tt = np.arange(0.0, 3.0 + DT / 2, DT)
    pos = np.array([np.interp(tt, t.t, t.position[:, k]) for k in range(3)]).T
    return Trajectory(t=tt, position=pos)


def shaken() -> Trajectory:
    """Five cycles at the nominal frequency (1.4 s), then rest up to 3 s."""
    we = GLASS.omega_n
    t = np.arange(0.0, 3.0 + DT / 2, DT)
    t_move = 5 * 2 * np.pi / we
    x = np.where(t <= t_move, 0.0004 * (1 - np.cos(we * t)), 0.0)
    return Trajectory(t=t, position=np.column_stack([x, 0.3 * x, 0.3 + 0 * t]))


def timed(fn, *args, repeat: int = 10):
    """The result, and the mean CPU and wall time per run over ``repeat`` runs (the mean, not the
    fastest: the kernel may account CPU time in scheduler ticks, so one short run can read low)."""
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(repeat):
        out = fn(*args)
    return out, (time.process_time() - c0) / repeat, (time.perf_counter() - w0) / repeat


def dense(traj: Trajectory, box: ParamBox, n: int = 20, tail: float = 3.0) -> float:
    spline = CubicSpline(traj.t, traj.position, bc_type=((1, np.zeros(3)), (1, np.zeros(3))), axis=0)
    t = np.arange(0.0, traj.t[-1] + tail, DT / 4)
    acc = np.where((t <= traj.t[-1])[:, None], spline(np.minimum(t, traj.t[-1]), 2), 0.0)[:, :2]
    return max(float(np.max(np.linalg.norm(simulate_linear(LiquidModel(w, z), t, acc)[:, 0], axis=1)))
               for w in np.linspace(box.omega_lo, box.omega_hi, n)
               for z in np.linspace(box.xi_lo, box.xi_hi, n))


def main() -> None:
    deg = np.degrees
    print(f"{'trajectory':<12} {'box':>12} {'single cpu/wall s':>18} {'robust cpu/wall s':>18} "
          f"{'cpu x':>6} {'bound':>7} {'worst':>7} {'at w, xi':>15} {'corner':>7} {'dense':>7} "
          f"{'bound/dense':>11} {'liquids':>7}")
    # warm-up: imports and compiled kernels out of the timings
    certify(sample_move(), GLASS, None)
    robust_certify(sample_move(), ParamBox.around(GLASS, 0.02, 0.3), None)
    r0 = os.times()
    for name, traj in (("sample move", sample_move()), ("resonant", shaken())):
        for rel in (0.02, 0.05, 0.10):
            box = ParamBox.around(GLASS, rel, 0.30)
            _, c1, w1 = timed(certify, traj, GLASS, None)
            rc, c2, w2 = timed(robust_certify, traj, box, None)
            ref = dense(traj, box)
            print(f"{name:<12} {f'+-{rel:.0%}/30%':>12} {f'{c1:.3f}/{w1:.3f}':>18} "
                  f"{f'{c2:.3f}/{w2:.3f}':>18} {c2 / c1:6.1f} {deg(rc.linear_bound):7.3f} "
                  f"{deg(rc.linear_worst):7.3f} {f'{rc.omega_worst:.2f}, {rc.xi_worst:.4f}':>15} "
                  f"{deg(rc.corner_worst):7.3f} {deg(ref):7.3f} {rc.linear_bound / ref:11.4f} "
                  f"{rc.cells:7d}{'' if rc.converged else ' (budget reached)'}")
    r1 = os.times()
    cpu = r1.user - r0.user + r1.system - r0.system
    print(f"process CPU {cpu:.1f} s (mostly the dense grids); load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
