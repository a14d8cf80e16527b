"""The robust certificate: a bound for every liquid of a box, checked against dense grids."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slosh_cli.core.certify.robust import ParamBox, robust_certify
from slosh_cli.core.certify.robust_cells import LinearResponse, cell_bounds
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.discretise_many import closed_form
from slosh_cli.core.liquid.model import G, LiquidModel, discretise, simulate_linear
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError

DT = 0.004


def shaken(omega_e: float, cycles: int = 3, amp: float = 0.001, rest: float = 1.0,
           planar: bool = False) -> Trajectory:
    """The container shaken at omega_e for whole cycles (ends at rest), then held."""
    t_move = cycles * 2 * np.pi / omega_e
    t = np.arange(0.0, t_move + rest, DT)
    on = t <= t_move
    x = np.where(on, amp * (1 - np.cos(omega_e * t)), 0.0)
    y = np.where(on, 0.5 * amp * (1 - np.cos(omega_e * t)) ** 2, 0.0) if planar else 0 * t
    return Trajectory(t=t, position=np.column_stack([x, y, 0.3 + 0 * t]))


def dense_grid_max(traj: Trajectory, box: ParamBox, n_w: int = 40, n_z: int = 10,
                   tail: float = 3.0) -> tuple[float, float, float]:
    """Max |tau| over an n_w x n_z grid of liquids, each simulated independently by
    ``simulate_linear`` on a 4x finer time grid (spline acceleration) padded with rest."""
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(traj.t, traj.position, bc_type=((1, np.zeros(3)), (1, np.zeros(3))), axis=0)
    t = np.arange(0.0, traj.t[-1] + tail, DT / 4)
    acc = np.where((t <= traj.t[-1])[:, None], spline(np.minimum(t, traj.t[-1]), 2), 0.0)[:, :2]
    best = (0.0, 0.0, 0.0)
    for w in np.linspace(box.omega_lo, box.omega_hi, n_w):
        for z in np.linspace(box.xi_lo, box.xi_hi, n_z):
            a = float(np.max(np.linalg.norm(simulate_linear(LiquidModel(w, z), t, acc)[:, 0], axis=1)))
            best = max(best, (a, w, z))
    return best


def test_batched_discretisation_matches_expm():
    w, z, dt = np.array([22.7, 3.0, 60.0]), np.array([0.008, 0.9, 0.3]), np.array([0.004, 0.3])
    phi, g0, g1 = closed_form((w * w)[None], (2 * z * w)[None], (w * w / G)[None], dt[:, None])
    for u in range(dt.size):
        for k in range(w.size):
            d = discretise(LiquidModel(w[k], z[k]), dt[u])
            np.testing.assert_allclose(phi[u, k], d.phi, rtol=0, atol=1e-12)
            np.testing.assert_allclose(g0[u, k], d.gamma0, rtol=1e-10, atol=1e-15)
            np.testing.assert_allclose(g1[u, k], d.gamma1, rtol=1e-10, atol=1e-15)


def test_complex_step_derivatives_match_central_differences():
    traj = shaken(20.0, cycles=2)
    resp = LinearResponse(traj, traj.position, 25.0, 50)
    w2, c = np.array([400.0, 30.0**2]), np.array([0.8, 3.0])
    mats = resp.matrices(w2, c)
    for m, (dw2, dc) in ((1, (1e-3, 0.0)), (2, (0.0, 1e-5))):
        fd = (resp.matrices(w2 + dw2, c + dc)[:, :, 0] - resp.matrices(w2 - dw2, c - dc)[:, :, 0]) \
            / (2 * (dw2 + dc))
        np.testing.assert_allclose(mats[:, :, m], fd, rtol=1e-5, atol=1e-9 * np.abs(fd).max())


@settings(max_examples=12, deadline=None)
@given(wc=st.floats(17.0, 23.0), rel_w=st.floats(0.0, 0.05), zc=st.floats(0.005, 0.05),
       rel_z=st.floats(0.0, 0.5))
def test_a_cell_bound_covers_every_liquid_of_the_cell(wc, rel_w, zc, rel_z):
    # any cell, small or large: its bound is above the angle each liquid of a 7 x 7 grid in it
    # reaches at the points of a 4x finer time grid (exact values: the same recurrence)
    traj = shaken(20.0, cycles=6, amp=0.0003)
    resp = LinearResponse(traj, traj.position, wc * 1.06, 50)
    fine = LinearResponse(traj, traj.position, wc * 1.06, 200)
    dw, dz = rel_w * wc, rel_z * zc
    cell = cell_bounds(resp, np.array([wc]), np.array([zc]), np.array([dw]), np.array([dz]))
    w, z = (g.ravel() for g in np.meshgrid(np.linspace(wc - dw, wc + dw, 7),
                                            np.linspace(zc - dz, zc + dz, 7)))
    attained = cell_bounds(fine, w, z, 0 * w, 0 * z).lower
    assert cell.bound[0] >= np.max(attained)


@pytest.mark.parametrize("w, z", [(22.7, 0.0073), (20.0, 0.005), (24.0, 0.3)])
def test_a_single_liquid_cell_is_verifys_certificate(w, z):
    traj = shaken(21.0, cycles=4, planar=True)
    resp = LinearResponse(traj, traj.position, w, 50)
    cell = cell_bounds(resp, np.array([w]), np.array([z]), np.zeros(1), np.zeros(1))
    ref = certify(traj, LiquidModel(w, z), None).linear.alpha_max
    assert cell.bound[0] == pytest.approx(ref, rel=1e-9)
    assert cell.own[0] == pytest.approx(ref, rel=1e-9)


def test_box_around_a_resonance_is_bounded_and_tight():
    # shaken at the nominal frequency: alpha peaks inside the omega range, not at a corner
    model = LiquidModel(20.0, 0.02)
    traj = shaken(20.0, cycles=10, amp=0.0003)
    box = ParamBox.around(model, 0.05, 0.3)
    rc = robust_certify(traj, box, np.radians(12))
    ref, w_ref, _ = dense_grid_max(traj, box)
    assert rc.converged
    # the cost (CPU time is proportional to the liquids evaluated, ~60 us each): a few hundred
    # here, where the first-order bound through ||g||_1 needed over ten thousand
    assert rc.cells <= 1000
    assert rc.linear_bound >= ref
    assert rc.linear_bound <= 1.01 * ref
    assert box.omega_lo < rc.omega_worst < box.omega_hi       # an interior worst case ...
    assert rc.corner_worst < 0.8 * rc.linear_worst            # ... that the corners miss
    assert abs(rc.omega_worst - w_ref) < 2 * (box.omega_hi - box.omega_lo) / 39
    assert rc.xi_worst == pytest.approx(box.xi_lo, rel=0.05)  # less damping, more slosh
    # the certificate at the worst liquid is certify's, and the box bound is above it
    assert rc.at_worst.linear.alpha_max <= rc.linear_bound * (1 + 1e-9)
    assert rc.passed is False                                  # 14 deg > 12 deg
    assert rc.at_worst.model_passed("linear") is False


def test_planar_motion_off_resonance_box():
    # a 2-D motion, the box below the excitation: the worst case sits on the box's edge
    model = LiquidModel(15.0, 0.05)
    traj = shaken(19.0, cycles=2, planar=True)
    box = ParamBox.around(model, 0.1, 0.3)
    rc = robust_certify(traj, box)
    ref, _, _ = dense_grid_max(traj, box, n_w=20, n_z=20)
    assert ref <= rc.linear_bound <= 1.01 * ref


def test_an_undamped_box_is_refused():
    with pytest.raises(ModelError, match="undamped"):
        ParamBox(20.0, 21.0, 0.0, 0.01)
    with pytest.raises(ModelError, match="omega_n"):
        ParamBox(21.0, 20.0, 0.01, 0.02)


def test_a_rough_motion_stops_at_the_time_grids_floor():
    # the container stops dead mid-cycle and jumps 1 mm sideways: the spline's acceleration is
    # rough at the grid's scale, so verify's own between-sample margin exceeds the 0.5 %
    # tolerance; the branch and bound stops within 0.1 % of the largest single-liquid
    # certificate instead of exhausting its budget
    t = np.arange(0.0, 3.2, DT)
    on = t <= 2.18
    x = 0.0017 * (1 - np.cos(10.5 * np.minimum(t, 2.18)))
    y = np.where(on, 0.75 * x, 0.0)
    traj = Trajectory(t=t, position=np.column_stack([x, y, 0.3 + 0 * t]))
    box = ParamBox(20.5, 23.6, 0.057, 0.10)
    rc = robust_certify(traj, box)
    fine = LinearResponse(traj, traj.position, box.omega_hi, 400)
    w, z = (g.ravel() for g in np.meshgrid(np.linspace(20.5, 23.6, 20),
                                            np.linspace(0.057, 0.1, 20)))
    ref = np.max(cell_bounds(fine, w, z, 0 * w, 0 * z).lower)
    assert rc.point_bound > 1.01 * rc.linear_worst          # the time grid's floor is above 1 %
    assert rc.converged and rc.cells < 2000
    assert ref <= rc.linear_bound <= rc.point_bound * (1 + 0.005 / 5) * (1 + 1e-12)


def _vertical_shake(wn=22.7, amp_g=0.5, seconds=4.0, h=0.004, seed=1e-3):
    """A vertical shake at 2 omega_n (0.5 g) after a tiny sideways shove: the nonlinear
    pendulum's parametric resonance, which the linear model (horizontal drive only) does not
    see. Positions and velocities exact for an acceleration linear between samples."""
    tv = np.pi / wn
    dur = round(seconds / tv) * tv
    n = int(round(dur / h))
    t = np.linspace(0, dur, n + 1)
    t = np.concatenate([t, dur + (t[1] - t[0]) * np.arange(1, 6)])
    acc = np.zeros((t.size, 3))
    acc[:, 2] = np.where(t <= dur + 1e-12, amp_g * G * np.cos(2 * wn * np.minimum(t, dur)), 0.0)
    k = int(round(0.05 / (t[1] - t[0])))
    acc[1:k + 1, 0], acc[k + 1:2 * k + 1, 0] = seed, -seed

    def integrate(a):
        x, v = np.zeros((t.size, 3)), np.zeros((t.size, 3))
        x[0] = (0.45, 0.0, 0.4)
        for i in range(t.size - 1):
            dt = t[i + 1] - t[i]
            v[i + 1] = v[i] + dt * (a[i] + a[i + 1]) / 2
            x[i + 1] = x[i] + dt * v[i] + dt * dt * (2 * a[i] + a[i + 1]) / 6
        return x, v

    x, v = integrate(acc)
    acc[1:n, 2] -= v[-1, 2] / ((t[1] - t[0]) * (n - 1))   # ends at rest
    x, v = integrate(acc)
    return Trajectory(t=t, position=x, velocity=v, acceleration=acc)


def test_the_nonlinear_model_is_checked_beyond_the_linear_worst_liquid():
    """A vertical shake at 2 omega_n: 106 deg (nonlinear) at omega_n 22.7, xi 0.001, inside the
    box 22-30 x 0.001-0.002, while the linear model's worst liquid swings 0.01 deg; the robust
    result passed (the nonlinear model certified at that liquid only). The box's corners are
    certified with the nonlinear model too: 80 deg at (22, 0.001), and it fails."""
    traj = _vertical_shake()
    lim = np.radians(10)
    inside = certify(traj, LiquidModel(22.7, 0.001), lim)
    assert inside.models["nonlinear"].alpha_max > np.radians(60) and inside.passed is False
    rc = robust_certify(traj, ParamBox(22.0, 30.0, 0.001, 0.002), lim)
    assert rc.linear_bound < np.radians(0.1)
    assert rc.nonlinear_worst > np.radians(60) and rc.passed is False
    assert rc.nonlinear_omega == 22.0 and rc.nonlinear_xi == 0.001
