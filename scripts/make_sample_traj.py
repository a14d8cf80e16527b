"""Make data/sample_traj.csv (synthetic): a jerk-limited straight container move by ruckig.

The glass of the paper's experiment (tank theory, milk in a 35 mm-radius glass filled 80 mm:
data/sample_model.yaml) moved 0.45 m along y at 0.40 m height, then held still for 1 s.
Run: .venv/bin/python scripts/make_sample_traj.py
"""

from pathlib import Path

import numpy as np
from ruckig import InputParameter, Result, Ruckig
from ruckig import Trajectory as RTraj

from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.model_file import read_model
from slosh_cli.io.traj_csv import write_trajectory

root = Path(__file__).resolve().parents[1]
mf = read_model(root / "data/sample_model.yaml")
inp = InputParameter(3)
inp.current_position = [0.45, 0.25, 0.40]
inp.target_position = [0.45, -0.20, 0.40]
inp.max_velocity = [0.6] * 3
inp.max_acceleration = [1.2] * 3
inp.max_jerk = [6.0] * 3
rt = RTraj(3)
assert Ruckig(3).calculate(inp, rt) == Result.Working
dt = 0.004
t = np.arange(0.0, rt.duration + 1.0 + dt / 2, dt)
pos = np.array([rt.at_time(min(tk, rt.duration))[0] for tk in t])
vel = np.array([rt.at_time(tk)[1] if tk <= rt.duration else [0, 0, 0] for tk in t])
traj = Trajectory(t=t, position=pos, velocity=vel, yaw=np.zeros_like(t))
write_trajectory(root / "data/sample_traj.csv", traj, {
    "source": "synthetic: ruckig jerk-limited straight move, vmax 0.6 m/s, amax 1.2 m/s^2, jerk 6 m/s^3",
    "omega_n": f"{mf.model.omega_n:.6f}", "xi": f"{mf.model.xi:.6f}", "alpha_lim_deg": "15",
    "sample_time": f"{dt}"})
print(f"wrote data/sample_traj.csv: {t.size} samples, move {rt.duration:.3f} s")
