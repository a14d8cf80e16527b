"""The anti-spill cones against the exact free response of the linear model."""

import numpy as np
import pytest

from slosh_cli.core.liquid.cone import SloshCone, envelope_bound, sigma_bound
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear

DT = 0.004


def free_max(model, s1, periods=1.5, n_per_period=1000):
    """max_t |tau(t)| of the free oscillation from state s1, sampled densely (exact ZOH steps)."""
    n = int(periods * n_per_period)
    t = np.arange(n) * model.period / n_per_period
    out = simulate_linear(model, t, np.zeros((n, 2)), state0=s1, hold="zoh")
    return float(np.max(np.linalg.norm(out[:, 0, :], axis=1)))


@pytest.mark.parametrize("xi", [0.0, 0.008, 0.05])
def test_bounds_dominate_the_free_response_and_tight_is_exact_undamped(xi):
    model = LiquidModel(22.7, xi)
    cone = SloshCone(model, DT, 0.2, "tight")
    rng = np.random.default_rng(1)
    for _ in range(10):
        s0 = rng.normal(scale=[[0.1], [2.0]], size=(2, 2))
        a = rng.normal(scale=3.0, size=2)
        c = cone.coefficients(s0, a)
        s1 = cone.step(s0, a)
        peak = free_max(model, s1)
        assert peak <= sigma_bound(c) * (1 + 1e-6) + 1e-12
        assert sigma_bound(c) <= envelope_bound(c) * (1 + 1e-12)
        if xi == 0.0:  # sigma_max is the exact maximum without damping
            assert peak == pytest.approx(sigma_bound(c), rel=1e-4)


def test_planar_oscillation_makes_both_bounds_equal():
    model = LiquidModel(22.7, 0.008)
    cone = SloshCone(model, DT, 0.2)
    s0 = np.outer([0.05, 1.0], [1.0, -2.0])  # both axes proportional: a straight-line motion
    c = cone.coefficients(s0, np.array([1.0, -2.0]))
    assert sigma_bound(c) == pytest.approx(envelope_bound(c), rel=1e-12)


@pytest.mark.parametrize("kind", ["envelope", "tight"])
def test_cone_rows_are_the_affine_coefficients(kind):
    model = LiquidModel(22.7, 0.008)
    alpha = 0.2
    cone = SloshCone(model, DT, alpha, kind)
    rng = np.random.default_rng(2)
    ja = rng.normal(size=(2, 6))
    a0 = rng.normal(size=2)
    s0 = rng.normal(scale=[[0.1], [2.0]], size=(2, 2))
    rows = cone.rows(s0, a0, ja)
    for _ in range(10):
        u = rng.normal(size=6)
        c = cone.coefficients(s0, a0 + ja @ u)
        if kind == "envelope":
            s = rows.b - rows.a @ u
            assert s[0] == alpha
            assert np.linalg.norm(s[1:]) == pytest.approx(envelope_bound(c), rel=1e-12)
        else:
            # with zero auxiliaries: the linear row alpha - t1 - t2, then the two cone vectors
            # (a+d, c-b) and (a-d, b+c)
            x = np.concatenate([u, [0.0, 0.0]])
            s = rows.b - rows.a @ x
            half = 0.5 * (np.linalg.norm(s[2:4]) + np.linalg.norm(s[5:7]))
            assert half == pytest.approx(sigma_bound(c), rel=1e-12)
            assert s[0] == alpha


@pytest.mark.parametrize("kind", ["envelope", "tight"])
def test_rows_stay_inside_the_fixed_pattern(kind):
    """The controller builds its sparsity once from ``pattern``: rows of any state must fit it,
    and the pattern must not hold entries that are zero for every state."""
    cone = SloshCone(LiquidModel(22.7, 0.008), DT, 0.2, kind)
    rng = np.random.default_rng(3)
    pat = cone.pattern(6)
    seen = np.zeros_like(pat)
    for _ in range(5):
        ja, a0 = rng.normal(size=(2, 6)), rng.normal(size=2)
        rows = cone.rows(rng.normal(size=(2, 2)), a0, ja)
        assert rows.a.shape == pat.shape == (sum(n for _, n in rows.cones), 6 + cone.n_aux)
        assert not np.any(rows.a[~pat])
        seen |= rows.a != 0
    assert np.array_equal(seen, pat)
