"""The segment search's start from a guess (SegmentOptions.n_hint): the bracket it returns and
the same smallest feasible N as the search from the analytic minimum."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.segment import DOWN_STEPS, _bracket, min_time_segment

GLASS = LiquidModel(22.7, 0.008)


@settings(max_examples=200, deadline=None)
@given(n_lo=st.integers(1, 50), extra=st.integers(0, 400), cap_extra=st.integers(0, 400),
       hint=st.one_of(st.none(), st.integers(0, 1000)))
def test_bracket_holds_the_threshold(n_lo, extra, cap_extra, hint):
    n_star = n_lo + extra                 # the smallest feasible N of a monotone problem
    n_cap = n_lo + cap_extra
    probed = []

    def solution(n):
        probed.append(n)
        return "x" if n >= n_star else None

    lo, hi = _bracket(solution, n_lo, n_cap, hint)
    assert all(n_lo <= n <= n_cap for n in probed)
    if n_star > n_cap:
        assert hi is None
        return
    assert hi is not None and hi >= n_star and solution(hi) is not None
    assert lo < n_star and (lo < n_lo or solution(lo) is None)
    if hint is not None and n_lo <= hint <= n_cap:
        below = hint - (2 ** DOWN_STEPS - 1)      # after the steps of 1, 2, 4, ... down
        if below >= max(n_star, n_lo):
            # a hint far too long: the rest from the bottom, for the bisection
            assert (lo, hi) == (n_lo - 1, below)
        else:
            # stepping by doubling: a bracket no wider than twice the guess's error (plus one)
            assert hi - lo <= max(2, 2 * abs(hint - n_star) + 1)


@pytest.mark.parametrize("alpha_deg", [15.0, 5.0])
@pytest.mark.parametrize("offset", [-7, -1, 0, 3, 40])
def test_hint_finds_the_same_minimum(alpha_deg, offset):
    args = ([0.45, 0.25, 0.40], [0.45, -0.25, 0.45], GLASS, 1.0, 5.0, np.radians(alpha_deg), 0.01)
    ref = min_time_segment(*args, jerk=100.0, vertical=True)
    got = min_time_segment(*args, jerk=100.0, vertical=True, n_hint=ref.n + offset)
    assert got.n == ref.n
    assert np.allclose(got.acceleration, ref.acceleration, atol=1e-6)
    if abs(offset) <= 1:
        assert got.n_solves <= 3 < ref.n_solves


def test_a_level_segment_is_planned_without_the_vertical_block():
    """A start a few 1e-8 m off the waypoint's height (a path's start_deg through the forward
    kinematics) is planned as level: the same length as the exactly level move, both ends met,
    and the vertical model (with a 1 mm rise, kept) still lengthens a move that really rises."""
    from slosh_cli.core.min_time.segment import VERTICAL_MIN, SegmentOptions, _segment

    p0, p1 = np.array([0.45, 0.25, 0.40]), np.array([0.45, -0.25, 0.40])
    opts = SegmentOptions(jerk=100.0, vertical=True)
    args = (GLASS, 1.0, 5.0, np.radians(10.0), 0.01)
    assert not _segment(p0 + [0, 0, 4e-8], p1, *args, opts).vertical
    assert _segment(p0 + [0, 0, 2 * VERTICAL_MIN], p1, *args, opts).vertical
    via = SegmentOptions(jerk=100.0, vertical=True, via=[[0.45, 0.0, 0.41]])
    assert _segment(p0, p1, *args, via).vertical          # level ends, a via point above them
    level = min_time_segment(p0, p1, *args, jerk=100.0, vertical=True)
    nearly = min_time_segment(p0 + [0, 0, 4e-8], p1, *args, jerk=100.0, vertical=True)
    assert nearly.n == level.n
    assert np.allclose(nearly.position[[0, -1]], [p0 + [0, 0, 4e-8], p1], atol=1e-12)
    rising = min_time_segment(p0, p1 + [0, 0, 1e-3], *args, jerk=100.0, vertical=True)
    assert rising.n >= level.n
