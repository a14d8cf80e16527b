"""The tilt planner's correction rounds and pass-through timing (core/tilt_plan/planner.py):
each segment is corrected by what its own samples exceeded, and pass-through points are passed
at the time-optimal timing's shares."""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.core.tilt_plan import planner as P


def _excess(n: int, **peaks) -> P._Excess:
    e = P._Excess(velocity=np.full((n, 6), 0.5), acceleration=np.full((n - 1, 6), 0.5),
                  alpha=np.full(n, 0.5), tilt=np.full(n, 0.5))
    for name, (k, value, joint) in peaks.items():
        arr = getattr(e, name)
        if arr.ndim == 2:
            arr[k, joint] = value
        else:
            arr[k] = value
    return e


def test_spans_cover_every_sample_and_the_hold_belongs_to_the_last_segment():
    spans = P._spans({0: 100, 2: 250}, 400)
    assert spans == [(0, 100), (100, 399)]


def test_only_the_segment_whose_samples_exceed_a_limit_is_slowed():
    e = _excess(400, acceleration=(300, 1.5, 2))      # joint 3, in the second segment only
    per_seg = [e.within(a, b) for a, b in P._spans({0: 100, 1: 250}, 400)]
    assert [s.ok() for s in per_seg] == [True, False]
    first, second = (P._rescaled(P._Scales(), s) for s in per_seg)
    assert first == P._Scales()
    assert math.isclose(second.acc, 1 / (1.01 * 1.5)) and second.wrist == 1.0


def test_a_wrist_joint_slows_the_containers_turning_not_the_pivot():
    e = _excess(50, acceleration=(10, 1.2, 4))        # joint 5
    sc = P._rescaled(P._Scales(), e)
    assert math.isclose(sc.wrist, 1 / (1.01 * 1.2)) and sc.acc == 1.0


def test_the_angle_and_the_tilt_are_lowered_by_their_ratio():
    e = _excess(50, alpha=(20, 1.1, None), tilt=(30, 1.05, None))
    sc = P._rescaled(P._Scales(), e)
    assert math.isclose(sc.alpha, 0.995 / 1.1) and math.isclose(sc.tilt, 1 / (1.005 * 1.05))
    assert sc.acc == sc.vel == sc.wrist == 1.0


def test_pass_through_shares_follow_a_timing_that_starts_and_ends_at_rest():
    """Five points equally spaced on a line: a motion from rest covers its first quarter of
    the length in more than a quarter of its time (shares of the length would say 1/4, 1/2,
    3/4), symmetrically; the middle at half the time."""
    pts = np.column_stack([np.linspace(0.0, 0.4, 5), np.zeros(5), np.full(5, 0.4)])
    opts = P.TiltOptions(alpha_lim=math.radians(10))
    slim = P.qp.SegmentLimits(velocity=np.ones(3), acceleration=np.full(3, 5.0),
                              jerk=np.full(3, 100.0), tan_tilt=0.5, tan_alpha=0.1, rate=1.0,
                              rate_acc=1.0, rate_jerk=1.0)
    f = P._passages(pts, slim, opts)
    assert f.shape == (3,) and f[0] > 0.25 + 0.02 and f[2] < 0.75 - 0.02
    assert abs(f[1] - 0.5) < 0.01 and abs(f[0] + f[2] - 1.0) < 0.01
    assert P._passages(pts[[0, -1]], slim, opts).shape == (0,)


def test_an_angle_excess_right_after_a_stop_also_lowers_the_segment_before():
    """The swing a segment leaves at its stop shows in the next segment's first samples."""
    early = _excess(100, alpha=(5, 1.2, None))       # within the 25-sample blend
    late = _excess(100, alpha=(60, 1.2, None))
    first = _excess(100)
    for second, lowered in ((early, True), (late, False)):
        per_seg = [first, second]
        scales = [P._rescaled(P._Scales(), e) for e in per_seg]
        out = P._carried_alpha(scales, per_seg, lead=25)
        assert out[1] == scales[1]
        assert (out[0].alpha < 1.0) is lowered


def test_a_pass_through_point_is_passed_within_the_radius_not_a_box():
    """A corner passed on the way from (0, 0, 0) to (0.2, 0.2, 0): the segment QP held the pivot
    in a box of half-width pass_radius around the corner, and a tilted plan passed one 7.07 mm
    off (5 mm in x and in y) with pass_radius 5 mm; the pivot is now within the ball."""
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.core.tilt_plan.segment_qp import SegmentLimits, solve_segment

    lim = SegmentLimits(velocity=np.full(3, 1.0), acceleration=np.full(3, 5.0),
                        jerk=np.full(3, 100.0), tan_tilt=np.tan(np.radians(30)),
                        tan_alpha=np.tan(np.radians(10)), rate=3.0, rate_acc=15.0,
                        rate_jerk=300.0, pass_radius=0.005)
    corner = np.array([0.2, 0.0, 0.0])
    n, h = 150, 0.008
    sol = solve_segment(LiquidModel(22.7, 0.008), np.zeros(3), np.array([0.2, 0.2, 0.0]),
                        np.zeros(4), lim, n, h, vias=[(n // 2, corner)])
    assert sol is not None
    d = np.linalg.norm(sol.p[n // 2] - corner)
    assert d <= 0.005 * (1 + 1e-6)
    assert d >= 0.004   # the corner is cut as far as the ball allows: the constraint binds
