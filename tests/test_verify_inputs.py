"""Inputs verify must refuse or fail: columns that contradict each other (exit 2, naming the
columns and the largest discrepancy), the same quantity twice (exit 2, naming both columns), and
joint trajectories outside the robot's limits (exit 1, or a warning with --joint-limits warn)."""

import json

import numpy as np
import pytest
from conftest import invoke

from slosh_cli.core.certify.consistency import acceleration_discrepancy, velocity_discrepancy
from slosh_cli.core.certify.joint_limits import joint_limit_violations
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.robot_file import load_robot
from slosh_cli.io.traj_csv import write_trajectory

META = {"omega_n": 22.7, "xi": 0.008}


def assert_one_line_error(res, *fragments):
    assert res.exit_code == 2, res.output
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), res.stderr
    for f in fragments:
        assert f in err[0], err[0]


def min_jerk(t, dist=0.5, dur=1.2):
    s = np.clip(t / dur, 0, 1)
    x = dist * (10 * s**3 - 15 * s**4 + 6 * s**5)
    v = dist * (30 * s**2 - 60 * s**3 + 30 * s**4) / dur
    a = dist * (60 * s - 180 * s**2 + 120 * s**3) / dur**2
    z = 0 * t
    return (np.column_stack([x, z, z]), np.column_stack([v, z, z]), np.column_stack([a, z, z]))


def test_consistent_columns_pass_the_checks():
    """Exact kinematics sampled at 4 ms, printed to 9 decimals: no discrepancy (the smooth
    acceleration interpolated linearly stays within its interpolation allowance)."""
    t = np.arange(0, 1.6, 0.004)
    pos, vel, acc = (np.round(x, 9) for x in min_jerk(t))
    assert acceleration_discrepancy(t, pos, acc, "linear") is None
    assert velocity_discrepancy(t, pos, vel) is None
    assert velocity_discrepancy(t, pos, vel, acc, "linear") is None


def test_zero_accelerations_while_the_container_moves_half_a_metre(tmp_path):
    t = np.arange(0, 1.6, 0.004)
    pos, _vel, acc = min_jerk(t)
    p = tmp_path / "zero_acc.csv"
    write_trajectory(p, Trajectory(t=t, position=pos, acceleration=0 * acc), META)
    res = invoke("verify", p)
    assert_one_line_error(res, "acceleration columns (ax_mps2, ay_mps2, az_mps2) contradict the positions",
                          "x_m", "along x", "field 'ax_mps2'")
    # found on the shortest stride that shows it (the one-step difference's tolerance counts
    # t's printed rounding, 0.5 ms here, times the speed), where the positions accelerate and
    # the columns say 0
    d = acceleration_discrepancy(t, pos, 0 * acc, "linear")
    assert d is not None and d.given == 0 and abs(d.implied) > d.tolerance > 0


def test_accelerations_of_the_wrong_sign_or_scale_are_refused():
    t = np.arange(0, 1.6, 0.004)
    pos, _vel, acc = min_jerk(t)
    for bad in (-acc, 1.05 * acc):
        assert acceleration_discrepancy(t, pos, bad, "linear") is not None
    # a held-acceleration file whose positions follow the held motion exactly is consistent
    a = np.zeros((t.size, 3))
    a[(t > 0.1) & (t < 0.5), 0], a[(t >= 0.5) & (t < 0.9), 0] = 1.0, -1.0
    dt = np.diff(t)[:, None]
    v = np.vstack([np.zeros(3), np.cumsum(a[:-1] * dt, axis=0)])
    x = np.vstack([np.zeros(3), np.cumsum(v[:-1] * dt + 0.5 * dt * dt * a[:-1], axis=0)])
    assert acceleration_discrepancy(t, x, a, "zoh") is None
    assert velocity_discrepancy(t, x, v, a, "zoh") is None
    assert acceleration_discrepancy(t, x, np.roll(a, 25, axis=0), "zoh") is not None


def test_velocity_columns_that_contradict_the_positions(tmp_path):
    t = np.arange(0, 1.6, 0.004)
    pos, vel, _ = min_jerk(t)
    p = tmp_path / "zero_vel.csv"
    write_trajectory(p, Trajectory(t=t, position=pos, velocity=0 * vel), META)
    assert_one_line_error(invoke("verify", p), "velocity columns (vx_mps, vy_mps, vz_mps) contradict")


def test_position_noise_widens_the_tolerance():
    t = np.arange(0, 1.6, 0.004)
    pos, _, acc = min_jerk(t)
    noisy = pos + np.random.default_rng(0).normal(scale=2e-6, size=pos.shape)
    assert acceleration_discrepancy(t, noisy, acc, "linear") is not None
    assert acceleration_discrepancy(t, noisy, acc, "linear", position_noise=2e-6) is None


@pytest.mark.parametrize("cols", [("y_m", "y_mm"), ("t_s", "t_ms"), ("z_mm", "z_m")])
def test_the_same_quantity_twice_is_refused(tmp_path, cols):
    a, b = cols
    names = ["t_s", "x_m", "y_m", "z_m"]
    names[names.index(a.split("_")[0] + ("_s" if a.startswith("t") else "_m"))] = a
    header = names + [b]
    rows = [[0.0, 0, 0, 0, 0], [0.004, 0, 0, 0, 0], [0.008, 0, 0, 0, 0]]
    if b == "t_ms":
        for r in rows:
            r[-1] = r[0] * 1000
    p = tmp_path / "twice.csv"
    p.write_text("# omega_n: 22.7\n# xi: 0.01\n" + ",".join(header) + "\n"
                 + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    assert_one_line_error(invoke("verify", p), f"'{a}' and '{b}'", "same quantity")


def _joint_file(tmp_path, q, qd=None, name="j.csv"):
    t = np.arange(q.shape[0]) * 0.004
    p = tmp_path / name
    write_trajectory(p, Trajectory(t=t, q=q, qd=qd), {"robot": "irb140", "tool": "0,0,0.1,180,0,0", **META})
    return p


def _rest_joints(n=300):
    return np.tile(np.radians([0, 20, 10, 0, 60, 0]), (n, 1))


def test_joint_position_beyond_its_range_fails_and_can_only_warn(tmp_path):
    q = _rest_joints()
    q[:, 1] = np.radians(400.0)  # q2 400 deg, beyond its range (-90..110 deg)
    p = _joint_file(tmp_path, q)
    res = invoke("verify", p, "--json")
    assert res.exit_code == 1, res.output
    r = json.loads(res.stdout)
    v = r["joint_limits"]["violations"]
    assert r["pass"] is False and any(x["joint"] == 2 and x["kind"] == "position" for x in v)
    assert "joint 2 (q2_deg) position 400.000 deg" in res.stderr
    res = invoke("verify", p, "--json", "--joint-limits", "warn")
    assert res.exit_code == 0 and "joint 2" in res.stderr


def test_joint_speed_beyond_its_limit(tmp_path):
    """q6 at 2000 deg/s (its limit 450 deg/s): from the qd columns and from the samples."""
    n = 300
    q, qd = _rest_joints(n), np.zeros((n, 6))
    t = np.arange(n) * 0.004
    window = (t > 0.2) & (t < 0.3)
    qd[window, 5] = np.radians(2000.0)
    q[:, 5] = np.concatenate([[0], np.cumsum(qd[:-1, 5] * 0.004)])
    p = _joint_file(tmp_path, q, qd)
    res = invoke("verify", p, "--json")
    assert res.exit_code == 1, res.output
    kinds = {(x["joint"], x["kind"]) for x in json.loads(res.stdout)["joint_limits"]["violations"]}
    assert {(6, "speed"), (6, "mean speed")} <= kinds
    # the same speeds within the limit are fine
    rob = load_robot("irb140")
    assert joint_limit_violations(t, q * 0.2, qd * 0.2, rob.limits) == ()


def test_positions_that_contradict_the_joints_are_refused(tmp_path):
    t = np.arange(0, 1.0, 0.004)
    q = _rest_joints(t.size)
    rob = load_robot("irb140")
    from slosh_cli.io.robot_file import parse_tool
    rob = load_robot("irb140", parse_tool("0,0,0.1,180,0,0"))
    pos, _ = rob.positions(q)
    p = tmp_path / "both.csv"
    write_trajectory(p, Trajectory(t=t, q=q, position=pos + [0.0, 0.0, 0.02]),
                     {"robot": "irb140", "tool": "0,0,0.1,180,0,0", **META})
    assert_one_line_error(invoke("verify", p), "20.0 mm from the forward kinematics", "x_m")


def test_samples_too_sparse_for_the_liquid_are_warned():
    """A resonant motion sampled 2.5 times per natural period is certified as the spline
    through its samples, silently; now warned (fewer than 8 per period, the moving steps
    only: a rest sampled sparsely is not)."""
    import numpy as np

    from slosh_cli.core.certify.verify import certify
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.core.trajectory import Trajectory

    model = LiquidModel(50.0, 0.005)
    for step, warned in ((model.period / 2.5, True), (model.period / 10, False)):
        t = np.arange(0, 3.0, step)
        x = 0.01 * np.sin(np.pi * t / t[-1]) ** 2
        t = np.concatenate([t, [t[-1] + 5.0]])           # a rest, 5 s later
        x = np.concatenate([x, [x[-1]]])
        pos = np.stack([0.45 + x, np.zeros_like(x), np.full_like(x, 0.4)], axis=1)
        cert = certify(Trajectory(t=t, position=pos), model, None)
        said = [w for w in cert.warnings if "per natural period" in w]
        assert bool(said) == warned, cert.warnings
