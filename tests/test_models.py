"""Physics of the liquid models: closed forms, linearisation, energy, steady state, bounds."""

import math

import numpy as np
import pytest
from scipy.interpolate import PPoly

from slosh_cli.core.liquid.bounds import (
    linear_after_rest_bound,
    linear_envelope_rss,
    nonlinear_after_rest_bound,
)
from slosh_cli.core.liquid.model import G, LiquidModel, discretise, simulate_linear
from slosh_cli.core.liquid.nonlinear import (
    acceleration_rhs,
    energy,
    simulate_nonlinear,
    sloshing_angle,
)
from slosh_cli.errors import ModelError


def const_acc(a, t_end):
    """PPoly of a constant 3-D acceleration on [0, t_end]."""
    return PPoly(np.asarray(a, float).reshape(1, 1, 3), np.array([0.0, t_end]))


def test_model_validation():
    with pytest.raises(ModelError, match="omega_n"):
        LiquidModel(0.0, 0.01)
    with pytest.raises(ModelError, match="xi"):
        LiquidModel(20.0, 1.0)
    with pytest.raises(ModelError, match="xi"):
        LiquidModel(20.0, -0.1)
    assert LiquidModel(22.7, 0.0).length == pytest.approx(G / 22.7**2)


def test_linear_step_response_matches_closed_form(glass):
    # tau(t) = (A/g) [1 - e^{-s t} (cos wd t + s/wd sin wd t)], s = xi w
    a = 2.0
    t = np.linspace(0.0, 3.0, 751)
    acc = np.zeros((t.size, 2))
    acc[:, 0] = a
    states = simulate_linear(glass, t, acc, hold="zoh")
    s, wd = glass.xi * glass.omega_n, glass.omega_d
    expect = a / G * (1 - np.exp(-s * t) * (np.cos(wd * t) + s / wd * np.sin(wd * t)))
    assert np.max(np.abs(states[:, 0, 0] - expect)) < 1e-12
    assert np.max(np.abs(states[:, 0, 1])) == 0.0  # the y axis is not excited


def test_linear_ramp_input_matches_python_control(glass):
    import control

    t = np.linspace(0.0, 2.0, 401)
    u = np.where(t < 0.5, 4.0 * t, np.maximum(0.0, 2.0 - 4.0 * (t - 0.5)))  # piecewise linear
    ours = simulate_linear(glass, t, np.stack([u, -u], axis=1))[:, 0, :]
    ref = control.forced_response(glass.transfer_function(), T=t, U=u).outputs
    # python-control interpolates the input linearly between samples too (FOH)
    assert np.max(np.abs(ours[:, 0] - ref)) < 1e-9 * max(1.0, np.max(np.abs(ref)))
    assert np.allclose(ours[:, 1], -ours[:, 0], atol=1e-15)


def test_discretisation_is_exact_over_nonuniform_steps(glass):
    t = np.cumsum(np.r_[0.0, np.full(50, 0.003), np.full(50, 0.011)])
    acc = np.column_stack([np.sin(7 * t), np.cos(5 * t)])
    coarse = simulate_linear(glass, t, acc)
    # the same piecewise-linear input on a grid refined 8x gives the same samples
    fine_t = np.concatenate([np.linspace(t[i], t[i + 1], 9)[:-1] for i in range(t.size - 1)] + [t[-1:]])
    fine_acc = np.column_stack([np.interp(fine_t, t, acc[:, 0]), np.interp(fine_t, t, acc[:, 1])])
    fine = simulate_linear(glass, fine_t, fine_acc)
    assert np.max(np.abs(fine[::8] - coarse)) < 1e-12
    h = 0.004
    d = discretise(glass, h)
    s, wd = glass.xi * glass.omega_n, glass.omega_d
    # free response from (1, 0): tau(h) = e^{-s h} (cos wd h + s/wd sin wd h)
    assert d.phi[0, 0] == pytest.approx(np.exp(-s * h) * (np.cos(wd * h) + s / wd * np.sin(wd * h)), rel=1e-13)


def test_nonlinear_linearises_exactly_to_eq10(glass):
    """Finite-difference Jacobian of the nonlinear n'' at the upright rest state."""
    n0, v0 = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    a0 = np.zeros(3)
    h = 1e-6
    w2, c = glass.omega_n**2, 2 * glass.xi * glass.omega_n

    def f(tau, tau_d, a):
        n = np.array([tau[0], tau[1], np.sqrt(1 - tau @ tau)])
        nd = np.array([tau_d[0], tau_d[1], -(tau @ tau_d) / n[2]])
        return acceleration_rhs(glass, n, nd, a)[:2]

    jac_tau = np.column_stack([(f(h * e, np.zeros(2), a0) - f(-h * e, np.zeros(2), a0)) / (2 * h) for e in np.eye(2)])
    jac_taud = np.column_stack([(f(np.zeros(2), h * e, a0) - f(np.zeros(2), -h * e, a0)) / (2 * h) for e in np.eye(2)])
    jac_a = np.column_stack([(f(np.zeros(2), np.zeros(2), h * e) - f(np.zeros(2), np.zeros(2), -h * e)) / (2 * h)
                             for e in np.eye(3)])
    assert np.allclose(jac_tau, -w2 * np.eye(2), rtol=1e-7, atol=1e-6)
    assert np.allclose(jac_taud, -c * np.eye(2), rtol=1e-7, atol=1e-8)
    # input: a_xy / L, and no first-order effect of a_z at rest
    assert np.allclose(jac_a[:, :2], np.eye(2) / glass.length, rtol=1e-7)
    assert np.allclose(jac_a[:, 2], 0.0, atol=1e-7)
    assert np.allclose(acceleration_rhs(glass, n0, v0, a0), 0.0)
    # vertical acceleration changes the effective gravity: d(tau'')/d(tau) = -(g + a_z)/L
    az = 3.0
    jz = (f(np.array([h, 0]), np.zeros(2), np.array([0, 0, az]))[0]
          - f(np.array([-h, 0]), np.zeros(2), np.array([0, 0, az]))[0]) / (2 * h)
    assert jz == pytest.approx(-(G + az) / glass.length, rel=1e-6)


def test_small_amplitude_nonlinear_equals_linear(glass):
    t = np.linspace(0.0, 4.0, 1001)
    acc3 = np.zeros((t.size, 3))
    acc3[:, 0] = 0.02 * np.sin(9 * t)          # ~0.1 deg of slosh
    acc3[:, 1] = 0.015 * (t < 1.0)
    ppoly = PPoly(np.stack([(acc3[1:] - acc3[:-1]) / np.diff(t)[:, None], acc3[:-1]]), t)
    lin = simulate_linear(glass, t, acc3[:, :2])[:, 0, :]
    nl = simulate_nonlinear(glass, ppoly, t)
    scale = np.max(np.abs(lin))
    # differences are second order in the amplitude (~1e-3 rad here), i.e. ~1e-6 rad
    assert np.max(np.abs(nl[:, :2] - lin)) < 1e-3 * scale


def test_energy_conserved_without_damping():
    m = LiquidModel(22.7, 0.0)
    alpha0 = np.radians(25.0)
    n0 = np.array([np.sin(alpha0), 0.0, np.cos(alpha0)])
    v0 = np.array([0.0, 3.0, 0.0])  # out of plane: a genuinely spherical motion
    t = np.linspace(0.0, 10.0, 2001)
    y = simulate_nonlinear(m, const_acc([0, 0, 0], 10.0), t, state0=np.r_[n0, v0], rtol=1e-11, atol=1e-13)
    e = energy(m, y[:, :3], y[:, 3:])
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-7
    assert np.max(np.abs(np.linalg.norm(y[:, :3], axis=1) - 1.0)) < 1e-8


def test_energy_decays_with_damping(glass):
    n0 = np.array([np.sin(0.3), 0.0, np.cos(0.3)])
    t = np.linspace(0.0, 5.0, 1001)
    y = simulate_nonlinear(glass, const_acc([0, 0, 0], 5.0), t, state0=np.r_[n0, 0, 1.0, 0])
    e = energy(glass, y[:, :3], y[:, 3:])
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < 0.7 * e[0]


@pytest.mark.parametrize("a", [1.0, 3.0, 6.0])
def test_constant_acceleration_settles_at_atan_a_over_g(a):
    m = LiquidModel(22.7, 0.2)
    t = np.linspace(0.0, 6.0, 601)
    y = simulate_nonlinear(m, const_acc([a, 0, 0], 6.0), t)
    alpha = sloshing_angle(y[-1, :3])
    assert alpha == pytest.approx(np.arctan(a / G), abs=1e-6)
    assert y[-1, 0] > 0  # the surface normal tilts towards the acceleration
    # vertical acceleration adds to gravity: atan(a / (g + az))
    y = simulate_nonlinear(m, const_acc([a, 0, 2.0], 6.0), t)
    assert sloshing_angle(y[-1, :3]) == pytest.approx(np.arctan(a / (G + 2.0)), abs=1e-6)


def test_vertical_acceleration_alone_does_not_slosh(glass):
    t = np.linspace(0.0, 2.0, 201)
    y = simulate_nonlinear(glass, const_acc([0, 0, 5.0], 2.0), t)
    assert np.max(sloshing_angle(y[:, :3])) < 1e-12


def test_linear_after_rest_bound_is_the_exact_free_maximum(rng):
    m = LiquidModel(22.7, 0.0)  # without damping the bound is attained
    tt = np.linspace(0.0, m.period, 20001)
    for _ in range(20):
        tau, tau_d = rng.normal(size=2) * 0.1, rng.normal(size=2)
        wd = m.omega_d
        free = np.outer(np.cos(wd * tt), tau) + np.outer(np.sin(wd * tt), tau_d / wd)
        peak = np.max(np.linalg.norm(free, axis=1))
        bound = linear_after_rest_bound(m, tau, tau_d)
        assert bound == pytest.approx(peak, rel=1e-6)
        assert bound <= linear_envelope_rss(m, tau, tau_d) + 1e-15


def test_linear_after_rest_bound_holds_with_damping(glass, rng):
    t = np.linspace(0.0, 3.0, 3001)
    for _ in range(10):
        s0 = np.stack([rng.normal(size=2) * 0.1, rng.normal(size=2)])
        states = simulate_linear(glass, t, np.zeros((t.size, 2)), state0=s0)
        peak = np.max(np.linalg.norm(states[:, 0, :], axis=1))
        bound = linear_after_rest_bound(glass, s0[0], s0[1])
        assert peak <= bound + 1e-12
        assert bound < 1.05 * peak  # and it is tight for small damping


def test_energy_bound_holds_for_the_free_nonlinear_pendulum(glass, rng):
    t = np.linspace(0.0, 3.0, 3001)
    for _ in range(5):
        alpha0 = rng.uniform(0.05, 0.5)
        phi = rng.uniform(0, 2 * np.pi)
        n0 = np.array([np.sin(alpha0) * np.cos(phi), np.sin(alpha0) * np.sin(phi), np.cos(alpha0)])
        v0 = np.cross(n0, rng.normal(size=3)) * 2.0  # tangent velocity
        y = simulate_nonlinear(glass, const_acc([0, 0, 0], 3.0), t, state0=np.r_[n0, v0])
        peak = np.max(sloshing_angle(y[:, :3]))
        assert peak <= nonlinear_after_rest_bound(glass, n0, v0) + 1e-9


@pytest.mark.parametrize("hold", ["linear", "zoh"])
def test_uniform_filter_path_equals_the_stepwise_recurrence(glass, hold):
    t = np.arange(0, 20, 0.004)
    acc = np.column_stack([np.sin(3 * t) * (t < 10) + 1.0, np.cos(7 * t) * (t > 5)])  # a_0 != 0
    fast = simulate_linear(glass, t, acc, hold=hold)                            # lfilter path
    slow = simulate_linear(glass, t, acc, hold=hold, state0=np.zeros((2, 2)))   # loop path
    assert np.max(np.abs(fast - slow)) < 1e-11 * np.max(np.abs(slow))
    assert np.all(fast[0] == 0.0)


def test_compiled_nonlinear_integration_matches_solve_ivp_piece_by_piece(glass):
    """The compiled DOP853 stepping against plain solve_ivp (DOP853, rtol 1e-12) restarted at each
    breakpoint, on a rough piecewise-linear input driving the pendulum to large angles."""
    from scipy.integrate import solve_ivp
    from scipy.interpolate import PPoly

    t = np.arange(0, 1.5001, 0.004)
    a = np.cumsum(np.random.default_rng(3).normal(size=(t.size, 3)), axis=0) * 0.3
    acc = PPoly(np.stack([np.diff(a, axis=0) / 0.004, a[:-1]]), t)
    y = simulate_nonlinear(glass, acc, t)
    ref = [np.array([0, 0, 1.0, 0, 0, 0])]
    for k in range(t.size - 1):
        def f(tt, s, k=k):  # piece k's own polynomial, also at its right end
            return np.concatenate([s[3:], acceleration_rhs(glass, s[:3], s[3:], acc.c[0, k] * (tt - t[k]) + acc.c[1, k])])
        ref.append(solve_ivp(f, (t[k], t[k + 1]), ref[-1], method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1])
    assert np.degrees(np.max(sloshing_angle(y[:, :3]))) > 60
    assert np.max(np.abs(np.array(ref) - y)) < 1e-8


def test_nonlinear_integration_survives_subnormal_inputs(glass):
    """A long exact rest makes the spline's acceleration decay to subnormal numbers before the
    move; the step control must not fail on them (it used to, with 'integrator code -3')."""
    from scipy.interpolate import CubicSpline

    t = np.arange(0, 32.0001, 0.004)
    s = np.clip((t - 30) / 1.5, 0, 1)
    pos = np.column_stack([0.3 * (10 * s**3 - 15 * s**4 + 6 * s**5), 0 * t, 0 * t])
    acc = CubicSpline(t, pos, bc_type=((1, np.zeros(3)), (1, np.zeros(3))), axis=0).derivative(2)
    tiny = np.abs(acc.c[acc.c != 0])
    assert np.any(tiny < np.finfo(float).tiny)  # the case: subnormal coefficients
    y = simulate_nonlinear(glass, acc, t)
    assert np.all(np.isfinite(y)) and np.max(sloshing_angle(y[:, :3])) > 0.01


def test_model_warns_of_a_container_given_in_mm_and_stays_finite_for_a_deep_fill():
    """--radius 35 --fill 80 (mm typed as m) wrote a 35 m tank without a word; --fill 1e308
    was refused as 'xi nan' (inf * 0 in the damping's deep-fill term, whose limit is 0)."""
    from tests.conftest import invoke

    r = invoke("model", "--radius", "35", "--fill", "80", "--json")
    assert r.exit_code == 0
    assert "give 0.035 (--radius is in m)" in r.stderr and "give 0.08 (--fill is in m)" in r.stderr
    deep = invoke("model", "--radius", "0.04", "--fill", "1e308", "--json")
    assert deep.exit_code == 0, deep.output
    import json

    doc = json.loads(deep.stdout)
    shallow_limit = math.sqrt(9.80665 * 1.8412 / 0.04)
    assert doc["omega_n"] == pytest.approx(shallow_limit, rel=1e-4) and 0 < doc["xi"] < 0.01
    assert invoke("model", "--radius", "0.035", "--fill", "0.08").stderr == ""
