"""`slosh stream` against the SIMULATED IRC5 EGM peer, on 127.0.0.1 only.

Every run is bounded: the simulated controller stops by itself (max_time), the stream by its
own time bound and --wait-robot; the longest run is the sample plan's 4.2 s.
"""

import json
import math
import signal
import socket
import threading
from pathlib import Path

import numpy as np
import pytest

from slosh_cli.core.execute import JointModeParams, JointModeState, JointPlan, joint_mode_step
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.net.egm_sim import IRB140_SPEED_DEG, LOOPBACK, SimOptions, SimulatedIrc5
from slosh_cli.io.traj_csv import read_trajectory, trajectory_to_csv
from tests.conftest import invoke

ROOT = Path(__file__).resolve().parents[1]
START = (0.0, 20.0, 10.0, 0.0, 60.0, 0.0)
META = {"robot": "irb140", "tool": "0,0,0.1,180,0,0", "omega_n": "22.7", "xi": "0.008", "alpha_lim_deg": "15"}


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def short_traj(tmp_path_factory):
    """A certified 1 s rest-to-rest turn of joint 1 by 10 deg (cosine profile), sampled at 4 ms."""
    t = np.arange(0.0, 1.0 + 1e-9, 0.004)
    s = (1 - np.cos(np.pi * t)) / 2
    sd = np.pi / 2 * np.sin(np.pi * t)
    q = np.tile(np.radians(START), (t.size, 1))
    qd = np.zeros_like(q)
    q[:, 0] += np.radians(10) * s
    qd[:, 0] = np.radians(10) * sd
    path = tmp_path_factory.mktemp("short") / "short.csv"
    path.write_text(trajectory_to_csv(Trajectory(t=t, q=q, qd=qd), META))
    return path


@pytest.fixture(scope="module")
def sample_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "traj.csv"
    # the reactive plan (5 % planning margin): the optimal plan is certified within 0.5 % of the
    # limit, less than the simulated controller's tracking adds (README, "Executing a plan")
    r = invoke("plan", ROOT / "data" / "sample_path.yaml", "-o", out, "--quiet", "--method",
               "reactive")
    assert r.exit_code == 0, r.output
    return out


def _stream(traj, port, *extra):
    return invoke("stream", traj, "--bind", LOOPBACK, "--port", port, "--end-hold", "0.2",
                  "--wait-robot", "5", "--quiet", *extra)


def _sim(port, traj, **kw):
    q0 = tuple(np.degrees(read_trajectory(traj).traj.q[0]))
    kw.setdefault("max_time", 15.0)
    return SimulatedIrc5(port, SimOptions(q0_deg=q0, **kw))


def _offline(plan: JointPlan, n: int, start_hold_cycles: int) -> np.ndarray:
    """The same joint-mode model fed without a network: each cycle uses the answer to the
    previous message (the plan at the previous time stamp). Independent of the UDP code."""
    p = JointModeParams(v_max=tuple(np.radians(IRB140_SPEED_DEG)))
    s = JointModeState(q=plan.q[0].copy(), v=np.zeros(6))
    out = []
    for k in range(n):
        tau = (k - 1 - start_hold_cycles) * 0.004
        ref = plan.at(tau)
        s = joint_mode_step(p, s, ref.q, ref.qd)
        out.append(s.q.copy())
    return np.array(out)


def test_sample_plan_end_to_end_executed_motion_is_certified(sample_plan, tmp_path):
    """Stream the sample plan to the simulated controller (ideal link), log, verify the log."""
    port, log = free_port(), tmp_path / "executed.csv"
    with _sim(port, sample_plan, reply_wait=0.5) as sim:
        r = _stream(sample_plan, port, "--log", log, "--json")
    assert sim.error is None
    assert r.exit_code == 0, r.output
    rep = json.loads(r.stdout)
    assert rep["ok"] and rep["messages"]["lost"] == 0 and rep["messages"]["answered"] > 1000
    planned = json.loads(invoke("verify", sample_plan, "--json").stdout)
    v = invoke("verify", log, "--json")
    assert v.exit_code == 0, v.output
    executed = json.loads(v.stdout)
    a_plan = planned["models"]["nonlinear"]["alpha_max_deg"]
    a_exec = executed["models"]["nonlinear"]["alpha_max_deg"]
    # the simulated lag and filter change the certified angle by about 1 % (measured 14.09 -> 14.24)
    assert executed["pass"] and abs(a_exec - a_plan) < 0.03 * a_plan
    assert rep["deviation_from_plan"]["max_deg"] < 0.1
    # stream certified the motion executed itself, as verify does on the log
    assert rep["executed"]["pass"] is True
    assert rep["executed"]["nonlinear_deg"] == pytest.approx(a_exec, abs=1e-9)
    assert rep["executed"]["linear_deg"] == pytest.approx(
        executed["models"]["linear"]["alpha_max_deg"], abs=1e-9)
    # the log is the joint-mode model fed the plan one cycle late, to the last digit written
    tf = read_trajectory(log)
    plan = JointPlan.from_trajectory(read_trajectory(sample_plan).traj)
    k0 = int(round(-tf.traj.t[0] / 0.004))
    expected = _offline(plan, tf.traj.n, k0)
    np.testing.assert_allclose(np.degrees(tf.traj.q), np.degrees(expected), atol=2e-9)


def test_a_motion_executed_over_the_limit_fails_the_stream(sample_plan, tmp_path):
    """The plan passes its limit, the motion the simulated controller executes does not (its lag
    adds ~1 %: 14.255 -> 14.401 deg linear on an ideal link): streamed to the end, yet exit 1, one
    line naming both figures, and the log (complete, under its own name) says the same."""
    text = sample_plan.read_text()
    assert "# alpha_lim_deg: 15" in text
    tight = tmp_path / "tight.csv"
    tight.write_text(text.replace("# alpha_lim_deg: 15", "# alpha_lim_deg: 14.33", 1))
    assert invoke("verify", tight).exit_code == 0
    port, log = free_port(), tmp_path / "executed.csv"
    with _sim(port, tight, reply_wait=0.5):
        r = _stream(tight, port, "--log", log, "--json")
    assert r.exit_code == 1, r.output
    rep = json.loads(r.stdout)
    assert rep["ok"] and rep["executed"]["pass"] is False and rep["executed"]["exceeds"]
    assert rep["pass"] is False and rep["executed"]["alpha_lim_deg"] == 14.33
    (line,) = r.stderr.splitlines()
    assert line.startswith("error: the motion executed exceeds the limit") and "14.33" in line
    assert invoke("verify", log).exit_code == 1


def test_lost_messages_are_counted_and_the_stream_completes(short_traj, tmp_path):
    port = free_port()
    with _sim(port, short_traj, drop=0.05, seed=3, reply_wait=0.5) as sim:
        r = _stream(short_traj, port, "--json", "--log", tmp_path / "x.csv")
    assert r.exit_code == 0, r.output
    m = json.loads(r.stdout)["messages"]
    assert 0 < m["lost"] <= sim.dropped_out and sim.dropped_in > 0
    assert m["answered"] == m["received"] - m["skipped"]
    assert invoke("verify", tmp_path / "x.csv").exit_code == 0


def test_a_robot_that_stops_answering_stops_the_stream_with_a_partial_log(short_traj, tmp_path):
    port, log = free_port(), tmp_path / "executed.csv"
    log.write_text("an existing log\n")
    with _sim(port, short_traj, silent_after=0.5, reply_wait=0.5) as sim:
        r = _stream(short_traj, port, "--log", log, "--silence-ms", "100")
        sim.join(0.3)  # the simulated robot runs on after the stream gave up
    assert r.exit_code == 1
    assert "stopped answering" in r.stderr and "plan time" in r.stderr
    assert log.read_text() == "an existing log\n"
    partial = read_trajectory(tmp_path / "executed.partial.csv")
    assert 0.2 < partial.traj.t[-1] < 0.5
    # a second failed run keeps the first one's partial log: its own goes beside it
    first = (tmp_path / "executed.partial.csv").read_bytes()
    port = free_port()
    with _sim(port, short_traj, silent_after=0.5, reply_wait=0.5):
        assert _stream(short_traj, port, "--log", log, "--silence-ms", "100").exit_code == 1
    assert (tmp_path / "executed.partial.csv").read_bytes() == first
    assert read_trajectory(tmp_path / "executed.partial-2.csv").traj.n > 10
    # after going quiet the simulated robot got only zero-speed holds of the last reference
    refs = np.array([h[2] for h in sim.history if h[0] > 0.5 + 0.1 + 0.03])
    assert len(refs) > 20 and np.ptp(refs, axis=0).max() == 0.0


def test_no_start_unless_the_robot_is_at_the_first_sample(short_traj):
    port = free_port()
    q0 = tuple(np.degrees(read_trajectory(short_traj).traj.q[0]) + np.array([0, 0, 0.5, 0, 0, 0]))
    with SimulatedIrc5(port, SimOptions(q0_deg=q0, max_time=10.0, reply_wait=0.5)) as sim:
        r = _stream(short_traj, port, "--wait-start", "0.3", "--start-tol", "0.1")
    assert r.exit_code == 1
    assert "joint 3 is 0.500 deg" in r.stderr and "tolerance 0.1 deg" in r.stderr
    refs = np.degrees(np.array([h[2] for h in sim.history]))
    np.testing.assert_allclose(refs, np.tile(q0, (len(refs), 1)), atol=1e-9)  # held where it was


def test_ctrl_c_holds_the_last_reference(short_traj):
    port = free_port()
    q_start = read_trajectory(short_traj).traj.q[0]
    done = threading.Event()

    def interrupt_mid_motion():
        """Ctrl-C 0.3 s after the simulated robot's reference starts to move (bounded wait)."""
        for _ in range(1000):
            if done.wait(0.01):
                return
            if sim.history and np.any(np.abs(sim.history[-1][2] - q_start) > 1e-6):
                done.wait(0.3)
                signal.raise_signal(signal.SIGINT)
                return

    with _sim(port, short_traj, reply_wait=0.5) as sim:
        watcher = threading.Thread(target=interrupt_mid_motion, daemon=True)
        watcher.start()
        try:
            r = _stream(short_traj, port)
            sim.join(0.2)
        finally:
            done.set()
            watcher.join(5)
    assert r.exit_code == 130 and "interrupted" in r.stderr
    refs = np.array([h[2] for h in sim.history])
    moving = np.flatnonzero(np.any(np.diff(refs, axis=0) != 0, axis=1))
    last_change = moving[-1] + 1
    held = refs[last_change:]
    assert len(held) > 50 and np.ptp(held, axis=0).max() == 0.0
    # the held reference is where the plan was at the interrupt: a step of one cycle, no jump
    assert np.max(np.abs(refs[last_change] - refs[last_change - 1])) < np.radians(10) * np.pi / 2 * 0.004 * 1.01


def test_port_in_use_and_no_robot_and_uncertified_file(short_traj, tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((LOOPBACK, 0))
        r = _stream(short_traj, s.getsockname()[1])
    assert r.exit_code == 2 and "cannot listen on UDP" in r.stderr
    r = invoke("stream", short_traj, "--bind", LOOPBACK, "--port", free_port(), "--wait-robot", "0.3", "--quiet")
    assert r.exit_code == 1 and "no EGM message" in r.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text(short_traj.read_text().replace("# alpha_lim_deg: 15", "# alpha_lim_deg: 1"))
    r = invoke("stream", bad, "--bind", LOOPBACK, "--port", free_port(), "--wait-robot", "0.3")
    assert r.exit_code == 1 and "fails 'slosh verify'" in r.stderr


def test_the_simulated_controller_talks_to_loopback_only():
    sim = SimulatedIrc5(free_port(), SimOptions(q0_deg=START, max_time=0.1))
    try:
        assert sim._sock.getsockname()[0] == LOOPBACK and sim.target[0] == LOOPBACK == "127.0.0.1"
    finally:
        sim.stop()
    with pytest.raises(Exception, match="finite"):
        SimOptions(q0_deg=START, max_time=math.inf)


def test_the_headers_millisecond_clock_is_unwrapped_across_its_uint32_wrap():
    """``header.tm`` (uint32 ms, egm.proto) wraps every 49.7 days; read as it is, a stream across
    the wrap would step the plan back 4.3e6 s. The endpoint's clock counts the wraps; the
    feedback time (sec, usec) is taken as it is when present."""
    from abb_robot_client.egm import egm_pb2

    from slosh_cli.io.net.egm_endpoint import TM_WRAP, _RobotClock

    clock = _RobotClock()
    stamps = []
    for tm in (TM_WRAP - 8, TM_WRAP - 4, 0, 4, 8):
        msg = egm_pb2.EgmRobot()
        msg.header.tm = tm
        stamps.append(clock(msg))
    np.testing.assert_allclose(np.diff(stamps), 0.004, atol=1e-9)
    msg = egm_pb2.EgmRobot()
    msg.header.tm = 12
    msg.feedBack.time.sec, msg.feedBack.time.usec = 7, 250000
    assert clock(msg) == 7.25


def test_the_simulated_controller_ends_its_session_when_the_pc_stops_answering():
    """As EGMSetupUC's \\CommTimeout (1 s) ends a controller's session: a PC that answered for
    0.2 s and went away leaves the simulation running ~1 s more, not its whole --duration."""
    import time

    from abb_robot_client._egm_protobuf import egm_pb2

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as pc:
        pc.bind((LOOPBACK, 0))
        pc.settimeout(2.0)
        sim = SimulatedIrc5(pc.getsockname()[1], SimOptions(q0_deg=START, max_time=20.0))
        sim.start()
        answer = egm_pb2.EgmSensor()
        answer.planned.joints.joints.extend(START)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.2:
            _, addr = pc.recvfrom(65536)
            pc.sendto(answer.SerializeToString(), addr)
        sim.join(5.0)
        ended = time.monotonic() - t0
    assert not sim._thread.is_alive() and sim.error is None
    assert 1.0 <= ended < 3.0, ended


def test_a_log_within_the_limit_that_is_not_at_rest_is_no_excess(sample_plan, capsys):
    """Feedback noise of 1e-4 deg at the end hold makes verify read the log as not at rest: that
    is said as such, not as 'exceeds the limit' (the angle there is within it)."""
    from types import SimpleNamespace

    from slosh_cli.cli.stream_cmd import _executed
    from slosh_cli.core.liquid.model import LiquidModel

    tf = read_trajectory(sample_plan)
    rng = np.random.default_rng(1)
    noisy = tf.traj.q + np.radians(1e-4) * rng.standard_normal(tf.traj.q.shape)
    text = trajectory_to_csv(Trajectory(t=tf.traj.t, q=noisy), dict(tf.meta))
    res = SimpleNamespace(state=SimpleNamespace(ok=True))
    got = _executed(res, text, LiquidModel(22.7, 0.008), math.radians(15.0), quiet=True)
    assert got is not None and got["pass"] is False and got["exceeds"] is False
    assert got["alpha_max_deg"] < 15.0 and got["ends_at_rest"] is False
    assert "does not end at rest" in capsys.readouterr().err


def test_a_message_delivered_out_of_order_is_stale_not_a_clock_step():
    """UDP may swap two datagrams: the older one (older sequence number, older stamp) is stale,
    answered with the reference in force; it stopped the motion as 'the clock went back'. Its
    header.tm from before a wrap keeps its own count of wraps."""
    from types import SimpleNamespace

    from abb_robot_client.egm import egm_pb2

    from slosh_cli.io.net.egm_endpoint import TM_WRAP, _RobotClock
    from slosh_cli.io.net.egm_stream import _stale

    def msg(seq, t=1.0):
        return SimpleNamespace(seqno=seq, t=t)

    assert _stale(msg(50, 0.200), msg(51, 0.204)) and _stale(msg(51), msg(51))
    assert not _stale(msg(52), msg(51)) and not _stale(msg(0), msg(0xFFFFFFFF))
    assert _stale(msg(0xFFFFFFFF), msg(0)) and not _stale(msg(None), msg(3))
    # a numbering that restarts, or never advances, while the clock runs on: followed, not stale
    assert not _stale(msg(0, 20.004), msg(5079, 20.0)) and not _stale(msg(7, 1.004), msg(7, 1.0))
    assert not _stale(msg(5000 - 65, 0.9), msg(5000, 1.0))   # too far back: a restart
    clock = _RobotClock()

    def stamp(tm):
        m = egm_pb2.EgmRobot()
        m.header.tm = tm
        return clock(m)

    t = [stamp(TM_WRAP - 8), stamp(0), stamp(TM_WRAP - 4), stamp(4)]
    np.testing.assert_allclose(np.array(t) - t[0], [0.0, 0.008, 0.004, 0.012], atol=1e-9)
