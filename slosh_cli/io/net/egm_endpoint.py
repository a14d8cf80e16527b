"""The PC side of EGM: a UDP endpoint that answers each ``EgmRobot`` message with an ``EgmSensor``.

The robot is the UDP client: it sends its state every cycle (4 ms) to the address and port of
its transmission protocol (6510 is the usual one) and takes the answer, sent back to the address
the message came from, as its reference. Messages are ABB's ``egm.proto`` as generated in
``abb_robot_client._egm_protobuf.egm_pb2``; the robot's messages are parsed by
``abb_robot_client.egm.EGM.receive_from_robot``. This class is that EGM class with two changes:

* the socket is bound to the address given (``EGM`` binds every interface; a cell PC should
  listen on the robot's network only, and the tests on loopback only);
* the answer carries the time header (``tm``, ms) and one sequence number per message
  (``EGM.send_to_robot`` sets no time and counts two per message).

Joint values on the wire are degrees and deg/s (EGM's units); SI everywhere else.
"""

from __future__ import annotations

import errno
import socket
import time
from dataclasses import dataclass

import numpy as np
from abb_robot_client._egm_protobuf import egm_pb2
from abb_robot_client.egm import EGM
from google.protobuf.message import DecodeError

from slosh_cli.core.execute.reference import JointReference
from slosh_cli.errors import InputError

DEFAULT_PORT = 6510
"""UDP port of the robot's EGM transmission protocol in most public configurations."""


@dataclass(frozen=True)
class RobotMessage:
    """One robot state: its time (s, the controller's clock), sequence number, fed-back joints
    (rad), whether its motion control runs EGM, the sender's address, and the PC's reception time."""

    t: float
    seqno: int | None
    q: np.ndarray
    mci_running: bool | None
    addr: tuple
    received: float


TM_WRAP = 2 ** 32
"""The header's ``tm`` is a uint32 of milliseconds (egm.proto): it wraps every 49.7 days."""


class _RobotClock:
    """The controller's time stamp of each message, s: the feedback time (sec, usec), else the
    header's ms, unwrapped (a wrap read as such would step the plan back 49.7 days, which the
    session refuses; unwrapped, a stream across it goes on)."""

    def __init__(self) -> None:
        self._wraps = 0
        self._tm: int | None = None

    def __call__(self, msg) -> float | None:
        if msg.HasField("feedBack") and msg.feedBack.HasField("time"):
            return msg.feedBack.time.sec + 1e-6 * msg.feedBack.time.usec
        if msg.HasField("header") and msg.header.HasField("tm"):
            tm = int(msg.header.tm)
            if self._tm is not None and tm - self._tm > TM_WRAP // 2:
                # a message from before the last wrap, delivered late: its own count of wraps
                return 1e-3 * (tm + (self._wraps - 1) * TM_WRAP)
            if self._tm is not None and self._tm - tm > TM_WRAP // 2:
                self._wraps += 1
            self._tm = tm
            return 1e-3 * (tm + self._wraps * TM_WRAP)
        return None


class EgmEndpoint(EGM):
    """A bound EGM endpoint. ``receive`` returns the newest robot state, ``send`` answers it."""

    def __init__(self, host: str = "0.0.0.0", port: int = DEFAULT_PORT) -> None:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((host, port))
        except OSError as exc:
            sock.close()
            if exc.errno == errno.EADDRINUSE:   # the port; anything else is the address
                raise InputError(f"cannot listen on UDP {host}:{port}: {exc.strerror or exc} "
                                 "(is another program using the port?)", field="--port") from exc
            raise InputError(f"cannot listen on UDP {host}:{port}: {exc.strerror or exc} (give "
                             "an address of this machine on the robot's network, or 127.0.0.1)",
                             field="--bind") from exc
        # the attributes EGM.__init__ would set, without its bind to every interface
        self.socket = sock
        self.send_sequence_number = 0
        self.egm_addr = None
        self.count = 0
        self.bad_messages = 0
        self.send_failures = 0
        self._t0 = time.monotonic()
        self._clock = _RobotClock()

    @property
    def address(self) -> tuple[str, int]:
        return self.socket.getsockname()

    def __enter__(self) -> EgmEndpoint:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _receive_one(self, timeout: float) -> RobotMessage | None:
        deadline = time.monotonic() + timeout
        while True:
            try:
                ok, state = self.receive_from_robot(max(0.0, deadline - time.monotonic()))
            except DecodeError:
                ok, state = False, None
                self.bad_messages += 1
            if ok and state.joint_angles is not None and len(state.joint_angles) > 0:
                msg = state.robot_message
                t = self._clock(msg)
                now = time.monotonic()
                mci = None
                if msg.HasField("mciState"):
                    mci = msg.mciState.state == egm_pb2.EgmMCIState.MCI_RUNNING
                return RobotMessage(t=now if t is None else t,
                                    seqno=msg.header.seqno if msg.header.HasField("seqno") else None,
                                    q=np.radians(np.asarray(state.joint_angles, dtype=float)),
                                    mci_running=mci, addr=self.egm_addr, received=now)
            if ok:  # a message without joint feedback
                self.bad_messages += 1
            if time.monotonic() >= deadline:
                return None

    def receive(self, timeout: float) -> tuple[RobotMessage | None, int]:
        """The newest robot message within ``timeout`` s (None if none) and how many older ones
        queued behind it were skipped (answering those would only delay the answer that counts)."""
        msg = self._receive_one(timeout)
        skipped = 0
        while msg is not None:
            newer = self._receive_one(0.0)
            if newer is None:
                break
            msg, skipped = newer, skipped + 1
        return msg, skipped

    def send(self, ref: JointReference, addr: tuple | None = None) -> bool:
        """Answer with the reference (planned joints and speed reference), to ``addr`` or the
        sender of the last message. False if there is nobody to answer or the send failed."""
        addr = addr or self.egm_addr
        if addr is None:
            return False
        self.send_sequence_number += 1
        out = egm_pb2.EgmSensor()
        out.header.seqno = self.send_sequence_number & 0xFFFFFFFF
        out.header.tm = int(1000 * (time.monotonic() - self._t0)) & 0xFFFFFFFF
        out.header.mtype = egm_pb2.EgmHeader.MSGTYPE_CORRECTION
        out.planned.joints.joints.extend(np.degrees(ref.q).tolist())
        out.speedRef.joints.joints.extend(np.degrees(ref.qd).tolist())
        try:
            self.socket.sendto(out.SerializeToString(), addr)
        except OSError:
            self.send_failures += 1
            return False
        return True
