"""The streaming session as a pure state machine: what to answer the robot, and when to stop.

The robot (IRC5 EGM) sends its fed-back joints every cycle and uses the latest answer as its
reference; an answer that does not arrive leaves the previous reference in force (ABB,
*Application manual - Externally Guided Motion*, 3HAC073318-001, data flow of the UdpUc
interface). So every answer must be safe on its own, and the session must end on a message that
holds still (zero speed reference): a robot left with a non-zero speed reference keeps moving
with it.

Phases:

* ``waiting``: until the fed-back joints match the plan's first sample within ``start_tol``,
  answer with the first fed-back position (hold where the robot is: never pull it to the start,
  which would move it joint-interpolated with nothing keeping the container upright).
* ``streaming``: plan time ``tau`` runs with the robot's clock from ``-start_hold`` (the first
  sample held while the controller ramps EGM in) to the end of the plan.
* ``holding``: the last sample at zero speed, until the robot goes quiet or ``end_hold`` passes.
* ``stopped``: stopped early (interrupt, deviation, silence, no start, a jump of the robot's
  clock): the last reference at zero speed, for ``stop_hold``.

The reference is the plan at the robot's own time stamp, so that a lost or late message shifts
nothing; a stamp that jumps would then make the reference jump with it (a clock stepped back by
0.5 s commands the joints half a second back along the plan, in one cycle). A stamp is therefore
checked against the PC's monotonic clock: the robot's time may not go back by more than
``clock_slack`` (less is a message delivered out of order, answered as it stood), nor step ahead
of the PC's by more than that beyond the clocks' offset (the network's delays only make a
message later on the PC's clock, never earlier: ahead is the robot's clock, not the network).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.execute.reference import JointPlan, JointReference
from slosh_cli.errors import ModelError

WAITING, STREAMING, HOLDING, STOPPED = "waiting", "streaming", "holding", "stopped"

CLOCK_SLACK = 0.05
"""s: how far a stamp may step ahead of the PC's clock (beyond the largest lead seen, the
clocks' offset less the least delay), or back, before the session stops; a stamp less than this
older than the last is a message delivered out of order. 12 cycles of 4 ms: a plan advanced by
that in one answer is what a burst of lost messages of the same length does too (the silence
limit is 200 ms)."""


@dataclass(frozen=True)
class StreamOptions:
    """Start, hold and abort rules (SI: rad, s)."""

    start_tol: float = math.radians(0.1)
    start_hold: float = 0.1
    end_hold: float = 2.0
    stop_hold: float = 0.5
    wait_start: float = 10.0
    max_deviation: float = math.radians(3.0)
    clock_slack: float = CLOCK_SLACK

    def __post_init__(self) -> None:
        for name in ("start_tol", "max_deviation", "clock_slack"):
            if not getattr(self, name) > 0:
                raise ModelError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("start_hold", "end_hold", "stop_hold", "wait_start"):
            val = getattr(self, name)
            if not (val >= 0 and math.isfinite(val)):
                raise ModelError(f"{name} must be a finite time >= 0 s, got {val}")


@dataclass(frozen=True)
class SessionState:
    """Where the session is. ``t_zero`` is the robot time of plan time 0; ``t_phase`` the robot
    time the phase began; ``hold`` the position held in waiting/holding/stopped."""

    phase: str = WAITING
    t_zero: float | None = None
    t_phase: float | None = None
    hold: np.ndarray | None = None
    last: JointReference | None = None
    finished: bool = False
    ok: bool = False
    reason: str = ""
    max_deviation: float = 0.0
    t_last: float | None = None
    lead_max: float | None = None

    @property
    def started(self) -> bool:
        return self.t_zero is not None


def _hold(q: np.ndarray, tau: float) -> JointReference:
    return JointReference(np.array(q, dtype=float), np.zeros(len(q)), tau)


def start_error(plan: JointPlan, q_fb: np.ndarray) -> tuple[int, float]:
    """The joint (0-based) farthest from the first sample and its distance (rad)."""
    err = np.abs(np.asarray(q_fb, dtype=float) - plan.q[0])
    j = int(np.argmax(err))
    return j, float(err[j])


def _clock_jump(s: SessionState, opts: StreamOptions, t_robot: float,
                received: float | None) -> tuple[SessionState, str | None]:
    """The state with this stamp noted, and why the robot's clock cannot be followed (None: it
    can): a stamp before the previous one, or one that stepped by more than ``opts.clock_slack``
    with its lead over the PC's clock (``t_robot - received``, ``received`` on any origin; None:
    not checked) above the largest lead seen by more than that. The lead is the clocks' offset
    less the message's delay: a late message lowers it, only a clock that jumps ahead raises it;
    a burst of lost messages steps the stamp and the arrival alike. After a jump the lead is
    measured afresh. While waiting for the start nothing follows the clock: its messages only
    set the lead (a jump there re-bases it), so that one late message at the start is no
    baseline."""
    lead = None if received is None else t_robot - received
    back = s.t_last is not None and t_robot < s.t_last
    ahead = lead is not None and s.lead_max is not None and lead > s.lead_max + opts.clock_slack
    stepped = s.t_last is not None and t_robot - s.t_last > opts.clock_slack
    why = None
    if s.phase != WAITING and back:
        why = (f"the robot's clock went back {s.t_last - t_robot:.3f} s (from {s.t_last:.3f} to "
               f"{t_robot:.3f} s): the plan cannot follow it")
    elif s.phase != WAITING and ahead and stepped:
        why = (f"the robot's clock jumped {lead - s.lead_max:.3f} s ahead of this PC's "
               f"(limit {opts.clock_slack:g} s): the plan cannot follow it")
    rebase = why is not None or (s.phase == WAITING and (back or ahead))
    lead_max = s.lead_max if lead is None else (
        lead if s.lead_max is None or rebase else max(s.lead_max, lead))
    return dataclasses.replace(s, t_last=t_robot, lead_max=lead_max), why


def on_feedback(s: SessionState, plan: JointPlan, opts: StreamOptions, t_robot: float,
                q_fb: np.ndarray, received: float | None = None
                ) -> tuple[SessionState, JointReference]:
    """The next state and the reference to answer a feedback message stamped ``t_robot`` (s),
    which reached the PC at ``received`` (s, the PC's monotonic clock; None: the stamp is only
    checked for going back)."""
    q_fb = np.asarray(q_fb, dtype=float)
    if q_fb.shape != (plan.nq,):
        raise ModelError(f"the robot reports {q_fb.size} joints, the plan has {plan.nq}")
    if s.finished:
        return s, s.last
    if s.last is not None and s.t_last is not None and 0 < s.t_last - t_robot <= opts.clock_slack:
        # an older stamp, by less than the slack: a message delivered out of order (a robot
        # that sends no sequence number), answered with the reference in force
        return s, s.last
    s, jump = _clock_jump(s, opts, t_robot, received)
    if jump is not None:
        return stop(s, t_robot, jump, q_fb)
    if s.phase == WAITING:
        if s.t_phase is None:
            s = dataclasses.replace(s, t_phase=t_robot, hold=q_fb.copy())
        j, err = start_error(plan, q_fb)
        if err <= opts.start_tol:
            s = dataclasses.replace(s, phase=STREAMING, t_zero=t_robot + opts.start_hold, t_phase=t_robot)
        elif t_robot - s.t_phase >= opts.wait_start:
            ref = _hold(s.hold, -math.inf)
            return dataclasses.replace(
                s, phase=STOPPED, t_phase=t_robot, last=ref,
                reason=f"the robot did not reach the first sample within {opts.wait_start:g} s: joint "
                       f"{j + 1} is {math.degrees(err):.3f} deg from it (tolerance "
                       f"{math.degrees(opts.start_tol):g} deg)"), ref
        else:
            ref = _hold(s.hold, -math.inf)
            return dataclasses.replace(s, last=ref), ref
    if s.phase == STREAMING:
        # the robot trails the previous reference by its lag; a larger gap means it is not following
        dev = float(np.max(np.abs(q_fb - s.last.q))) if s.last is not None and s.last.tau > -math.inf else 0.0
        s = dataclasses.replace(s, max_deviation=max(s.max_deviation, dev))
        if dev > opts.max_deviation:
            return stop(s, t_robot, f"the robot deviates {math.degrees(dev):.2f} deg from the reference "
                                    f"(limit {math.degrees(opts.max_deviation):g} deg)", q_fb)
        tau = t_robot - s.t_zero
        if tau >= plan.duration:
            s = dataclasses.replace(s, phase=HOLDING, t_phase=t_robot, hold=plan.q[-1].copy())
        else:
            ref = plan.at(tau)
            return dataclasses.replace(s, last=ref), ref
    tau = t_robot - s.t_zero if s.t_zero is not None else -math.inf
    ref = _hold(s.hold, tau)
    limit = opts.end_hold if s.phase == HOLDING else opts.stop_hold
    finished = t_robot - s.t_phase >= limit
    return dataclasses.replace(s, last=ref, finished=finished, ok=finished and s.phase == HOLDING), ref


def stop(s: SessionState, t_robot: float, reason: str, q_fb: np.ndarray | None = None) -> tuple[SessionState, JointReference]:
    """Stop early: hold the last reference sent (never a jump), or the robot's position if none."""
    if s.finished or s.phase == STOPPED:
        return s, s.last
    if s.phase == HOLDING:  # the plan is complete: stopping now is the normal end
        return dataclasses.replace(s, finished=True, ok=True), s.last
    q = s.last.q if s.last is not None else q_fb
    ref = _hold(q, s.last.tau if s.last is not None else -math.inf)
    return dataclasses.replace(s, phase=STOPPED, t_phase=t_robot, hold=ref.q, last=ref, reason=reason), ref


def on_silence(s: SessionState, t_robot_last: float, quiet_for: float) -> SessionState:
    """The robot sent nothing for ``quiet_for`` s: the normal end after the plan, a failure before."""
    if s.finished:
        return s
    if s.phase == HOLDING:
        return dataclasses.replace(s, finished=True, ok=True)
    reason = s.reason if s.phase == STOPPED else (
        f"the robot stopped answering ({1000 * quiet_for:.0f} ms without a message"
        + (f", at plan time {t_robot_last - s.t_zero:.3f} s)" if s.t_zero is not None else ", before the start)"))
    s, _ = stop(s, t_robot_last, reason)
    return dataclasses.replace(s, finished=True, ok=False)
