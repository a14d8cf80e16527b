"""Tilted and turning containers: `slosh verify`'s alpha_rel against independent references, and
what the tilted path costs in time against the upright path on the same motion.

Run: .venv/bin/python bench/bench_tilt.py [--mujoco] [--seconds S]
Prints:
  * a static tilt of 20 deg, liquid at rest (both models: 20.000);
  * the IRB 140 tilting the container 15 deg and back while joint 1 swings 40 deg (and a 25 deg,
    -60 deg variant): the certificate (alpha_rel, linear / nonlinear), the truth from the
    independent DH forward kinematics + solve_ivp pendulum (tests/reference_tilt.py), and the
    upright certificate of the same positions (the angle to the vertical, what verify reported
    before);
  * with --mujoco, the three MuJoCo cases of tests/test_verify_tilt.py (tilt, spin, cone):
    MuJoCo, solve_ivp reference and certificate, and the certificate with the container's turn
    left out of the damping (upright path on the same accelerations) for comparison;
  * speed: certify on S s (default 60) of a 250 Hz motion that tilts and turns, best of 3, against
    the upright path on the same positions (the baseline, same run), wall clock and CPU time.
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from reference_tilt import (  # noqa: E402
    container_poses,
    pieces_from_accelerations,
    pieces_from_positions,
    tilted_reference_max,
)

from slosh_cli.core.certify.verify import certify  # noqa: E402
from slosh_cli.core.liquid.model import LiquidModel  # noqa: E402
from slosh_cli.core.trajectory import Trajectory  # noqa: E402

Q_UP = np.radians([0, 20, 10, 0, 60, 0])
deg = math.degrees


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def static_tilt() -> None:
    t = np.arange(100) * 0.004
    rot = np.tile(Rotation.from_euler("y", 20, degrees=True).as_matrix(), (t.size, 1, 1))
    c = certify(Trajectory(t=t, position=np.zeros((t.size, 3))), LiquidModel(22.7, 0.008), None,
                rotations=rot)
    print(f"static tilt 20 deg, liquid at rest: linear {deg(c.linear.alpha_max):.6f}, "
          f"nonlinear {deg(c.nonlinear.alpha_max):.6f} deg")


def irb140(q1_deg: float, tilt_deg: float, xi: float) -> None:
    t = np.arange(0, 2.0 + 0.002, 0.004)
    s = np.clip(t / 1.2, 0, 1)
    q = np.tile(Q_UP, (t.size, 1))
    q[:, 0] += np.radians(q1_deg) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    q[:, 4] += np.radians(tilt_deg) * np.sin(np.pi * s) ** 2
    pos, rot = container_poses(q, [0, 0, 0.1], [180, 0, 0], np.eye(3))
    model = LiquidModel(22.7, xi)
    traj = Trajectory(t=t, position=pos)
    c = certify(traj, model, None, rotations=rot)
    up = certify(traj, model, None)
    pieces = pieces_from_positions(t, pos)
    truth = {k: tilted_reference_max(22.7, xi, pieces, t, rot, kind=k) for k in ("linear", "nonlinear")}
    print(f"IRB 140, joint 1 {q1_deg:+.0f} deg, tilt {tilt_deg:.0f} deg and back, xi {xi}:")
    for k in ("linear", "nonlinear"):
        ours = c.models[k].alpha_max
        print(f"  {k:<9} alpha_rel certified {deg(ours):8.4f}  truth {deg(truth[k]):8.4f} "
              f"({100 * (ours / truth[k] - 1):+.3f} %)   upright certificate (to the vertical) "
              f"{deg(up.models[k].alpha_max):8.4f}")


def mujoco_cases() -> None:
    from reference_mujoco import mujoco_turning_max
    from test_verify_tilt import MJ_CASES

    for name, (w, xi, axis, r_fixed, phi, amp) in MJ_CASES.items():
        axis = np.asarray(axis)
        t = np.arange(0, 1.2 + 1e-9, 0.001)
        acc = np.zeros((t.size, 3))
        acc[:, 0] = np.where(t < 0.5, amp * np.sin(2 * np.pi * t / 0.5), 0.0)
        acc[:, 1] = np.where((t > 0.2) & (t < 0.45), amp * np.sin(2 * np.pi * (t - 0.2) / 0.25), 0.0)
        rot = np.array([Rotation.from_rotvec(axis * phi(s)[0]).as_matrix() @ r_fixed for s in t])
        pieces = pieces_from_accelerations(t, acc)
        mj, _ = mujoco_turning_max(w, xi, pieces, axis, phi, r_fixed)
        ref = tilted_reference_max(w, xi, pieces, t, rot, max_tail_periods=3.0)
        traj = Trajectory(t=t, position=np.zeros((t.size, 3)), velocity=np.zeros((t.size, 3)),
                          acceleration=acc)
        c = certify(traj, LiquidModel(w, xi), None, rotations=rot)
        span = c.nonlinear.t <= t[-1] + 3 * 2 * math.pi / w + 1e-9
        print(f"MuJoCo {name:<5} MuJoCo {deg(mj):8.4f}  solve_ivp {deg(ref):8.4f}  "
              f"(|diff| {deg(abs(mj - ref)):.5f})  certificate {deg(c.nonlinear.alpha_max):8.4f} "
              f"(grid max {deg(float(np.max(c.nonlinear.alpha[span]))):8.4f})")


def speed(seconds: float) -> None:
    t = np.arange(0, seconds + 1e-9, 0.004)
    ramp = np.clip(t / 0.5, 0, 1) * np.clip((seconds - t) / 0.5, 0, 1)
    pos = np.stack([0.2 * np.sin(1.3 * t), 0.15 * np.sin(0.9 * t), 0.05 * np.sin(0.5 * t)], axis=1) * ramp[:, None]
    rv = np.stack([0.2 * np.sin(0.7 * t), 0.2 * np.sin(1.1 * t), 0.5 * t], axis=1) * ramp[:, None]
    rot = Rotation.from_rotvec(rv).as_matrix()
    traj = Trajectory(t=t, position=pos)
    model = LiquidModel(22.7, 0.008)
    certify(traj, model, None, rotations=rot)  # warm (numba)
    for label, kw in (("upright path (baseline)", {}), ("tilted path", {"rotations": rot})):
        best = (math.inf, math.inf)
        for _ in range(3):
            w0, c0 = time.perf_counter(), _cpu()
            certify(traj, model, None, **kw)
            best = min(best, (time.perf_counter() - w0, _cpu() - c0))
        print(f"speed, {seconds:g} s at 250 Hz, {label:<24}: {best[0]:.3f} s wall, {best[1]:.3f} s CPU")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mujoco", action="store_true")
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    static_tilt()
    irb140(40.0, 15.0, 0.008)
    irb140(-60.0, 25.0, 0.02)
    if args.mujoco:
        mujoco_cases()
    speed(args.seconds)
    print(f"load average {' '.join(f'{x:.2f}' for x in __import__('os').getloadavg())}")


if __name__ == "__main__":
    main()
