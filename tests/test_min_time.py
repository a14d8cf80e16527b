"""The minimum-time SOCP bound: analytic limits, re-simulation, monotonicity, infeasibility."""

import numpy as np
import pytest

from slosh_cli.core.liquid.cone import damped_excess, damped_peak
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.core.min_time.segment import min_time_segment, trapezoid_time
from slosh_cli.errors import InfeasibleError, ModelError

GLASS = LiquidModel(22.7, 0.008)
DT = 0.01
P0 = np.array([0.45, 0.25, 0.40])
P1 = np.array([0.45, -0.25, 0.40])


def test_trapezoid_time_analytic():
    assert trapezoid_time(0.5, 1.0, 5.0) == pytest.approx(0.5 + 0.2)       # trapezoid
    assert trapezoid_time(0.1, 1.0, 5.0) == pytest.approx(2 * np.sqrt(0.02))  # triangle
    assert trapezoid_time(0.0, 1.0, 5.0) == 0.0


@pytest.mark.parametrize("delta,vel,acc", [
    ([0.5, 0.0, 0.0], 1.0, 5.0),
    ([0.123, 0.04, -0.06], [1.0, 0.8, 0.5], [5.0, 4.0, 3.0]),
    ([0.3, -0.7, 0.2], [0.6, 1.0, 0.5], [5.0, 2.0, 3.0]),
])
def test_no_slosh_limit_gives_analytic_minimum_time(delta, vel, acc):
    r = min_time_segment(P0, P0 + np.array(delta), GLASS, vel, acc, np.inf, DT)
    t_exact = max(trapezoid_time(d, v, a) for d, v, a in
                  zip(delta, np.broadcast_to(vel, 3), np.broadcast_to(acc, 3)))
    assert t_exact - 1e-12 <= r.time <= t_exact + DT + 1e-12


def test_norm_limits_analytic_minimum_time():
    delta = np.array([0.3, 0.4, 0.0])  # 0.5 m
    r = min_time_segment(P0, P0 + delta, GLASS, 1.0, 5.0, np.inf, DT, limit_mode="norm")
    t_exact = trapezoid_time(0.5, 1.0, 5.0)
    assert t_exact - 1e-12 <= r.time <= t_exact + DT + 1e-12
    assert np.all(np.linalg.norm(r.acceleration, axis=1) <= 5.0 * (1 + 1e-6))
    assert np.all(np.linalg.norm(r.velocity, axis=1) <= 1.0 * (1 + 1e-6))


@pytest.mark.parametrize("alpha_deg,terminal", [(10.0, "tight"), (5.0, "tight"), (10.0, "frobenius")])
def test_resimulated_trajectory_respects_the_limits(alpha_deg, terminal):
    lim = np.radians(alpha_deg)
    r = min_time_segment(P0, P1, GLASS, 1.0, 5.0, lim, DT, terminal=terminal)
    tol = 1e-6 * lim  # solver tolerance (clarabel, relative 1e-8 gap) with margin
    # motion, then 4 s at rest: everything re-simulated independently with the exact model
    n_rest = 400
    t = np.arange(r.n + 1 + n_rest) * DT
    acc = np.vstack([r.acceleration[:, :2], np.zeros((n_rest, 2))])
    states = simulate_linear(GLASS, t, acc, hold="zoh")
    alpha = np.linalg.norm(states[:, 0, :], axis=1)
    # after arrival the default asks only what any motion within the limit meets: the damped
    # response at instants (a lower bound), so it may swing up to damped_excess above
    cap = lim * (damped_excess(GLASS) if terminal == "tight" else 1.0)
    assert np.max(alpha[: r.n + 1]) <= lim + tol and np.max(alpha) <= cap + tol
    if terminal == "tight":
        assert damped_peak(GLASS, states[r.n]) <= lim + tol
    np.testing.assert_allclose(states[: r.n + 1, 0, :], r.tilt, atol=1e-9)
    # arrival at rest at the goal, and task limits
    np.testing.assert_allclose(r.position[-1], P1, atol=1e-6)
    np.testing.assert_allclose(r.velocity[-1], 0.0, atol=1e-6)
    np.testing.assert_allclose(r.position[0], P0)
    assert np.all(np.abs(r.velocity) <= 1.0 * (1 + 1e-6))
    assert np.all(np.abs(r.acceleration) <= 5.0 * (1 + 1e-6))
    assert r.alpha_free_max <= cap + tol
    # the slosh constraint costs time over the plain trapezoid
    assert r.time > r.lower_bound_time + DT


@pytest.mark.parametrize("xi", [0.0, 0.05, 0.6])
def test_the_free_oscillation_after_arrival_peaks_at_alpha_free_max(xi):
    """alpha_free_max is the damped free response's peak (the largest singular value of its
    coefficients when xi = 0): a 0.1 ms grid after arrival reaches it and never exceeds it."""
    model = LiquidModel(15.0, xi)
    lim = np.radians(8.0)
    r = min_time_segment([0, 0, 0], [0.3, 0.25, 0.0], model, 1.0, 4.0, lim, DT)
    t = np.concatenate([r.t, r.t[-1] + np.arange(1, 10001) * 1e-4])
    acc = np.vstack([r.acceleration[:, :2], np.zeros((10000, 2))])
    states = simulate_linear(model, t, acc, hold="zoh")
    after = np.linalg.norm(states[r.n:, 0, :], axis=1)
    assert np.max(after) <= r.alpha_free_max * (1 + 2e-6)
    assert np.max(after) >= r.alpha_free_max * (1 - 1e-4)
    assert r.alpha_free_max <= lim * damped_excess(model) * (1 + 1e-6)
    if xi == 0.0:
        c = np.stack([states[r.n, 0, :], states[r.n, 1, :] / model.omega_d], axis=-1)
        assert r.alpha_free_max == pytest.approx(np.linalg.svd(c, compute_uv=False)[0], rel=2e-6)


def test_a_damped_liquid_arrives_as_a_certified_motion_may_the_bound_stays_below_it():
    """A bound must not ask more than the limit: with xi = 0.6 the undamped arrival bound (the
    largest singular value) refused states whose damped swing stays within 10 deg and gave
    110 samples, where an independent solver's motion of 109 certifies (slosh verify, both
    models). The damped arrival gives 108 (that solver's own minimum)."""
    model = LiquidModel(22.7, 0.6)
    lim = np.radians(10.0)
    r = min_time_segment([0.45, 0.25, 0.4], [0.45, -0.25, 0.4], model, 1.0, 5.0, lim, DT,
                         jerk=100.0)
    assert r.n <= 109
    s = np.array([r.tilt[-1], r.tilt_rate[-1]])
    from slosh_cli.core.liquid.cone import sigma_bound, state_coefficients

    assert sigma_bound(state_coefficients(model, s)) > lim * 1.001   # the old rule refuses it
    assert damped_peak(model, s) <= lim * (1 + 1e-6)


def test_smaller_limit_never_gives_a_shorter_time():
    times = [min_time_segment(P0, P1, GLASS, 1.0, 5.0, np.radians(a), DT).time
             for a in (np.inf, 20.0, 15.0, 10.0, 7.0, 5.0)]
    assert all(b >= a for a, b in zip(times, times[1:])), times
    assert times[-1] > times[0]


def test_tight_terminal_is_never_slower_than_the_papers_sum_of_squares():
    lim = np.radians(8.0)
    p1 = P0 + np.array([0.3, 0.3, 0.0])  # diagonal: both axes oscillate
    t_tight = min_time_segment(P0, p1, GLASS, 1.0, 5.0, lim, DT, terminal="tight").time
    t_frob = min_time_segment(P0, p1, GLASS, 1.0, 5.0, lim, DT, terminal="frobenius").time
    assert t_tight <= t_frob


def test_result_is_minimal_one_sample_shorter_is_infeasible():
    lim = np.radians(10.0)
    r = min_time_segment(P0, P1, GLASS, 1.0, 5.0, lim, DT)
    with pytest.raises(InfeasibleError):
        min_time_segment(P0, P1, GLASS, 1.0, 5.0, lim, DT, max_time=(r.n - 1) * DT)


def test_substeps_bound_the_tilt_between_samples():
    lim = np.radians(10.0)
    r = min_time_segment(P0, P1, GLASS, 1.0, 5.0, lim, DT, substeps=4)
    # 20 points per sample: only the points between the 4 constrained ones may exceed, slightly
    assert r.alpha_max_continuous <= lim * max(1 + 2e-4, damped_excess(GLASS))
    r1 = min_time_segment(P0, P1, GLASS, 1.0, 5.0, lim, DT)
    assert r.time >= r1.time


def test_vertical_move_needs_no_tilt():
    r = min_time_segment(P0, P0 + [0, 0, 0.2], GLASS, 1.0, 5.0, 0.0, DT)
    assert r.time <= trapezoid_time(0.2, 1.0, 5.0) + DT
    assert np.max(r.alpha) <= 1e-9


def test_infeasible_inputs_raise():
    with pytest.raises(InfeasibleError):  # no horizontal motion without any tilt
        min_time_segment(P0, P1, GLASS, 1.0, 5.0, 0.0, DT, max_time=1.0)
    with pytest.raises(InfeasibleError):  # plain kinematics already need 0.7 s
        min_time_segment(P0, P1, GLASS, 1.0, 5.0, np.inf, DT, max_time=0.5)
    with pytest.raises(InfeasibleError):
        min_time_segment(P0, P1, GLASS, 1.0, 5.0, np.radians(0.5), DT, max_time=1.0)


@pytest.mark.parametrize("kwargs", [
    dict(velocity=0.0), dict(acceleration=-1.0), dict(alpha_lim=-0.1), dict(dt=0.0),
    dict(limit_mode="box"), dict(terminal="envelope"), dict(substeps=0),
    dict(velocity=[1.0, 2.0, 1.0], limit_mode="norm"),
])
def test_invalid_parameters_raise_model_error(kwargs):
    args = dict(velocity=1.0, acceleration=5.0, alpha_lim=0.2, dt=DT)
    args.update(kwargs)
    with pytest.raises(ModelError):
        min_time_segment(P0, P1, GLASS, args.pop("velocity"), args.pop("acceleration"),
                         args.pop("alpha_lim"), args.pop("dt"), **args)


def test_via_point_is_passed_and_costs_time():
    lim = np.radians(10.0)
    corner = [0.45, -0.10, 0.40]
    goal = [0.30, -0.10, 0.40]
    r = min_time_segment(P0, goal, GLASS, 1.0, 5.0, lim, DT, via=[corner])
    assert np.min(np.linalg.norm(r.position - corner, axis=1)) <= 1e-6
    assert np.max(r.alpha) <= lim * (1 + 1e-6)
    assert r.alpha_free_max <= lim * damped_excess(GLASS) * (1 + 1e-6)
    direct = min_time_segment(P0, goal, GLASS, 1.0, 5.0, lim, DT)
    assert r.time >= direct.time  # the straight move is a relaxation: a lower bound


@pytest.mark.parametrize("via_z, end_z", [(0.40, 0.335), (0.36, 0.40), (0.45, 0.40)])
def test_a_via_point_at_another_height_than_the_ends(via_z, end_z):
    """The vertical motion is planned before the SOCP (to keep it convex) and must pass each
    pass-through point's height at its sample: it went from the start's height to the end's,
    so a leg from 0.335 m up to a pass-through point at 0.40 m and on was infeasible at every
    length ('no rest-to-rest motion of at most 60 s') and the default plan failed."""
    lim = np.radians(14.9)
    start = np.array([0.52, 0.0, 0.335])
    corner = [0.45, 0.25, via_z]
    goal = [0.45, -0.25, end_z]
    r = min_time_segment(start, goal, GLASS, 1.0, 5.0, lim, DT, via=[corner], jerk=100.0,
                         vertical=True, max_time=10.0)
    assert np.min(np.linalg.norm(r.position - corner, axis=1)) <= 1e-6
    assert np.max(r.alpha) <= lim * (1 + 1e-6)
    assert r.time <= 3.0


def test_initial_oscillation_is_accounted_for():
    lim = np.radians(10.0)
    first = min_time_segment(P0, P1, GLASS, 1.0, 5.0, lim, DT)
    # the exact state at arrival (tilt and rate), re-simulated
    t = first.t
    states = simulate_linear(GLASS, t, first.acceleration[:, :2], hold="zoh")
    s_end = states[-1]
    back = min_time_segment(P1, P0, GLASS, 1.0, 5.0, lim, DT, s0=s_end)
    t2 = np.arange(back.n + 1 + 300) * DT
    acc = np.vstack([back.acceleration[:, :2], np.zeros((300, 2))])
    st = simulate_linear(GLASS, t2, acc, state0=s_end, hold="zoh")
    assert np.max(np.linalg.norm(st[1:, 0, :], axis=1)) <= lim * damped_excess(GLASS) * (1 + 1e-6)
    np.testing.assert_allclose(back.tilt[0], s_end[0])
    longer = min_time_segment(P0, P1, GLASS, 1.0, 5.0, lim, DT, min_samples=first.n + 7)
    assert longer.n == first.n + 7


@pytest.mark.parametrize("kind", ["tight", "frobenius"])
def test_free_oscillation_bound_after_every_sample(kind):
    """The reactive QP's cone as the per-sample constraint: the free oscillation that would
    follow any sample stays under the limit (implies the tilt and arrival conditions)."""
    lim = np.radians(10.0)
    r = min_time_segment(P0, P1, GLASS, 1.0, 3.0, lim, 0.004, sample_bound=kind, jerk=100.0)
    states = simulate_linear(GLASS, r.t, r.acceleration[:, :2], hold="zoh")
    c = np.stack([states[:, 0, :], (states[:, 1, :] + GLASS.xi * GLASS.omega_n * states[:, 0, :])
                  / GLASS.omega_d], axis=-1)
    bound = (np.linalg.svd(c, compute_uv=False)[:, 0] if kind == "tight"
             else np.linalg.norm(c, axis=(1, 2)))
    assert np.max(bound) <= lim * (1 + 1e-6)
    steps = np.diff(np.vstack([np.zeros(3), r.acceleration]), axis=0)
    assert np.max(np.abs(steps)) <= 100.0 * 0.004 * (1 + 1e-6) + 1e-9
    plain = min_time_segment(P0, P1, GLASS, 1.0, 3.0, lim, 0.004)
    assert r.time >= plain.time
