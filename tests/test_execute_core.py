"""core/execute: the streamed reference, the session's rules, the joint-mode model, the comparison."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slosh_cli.core.execute import (
    HOLDING,
    STOPPED,
    STREAMING,
    WAITING,
    JointModeParams,
    JointModeState,
    JointPlan,
    SessionState,
    StreamOptions,
    deviation,
    joint_mode_step,
    on_feedback,
    on_silence,
    stop,
)

DT = 0.004


def _plan(duration=1.0, nq=6):
    """A rest-to-rest move: q = A (1 - cos(pi t / T)) / 2 per joint."""
    t = np.arange(0.0, duration + DT / 2, DT)
    amp = np.radians(np.linspace(5, 30, nq))
    s = (1 - np.cos(np.pi * t / duration)) / 2
    sd = np.pi / (2 * duration) * np.sin(np.pi * t / duration)
    return JointPlan(t=t, q=np.outer(s, amp) + 0.1, qd=np.outer(sd, amp))


def test_reference_is_exact_at_samples_c1_and_held_at_the_ends():
    p = _plan()
    for k in (0, 17, 125, len(p.t) - 1):
        np.testing.assert_allclose(p.at(p.t[k] + 1e-12).q, p.q[k], atol=1e-9)
    # derivative of the interpolated position = the interpolated velocity (finite differences)
    for tau in (0.1013, 0.5007, 0.8889):
        h = 1e-6
        fd = (p.at(tau + h).q - p.at(tau - h).q) / (2 * h)
        np.testing.assert_allclose(fd, p.at(tau).qd, rtol=1e-6, atol=1e-9)
    before, after = p.at(-0.3), p.at(p.duration + 0.3)
    np.testing.assert_array_equal(before.q, p.q[0])
    np.testing.assert_array_equal(after.q, p.q[-1])
    assert not before.qd.any() and not after.qd.any()


def _run(p, opts, feedback):
    """Feed (t, q) pairs; return the states and references."""
    s, out = SessionState(), []
    for t, q in feedback:
        s, ref = on_feedback(s, p, opts, t, q)
        out.append((s, ref))
    return out


def test_waiting_holds_where_the_robot_is_and_never_pulls_it_to_the_start():
    p = _plan()
    opts = StreamOptions(wait_start=0.2, stop_hold=0.0)
    far = p.q[0] + np.radians([0, 0.5, 0, 0, 0, 0])
    out = _run(p, opts, [(k * DT, far) for k in range(60)])
    for s, ref in out[:-11]:
        assert s.phase == WAITING
        np.testing.assert_array_equal(ref.q, far)
        assert not ref.qd.any()
    s, _ = out[-1]
    assert s.phase == STOPPED and "joint 2 is 0.500 deg" in s.reason
    assert s.finished and not s.ok


def test_streaming_starts_within_tolerance_holds_the_first_sample_then_follows_the_plan():
    p = _plan()
    opts = StreamOptions(start_hold=0.1, end_hold=0.05)
    q0 = p.q[0] + np.radians(0.05)
    t0 = 12.345  # the robot's clock, not the plan's
    out = _run(p, opts, [(t0 + k * DT, q0 if k < 3 else p.at(k * DT - 0.1 - t0 + t0).q) for k in range(400)])
    s, ref = out[0]
    assert s.phase == STREAMING and s.t_zero == pytest.approx(t0 + 0.1)
    np.testing.assert_array_equal(ref.q, p.q[0])
    for k in (40, 100, 200):
        s, ref = out[k]
        tau = k * DT - 0.1
        assert ref.tau == pytest.approx(tau)
        np.testing.assert_allclose(ref.q, p.at(tau).q, atol=1e-12)
        np.testing.assert_allclose(ref.qd, p.at(tau).qd, atol=1e-12)
    phases = [s.phase for s, _ in out]
    k_hold = phases.index(HOLDING)
    assert (k_hold - 1) * DT - 0.1 < p.duration <= k_hold * DT - 0.1 + 1e-9
    done = [k for k, (s, _) in enumerate(out) if s.finished]
    assert done and out[done[0]][0].ok and (done[0] - k_hold) * DT >= 0.05 - 1e-9
    assert all(not ref.qd.any() and np.array_equal(ref.q, p.q[-1]) for _, ref in out[k_hold:])


def test_a_robot_that_does_not_follow_is_stopped_at_the_last_reference():
    p = _plan()
    opts = StreamOptions(start_hold=0.0, max_deviation=math.radians(1.0))
    out = _run(p, opts, [(k * DT, p.q[0]) for k in range(200)])  # the robot never moves
    k = next(i for i, (s, _) in enumerate(out) if s.phase == STOPPED)
    s, ref = out[k]
    assert "deviates" in s.reason
    np.testing.assert_array_equal(ref.q, out[k - 1][1].q)  # the last reference: no jump
    assert not ref.qd.any()
    assert math.radians(1.0) < s.max_deviation < math.radians(1.0) + np.max(np.abs(p.qd)) * DT


def test_silence_fails_during_the_motion_and_ends_normally_after_it():
    p = _plan()
    opts = StreamOptions(start_hold=0.0)
    s = _run(p, opts, [(k * DT, p.at(k * DT).q) for k in range(100)])[-1][0]
    s2 = on_silence(s, 99 * DT, 0.2)
    assert s2.finished and not s2.ok and "stopped answering" in s2.reason and "0.396 s" in s2.reason
    assert not s2.last.qd.any()
    s = _run(p, opts, [(k * DT, p.at(k * DT).q) for k in range(300)])[-1][0]
    assert s.phase == HOLDING
    assert on_silence(s, 299 * DT, 0.2).ok


@settings(max_examples=60, deadline=None)
@given(gaps=st.lists(st.integers(1, 6), min_size=20, max_size=200),
       stop_at=st.integers(0, 199))
def test_property_every_answer_is_the_hold_or_the_plan_and_a_stop_never_jumps(gaps, stop_at):
    """Lost messages (gaps of several cycles) and an interrupt anywhere: each answer is the
    initial hold or the plan at the message's own time; after the stop, the last answer at zero speed."""
    p = _plan(0.5)
    opts = StreamOptions(start_hold=0.02, end_hold=10)
    s, t, last, stopped_q = SessionState(), 0.0, None, None
    for i, g in enumerate(gaps):
        t += g * DT
        q_fb = last.q if last is not None else p.q[0]
        if i == stop_at:
            s, ref = stop(s, t, "interrupted", q_fb)
            if last is not None:
                np.testing.assert_array_equal(ref.q, last.q)
            stopped_q = ref.q
        else:
            s, ref = on_feedback(s, p, opts, t, q_fb)
        if s.phase == STREAMING:
            np.testing.assert_allclose(ref.q, p.at(t - s.t_zero).q, atol=1e-12)
        else:
            assert not ref.qd.any()
        if s.phase == STOPPED:
            np.testing.assert_array_equal(ref.q, stopped_q)
        last = ref


def test_joint_mode_lag_without_feedforward_and_tracking_with_it():
    v = math.radians(20.0)
    p = JointModeParams(v_max=(10.0,), kp=20.0, lp_hz=1e6, cycle=0.001)
    for ff in (0.0, 1.0):
        s = JointModeState(q=np.zeros(1), v=np.zeros(1))
        for k in range(3000):
            t = k * p.cycle
            s = joint_mode_step(p, s, np.array([v * t]), np.array([ff * v]))
        # after 60 time constants the error of a ramp is v/kp (first-order lag), 0 with
        # feed-forward; q is read one cycle after the reference it answered (- v dt)
        assert v * t - s.q[0] == pytest.approx(v * (1 - ff) / 20.0 - v * p.cycle, abs=1e-9)


def test_joint_mode_respects_the_speed_limit():
    p = JointModeParams(v_max=(1.0, 2.0), kp=20.0)
    s = JointModeState(q=np.zeros(2), v=np.zeros(2))
    for _ in range(100):
        s = joint_mode_step(p, s, np.array([5.0, -5.0]), np.zeros(2))
        assert abs(s.v[0]) <= 1.0 + 1e-12 and abs(s.v[1]) <= 2.0 + 1e-12
    assert s.q[0] == pytest.approx(100 * 0.004 * 1.0, rel=0.05)


def test_deviation_finds_a_pure_delay():
    p = _plan()
    t = np.arange(-0.1, 1.2, DT)
    q = p.positions(t - 0.012)
    d = deviation(p, t, q)
    assert d.delay == pytest.approx(0.012, abs=1e-9) and d.shifted < 1e-9
    assert d.max_abs == pytest.approx(np.max(np.abs(q - p.positions(t))))
    assert d.joint == 5


def _clocked(p, opts, stamps, received):
    """Feed the plan's own positions (a perfect robot) at robot ``stamps`` reaching the PC at
    ``received``; return the states and references."""
    s, out = SessionState(), []
    for t, r in zip(stamps, received):
        q = p.at(t - s.t_zero).q if s.t_zero is not None else p.q[0]
        s, ref = on_feedback(s, p, opts, t, q, r)
        out.append((s, ref))
    return out


@pytest.mark.parametrize("jump", [-0.5, -0.06, 0.06, 0.5])
def test_a_robot_clock_that_jumps_stops_the_stream_with_a_hold_not_a_step(jump):
    """The reference is the plan at the robot's stamp: a stamp stepped back (a clock
    correction) or ahead of the PC's clock by more than clock_slack would step the joints along
    the plan in one cycle. The session stops instead, holding the last reference at zero speed,
    and says why; the hold then ends on the robot's new clock."""
    p = _plan(duration=1.0)
    opts = StreamOptions(start_hold=0.0, stop_hold=0.05)
    k_jump = 100
    stamps = [1000.0 + k * DT + (jump if k >= k_jump else 0.0) for k in range(200)]
    received = [5.0 + k * DT for k in range(200)]
    out = _clocked(p, opts, stamps, received)
    before, _ = out[k_jump - 1]
    assert before.phase == STREAMING
    s, ref = out[k_jump]
    assert s.phase == STOPPED and "the robot's clock" in s.reason
    np.testing.assert_array_equal(ref.q, before.last.q)   # no step
    assert not ref.qd.any()
    last, _ = out[-1]
    assert last.finished and not last.ok


def test_network_delays_and_lost_messages_are_not_clock_jumps():
    """Late arrivals (up to 150 ms of queueing) and gaps in the stamps with the PC's clock
    running alike (lost messages) are followed: the stream runs to its end."""
    p = _plan(duration=0.5)
    opts = StreamOptions(start_hold=0.0, end_hold=0.02)
    rng = np.random.default_rng(3)
    stamps, received = [], []
    for k in range(250):
        if k % 7 == 3:
            continue        # lost: a gap in the stamps, and in the PC's arrivals alike
        stamps.append(k * DT)
        received.append(k * DT + 0.001 + (0.15 * rng.random() if k % 31 == 0 else 0.0))
    out = _clocked(p, opts, stamps, received)
    assert all("clock" not in s.reason for s, _ in out)
    assert out[-1][0].finished and out[-1][0].ok


def test_clock_slack_is_validated():
    from slosh_cli.errors import ModelError

    with pytest.raises(ModelError, match="clock_slack"):
        StreamOptions(clock_slack=0.0)


def test_a_late_first_streaming_message_is_no_baseline_for_the_clock():
    """The lead over the PC's clock is measured from the waiting messages on: the first message
    after the start arriving 60 ms late made the next normal one look 60 ms ahead (a stop)."""
    p = _plan(duration=0.5)
    opts = StreamOptions(start_hold=0.0, end_hold=0.02)
    far = p.q[0] + np.radians(0.5)
    s = SessionState()
    for k in range(20):                       # waiting: the robot is not at the start yet
        s, _ = on_feedback(s, p, opts, k * DT, far, 5.0 + k * DT)
    assert s.phase == WAITING
    k0 = 20
    s, _ = on_feedback(s, p, opts, k0 * DT, p.q[0], 5.0 + k0 * DT + 0.06)   # starts, 60 ms late
    for k in range(k0 + 1, k0 + 200):
        s, _ = on_feedback(s, p, opts, k * DT, p.at(k * DT - s.t_zero).q, 5.0 + k * DT)
    assert "clock" not in s.reason and s.finished and s.ok
    # the project's RAPID module starts at the first sample: one waiting message, itself late
    s = SessionState()
    s, _ = on_feedback(s, p, opts, 0.0, p.q[0], 5.0 + 0.06)
    for k in range(1, 200):
        s, _ = on_feedback(s, p, opts, k * DT, p.at(k * DT - s.t_zero).q, 5.0 + k * DT)
    assert "clock" not in s.reason and s.finished and s.ok


def test_a_stamp_a_little_older_than_the_last_is_answered_as_it_stood():
    """A message delivered out of order by a robot that sends no sequence number looks like a
    clock stepped back by a cycle or two: within clock_slack it is answered with the reference
    in force, and the stream goes on without a step (it stopped the motion)."""
    p = _plan(duration=0.5)
    opts = StreamOptions(start_hold=0.0, end_hold=0.02)
    order = list(range(200))
    order[50], order[51] = 51, 50
    stamps = [1000.0 + k * DT for k in order]
    received = [5.0 + i * DT for i in range(200)]
    out = _clocked(p, opts, stamps, received)
    assert all("clock" not in s.reason for s, _ in out)
    np.testing.assert_array_equal(out[51][1].q, out[50][1].q)      # answered as it stood
    steps = [np.max(np.abs(b[1].q - a[1].q)) for a, b in zip(out, out[1:])]
    assert max(steps) < 2 * np.max(np.abs(np.diff(p.q, axis=0)))   # no step beyond the plan's
    assert out[-1][0].finished and out[-1][0].ok
