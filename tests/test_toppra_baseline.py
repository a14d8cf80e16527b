"""TOPP-RA baseline: its output respects the velocity, acceleration and quasi-static tilt limits."""

import numpy as np
import pytest

from slosh_cli.core.baselines.toppra import toppra_segment
from slosh_cli.core.liquid.model import G
from slosh_cli.core.min_time.segment import trapezoid_time
from slosh_cli.errors import InfeasibleError, ModelError

STRAIGHT = [[0.45, 0.25, 0.40], [0.45, -0.25, 0.40]]
CURVED = [[0.45, 0.25, 0.40, 0.0], [0.60, 0.0, 0.50, 0.5], [0.45, -0.25, 0.40, 1.0]]
SIDES = 32


@pytest.mark.parametrize("alpha_deg", [np.inf, 15.0, 10.0, 5.0])
def test_straight_line_respects_limits_and_matches_the_trapezoid(alpha_deg):
    lim = np.radians(alpha_deg)
    r = toppra_segment(STRAIGHT, 1.0, 5.0, lim, dt=0.004, polygon_sides=SIDES)
    tol = 1e-6
    assert np.all(np.abs(r.velocity) <= 1.0 + tol)
    assert np.all(np.abs(r.acceleration) <= 5.0 + tol)
    a_tilt = G * np.tan(lim) if np.isfinite(lim) else np.inf
    if np.isfinite(lim):
        assert np.all(np.linalg.norm(r.acceleration[:, :2], axis=1) <= a_tilt + tol)
    np.testing.assert_allclose(r.coords[0], STRAIGHT[0], atol=1e-9)
    np.testing.assert_allclose(r.coords[-1], STRAIGHT[1], atol=1e-6)
    np.testing.assert_allclose(r.velocity[[0, -1]], 0.0, atol=1e-9)
    assert np.max(np.diff(r.t)) <= 0.004 + 1e-12
    # along y a polygon face is normal to the motion: the bound is g tan(alpha) cos(pi/sides)
    a_eff = min(5.0, a_tilt * np.cos(np.pi / SIDES)) if np.isfinite(lim) else 5.0
    t_exact = trapezoid_time(0.5, 1.0, a_eff)
    assert r.time == pytest.approx(t_exact, rel=1e-4)  # 200-point grid


def test_curved_path_with_yaw_respects_limits_at_the_samples():
    vel, acc = [1.0, 1.0, 1.0, 1.5], [5.0, 5.0, 5.0, 6.0]
    lim = np.radians(10.0)
    r = toppra_segment(CURVED, vel, acc, lim, dt=0.002)
    # the limits are enforced at the grid points; between them the path curvature changes
    # the acceleration a little (measured < 0.02 % at 200 grid points)
    tol = 1e-3
    assert np.all(np.abs(r.velocity) <= np.array(vel) * (1 + tol))
    assert np.all(np.abs(r.acceleration) <= np.array(acc) * (1 + tol))
    assert np.all(np.linalg.norm(r.acceleration[:, :2], axis=1) <= G * np.tan(lim) * (1 + tol))
    np.testing.assert_allclose(r.coords[-1], CURVED[-1], atol=1e-6)
    traj = r.to_trajectory()
    assert traj.yaw is not None and traj.duration == pytest.approx(r.time)


def test_lower_tilt_limit_is_slower():
    times = [toppra_segment(STRAIGHT, 1.0, 5.0, np.radians(a)).time for a in (np.inf, 15, 10, 5)]
    assert all(b > a for a, b in zip(times, times[1:]))


def test_zero_tilt_limit_horizontal_motion_is_infeasible_vertical_is_not():
    with pytest.raises(InfeasibleError):
        toppra_segment(STRAIGHT, 1.0, 5.0, 0.0)
    r = toppra_segment([[0, 0, 0], [0, 0, 0.3]], 1.0, 5.0, 0.0)
    assert r.time == pytest.approx(trapezoid_time(0.3, 1.0, 5.0), rel=1e-4)


@pytest.mark.parametrize("kwargs", [dict(velocity=0.0), dict(acceleration=-1.0),
                                    dict(alpha_lim=-0.1), dict(waypoints=[[0, 0, 0]]),
                                    dict(waypoints=[[0, 0, 0], [0, 0, 0]])])
def test_bad_arguments(kwargs):
    args = dict(waypoints=STRAIGHT, velocity=1.0, acceleration=5.0, alpha_lim=0.2)
    args.update(kwargs)
    with pytest.raises(ModelError):
        toppra_segment(**args)


def test_passage_fractions_are_symmetric_increasing_and_help_the_socp():
    """TOPP-RA's passage shares: increasing, symmetric on a symmetric arc, and on an L-shaped
    path a better timing for the min-time SOCP than shares of the length."""
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.core.min_time.passage import passage_fractions
    from slosh_cli.core.min_time.segment import min_time_segment

    ang = np.radians(np.linspace(-60, 60, 7))
    arc = np.column_stack([0.5 * np.cos(ang), 0.5 * np.sin(ang), np.full(7, 0.4)])
    f = passage_fractions(arc, 1.0, 5.0, np.radians(10))
    assert f.shape == (5,) and np.all(np.diff(f) > 0)
    np.testing.assert_allclose(f + f[::-1], 1.0, atol=0.01)
    # slower near the ends than uniform shares of the length (the motion starts and stops there)
    assert f[0] > 1 / 6 + 0.03
    corner = np.array([[0.35, 0.25, 0.4], [0.6, 0.25, 0.4], [0.6, -0.15, 0.4]])
    fc = passage_fractions(corner, 1.0, 5.0, np.radians(10))
    liquid, a = LiquidModel(22.7, 0.008), np.radians(10)
    t_top = min_time_segment(corner[0], corner[2], liquid, 1.0, 5.0, a, 0.01, via=corner[1:2],
                             via_fractions=fc).time
    t_len = min_time_segment(corner[0], corner[2], liquid, 1.0, 5.0, a, 0.01, via=corner[1:2]).time
    assert t_top < t_len


def test_passage_fractions_give_up_quietly_on_a_degenerate_path():
    from slosh_cli.core.min_time.passage import passage_fractions

    pts = np.array([[0.4, 0.2, 0.4], [0.4, 0.2, 0.4], [0.4, -0.2, 0.4]])  # a repeated point
    assert passage_fractions(pts, 1.0, 5.0, np.radians(10)) is None
    assert passage_fractions(pts[1:], 1.0, 5.0, np.radians(10)).shape == (0,)
