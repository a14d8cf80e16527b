"""The virtual-quadrotor baseline (core/baselines/gsft.py, after Arrizabalaga et al., ICRA 2024):
its polynomial, time law and orientation against closed forms and the certificate."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import null_space

from slosh_cli.core.baselines import gsft
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import G, LiquidModel
from slosh_cli.core.paths import TaskLimits, Waypoint

ROOT = Path(__file__).resolve().parents[1]
LIMITS = TaskLimits(velocity=np.array([1.0, 1.0, 1.0, 1.5]),
                    acceleration=np.array([5.0, 5.0, 5.0, 6.0]),
                    jerk=np.array([100.0, 100.0, 100.0, 50.0]))
POINTS = np.array([[0.0, 0.0, 0.4], [0.1, 0.05, 0.4], [0.2, 0.0, 0.45], [0.25, -0.1, 0.4]])


def test_one_piece_is_the_degree_9_smoothstep():
    """Rest to rest with velocity, acceleration, jerk and snap zero at both ends: the unique
    degree-9 polynomial 126u^5 - 420u^6 + 540u^7 - 315u^8 + 70u^9."""
    p0, p1 = np.array([0.1, 0.2, 0.3]), np.array([0.5, -0.2, 0.4])
    seg = gsft.flat_segment(np.vstack([p0, p1]))
    u = np.linspace(0, 1, 101)
    s = 126 * u**5 - 420 * u**6 + 540 * u**7 - 315 * u**8 + 70 * u**9
    np.testing.assert_allclose(seg.derivative(u, 0), p0 + s[:, None] * (p1 - p0), atol=1e-10)


def test_pieces_pass_the_points_rest_at_the_ends_and_join_to_the_6th_derivative():
    seg = gsft.flat_segment(POINTS)
    m = seg.pieces
    np.testing.assert_allclose(seg.derivative(np.linspace(0, 1, m + 1), 0), POINTS, atol=1e-12)
    for d in range(1, 5):
        np.testing.assert_allclose(seg.derivative(np.array([0.0, 1.0]), d), 0.0, atol=1e-9)
    for i in range(1, m):     # the piece before the knot, at its end, against the next at 0
        for d in range(0, 7):
            left = sum(math.factorial(k) / math.factorial(k - d) * seg.coeffs[i - 1, k] * (1 / m) ** (k - d)
                       for k in range(d, 10))
            right = math.factorial(d) * seg.coeffs[i, d]
            np.testing.assert_allclose(left, right, rtol=1e-8, atol=1e-8 * (1 + np.abs(right).max()))


def _cost(seg: gsft.FlatSegment, n: int = 20001) -> float:
    u = np.linspace(0, 1, n)
    return float(sum(np.trapezoid(np.sum(seg.derivative(u, d) ** 2, axis=1), u) for d in (3, 4)))


def test_the_polynomial_has_the_least_jerk_and_snap_among_those_that_meet_the_constraints():
    """Moving the coefficients along the null space of the constraints only raises the cost."""
    seg = gsft.flat_segment(POINTS)
    base = _cost(seg)
    m, nc = seg.pieces, 10
    rows = []                              # the constraints' matrix, rebuilt by evaluation
    eye = np.eye(m * nc)
    for j in range(m * nc):
        c = eye[j].reshape(m, nc, 1) * np.ones((1, 1, 3))
        probe = gsft.FlatSegment(coeffs=c)
        vals = [probe.derivative(np.array([0.0, 1.0]), d)[:, 0] for d in range(0, 5)]
        knots = []
        for i in range(1, m):
            for d in range(0, 7):
                left = sum(math.factorial(k) / math.factorial(k - d) * c[i - 1, k, 0] * (1 / m) ** (k - d)
                           for k in range(d, 10))
                knots.append(left - math.factorial(d) * c[i, d, 0])
            knots.append(c[i, 0, 0])
        rows.append(np.concatenate([np.ravel(vals), knots]))
    null = null_space(np.array(rows).T)
    assert null.shape[1] > 0
    rng = np.random.default_rng(0)
    for _ in range(5):
        step = (null @ rng.normal(size=null.shape[1])).reshape(m, nc)
        step *= 1e-3 / np.abs(step).max()
        moved = gsft.FlatSegment(coeffs=seg.coeffs + step[:, :, None])
        assert _cost(moved) > base


def test_the_time_law_is_the_shortest_within_the_limits():
    seg = gsft.flat_segment(POINTS)
    t = gsft.shortest_time(seg, LIMITS)
    u = np.linspace(0, 1, 20001)
    use = [np.max(np.abs(seg.derivative(u, k)) / t**k / LIMITS_k) for k, LIMITS_k in
           ((1, LIMITS.velocity[:3]), (2, LIMITS.acceleration[:3]), (3, LIMITS.jerk[:3]))]
    assert max(use) == pytest.approx(1.0, abs=1e-4) and all(x <= 1 + 1e-4 for x in use)


def test_the_axis_is_along_the_specific_force():
    axes = gsft.flat_axes(np.array([[0.0, 0.0, 0.0], [G, 0.0, 0.0], [0.0, -G, 0.0], [0.0, 0.0, -0.5 * G]]))
    s = math.sqrt(0.5)
    np.testing.assert_allclose(axes, [[0, 0, 1], [s, 0, s], [0, -s, s], [0, 0, 1]], atol=1e-12)


def test_a_slow_flat_motion_keeps_the_liquid_on_the_containers_axis():
    """The orientation follows the pendulum's quasi-static direction: on a motion slow against
    the liquid's period the certified alpha_rel is a small share of the container's tilt (it
    would be the whole tilt, and more, if the container stayed upright)."""
    wps = [Waypoint(position=p, name=f"w{i}", pass_through=i < 3) for i, p in enumerate(POINTS[1:], 1)]
    liquid = LiquidModel(22.7, 0.02)
    traj, stops = gsft.gsft_trajectory(np.array([*POINTS[0], 0.0]), wps, LIMITS, 0.004, slow=3.0)
    assert list(stops) == [2] and np.allclose(traj.position[stops[2]], POINTS[-1], atol=1e-12)
    cert = certify(traj, liquid, None, rotations=traj.rotation)
    assert cert.relative and cert.ends_at_rest
    tilt = float(traj.tilt.max())
    assert math.radians(2) < tilt and cert.nonlinear.alpha_max < 0.1 * tilt   # 3.5 deg, 0.28 deg
    upright = certify(traj, liquid, None)
    assert upright.nonlinear.alpha_max > 0.9 * tilt


def test_slowing_stretches_the_time_law():
    wps = [Waypoint(position=POINTS[-1], name="end")]
    start = np.array([*POINTS[0], 0.0])
    fast, s1 = gsft.gsft_trajectory(start, wps, LIMITS, 0.004)
    slow, s2 = gsft.gsft_trajectory(start, wps, LIMITS, 0.004, slow=2.0)
    assert s2[0] == pytest.approx(2 * s1[0], abs=2)
    assert np.abs(slow.acceleration).max() == pytest.approx(np.abs(fast.acceleration).max() / 4, rel=0.02)
    with pytest.raises(Exception, match="slow must be"):
        gsft.gsft_trajectory(start, wps, LIMITS, 0.004, slow=0.5)


def test_falling_faster_than_g_is_refused_and_the_flat_planner_slows_down():
    """A lowering at 30 m/s^2: the specific force would point down (no container follows it);
    the flat planner tries slower time laws until one is certified instead of giving up."""
    from slosh_cli.cli.plan_tilt import tilt_options
    from slosh_cli.core.tilt_plan.flat import plan_flat
    from slosh_cli.io.path_file import read_path

    spec = read_path(ROOT / "bench" / "paths" / "straight.yaml", alpha_lim_deg=10)
    fs = spec.robot.frame_state(spec.q0)
    fast = TaskLimits(velocity=np.array([1.0, 1.0, 1.0, 1.5]),
                      acceleration=np.array([30.0, 30.0, 30.0, 6.0]),
                      jerk=np.array([3000.0, 3000.0, 3000.0, 50.0]))
    wps = [Waypoint(position=fs.position - np.array([0.0, 0.0, 0.1]), name="down")]
    with pytest.raises(Exception, match="downwards by"):
        gsft.gsft_trajectory(np.array([*fs.position, fs.yaw]), wps, fast, 0.004)
    plan = plan_flat(spec.robot, spec.q0, wps, fast, spec.liquid, tilt_options(spec))
    assert plan.time_scale > 1.0 and np.all(plan.acceleration[:, 2] > -G)
