"""Regression tests of the certificate against the independent reference (tests/reference_sloshing):
never below the truth (by more than 0.001 deg), and not loose (<= 2 % above it).

One test per class of under-report or failure that verify had: the last interval before rest,
angles beyond 90 deg, a long exact rest before the motion, trajectories that do not end at rest,
and the after-rest bound of elliptic and circular free swings.
"""

import json

import numpy as np
import pytest
from conftest import invoke
from reference_sloshing import pieces_from_positions, pieces_from_samples, reference_maxima

from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.traj_csv import write_trajectory

BELOW_TOL = np.radians(0.001)
LOOSE = 1.02


def assert_sound_and_tight(cert, ref, loose=LOOSE, names=("linear", "nonlinear")):
    for name in names:
        ours, truth = cert.models[name].alpha_max, ref[name][0]
        assert ours >= truth - BELOW_TOL, (name, np.degrees(ours), np.degrees(truth))
        assert ours <= loose * truth + 1e-9, (name, np.degrees(ours), np.degrees(truth))


def bang_coast_bang(t_acc, t_coast, a=2.0, dt=0.004):
    """Positions of an exact bang-coast-bang move sampled up to (and ending at) its stop."""
    n = round((2 * t_acc + t_coast) / dt)
    t = np.arange(n + 1) * dt
    v = a * t_acc
    t2 = t_acc + t_coast
    x = np.where(t < t_acc, 0.5 * a * t**2,
                 np.where(t < t2, 0.5 * a * t_acc**2 + v * (t - t_acc),
                          0.5 * a * t_acc**2 + v * t_coast + v * (t - t2) - 0.5 * a * (t - t2) ** 2))
    return t, np.column_stack([x, 0 * t, 0.1 * x])


def zoh_file(t, acc):
    """Positions and velocities of a container driven exactly by held accelerations."""
    dt = np.diff(t)[:, None]
    vel = np.vstack([np.zeros(3), np.cumsum(acc[:-1] * dt, axis=0)])
    pos = np.vstack([np.zeros(3), np.cumsum(vel[:-1] * dt + 0.5 * dt * dt * acc[:-1], axis=0)])
    return pos, vel


def test_position_file_that_ends_at_the_stop_while_braking(glass):
    """The spline's acceleration is -2 m/s^2 at the last sample and steps to zero there; the
    linear model used to ramp it to zero over the last interval (1.07 deg below the truth)."""
    t, pos = bang_coast_bang(0.1, 0.248)
    cert = certify(Trajectory(t=t, position=pos), glass, None)
    ref = reference_maxima(glass.omega_n, glass.xi, pieces_from_positions(t, pos))
    assert cert.ends_at_rest
    assert_sound_and_tight(cert, ref)


@pytest.mark.parametrize("hold", ["linear", "zoh"])
def test_acceleration_on_the_last_rows(glass, hold):
    """Acceleration columns non-zero on the last rows (the container at rest after the last
    sample): both models see the same step to zero there (the linear one saw none of it)."""
    t = np.arange(0, 0.5001, 0.004)
    acc = np.zeros((t.size, 3))
    acc[-3:, 0] = 2.0
    acc[-3:, 2] = -1.0
    cert = certify(Trajectory(t=t, position=np.zeros((t.size, 3)), acceleration=acc, acc_hold=hold),
                   glass, None)
    ref = reference_maxima(glass.omega_n, glass.xi, pieces_from_samples(t, acc, hold))
    assert ref["linear"][0] > np.radians(0.3)
    assert_sound_and_tight(cert, ref)
    assert cert.linear.alpha_max == pytest.approx(cert.nonlinear.alpha_max, rel=0.02)


def test_swings_beyond_90_degrees_are_bounded_not_clipped():
    """A strong shove makes the nonlinear pendulum swing to 155 deg: certified above it and
    tight (the bound between points used to be 90 deg or 180 deg)."""
    model = LiquidModel(22.7, 0.05)
    t = np.arange(0, 0.6001, 0.004)
    acc = np.zeros((t.size, 3))
    acc[t < 0.1, 0], acc[(t >= 0.1) & (t < 0.2), 0] = 12.0, -12.0
    pos, vel = zoh_file(t, acc)
    traj = Trajectory(t=t, position=pos, velocity=vel, acceleration=acc, acc_hold="zoh")
    cert = certify(traj, model, None)
    ref = reference_maxima(model.omega_n, model.xi, pieces_from_samples(t, acc, "zoh"))
    assert np.degrees(ref["nonlinear"][0]) > 150
    assert_sound_and_tight(cert, ref, loose=1.005, names=("nonlinear",))


def test_long_exact_rest_before_the_move(glass):
    """30 s of exact rest, then a move: the spline's coefficients decay to subnormal numbers in
    the rest; this used to stop the nonlinear integrator (exit 2 on a valid file)."""
    t = np.arange(0, 32.0001, 0.004)
    s = np.clip((t - 30) / 1.5, 0, 1)
    pos = np.column_stack([0.3 * (10 * s**3 - 15 * s**4 + 6 * s**5), 0 * t, 0 * t])
    cert = certify(Trajectory(t=t, position=pos), glass, None)
    keep = t >= 29.0  # the reference from the rest just before the move (exactly at rest there)
    ref = reference_maxima(glass.omega_n, glass.xi, pieces_from_positions(t, pos)[int(np.argmax(keep)):])
    assert_sound_and_tight(cert, ref)


def _write(path, traj, **meta):
    write_trajectory(path, traj, {"omega_n": 22.7, "xi": 0.008, **meta})
    return path


def test_not_at_rest_at_the_end_exits_1_also_without_a_limit(tmp_path):
    t = np.arange(0, 1.0, 0.004)
    v = np.column_stack([0.2 * np.ones_like(t), 0 * t, 0 * t])
    p = _write(tmp_path / "moving.csv", Trajectory(t=t, position=v * t[:, None], velocity=v))
    res = invoke("verify", p, "--json")
    assert res.exit_code == 1, res.output
    r = json.loads(res.stdout)
    assert r["ends_at_rest"] is False and r["pass"] is False
    assert any("may still move" in w for w in r["warnings"])


def test_position_only_file_cut_while_moving_is_not_at_rest(tmp_path):
    t = np.arange(0, 1.0, 0.004)
    x = np.column_stack([0.3 * t, 0 * t, 0 * t])  # 0.3 m/s, no velocity columns
    p = _write(tmp_path / "cut.csv", Trajectory(t=t, position=x))
    res = invoke("verify", p, "--json", "--alpha-lim", "30")
    assert res.exit_code == 1, res.output
    assert json.loads(res.stdout)["ends_at_rest"] is False


def test_joint_velocities_decide_the_end_condition(tmp_path):
    """A joint file whose joint 6 still turns at 30 deg/s (the container on its axis does not
    move) does not end at rest."""
    t = np.arange(0, 1.0, 0.004)
    q = np.tile(np.radians([0, 20, 10, 0, 60, 0]), (t.size, 1))
    qd = np.zeros_like(q)
    q[:, 5] = np.radians(30) * t
    qd[:, 5] = np.radians(30)
    p = _write(tmp_path / "j.csv", Trajectory(t=t, q=q, qd=qd), robot="irb140", tool="0,0,0.1,180,0,0")
    res = invoke("verify", p, "--json")
    assert res.exit_code == 1, res.output
    r = json.loads(res.stdout)
    assert r["ends_at_rest"] is False and any("joint 6" in w for w in r["warnings"])


@pytest.mark.parametrize("xi", [0.0, 2e-4, 1.4e-3, 0.05])
@pytest.mark.parametrize("gap_frac", [0.0, 0.15, 0.25])
def test_after_rest_bound_of_elliptic_and_circular_swings(xi, gap_frac):
    """Two shoves, along x then along y a fraction of a period later: planar (0), elliptic (0.15)
    and nearly circular (0.25) free swings. The after-rest bound used to fall back on the energy
    bound (12-50 % above the truth for xi <= 1.4e-3); it is within 2 % now."""
    model = LiquidModel(22.7, xi)
    dt = 0.004
    t = np.arange(0, 0.5001, dt)
    acc = np.zeros((t.size, 3))
    k = round(gap_frac * model.period / dt)
    acc[0:10, 0], acc[10:20, 0] = 3.0, -3.0
    acc[k:k + 10, 1] += 3.0
    acc[k + 10:k + 20, 1] -= 3.0
    pos, vel = zoh_file(t, acc)
    cert = certify(Trajectory(t=t, position=pos, velocity=vel, acceleration=acc, acc_hold="zoh"),
                   model, None)
    ref = reference_maxima(model.omega_n, model.xi, pieces_from_samples(t, acc, "zoh"))
    assert cert.ends_at_rest
    assert_sound_and_tight(cert, ref)


def _whirl(trial=48):
    """Sparse (100 ms) held random accelerations of 3-15 m/s^2 with a vertical component: the
    nonlinear pendulum whirls near the horizontal (draw ``trial`` of a seeded generator)."""
    rng = np.random.default_rng(0)
    t = np.arange(0, 0.8001, 0.1)
    for _ in range(trial + 1):
        acc = np.zeros((t.size, 3))
        acc[:-3, :2] = rng.normal(size=(t.size - 3, 2)) * rng.uniform(3, 15)
        acc[:-3, 2] = rng.uniform(-9, 0)
    return t, acc


def test_a_whirl_near_the_horizontal_sparse_points():
    """Sparse held accelerations whirl the pendulum past 90 deg for all time (xi = 0): above the
    truth during the motion and after it, at only 8 points per period."""
    model = LiquidModel(10.0, 0.0)
    t, acc = _whirl()
    pos, vel = zoh_file(t, acc)
    traj = Trajectory(t=t, position=pos, velocity=0 * vel, acceleration=acc, acc_hold="zoh")
    cert = certify(traj, model, None, points_per_period=8)
    pieces = pieces_from_samples(t, acc, "zoh")
    ref = reference_maxima(model.omega_n, model.xi, pieces)
    during = reference_maxima(model.omega_n, model.xi, [p for p in pieces if p.t1 <= cert.motion_end + 1e-9],
                              max_tail_periods=0, min_tail_periods=0)
    assert np.degrees(ref["nonlinear"][0]) > 100
    assert cert.nonlinear.alpha_max >= ref["nonlinear"][0] - BELOW_TOL
    assert cert.nonlinear.during_bound >= during["nonlinear"][0] - BELOW_TOL


def test_angle_bound_between_points_beyond_90_degrees():
    """n(t) on a great circle, at 89.95 deg at both ends of an interval and 90.05 deg in its
    middle: the bound must cover the middle (arcsin of a clipped sine gave 90 deg)."""
    from slosh_cli.core.liquid.bounds import angle_between_samples_bound

    h = 0.005
    top, c = np.radians(90.05), np.radians(0.1) / (h / 2) ** 2  # theta = top - c (t - h/2)^2

    def state(tt):
        th, thd, thdd = top - c * (tt - h / 2) ** 2, -2 * c * (tt - h / 2), -2 * c
        n = np.array([np.sin(th), 0, np.cos(th)])
        ndd = np.array([np.cos(th) * thdd - np.sin(th) * thd**2, 0, -np.sin(th) * thdd - np.cos(th) * thd**2])
        return n, ndd

    (n0, a0), (n1, a1) = state(0.0), state(h)
    upper, _margin = angle_between_samples_bound(np.array([n0, n1]), np.array([a0, a1]), np.array([0.0, h]))
    assert np.degrees(upper[0]) >= 90.05
    assert np.degrees(upper[0]) <= 90.05 + 0.2  # not a blanket 180 deg either


@pytest.mark.parametrize("h_rel", [0.0, 1e-19, 1e-9, 1e-3, 0.5, 1.0])
def test_turning_angle_at_small_angles_and_nearly_planar_swings(glass, h_rel):
    """A small elliptic swing theta(t) ~ (A cos wt, B sin wt), B = h_rel A: the turning angle of
    its state is A (small-angle limit), also when h is at rounding level (it used to round
    1 + k - 1 to 0 and report 180 deg)."""
    from slosh_cli.core.liquid.bounds import nonlinear_after_rest_bound

    a = np.radians(0.5)
    w = glass.omega_n
    n = np.array([np.sin(a), 0.0, np.cos(a)])
    ndot = np.array([0.0, h_rel * a * w, 0.0])  # at the end of the major axis
    bound = nonlinear_after_rest_bound(glass, n, ndot)
    assert a - 1e-12 <= bound <= a * (1 + 1e-4)


@pytest.mark.parametrize("rate_hz, speed, mm", [(250, 0.05, False), (100, 0.15, True),
                                                (250, 0.0025, False)])
def test_a_container_still_moving_at_the_end_is_never_at_rest(tmp_path, rate_hz, speed, mm):
    """Positions-only files moving at constant speed up to their last sample, printed on a grid
    as coarse as the motion's step (0.2 mm at 250 Hz; whole mm at 100 Hz): the rounding of such
    a grid was once added to the rest threshold (speed <= 1 mm/s + error), which let 0.05 and
    0.15 m/s pass as rest. The estimate plus its error must be below it."""
    from conftest import invoke

    t = np.arange(301) / rate_hz
    x = 0.4 + speed * t
    p = tmp_path / "moving.csv"
    if mm:
        rows = [f"{ti:.2f},{round(1000 * xi)},0,400" for ti, xi in zip(t, x)]
        p.write_text("t_s,x_mm,y_mm,z_mm\n" + "\n".join(rows) + "\n")
    else:
        rows = [f"{ti:.3f},{xi:.9f},0.000000000,0.400000000" for ti, xi in zip(t, x)]
        p.write_text("t_s,x_m,y_m,z_m\n" + "\n".join(rows) + "\n")
    res = invoke("verify", p, "--omega-n", 22.7, "--xi", 0.008, "--alpha-lim", 60)
    assert res.exit_code == 1, res.output
    assert "NOT at rest" in res.stdout and "may still move" in res.stderr


def test_a_hold_printed_to_the_micrometre_is_at_rest(tmp_path):
    """The other side: positions printed to 1 um at 100 Hz that stop and hold are at rest (the
    last three samples' rounding allows 0.2 mm/s). Coarser digits cannot show a rest at this
    rate (README, "verify": velocity columns or finer digits)."""
    from conftest import invoke

    t = np.arange(0, 4.0, 0.01)
    s = np.clip(t / 1.5, 0, 1)
    x = 0.4 + 0.3 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    rows = [f"{ti:.2f},{xi:.6f},0,0.4" for ti, xi in zip(t, x)]
    p = tmp_path / "held.csv"
    p.write_text("t_s,x_m,y_m,z_m\n" + "\n".join(rows) + "\n")
    res = invoke("verify", p, "--omega-n", 22.7, "--xi", 0.008)
    assert res.exit_code == 0, res.output
    assert "container at rest after it" in res.stdout


@pytest.mark.parametrize("case", ["late_start", "aliased"])
def test_a_motion_only_the_last_samples_show_is_not_rest(tmp_path, case):
    """A long rest that starts to move in its last 4 samples (0.02 m/s at the end), or a 2 mm
    oscillation whose period is 32 samples (22 mm/s at the end): a longer stride's parabola
    sees a rest in both; only the last samples can say (an earlier version took the smallest
    bound over strides and certified both)."""
    from conftest import invoke

    h, n = 0.01, 300
    t = np.arange(n) * h
    if case == "late_start":
        s = np.clip(t - t[n - 5], 0, None)
        x = 0.5 * 0.5 * s**2
    else:
        x = 0.002 * np.sin(2 * np.pi * t / (32 * h))
    rows = [f"{ti:.2f},{xi:.9f},0,0.4" for ti, xi in zip(t, x)]
    p = tmp_path / "late.csv"
    p.write_text("t_s,x_m,y_m,z_m\n" + "\n".join(rows) + "\n")
    res = invoke("verify", p, "--omega-n", 22.7, "--xi", 0.008, "--alpha-lim", 60)
    assert res.exit_code == 1, res.output
    assert "NOT at rest" in res.stdout


def test_a_heading_still_turning_at_the_end_is_not_rest(tmp_path):
    """A yaw column turning at 0.015 rad/s up to its last sample (positions still): the heading
    was left out of the rest check, and the file was certified at rest."""
    from conftest import invoke

    t = np.arange(300) * 0.01
    yaw = np.degrees(np.where(t > 2.9, 0.015 * (t - 2.9), 0.0))
    rows = [f"{ti:.2f},0.4,0,0.4,{y:.9f}" for ti, y in zip(t, yaw)]
    p = tmp_path / "yaw.csv"
    p.write_text("t_s,x_m,y_m,z_m,yaw_deg\n" + "\n".join(rows) + "\n")
    res = invoke("verify", p, "--omega-n", 22.7, "--xi", 0.008, "--alpha-lim", 60)
    assert res.exit_code == 1, res.output
    assert "NOT at rest" in res.stdout and "turn about the vertical" in res.stderr


@pytest.mark.parametrize("columns", ["velocity", "positions"])
def test_a_log_that_starts_mid_motion_is_not_certified(tmp_path, columns):
    """The models start with the liquid at rest, which only a container at rest at the first
    sample can be taken to have: the sample file cut 0.4 s into its motion (0.3-0.6 m/s) is not
    certified (it passed, with a warning, before: its liquid may already slosh)."""
    from slosh_cli.io.traj_csv import read_trajectory

    full = read_trajectory("data/sample_traj.csv").traj
    k = int(np.searchsorted(full.t, 0.4))
    vel = full.velocity[k:] if columns == "velocity" else None
    cut = Trajectory(t=full.t[k:] - full.t[k], position=full.position[k:], velocity=vel)
    assert np.linalg.norm(full.velocity[k]) > 0.1
    res = invoke("verify", _write(tmp_path / "cut.csv", cut), "--json", "--alpha-lim", "45")
    assert res.exit_code == 1, res.output
    r = json.loads(res.stdout)
    assert r["starts_at_rest"] is False and r["pass"] is False and r["ends_at_rest"] is True
    assert any("first sample" in w and "nothing is certified" in w for w in r["warnings"])
    text = invoke("verify", tmp_path / "cut.csv", "--alpha-lim", "45")
    assert "does not start at rest" in text.stdout
    box = invoke("verify", tmp_path / "cut.csv", "--alpha-lim", "45", "--json",
                 "--omega-n", "22:23.4", "--xi", "0.007:0.009")
    assert box.exit_code == 1 and json.loads(box.stdout)["robust"]["pass"] is False
    whole = json.loads(invoke("verify", "data/sample_traj.csv", "--json").stdout)
    assert whole["starts_at_rest"] is True and whole["pass"] is True


@pytest.mark.parametrize("step_m", [3e-12, 1e-10, 1e-7])
def test_tiny_swings_are_bounded_not_rounded_to_zero(step_m):
    """A step of picometres to 0.1 um, then a sparse hold: the swing is 3e-9 to 3e-6 rad. Its
    1 - cos is below float64's resolution of n_z at the smallest, and the nonlinear bound was
    9e-18 deg (the bound by n_z, fed an n_z'' that is all rounding there) or 0.04 % below the
    truth. At these angles both models are the linear one to 1e-12 relative: the reference's
    linear maximum is the truth for both."""
    glass = LiquidModel(omega_n=22.708, xi=0.0073)
    t = np.array([0.0, 0.001, 0.002, 10.0, 20.0, 30.0])
    pos = np.zeros((t.size, 3))
    pos[1:, 0] = step_m
    cert = certify(Trajectory(t=t, position=pos), glass, None)
    truth = reference_maxima(glass.omega_n, glass.xi, pieces_from_positions(t, pos))["linear"][0]
    for name in ("linear", "nonlinear"):
        ours = cert.models[name].alpha_max
        assert truth <= ours <= LOOSE * truth, (name, ours, truth)


@pytest.mark.parametrize("rate_hz, dur", [(250, 0.5), (1000, 0.3), (50, 1.0)])
def test_a_move_that_starts_on_its_first_sample_starts_still(tmp_path, rate_hz, dur):
    """Positions only, a minimum-jerk move from its first sample (v = a = 0 there, jerk up to
    ~60 / dur^3): still at the start. With the end's bound (third difference included) it was
    refused at 250 Hz (1.45 mm/s against 1 mm/s; review of the start rule)."""
    t = np.arange(0, dur + 1.0, 1.0 / rate_hz)
    s = np.clip(t / dur, 0, 1)
    x = 0.3 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    p = _write(tmp_path / "mj.csv", Trajectory(t=t, position=np.column_stack([x, 0 * t, 0 * t])))
    r = json.loads(invoke("verify", p, "--json").stdout)
    assert r["starts_at_rest"] is True and r["ends_at_rest"] is True, r["warnings"]
