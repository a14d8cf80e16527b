"""ZV/ZVD shapers: impulses sum to one and cancel the liquid mode under the linear model."""

import numpy as np
import pytest

from slosh_cli.core.baselines.shaping import (
    Shaper,
    residual_vibration,
    shape_signal,
    shape_trajectory,
    zv,
    zvd,
)
from slosh_cli.core.liquid.cone import free_response_coefficients
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError

DT = 1e-3
XI = 0.02
# a mode whose half damped period is exactly 140 samples, so the impulses fall on samples
OMEGA_D = np.pi / (140 * DT)
EXACT = LiquidModel(OMEGA_D / np.sqrt(1 - XI**2), XI)
GLASS = LiquidModel(22.7, 0.008)


def _free_max(model, state):
    c = free_response_coefficients(model, state[0], state[1])
    return float(np.linalg.svd(c, compute_uv=False)[0])


@pytest.mark.parametrize("make", [zv, zvd])
def test_impulses_sum_to_one_and_are_positive(make):
    for model in (EXACT, GLASS, LiquidModel(10.0, 0.0)):
        s = make(model)
        assert sum(s.amplitudes) == pytest.approx(1.0, abs=1e-15)
        assert all(a > 0 for a in s.amplitudes)
        assert s.times[0] == 0.0
        assert residual_vibration(s, model) < 1e-12


def test_durations():
    assert zv(GLASS).duration == pytest.approx(np.pi / GLASS.omega_d)
    assert zvd(GLASS).duration == pytest.approx(2 * np.pi / GLASS.omega_d)


@pytest.mark.parametrize("make", [zv, zvd])
def test_shaped_acceleration_step_leaves_no_residual_vibration(make):
    shaper = make(EXACT)
    t = np.arange(0, 1.0, DT)
    step = np.zeros((t.size, 2))
    step[t >= 0.05] = [3.0, -2.0]          # an acceleration step (m/s^2), x and y
    t_out, shaped = shape_signal(shaper, t, step)
    shaped_states = simulate_linear(EXACT, t_out, shaped, hold="zoh")
    raw_states = simulate_linear(EXACT, t, step, hold="zoh")
    steady = np.array([3.0, -2.0]) / EXACT.g
    after = t_out >= 0.05 + shaper.duration
    shaped_res = np.max(np.linalg.norm(shaped_states[after, 0, :] - steady, axis=1))
    raw_res = np.max(np.linalg.norm(raw_states[t >= 0.05 + shaper.duration, 0, :] - steady, axis=1))
    assert raw_res > 0.5 * np.linalg.norm(steady)
    assert shaped_res < 1e-9 * np.linalg.norm(steady)


@pytest.mark.parametrize("make", [zv, zvd])
def test_shaped_rest_to_rest_move_ends_without_oscillation(make):
    """A bang-bang move: unshaped it leaves the liquid sloshing; shaped, it does not."""
    model = GLASS                       # impulses between samples: linear interpolation
    shaper = make(model)
    t = np.arange(0, 0.6 + DT / 2, DT)
    acc = np.zeros((t.size, 2))
    acc[(t >= 0.05) & (t < 0.25)] = [4.0, 0.0]   # zero at both ends (held outside)
    acc[(t >= 0.25) & (t < 0.45)] = [-4.0, 0.0]
    t_out, shaped = shape_signal(shaper, t, acc)
    raw = simulate_linear(model, t, acc, hold="zoh")[-1]
    res = simulate_linear(model, t_out, shaped, hold="linear")[-1]
    # the delayed copies are linearly interpolated between the 1 ms samples: measured 3e-5
    assert _free_max(model, res) < 1e-3 * _free_max(model, raw)
    assert _free_max(model, raw) > np.radians(2.0)


def test_zvd_is_more_robust_to_frequency_error_than_zv():
    for err in (0.9, 1.1):
        wrong = LiquidModel(GLASS.omega_n * err, GLASS.xi)
        v_zv = residual_vibration(zv(GLASS), wrong)
        v_zvd = residual_vibration(zvd(GLASS), wrong)
        assert v_zvd < v_zv < 0.2
        assert v_zvd < 0.03


def test_shaped_trajectory_keeps_limits_and_endpoints():
    t = np.arange(0, 1.0, 0.004)
    s = np.clip(t / 0.8, 0, 1)
    pos = np.outer(3 * s**2 - 2 * s**3, [0.0, -0.5, 0.1]) + [0.45, 0.25, 0.4]
    vel = np.gradient(pos, t, axis=0)
    acc = np.gradient(vel, t, axis=0)
    ref = Trajectory(t=t, position=pos, velocity=vel, acceleration=acc, yaw=np.zeros(t.size))
    out = shape_trajectory(zvd(GLASS), ref)
    assert out.duration == pytest.approx(ref.duration + np.ceil(zvd(GLASS).duration / 0.004) * 0.004)
    np.testing.assert_allclose(out.position[0], pos[0])
    np.testing.assert_allclose(out.position[-1], pos[-1])
    assert np.all(np.abs(out.velocity).max(axis=0) <= np.abs(vel).max(axis=0) + 1e-12)
    assert np.all(np.abs(out.acceleration).max(axis=0) <= np.abs(acc).max(axis=0) + 1e-12)


def test_invalid_shapers_are_rejected():
    with pytest.raises(ModelError):
        Shaper((0.0, 0.1), (0.6, 0.6))
    with pytest.raises(ModelError):
        Shaper((0.1, 0.2), (0.5, 0.5))
    with pytest.raises(ModelError):
        Shaper((0.0, 0.1), (1.2, -0.2))
    with pytest.raises(ModelError):
        shape_signal(zv(GLASS), np.array([0.0, 0.1, 0.3]), np.zeros(3))
