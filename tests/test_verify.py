"""The certificate: it bounds what the models do, for all time, and is tight."""

import numpy as np
import pytest

from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import simulate_linear
from slosh_cli.core.trajectory import Trajectory


def smooth_move(dist=0.4, duration=1.2, dt=0.004, rest=0.5):
    """A rest-to-rest minimum-jerk move along x then y (C2), followed by rest."""
    t = np.arange(0.0, duration + rest + dt / 2, dt)
    s = np.clip(t / duration, 0, 1)
    prof = 10 * s**3 - 15 * s**4 + 6 * s**5
    pos = np.column_stack([dist * prof, 0.5 * dist * prof**2, 0.3 + 0.05 * prof])
    return Trajectory(t=t, position=pos)


def test_constant_velocity_does_not_slosh(glass):
    t = np.arange(0, 2.0, 0.004)
    v = np.array([0.3, -0.2, 0.1])
    traj = Trajectory(t=t, position=np.outer(t, v), velocity=np.tile(v, (t.size, 1)))
    cert = certify(traj, glass, np.radians(10))
    assert cert.linear.during_bound < 1e-12
    assert cert.nonlinear.during_bound < 1e-9
    # it never stops, so nothing is certified after it
    assert not cert.ends_at_rest and cert.passed is False
    assert any("may still move" in w for w in cert.warnings)


def test_bound_is_above_a_dense_resimulation_and_tight(glass):
    traj = smooth_move()
    cert = certify(traj, glass, None, points_per_period=20)
    dense = certify(traj, glass, None, points_per_period=2000)
    for name in ("linear", "nonlinear"):
        ours, ref = cert.models[name], dense.models[name]
        assert ours.alpha_max >= np.max(ref.alpha) - 1e-12, name
        assert ours.alpha_max <= 1.02 * np.max(ref.alpha), name   # and not loose
        assert ours.margin > 0


def test_after_rest_bound_covers_a_long_tail(glass):
    traj = smooth_move(rest=0.0)
    cert = certify(traj, glass, None)
    long = smooth_move(rest=20.0)
    tail = certify(long, glass, None, after_periods=0.0)
    mask = tail.linear.t >= cert.motion_end
    assert np.max(tail.linear.alpha[mask]) <= cert.linear.after_bound + 1e-12
    assert np.max(tail.nonlinear.alpha[mask]) <= cert.nonlinear.after_bound + 1e-9
    assert cert.linear.after_bound < 1.05 * np.max(tail.linear.alpha[mask])


def test_nonlinear_after_rest_bound_is_tight_for_an_elliptic_swing(glass):
    """A move in x, then y (the swing left is elliptic, not planar). The energy bound at the last
    sample is loose there (the kinetic energy never vanishes at the largest angle); the
    turning-angle bound from the same state is not, and the certificate is above a 20 s free
    simulation and within 0.5 % of it."""
    from scipy.interpolate import PPoly

    from slosh_cli.core.liquid.bounds import nonlinear_after_rest_bound, nonlinear_energy_bound
    from slosh_cli.core.liquid.nonlinear import simulate_nonlinear

    dt, m = 0.004, 100  # 0.4 s; the motion ends at 0.148 s
    acc = np.zeros((m + 1, 3))
    # two pulses a quarter of the period (69 ms) apart: a nearly circular swing
    acc[0:10, 0], acc[10:20, 0] = 1.0, -1.0
    acc[17:27, 1], acc[27:37, 1] = 1.0, -1.0
    t = np.arange(m + 1) * dt
    vel = np.vstack([np.zeros(3), np.cumsum(acc[:-1] * dt, axis=0)])
    pos = np.vstack([np.zeros(3), np.cumsum(vel[:-1] * dt + 0.5 * dt * dt * acc[:-1], axis=0)])
    traj = Trajectory(t=t, position=pos, velocity=vel, acceleration=acc, acc_hold="zoh")
    cert = certify(traj, glass, None)
    assert cert.ends_at_rest
    t_end = t[-1] + 20.0
    ppoly = PPoly(np.vstack([acc[:-1], np.zeros((1, 3))])[None], np.append(t, t_end))
    grid = np.concatenate([t, np.arange(t[-1] + 0.001, t_end, 0.001)])
    y = simulate_nonlinear(glass, ppoly, grid)
    alpha = np.arccos(np.clip(y[:, 2] / np.linalg.norm(y[:, :3], axis=1), -1.0, 1.0))
    k = 37  # the last held acceleration ends here: the free swing starts
    free_max = float(np.max(alpha[k:]))
    energy_at_last = nonlinear_energy_bound(glass, y[k, :3], y[k, 3:])
    assert energy_at_last > 1.02 * free_max  # the energy bound at the last sample: loose here
    turning = nonlinear_after_rest_bound(glass, y[k, :3], y[k, 3:])
    assert free_max - 1e-9 <= turning <= 1.02 * free_max  # above it by the damping before the peak
    assert free_max - 1e-6 <= cert.nonlinear.after_bound <= 1.005 * free_max


def test_models_agree_at_small_amplitude_and_limit_decides(glass):
    traj = smooth_move(dist=0.05, duration=1.5)
    cert = certify(traj, glass, np.radians(5))
    assert cert.passed is True
    lin, nl = cert.linear.alpha_max, cert.nonlinear.alpha_max
    assert abs(lin - nl) < 0.02 * lin
    assert certify(traj, glass, 0.5 * min(lin, nl)).passed is False


def test_zoh_accelerations_are_simulated_exactly(glass):
    dt = 0.004
    t = np.arange(0, 1.0, dt)
    acc = np.zeros((t.size, 3))
    acc[(t > 0.1) & (t < 0.3), 0] = 2.0
    acc[(t > 0.3) & (t < 0.5), 0] = -2.0
    vel = np.vstack([[0, 0, 0], np.cumsum(acc[:-1] * dt, axis=0)])
    pos = np.vstack([[0, 0, 0], np.cumsum(vel[:-1] * dt + 0.5 * acc[:-1] * dt**2, axis=0)])
    traj = Trajectory(t=t, position=pos, velocity=vel, acceleration=acc, acc_hold="zoh")
    cert = certify(traj, glass, None, points_per_period=8)
    direct = simulate_linear(glass, t, acc[:, :2], hold="zoh")[:, 0, :]
    on_samples = np.isin(np.round(cert.linear.t, 9), np.round(t, 9))
    assert np.allclose(cert.linear.alpha[on_samples][: t.size], np.linalg.norm(direct, axis=1), atol=1e-12)


def test_tilted_container_is_certified_relative_to_its_axis(glass):
    traj = smooth_move()
    rot = np.tile(np.eye(3), (traj.n, 1, 1))
    a = np.radians(5.0)
    rot[:, :, :] = [[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]
    cert = certify(traj, glass, None, rotations=rot)
    upright = certify(traj, glass, None)
    assert cert.max_tilt == pytest.approx(a) and cert.relative and not cert.warnings
    # alpha_rel = angle(n, z_c) is within the tilt of the angle from the vertical (triangle
    # inequality on the sphere), and the liquid at rest at the end reads the tilt
    for name in ("linear", "nonlinear"):
        assert abs(cert.models[name].alpha_max - upright.models[name].alpha_max) <= a + 1e-9
        assert cert.models[name].alpha_max >= a - 1e-12
