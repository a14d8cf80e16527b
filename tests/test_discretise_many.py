"""The closed-form discretisation over many effective gravities against scipy's expm
(slosh_cli.core.liquid.model.discretise of the vertical model), and its use in the SOCP."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slosh_cli.core.liquid.discretise_many import discretise_vertical
from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.core.min_time.socp import _Discs, vertical_model
from slosh_cli.errors import ModelError


@settings(max_examples=40, deadline=None)
@given(omega=st.floats(3.0, 60.0), xi=st.floats(0.0, 0.3), a_z=st.floats(-8.0, 30.0),
       dt=st.sampled_from([0.002, 0.004, 0.01, 0.05]))
def test_matches_expm(omega, xi, a_z, dt):
    model = LiquidModel(omega, xi)
    (got,) = discretise_vertical(model, dt, np.array([a_z]))
    ref = discretise(vertical_model(model, a_z), dt)
    for name in ("phi", "gamma0", "gamma1"):
        want = getattr(ref, name)
        # relative to the matrix's size: rounding of the closed form's cancellation only
        assert np.allclose(getattr(got, name), want, rtol=0, atol=1e-10 * np.abs(want).max())


def test_many_keeps_order_and_zero():
    model = LiquidModel(22.7, 0.008)
    discs = _Discs(model, 0.004, 2)
    az = np.array([0.0, 1.5, 0.0, -2.0])
    out = discs.many(az)
    for a, (d, sub) in zip(az, out):
        ref = discretise(vertical_model(model, a), 0.004)
        ref_sub = discretise(vertical_model(model, a), 0.002)
        assert np.allclose(d.phi, ref.phi, atol=1e-12) and np.allclose(d.gamma0, ref.gamma0, atol=1e-12)
        assert len(sub) == 1 and np.allclose(sub[0].gamma0, ref_sub.gamma0, atol=1e-12)


def test_cancelled_gravity_is_refused():
    with pytest.raises(ModelError):
        discretise_vertical(LiquidModel(22.7, 0.008), 0.004, np.array([0.0, -9.9]))
