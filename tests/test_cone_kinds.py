"""Every cone kind through its three forms (scalar bound, QP rows, SOCP rows), run over all kinds
the way mink's check_jacobian_finite_diff is run over every task: the forms must agree, and the
bound must dominate the free oscillation it bounds.

The free-oscillation coefficients are computed here from the definition (the state after one
exact ZOH step, then ``C = [tau, (tau' + xi w tau) / w_d]``), not from the module under test.
"""

import numpy as np
import pytest

from slosh_cli.core.conic import clarabel_cones, margins, solved
from slosh_cli.core.liquid.cone import (
    CONE_KINDS,
    MIN_TIME_KINDS,
    ConeKind,
    SloshCone,
    cone_kind,
    socp_rows,
)
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.errors import ModelError

KINDS = list(ConeKind)
MODELS = [LiquidModel(22.7, 0.0), LiquidModel(22.7, 0.008), LiquidModel(9.0, 0.3)]
DT = 0.004
ALPHA = 0.2
TOL = 1e-12


def _coefficients(model, s):
    """C (2, 2) of a slosh state s = [[tau_x, tau_y], [tau_x', tau_y']] from the definition."""
    w, z = model.omega_n, model.xi
    wd = w * np.sqrt(1 - z * z)
    return np.stack([s[0], (s[1] + z * w * s[0]) / wd], axis=-1)


def _state(rng):
    return rng.normal(scale=[[0.1], [2.0]], size=(2, 2))


def _agree(kind, s, cones, c, alpha_built):
    """The slack ``s`` (rows built for ``alpha_built``, auxiliaries at ``kind.aux(c)``): with the
    limit moved to the scalar bound, every cone holds and one is tight."""
    e = kind.slack(np.zeros((2, 2)), np.zeros(kind.n_aux), 1.0)  # how the limit enters
    m = margins(s + (kind.bound(c) - alpha_built) * e, cones)
    scale = max(1.0, float(kind.bound(c)))
    assert np.min(m) >= -TOL * scale
    assert abs(np.min(m)) <= TOL * scale


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.value)
@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"xi{m.xi}")
def test_qp_rows_at_random_u_are_the_kind_at_the_coefficients(kind, model):
    rng = np.random.default_rng(7)
    cone = SloshCone(model, DT, ALPHA, kind)
    nu = 6
    for _ in range(5):
        s0, a0, ja = _state(rng), rng.normal(scale=3.0, size=2), rng.normal(size=(2, nu))
        rows = cone.rows(s0, a0, ja)
        assert rows.a.shape == (kind.n_rows, nu + kind.n_aux) and rows.cones == kind.cones
        for _ in range(10):
            u = rng.normal(size=nu)
            acc = np.tile(a0 + ja @ u, (2, 1))
            s1 = simulate_linear(model, np.array([0.0, DT]), acc, state0=s0, hold="zoh")[1]
            c = _coefficients(model, s1)
            t = kind.aux(c)
            s = rows.b - rows.a @ np.concatenate([u, t])
            np.testing.assert_allclose(s, kind.slack(c, t, ALPHA), rtol=0, atol=TOL * 10)
            assert cone.bound(cone.coefficients(s0, a0 + ja @ u)) == pytest.approx(
                float(kind.bound(c)), rel=TOL, abs=TOL)
            _agree(kind, s, rows.cones, c, ALPHA)


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.value)
@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"xi{m.xi}")
def test_socp_rows_at_random_states_are_the_kind_at_the_coefficients(kind, model):
    rng = np.random.default_rng(8)
    k = 4
    nvar = k * (4 + kind.n_aux) + 3
    cols = rng.permutation(nvar)
    state_cols = cols[:4 * k].reshape(k, 4)
    aux_cols = cols[4 * k:4 * k + k * kind.n_aux].reshape(k, kind.n_aux)
    rows = socp_rows(kind, model, ALPHA, state_cols, aux_cols, nvar)
    assert rows.a.shape == (k * kind.n_rows, nvar) and rows.cones == kind.cones * k
    for _ in range(10):
        x = rng.normal(size=nvar)
        cs = []
        for i in range(k):  # columns (tau_x, tau_x', tau_y, tau_y') -> [[tau], [tau']]
            c = _coefficients(model, x[state_cols[i]].reshape(2, 2).T)
            x[aux_cols[i]] = kind.aux(c)
            cs.append(c)
        s = rows.b - rows.a @ x
        m = kind.n_rows
        for i, c in enumerate(cs):
            piece = s[i * m:(i + 1) * m]
            np.testing.assert_allclose(piece, kind.slack(c, x[aux_cols[i]], ALPHA), rtol=0,
                                       atol=TOL * 10)
            _agree(kind, piece, kind.cones, c, ALPHA)


def _holds_for_some_aux(kind, t_mat, b):
    """Is there t with ``b + T t`` in the kind's cones? (clarabel: A t + s = b with A = -T)."""
    if kind.n_aux == 0:
        return bool(np.min(margins(b, kind.cones)) >= 0)
    import clarabel
    import scipy.sparse as sp

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    n = kind.n_aux
    sol = clarabel.DefaultSolver(sp.csc_matrix((n, n)), np.zeros(n), sp.csc_matrix(-t_mat), b,
                                 clarabel_cones(kind.cones), settings).solve()
    return solved(sol.status)


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.value)
def test_no_auxiliaries_make_the_rows_hold_below_the_bound(kind):
    """The converse of the agreement: the bound is the least limit the rows allow (for a
    limit just below it no auxiliaries satisfy them, just above it some do)."""
    rng = np.random.default_rng(9)
    zero_c, zero_t = np.zeros((2, 2)), np.zeros(kind.n_aux)
    e = kind.slack(zero_c, zero_t, 1.0)                                  # the limit's rows
    t_mat = np.array([kind.slack(zero_c, np.eye(kind.n_aux)[j], 0.0)
                      for j in range(kind.n_aux)]).T.reshape(kind.n_rows, kind.n_aux)
    for _ in range(5):
        c = rng.normal(scale=0.1, size=(2, 2))
        bound = float(kind.bound(c))
        for factor, expect in ((1 - 1e-6, False), (1 + 1e-6, True)):
            b = kind.slack(c, zero_t, 0.0) + factor * bound * e
            assert _holds_for_some_aux(kind, t_mat, b) == expect


def _free_peak(model, s, periods=1.5, n_per_period=2000):
    """max_t |tau(t)| of the free oscillation from state s, sampled densely (exact ZOH steps)."""
    n = int(periods * n_per_period)
    t = np.arange(n) * model.period / n_per_period
    out = simulate_linear(model, t, np.zeros((n, 2)), state0=s, hold="zoh")
    return float(np.max(np.linalg.norm(out[:, 0, :], axis=1)))


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.value)
@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"xi{m.xi}")
def test_every_bound_dominates_the_sampled_free_oscillation(kind, model):
    rng = np.random.default_rng(10)
    for _ in range(20):
        s = _state(rng)
        peak = _free_peak(model, s)
        bound = float(kind.bound(_coefficients(model, s)))
        assert peak <= bound * (1 + 1e-9)
        # and no kind is looser than the paper's envelope
        assert bound <= float(ConeKind.ENVELOPE.bound(_coefficients(model, s))) * (1 + 1e-12)


def test_spellings_name_the_kinds_and_the_cli_offers_exactly_them():
    from slosh_cli.cli.bound_cmd import bound
    from slosh_cli.cli.plan_cmd import plan

    assert cone_kind("frobenius", MIN_TIME_KINDS) is cone_kind("envelope") is ConeKind.ENVELOPE
    assert cone_kind("tight", MIN_TIME_KINDS) is cone_kind("tight") is ConeKind.TIGHT
    assert {cone_kind(n) for n in CONE_KINDS} == set(ConeKind)
    assert {cone_kind(n, MIN_TIME_KINDS) for n in MIN_TIME_KINDS} == set(ConeKind)
    with pytest.raises(ModelError, match="must be one of"):
        cone_kind("envelope", MIN_TIME_KINDS)  # each vocabulary keeps its own spelling
    with pytest.raises(ModelError, match="must be one of"):
        cone_kind("frobenius")
    choices = {p.name: p.type.choices for p in plan.params if p.name == "cone"}
    choices |= {p.name: p.type.choices for p in bound.params if p.name == "terminal"}
    assert sorted(choices["cone"]) == sorted(CONE_KINDS)
    assert sorted(choices["terminal"]) == sorted(MIN_TIME_KINDS)


# -- the lower bound's arrival: the damped free response at instants --------------------------
@pytest.mark.parametrize("model", MODELS + [LiquidModel(22.7, 0.6)], ids=str)
def test_damped_rows_are_the_free_response_at_their_instants_and_bracket_its_peak(model):
    """The rows' slack is (alpha, tau(t_j)) of the free response (simulated here, 0.05 ms grid);
    their largest |tau(t_j)| is at most the response's peak (a necessary condition: what a lower
    bound may ask), and the peak at most damped_excess times it."""
    from slosh_cli.core.liquid.cone import (
        DAMPED_POINTS,
        damped_excess,
        damped_peak,
        damped_rows,
    )

    rng = np.random.default_rng(11)
    period = 2 * np.pi / model.omega_d
    t = np.arange(0.0, 2.5 * period, 5e-5)
    for _ in range(5):
        s = rng.normal(size=(2, 2)) * [[0.1], [0.1 * model.omega_n]]   # [[tau], [tau']] x axes
        x = np.array([s[0, 0], s[1, 0], s[0, 1], s[1, 1]])
        blk = damped_rows(model, ALPHA, np.arange(4)[None, :], 4)
        slack = (blk.b - blk.a @ x).reshape(DAMPED_POINTS, 3)
        tj = np.arange(DAMPED_POINTS) * period / DAMPED_POINTS
        free = simulate_linear(model, t, np.zeros((t.size, 2)), state0=s, hold="zoh")[:, 0, :]
        at = np.stack([np.interp(tj, t, free[:, i]) for i in range(2)], axis=1)
        np.testing.assert_allclose(slack[:, 0], ALPHA)
        np.testing.assert_allclose(slack[:, 1:], at, atol=1e-6 * np.abs(free).max())
        peak = np.linalg.norm(free, axis=1).max()
        sampled = damped_peak(model, s)
        assert sampled <= peak * (1 + 1e-9)
        assert peak <= sampled * damped_excess(model) * (1 + 1e-9)
        assert damped_peak(model, s, 4096) == pytest.approx(peak, rel=1e-6)
