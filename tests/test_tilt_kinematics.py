"""Tilted-container kinematics (core/liquid/tilt.py) against independent references: the
relative angle against scipy's rotations (the normal expressed in the container frame), the
pendulum direction against the nonlinear pendulum integrated to rest under a constant
acceleration, and the tilt limit."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.liquid.nonlinear import acceleration_rhs
from slosh_cli.core.liquid.tilt import limited_axis, pendulum_direction, relative_angle
from slosh_cli.errors import ModelError

unit = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=unit)
def test_relative_angle_is_the_normals_angle_in_the_container_frame(seed, n):
    rot = Rotation.random(random_state=seed)
    n = np.asarray(n) / np.linalg.norm(n)
    in_container = rot.inv().apply(n)            # the normal seen from the container
    want = np.arccos(np.clip(in_container[2], -1.0, 1.0))
    got = relative_angle(n, rot.apply([0.0, 0.0, 1.0]))
    # arccos of a rounded cosine: ~1e-8 rad near 0 and pi, far below any limit of interest
    assert got == pytest.approx(want, abs=2e-7)


@pytest.mark.parametrize("acc", [[3.0, 0.0, 0.0], [-2.0, 4.0, 1.5], [0.5, -0.5, -3.0]])
def test_pendulum_direction_is_where_the_nonlinear_pendulum_comes_to_rest(acc):
    model = LiquidModel(22.7, 0.6)               # heavily damped: at rest within a few seconds
    acc = np.asarray(acc)

    def rhs(_t, y):
        return np.concatenate([y[3:], acceleration_rhs(model, y[:3], y[3:], acc)])

    sol = solve_ivp(rhs, (0.0, 6.0), [0, 0, 1, 0, 0, 0], rtol=1e-10, atol=1e-12)
    n_rest = sol.y[:3, -1]
    assert np.linalg.norm(sol.y[3:, -1]) < 1e-6
    assert relative_angle(n_rest, pendulum_direction(acc)) < 1e-6
    # the linear model's steady state tau = a_xy / g for a small horizontal acceleration
    small = pendulum_direction(np.array([0.01, -0.02, 0.0]))
    assert small[:2] == pytest.approx(np.array([0.01, -0.02]) / model.g, rel=1e-5)


@settings(max_examples=100, deadline=None)
@given(d=unit, tilt_deg=st.floats(0.0, 80.0))
def test_limited_axis_within_the_tilt_and_in_the_vertical_plane(d, tilt_deg):
    d = np.asarray(d) / np.linalg.norm(d)
    lim = np.radians(tilt_deg)
    ez = np.array([0.0, 0.0, 1.0])
    if np.linalg.norm(d[:2]) <= 1e-12 and relative_angle(d, ez) > lim:
        with pytest.raises(ModelError):                    # straight down: no plane to tilt in
            limited_axis(d, lim)
        return
    z = limited_axis(d, lim)
    assert np.linalg.norm(z) == pytest.approx(1.0, abs=1e-12)
    tilt_d = relative_angle(d, ez)
    assert relative_angle(z, ez) <= lim + 1e-12
    if tilt_d <= lim:
        assert np.allclose(z, d, atol=1e-12)
    elif np.linalg.norm(d[:2]) > 1e-9:
        assert abs(np.dot(np.cross(ez, d), z)) < 1e-12           # the same vertical plane
        assert relative_angle(z, d) == pytest.approx(tilt_d - lim, abs=1e-9)  # nearest


def test_invalid_inputs_raise():
    with pytest.raises(ModelError):
        pendulum_direction(np.array([0.0, 0.0, -9.80665]))
    with pytest.raises(ModelError):
        limited_axis(np.array([0.0, 0.0, 1.0]), np.radians(95))
