"""The real-time loop of ``slosh stream``: receive the robot's state, answer it, log it.

Each message is answered at once with the session's reference for the message's own time stamp
(:mod:`slosh_cli.core.execute.session`), so that a lost message (a gap in the robot's sequence
numbers) or a late one shifts nothing: the reference is the plan at the robot's clock. When
several messages queued up (the PC was late), only the newest is answered. The fed-back joints
are logged with the robot's time stamps, in plan time, for ``slosh verify``.

A robot that sends nothing for ``silence`` seconds has stopped answering: during the motion the
stream stops (a few zero-speed hold answers go to its last address, in case it still listens)
and the session fails; after the motion that is the normal end.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.execute.reference import JointPlan
from slosh_cli.core.execute.session import (
    SessionState,
    StreamOptions,
    on_feedback,
    on_silence,
    stop,
)
from slosh_cli.errors import ModelError
from slosh_cli.io.net.egm_endpoint import EgmEndpoint

HOLD_REPEATS = 3
"""Zero-speed hold answers sent to a robot that went quiet (UDP may lose some)."""


@dataclass(frozen=True)
class LinkOptions:
    """Network rules (s): ``silence`` without a message = the robot stopped answering;
    ``wait_robot`` for the first message; ``cycle`` the controller's; a gap above ``late_factor``
    cycles with consecutive sequence numbers counts as a late message."""

    silence: float = 0.2
    wait_robot: float = 30.0
    cycle: float = 0.004
    late_factor: float = 1.5


@dataclass(frozen=True)
class LinkStats:
    """Messages received and answered; lost (sequence gaps), skipped (queued behind a newer one),
    late (gap above late_factor cycles without loss), malformed, stale (older than one already
    answered: UDP may deliver out of order); the longest gap between two messages (s) and
    between reception and answer (s)."""

    received: int = 0
    answered: int = 0
    lost: int = 0
    skipped: int = 0
    late: int = 0
    malformed: int = 0
    stale: int = 0
    max_gap: float = 0.0
    max_answer: float = 0.0


@dataclass(frozen=True)
class StreamResult:
    """How the session ended, the link figures, the log (plan time s, fed-back joints rad) and
    the robot's address."""

    state: SessionState
    stats: LinkStats
    t: np.ndarray
    q: np.ndarray
    peer: tuple | None


def _count(stats: LinkStats, msg, prev, skipped: int, link: LinkOptions) -> LinkStats:
    lost, late, gap = stats.lost, stats.late, stats.max_gap
    if prev is not None:
        dseq = None if msg.seqno is None or prev.seqno is None else (msg.seqno - prev.seqno) & 0xFFFFFFFF
        g = msg.received - prev.received
        gap = max(gap, g)
        if dseq is not None and 1 < dseq < 0x80000000:   # farther: the numbering restarted
            lost += dseq - 1 - skipped
        elif g > link.late_factor * link.cycle:
            late += 1
    return dataclasses.replace(stats, received=stats.received + 1 + skipped, skipped=stats.skipped + skipped,
                               lost=lost, late=late, max_gap=gap)


STALE_WINDOW = 64
"""Sequence numbers back within which a message is taken as delivered out of order (UDP's
reordering spans a few datagrams); farther back is a restart of the numbering, followed."""


def _stale(msg, prev) -> bool:
    """A message delivered out of order: up to STALE_WINDOW sequence numbers before (or the same
    as) the previous one, modulo 2^32, and stamped no later. A numbering that restarts while the
    clock runs on, or one that never advances, is no such message."""
    if prev is None or msg.seqno is None or prev.seqno is None or msg.t > prev.t:
        return False
    back = (prev.seqno - msg.seqno) & 0xFFFFFFFF
    return back <= STALE_WINDOW


def run_stream(ep: EgmEndpoint, plan: JointPlan, opts: StreamOptions, link: LinkOptions,
               stop_requested: Callable[[], bool] = lambda: False) -> StreamResult:
    """Stream ``plan`` to the robot talking to ``ep`` until the session ends."""
    s, stats = SessionState(), LinkStats()
    log_t: list[float] = []
    log_q: list[np.ndarray] = []
    prev = None
    bound = (link.wait_robot + opts.wait_start + opts.start_hold + plan.duration + opts.end_hold
             + opts.stop_hold + 10 * link.silence + 1.0)
    t_end = time.monotonic() + bound
    while not s.finished:
        msg, skipped = ep.receive(link.wait_robot if prev is None else link.silence)
        if msg is None:
            if prev is None:
                s = dataclasses.replace(s, finished=True, ok=False, reason=(
                    f"no EGM message from the robot on UDP port {ep.address[1]} within {link.wait_robot:g} s "
                    "(is the RAPID EGM module running, and its transmission protocol pointed at this PC?)"))
                break
            s = on_silence(s, prev.t, link.silence)
            if s.last is not None:
                for _ in range(HOLD_REPEATS):
                    ep.send(s.last, prev.addr)
            break
        if time.monotonic() > t_end:
            s, ref = stop(s, msg.t, f"the session exceeded its time bound ({bound:.1f} s)", msg.q)
            ep.send(ref)
            s = dataclasses.replace(s, finished=True, ok=False)
            break
        if _stale(msg, prev):   # answered with the reference in force; the session goes on
            stats = dataclasses.replace(stats, received=stats.received + 1 + skipped,
                                        stale=stats.stale + 1)
            if s.last is not None:
                ep.send(s.last)
            continue
        stats = _count(stats, msg, prev, skipped, link)
        prev = msg
        if stop_requested() and not s.finished:
            s, ref = stop(s, msg.t, "interrupted (Ctrl-C): holding the last reference", msg.q)
        try:
            s, ref = on_feedback(s, plan, opts, msg.t, msg.q, msg.received)
        except ModelError as exc:
            s = dataclasses.replace(s, finished=True, ok=False, reason=str(exc))
            break
        if ep.send(ref):
            stats = dataclasses.replace(stats, answered=stats.answered + 1,
                                        max_answer=max(stats.max_answer, time.monotonic() - msg.received))
        if s.started:
            tau = msg.t - s.t_zero
            if not log_t or tau > log_t[-1]:
                log_t.append(tau)
                log_q.append(msg.q)
    stats = dataclasses.replace(stats, malformed=ep.bad_messages)
    q = np.array(log_q) if log_q else np.zeros((0, plan.nq))
    return StreamResult(state=s, stats=stats, t=np.array(log_t), q=q, peer=None if prev is None else prev.addr)


def interrupt_flag() -> tuple[Callable[[], bool], Callable[..., None]]:
    """A flag for Ctrl-C: (is_set, handler). The first SIGINT sets it; the stream then holds."""
    state = {"set": False}

    def handler(*_):
        if state["set"]:
            raise KeyboardInterrupt
        state["set"] = True

    return (lambda: state["set"]), handler


__all__ = ["LinkOptions", "LinkStats", "StreamResult", "interrupt_flag", "run_stream"]
