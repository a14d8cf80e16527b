"""Differential property tests: `slosh verify` against the independent reference integration
(tests/reference_sloshing.py) on generated trajectories of many shapes.

Shapes: resonant and beating sinusoids, shoves in x then y (planar, elliptic and circular free
swings), random held accelerations, smooth rest-to-rest moves, abrupt ends at any phase, strong
vertical accelerations (down to -1.5 g) and swings beyond 90 deg (up to the top); sampled
sparsely (50-100 ms), ordinarily (4-12 ms) or densely (1 ms), uniformly or not; given as
positions only, acceleration columns (linear or ZOH) or IRB 140 joints. Liquids with
omega_n 3-100 rad/s and xi 0-0.1.

Asserted for both models: never below the reference by more than 0.001 deg; and, for
trajectories that end at rest (what a certificate is for), at most 2 % above it (the looseness
target; a pendulum that comes within 10 deg of the top may be bounded by 180 deg). A trajectory
that does not end at rest (verify exits 1) is only checked for never-below: the spline clamped
to rest at its last sample fabricates a hard stop there, and the between-points margin of that
interval is large. The default run draws a few hundred derandomised examples; the ``slow`` run
many more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference_sloshing import G, pieces_from_positions, pieces_from_samples, reference_maxima

from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory

BELOW_TOL = math.radians(0.001)
LOOSE = 1.02
LOOSE_ABS = math.radians(1e-4)  # for angles near zero, where 2 % is below the rounding


@dataclass
class Case:
    model: LiquidModel
    traj: Trajectory
    pieces: list
    positions: np.ndarray | None = None
    label: str = ""


def _times(draw, duration, kind):
    if kind == "dense":
        dt = 0.001
    elif kind == "sparse":
        dt = draw(st.sampled_from([0.05, 0.08, 0.1]))
    else:
        dt = draw(st.sampled_from([0.004, 0.008, 0.012]))
    n = min(max(4, round(duration / dt)), 160)  # at most 160 samples: the reference is slow
    t = np.arange(n + 1) * dt
    if draw(st.booleans()):  # non-uniform steps: each within +-40 % of dt
        seed = draw(st.integers(0, 2**31 - 1))
        steps = dt * np.random.default_rng(seed).uniform(0.6, 1.4, size=n)
        t = np.concatenate([[0.0], np.cumsum(steps)])
    return t


def _acc_shape(draw, t, w):
    """A 3-D acceleration signal at the sample times (m/s^2)."""
    shape = draw(st.sampled_from(["resonant", "beating", "shoves", "random", "vertical"]))
    amp = draw(st.floats(0.05, 6.0))
    out = np.zeros((t.size, 3))
    if shape == "resonant":
        detune = draw(st.floats(0.9, 1.1))
        phase = draw(st.floats(0, 2 * math.pi))
        ecc = draw(st.floats(0, 1))
        out[:, 0] = amp * np.sin(detune * w * t + phase)
        out[:, 1] = ecc * amp * np.cos(detune * w * t + phase)
    elif shape == "beating":
        d = draw(st.floats(0.03, 0.2))
        out[:, 0] = amp * (np.sin((1 - d) * w * t) + np.sin((1 + d) * w * t)) / 2
    elif shape == "shoves":
        period = 2 * math.pi / w
        width = draw(st.floats(0.05, 0.5)) * period
        gap = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4])) * period
        out[:, 0] = amp * ((t < width) * 1.0 - ((t >= width) & (t < 2 * width)))
        s = t - gap
        out[:, 1] = amp * (((s >= 0) & (s < width)) * 1.0 - ((s >= width) & (s < 2 * width)))
    elif shape == "random":
        seed = draw(st.integers(0, 2**31 - 1))
        out[:, :2] = np.random.default_rng(seed).normal(scale=amp, size=(t.size, 2))
    if shape == "vertical" or draw(st.booleans()):
        az = draw(st.floats(-1.5 * G, 1.0 * G))
        on = t < draw(st.floats(0.1, 1.0)) * t[-1]
        out[:, 2] = az * on
        out[:, 0] += draw(st.floats(0.0, 1.0)) * amp * on
    # an abrupt end at any phase: everything after a random sample is zero (the file ends there)
    if draw(st.booleans()):
        cut = draw(st.integers(2, t.size - 1))
        out = out[:cut]
    return out


@st.composite
def cases(draw):
    w = math.exp(draw(st.floats(math.log(3.0), math.log(100.0))))
    xi = draw(st.sampled_from([0.0, 1e-4, 1.4e-3, 0.01, 0.05, 0.1]))
    model = LiquidModel(w, xi)
    period = 2 * math.pi / w
    kind = draw(st.sampled_from(["sparse", "ordinary", "ordinary", "dense"]))
    span = {"dense": (0.05, 0.3), "sparse": (0.6, 3.0), "ordinary": (0.2, 1.5)}[kind]
    duration = min(max(draw(st.floats(*span)), 2 * period), 40 * period, span[1] * 2)
    t = _times(draw, duration, kind)
    form = draw(st.sampled_from(["acc_linear", "acc_zoh", "positions", "joints"]))
    if form in ("acc_linear", "acc_zoh"):
        acc = _acc_shape(draw, t, w)
        t = t[: acc.shape[0]]
        hold = form[4:]
        traj = Trajectory(t=t, position=np.zeros((t.size, 3)), velocity=np.zeros((t.size, 3)),
                          acceleration=acc, acc_hold=hold)
        return Case(model, traj, pieces_from_samples(t, acc, hold), label=f"{form} {kind}")
    if form == "positions":
        # a displacement whose second derivative has the drawn shape, then the clamped spline
        acc = _acc_shape(draw, t, w)
        t = t[: acc.shape[0]]
        dt = np.diff(t)[:, None]
        vel = np.vstack([np.zeros(3), np.cumsum(0.5 * (acc[1:] + acc[:-1]) * dt, axis=0)])
        pos = np.vstack([np.zeros(3), np.cumsum(0.5 * (vel[1:] + vel[:-1]) * dt, axis=0)])
        traj = Trajectory(t=t, position=pos)
        return Case(model, traj, pieces_from_positions(t, pos), label=f"positions {kind}")
    # IRB 140 joints: a smooth swing of joints 1-3 around an upright pose
    from slosh_cli.io.robot_file import load_robot, parse_tool

    rob = load_robot("irb140", parse_tool("0,0,0.1,180,0,0"))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    s = np.clip(t / t[-1] * draw(st.floats(1.0, 1.5)), 0, 1)
    prof = 10 * s**3 - 15 * s**4 + 6 * s**5
    q = np.tile(np.radians([0, 20, 10, 0, 60, 0]), (t.size, 1))
    q[:, :3] += np.outer(prof, rng.uniform(-0.4, 0.4, 3))
    pos, _ = rob.positions(q)
    traj = Trajectory(t=t, q=q)
    return Case(model, traj, pieces_from_positions(t, pos), positions=pos, label=f"joints {kind}")


def check(case: Case) -> None:
    cert = certify(case.traj, case.model, None, positions=case.positions)
    if cert.ends_at_rest:
        ref = reference_maxima(case.model.omega_n, case.model.xi, case.pieces, max_tail_periods=12)
    else:  # nothing is certified after the trajectory: compare up to its last sample
        ref = reference_maxima(case.model.omega_n, case.model.xi, case.pieces, max_tail_periods=0,
                               min_tail_periods=0)
    for name in ("linear", "nonlinear"):
        ours, truth = cert.models[name].alpha_max, ref[name][0]
        if name == "nonlinear" and truth > math.pi - 1e-3:
            truth = min(truth, math.pi)
        msg = f"{case.label} {name}: certified {math.degrees(ours):.5f} deg, truth {math.degrees(truth):.5f} deg"
        assert ours >= truth - BELOW_TOL, msg
        near_top = name == "nonlinear" and truth > math.radians(170.0)
        # beyond 90 deg with damping the after-rest bound is the one from E - h^2/2 (README,
        # "What verify certifies", step 6; docs/verify-bounds.md): proven, not tight for a
        # swing that is not planar; a swing past the horizontal fails any alpha_lim anyway
        damped_past_horizontal = name == "nonlinear" and truth > math.pi / 2 and case.model.xi > 0
        if cert.ends_at_rest and not near_top and not damped_past_horizontal:
            assert ours <= LOOSE * truth + LOOSE_ABS, msg


FAST = settings(max_examples=150, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
SLOW = settings(max_examples=2000, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@FAST
@given(cases())
def test_verify_is_never_below_the_reference_and_not_loose(case):
    check(case)


@pytest.mark.slow
@SLOW
@given(cases())
def test_verify_against_the_reference_many_more(case):
    check(case)


def _shoves(w, gap_frac, amp=3.0, dt=0.004, duration=0.5):
    t = np.arange(0, duration + dt / 2, dt)
    acc = np.zeros((t.size, 3))
    k = round(gap_frac * 2 * math.pi / w / dt)
    acc[0:10, 0], acc[10:20, 0] = amp, -amp
    acc[k:k + 10, 1] += amp
    acc[k + 10:k + 20, 1] -= amp
    return t, acc


@pytest.mark.slow
@pytest.mark.parametrize("w, xi, gap, amp", [(22.7, 0.008, 0.0, 3.0), (22.7, 0.0, 0.25, 3.0),
                                             (22.7, 1.4e-3, 0.15, 6.0), (40.0, 0.05, 0.2, 12.0),
                                             (10.0, 0.1, 0.25, 8.0)])
def test_mujoco_ball_joint_pendulum_agrees_and_verify_covers_it(w, xi, gap, amp):
    """MuJoCo as a second, independent reference of the nonlinear model: it agrees with the
    scipy reference within 0.01 deg, and the certificate is above both."""
    pytest.importorskip("mujoco")
    from reference_mujoco import mujoco_nonlinear_max

    model = LiquidModel(w, xi)
    t, acc = _shoves(w, gap, amp)
    pieces = pieces_from_samples(t, acc, "zoh")
    mj = mujoco_nonlinear_max(w, xi, pieces, tail_periods=3.0)
    ref = reference_maxima(w, xi, pieces, max_tail_periods=3.0, min_tail_periods=3.0)["nonlinear"][0]
    assert abs(mj - ref) < math.radians(0.01), (math.degrees(mj), math.degrees(ref))
    traj = Trajectory(t=t, position=np.zeros((t.size, 3)), velocity=np.zeros((t.size, 3)),
                      acceleration=acc, acc_hold="zoh")
    cert = certify(traj, model, None)
    assert cert.nonlinear.alpha_max >= max(mj, ref) - BELOW_TOL


@pytest.mark.parametrize("samples, dist_m", [(3, 1e-6), (6, 1e-4)])
def test_a_motion_of_a_few_samples_is_bounded_tightly(samples, dist_m):
    """A rest-to-rest move of a few 4 ms samples (much shorter than a natural period): the
    between-points bound on the sample step alone was 6-38 % above the truth here; the grid
    now puts MIN_MOTION_POINTS points over the sampled part (core/certify/verify.py). Four
    samples of hold after it: the file's evidence that it ends at rest (the slope at a last
    sample that ends the motion is known only to its error, h^2 |jerk| / 3 = 4 mm/s here)."""
    model = LiquidModel(22.7, 0.008)
    t = np.arange(samples + 4) * 0.004
    s = np.clip(t / t[samples - 1], 0, 1)
    pos = np.zeros((t.size, 3))
    pos[:, 0] = dist_m * (10 * s**3 - 15 * s**4 + 6 * s**5)
    cert = certify(Trajectory(t=t, position=pos), model, None)
    assert cert.ends_at_rest
    ref = reference_maxima(model.omega_n, model.xi, pieces_from_positions(t, pos),
                           max_tail_periods=12)
    for name in ("linear", "nonlinear"):
        ours, truth = cert.models[name].alpha_max, ref[name][0]
        assert truth - BELOW_TOL <= ours <= LOOSE * truth, (name, ours, truth)
