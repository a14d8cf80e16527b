"""The time-optimal container trajectory as the reference the reactive QP tracks
(``slosh plan --method optimal``).

:func:`slosh_cli.core.min_time.optimal_legs.plan_legs` plans the legs before the run (one angle),
:func:`slosh_cli.core.min_time.certified_reference.certified_plan` picks the angle so that they
certify below the limit; :class:`OptimalReference` replays such a plan to the controller.

At run time ``next`` returns the precomputed sample one step ahead. A leg follows the previous
one without waiting (it was planned from the slosh state the previous leg leaves at arrival;
waiting would change its phase); after the last leg the reference holds the last stop until the
actual container has arrived (``ArrivalTolerance``) and is then ``finished``. It records the
largest distance between the actual state and the sample it was asked to track
(``max_deviation``): when joint limits or the QP's cone bind, the QP deviates from the reference
and this says by how much.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.min_time.optimal_legs import Leg, OptimalPlan
from slosh_cli.core.reactive.reference import ArrivalTolerance, Reference


class OptimalReference:
    """A :class:`slosh_cli.core.reactive.reference.ReferenceSource` replaying a planned
    :class:`slosh_cli.core.min_time.optimal_legs.OptimalPlan` (one replay per run: it keeps the
    run's state).

    Args:
        plan: the legs to replay.
        tol: when the container counts as arrived at the last stop.
    """

    def __init__(self, plan: OptimalPlan, tol: ArrivalTolerance = ArrivalTolerance()) -> None:
        self.plan = plan
        self.tol = tol
        self.leg = 0
        self.k = 0
        self.finished = False
        self.max_deviation = 0.0
        self._last: np.ndarray | None = None

    @property
    def legs(self) -> tuple[Leg, ...]:
        return self.plan.legs

    @property
    def targets(self) -> np.ndarray:
        return self.plan.targets

    @property
    def scales(self) -> list[float]:
        return self.plan.scales

    @property
    def planned_alpha(self) -> float:
        return self.plan.planned_alpha

    @property
    def certified(self) -> float:
        return self.plan.certified

    @property
    def planned_time(self) -> float:
        return self.plan.planned_time

    def _arrived(self, x: np.ndarray, xd: np.ndarray, wp: np.ndarray) -> bool:
        t = self.tol
        return (np.linalg.norm(x[:3] - wp[:3]) <= t.position and abs(x[3] - wp[3]) <= t.yaw
                and np.linalg.norm(xd[:3]) <= t.speed and abs(xd[3]) <= t.speed)

    def next(self, x: np.ndarray, xd: np.ndarray, xdd: np.ndarray) -> Reference:
        x = np.asarray(x, dtype=float)
        if self._last is not None:
            self.max_deviation = max(self.max_deviation, float(np.linalg.norm(x[:3] - self._last)))
        legs, targets = self.plan.legs, self.plan.targets
        leg = legs[self.leg]
        if self.k >= leg.n and not self.finished:
            if self.leg + 1 < len(legs):
                # next leg right away: it was planned from this leg's slosh state at arrival,
                # which waiting would change (the QP tracks the stop within its tolerance)
                self.leg += 1
                self.k = 0
                leg = legs[self.leg]
            elif self._arrived(x, np.asarray(xd, dtype=float), targets[leg.stop]):
                self.finished = True
        if self.finished:
            wp = targets[-1]
            z = np.zeros(4)
            self._last = wp[:3].copy()
            return Reference(wp.copy(), z, z, len(targets) - 1, True)
        self.k = min(self.k + 1, leg.n)
        k = self.k
        self._last = leg.position[k, :3].copy()
        acc = leg.acceleration[k] if k < leg.n else np.zeros(4)
        return Reference(leg.position[k].copy(), leg.velocity[k].copy(), acc.copy(),
                         int(leg.target[k]), False)
