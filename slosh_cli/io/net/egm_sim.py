"""A SIMULATED IRC5 EGM peer, on the loopback interface only: for tests and demos, not a robot.

It plays the controller's side of EGM joint mode: every cycle (4 ms) it sends an ``EgmRobot``
message (header with sequence number and time, fed-back joints, planned joints, motors on, EGM
running) to the PC's port on 127.0.0.1, takes the newest ``EgmSensor`` answer as its reference
(the previous one stays in force when none arrived, as on the real controller) and moves its
joints toward it with :func:`slosh_cli.core.execute.joint_mode.joint_mode_step` (first-order
position loop, speed feed-forward, low-pass filter, speed limits). It can lose a share of the
messages each way (seeded, reproducible) and stop answering at a given time. It stops by itself
after ``max_time`` seconds of its clock or ``max_messages`` messages.

An answer that misses its cycle matters: the controller then keeps the previous reference for a
cycle, and its position loop pulls the joints back by k_p dt of a cycle's motion, a glitch of a
fraction of a millimetre that a 3-4 Hz sloshing mode picks up (``reply_wait`` isolates the
effect of deliberate drops from the scheduling of the machine the simulation runs on).

Its socket is bound to 127.0.0.1 and it sends to 127.0.0.1 only: there is no option for any
other address.
"""

from __future__ import annotations

import math
import select
import socket
import threading
import time
from dataclasses import dataclass

import numpy as np
from abb_robot_client._egm_protobuf import egm_pb2
from google.protobuf.message import DecodeError

from slosh_cli.core.execute.joint_mode import JointModeParams, JointModeState, joint_mode_step
from slosh_cli.errors import ModelError

LOOPBACK = "127.0.0.1"
"""The only address the simulated controller binds or sends to."""

IRB140_SPEED_DEG = (200.0, 200.0, 260.0, 360.0, 360.0, 450.0)
"""IRB 140 joint speed limits, deg/s (ROS-Industrial abb_irb140_support, as in robots/irb140.urdf)."""


@dataclass(frozen=True)
class SimOptions:
    """The simulated controller. Joints in deg, speeds in deg/s, times in s, drop a share in [0, 1).

    ``reply_wait`` > 0: after each message, wait up to that long for the answer before the next
    cycle (an ideal link: no answer misses its cycle unless dropped; the simulated clock then runs
    behind the wall clock). 0: real time, as the controller, which never waits.
    ``comm_timeout``: once answers have come, the session ends when none came for this long (s,
    of its clock), as EGMSetupUC's \\CommTimeout (1 s by default) ends the controller's; None:
    it runs on to ``max_time``.
    """

    q0_deg: tuple[float, ...]
    v_max_deg: tuple[float, ...] = IRB140_SPEED_DEG
    kp: float = 20.0
    lp_hz: float = 100.0
    cycle: float = 0.004
    drop: float = 0.0
    seed: int = 0
    silent_after: float | None = None
    max_time: float = 60.0
    max_messages: int | None = None
    reply_wait: float = 0.0
    comm_timeout: float | None = 1.0

    def __post_init__(self) -> None:
        if len(self.q0_deg) != len(self.v_max_deg):
            raise ModelError(f"{len(self.q0_deg)} start joints but {len(self.v_max_deg)} speed limits")
        if not 0.0 <= self.drop < 1.0:
            raise ModelError(f"drop must be a share in [0, 1), got {self.drop}")
        if not (0 < self.max_time < math.inf):
            raise ModelError("max_time must be finite and > 0 s (the simulation stops by itself)")


class SimulatedIrc5:
    """The SIMULATED controller, run in a thread: ``with SimulatedIrc5(port, opts) as sim: ...``.

    After it stops, ``history`` holds per cycle (robot time s, joints rad, reference rad);
    ``sent``, ``received``, ``dropped_out``, ``dropped_in`` count the messages, ``missed`` the
    cycles that began without a new answer once answers had started to come.
    """

    def __init__(self, pc_port: int, opts: SimOptions) -> None:
        self.opts = opts
        self.target = (LOOPBACK, int(pc_port))
        self.params = JointModeParams(v_max=tuple(math.radians(v) for v in opts.v_max_deg), kp=opts.kp,
                                      lp_hz=opts.lp_hz, cycle=opts.cycle)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((LOOPBACK, 0))
        self._sock.setblocking(False)
        self._stop = threading.Event()
        self._silent = threading.Event()
        self._thread = threading.Thread(target=self._run, name="simulated-irc5", daemon=True)
        self._rng = np.random.default_rng(opts.seed)
        self.history: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.sent = self.received = self.dropped_out = self.dropped_in = self.missed = 0
        self.error: BaseException | None = None

    def __enter__(self) -> SimulatedIrc5:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)
        self._sock.close()

    def join(self, timeout: float | None = None) -> None:
        self._thread.join(timeout)

    def go_silent(self) -> None:
        """Stop answering from now on (the thread keeps simulating until it stops)."""
        self._silent.set()

    def _latest_reference(self, q_ref: np.ndarray, qd_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        while True:
            try:
                data = self._sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return q_ref, qd_ref
            except OSError:
                return q_ref, qd_ref
            self.received += 1
            if self._rng.random() < self.opts.drop:
                self.dropped_in += 1
                continue
            msg = egm_pb2.EgmSensor()
            try:
                msg.ParseFromString(data)
            except DecodeError:
                continue
            joints = list(msg.planned.joints.joints)
            if len(joints) == len(q_ref):
                q_ref = np.radians(joints)
                speeds = list(msg.speedRef.joints.joints)
                qd_ref = np.radians(speeds) if len(speeds) == len(q_ref) else np.zeros(len(q_ref))

    def _message(self, k: int, t: float, q: np.ndarray, q_ref: np.ndarray) -> bytes:
        m = egm_pb2.EgmRobot()
        m.header.seqno = k & 0xFFFFFFFF
        m.header.tm = int(round(1000 * t)) & 0xFFFFFFFF
        m.header.mtype = egm_pb2.EgmHeader.MSGTYPE_DATA
        m.feedBack.joints.joints.extend(np.degrees(q).tolist())
        m.feedBack.time.sec = int(t)
        m.feedBack.time.usec = int(round(1e6 * (t - int(t))))
        m.planned.joints.joints.extend(np.degrees(q_ref).tolist())
        m.motorState.state = egm_pb2.EgmMotorState.MOTORS_ON
        m.mciState.state = egm_pb2.EgmMCIState.MCI_RUNNING
        m.rapidExecState.state = egm_pb2.EgmRapidCtrlExecState.RAPID_RUNNING
        return m.SerializeToString()

    def _run(self) -> None:
        try:
            self._loop()
        except BaseException as exc:  # reported to the test/demo that runs it
            self.error = exc

    def _loop(self) -> None:
        o = self.opts
        s = JointModeState(q=np.radians(o.q0_deg), v=np.zeros(len(o.q0_deg)))
        q_ref, qd_ref = s.q.copy(), np.zeros(len(o.q0_deg))
        n_max = int(o.max_time / o.cycle)
        if o.max_messages is not None:
            n_max = min(n_max, o.max_messages)
        next_wall = time.monotonic()
        answered_at = None   # its clock's time of the last answer
        for k in range(n_max):
            if self._stop.is_set():
                return
            delay = next_wall - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            # one message per cycle of the simulated clock, never a burst to catch up
            next_wall = max(next_wall + o.cycle, time.monotonic())
            t = k * o.cycle
            before = self.received - self.dropped_in
            q_ref, qd_ref = self._latest_reference(q_ref, qd_ref)
            if self.received - self.dropped_in > before:
                answered_at = t
            elif before > 0 and not self._silent.is_set():
                self.missed += 1
            if (o.comm_timeout is not None and answered_at is not None
                    and t - answered_at >= o.comm_timeout):
                return   # the PC went away: the controller ends the session
            s = joint_mode_step(self.params, s, q_ref, qd_ref)
            self.history.append((t, s.q.copy(), q_ref.copy()))
            silent = self._silent.is_set() or (o.silent_after is not None and t >= o.silent_after)
            if silent:
                continue
            if self._rng.random() < o.drop:
                self.dropped_out += 1
                continue
            try:
                self._sock.sendto(self._message(k, t, s.q, q_ref), self.target)
                self.sent += 1
            except OSError:
                continue
            if o.reply_wait > 0:
                select.select([self._sock], [], [], o.reply_wait)
