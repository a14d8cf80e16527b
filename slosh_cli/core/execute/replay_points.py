"""Which samples a RAPID replay (``MoveAbsJ ... \\T:=``) keeps, and which of them are stops.

The 4 ms samples are far too dense for the controller's path planner (too many close points
raise IRC5 error 50078), so one point is kept every ``spacing`` seconds. A *stop* is a sample
where the plan's joints are at rest (every joint slower than ``stop_speed``; the slowest sample
of such a run): it is always kept and replayed as a ``fine`` point, so that the controller
stops there as the plan does; only moving points are blended with a zone. A run of rest that
lasts at least ``min_segment`` is replayed as a wait at the stop. No move is shorter than
``min_segment`` (a regular point that would leave a shorter move before a stop is dropped, its
time joins the move to the stop) or moves every joint less than ``min_move`` (dropped likewise):
each such merge is reported. The settling hold after the last stop is not replayed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slosh_cli.errors import ModelError

DEFAULT_SPACING = 0.048
"""Time between replayed points, s (12 samples at 4 ms)."""

MIN_SEGMENT = 0.024
"""Shortest move the replay emits, s. An assumption (ABB publishes no figure): six 4 ms cycles,
half the default spacing; ``--min-segment`` changes it."""


@dataclass(frozen=True)
class ReplayOptions:
    """Spacing and minimum move time (s), rest speed (rad/s) and minimum move (rad)."""

    spacing: float = DEFAULT_SPACING
    min_segment: float = MIN_SEGMENT
    stop_speed: float = math.radians(0.1)
    min_move: float = math.radians(0.001)

    def __post_init__(self) -> None:
        if not self.spacing > 0:
            raise ModelError(f"point spacing must be > 0 s, got {self.spacing}")
        if not 0 <= self.min_segment <= self.spacing:
            raise ModelError(f"the minimum move time must be in [0, spacing = {self.spacing:g}] s, "
                             f"got {self.min_segment}")
        if not (self.stop_speed > 0 and self.min_move >= 0):
            raise ModelError("stop_speed must be > 0 and min_move >= 0")


@dataclass(frozen=True)
class ReplayPoints:
    """Kept sample indices (the first is the start), per point: a stop (``fine``) or not, the
    time of the move to it (``dur``, s; 0 for the start) and the wait after arriving (s);
    ``notes`` says what was merged or dropped."""

    index: np.ndarray
    fine: np.ndarray
    dur: np.ndarray
    dwell: np.ndarray
    notes: tuple[str, ...]

    @property
    def n(self) -> int:
        return int(self.index.size)


def difference_slack(t: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """How far joint rates from differences of the positions (``qd``, (N, nq)) may be from the
    true rates at a momentary stop: the largest acceleration within two samples times the
    sample step. A joint braking to rest at a and leaving it at a moves a dt^2 / 2 in the step
    on either side, which central differences read as a dt / 2 (0.6 deg/s at 5 rad/s^2 and
    4 ms, six times ``stop_speed``): a planned stop on the way became a blended point."""
    from scipy.ndimage import maximum_filter1d

    acc = maximum_filter1d(np.abs(np.gradient(qd, t, axis=0)), size=5, axis=0)
    dt = np.gradient(t)
    return acc * dt[:, None]


def smooth_positions(q: np.ndarray) -> bool:
    """Whether joint positions (N, nq) are a smooth motion's, not noise's: the median fourth
    difference is below half the median third one (a plan's: 0.01-0.14; white noise's, also
    1e-4 deg of it, or coarse printing: 1.8). On noisy positions the slack of
    :func:`difference_slack` is the noise's and would make rests where the motion goes on (a
    log with 0.001 deg of noise got 4-6 stops for 2): they keep the plain rule."""
    if q.shape[0] < 6:
        return False
    m3 = float(np.median(np.abs(np.diff(q, 3, axis=0))))
    m4 = float(np.median(np.abs(np.diff(q, 4, axis=0))))
    return m3 == 0.0 or m4 < 0.5 * m3


def _rest_runs(speed: np.ndarray, at_rest: np.ndarray, end: int) -> list[tuple[int, int, int]]:
    """(first, slowest, last) sample of each run at rest (``at_rest``) up to ``end``; the start
    and the end are always rests (the replay starts at the first sample and stops at the last
    run's slowest, the plan's arrival: what follows is settling, not replayed)."""
    rest = at_rest[: end + 1].copy()
    rest[0] = rest[end] = True
    runs, k = [], 0
    while k <= end:
        if rest[k]:
            j = k
            while j + 1 <= end and rest[j + 1]:
                j += 1
            runs.append((k, k + int(np.argmin(speed[k:j + 1])), j))
            k = j + 1
        else:
            k += 1
    first, _, last = runs[0]
    runs[0] = (first, 0, last)
    return runs


def replay_points(t: np.ndarray, q: np.ndarray, qd: np.ndarray | None, opts: ReplayOptions = ReplayOptions(),
                  end: int | None = None) -> ReplayPoints:
    """Choose the replayed points of samples ``t`` (N,), joints ``q`` (N, nq) up to ``end``."""
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    end = t.size - 1 if end is None else int(end)
    if not 1 <= end < t.size:
        raise ModelError(f"the motion end {end} is outside the {t.size} samples")
    if qd is None:
        qd = np.gradient(q, t, axis=0)
        over = np.abs(qd) - (difference_slack(t, qd) if smooth_positions(q) else 0.0)
    else:
        qd = np.asarray(qd, dtype=float)
        over = np.abs(qd)
    speed = np.max(np.abs(qd), axis=1)
    runs = _rest_runs(speed, np.max(over, axis=1) < opts.stop_speed, end)
    idx, fine, dwell, notes = [0], [True], [0.0], []
    depart = 0
    for r, (first, slow, last) in enumerate(runs):
        if r > 0:
            _moving_points(t, q, depart, slow, opts, idx, fine, dwell, notes)
            idx.append(slow)
            fine.append(True)
            dwell.append(0.0)
        hold = t[last] - t[slow]
        if r < len(runs) - 1 and hold >= opts.min_segment:
            dwell[-1] = float(hold)
            depart = last
        else:
            depart = slow
    idx_a = np.array(idx)
    dur = np.concatenate([[0.0], np.diff(t[idx_a])])
    # a wait is replayed as such: the move after it starts at its end
    for k in range(1, idx_a.size):
        dur[k] -= dwell[k - 1]
    return ReplayPoints(index=idx_a, fine=np.array(fine), dur=dur, dwell=np.array(dwell), notes=tuple(notes))


def _moving_points(t, q, depart, arrive, opts, idx, fine, dwell, notes) -> None:
    """Regular points between a departure and the next stop, appended in place."""
    last = depart
    k = depart + 1
    merged: list[int] = []
    while k < arrive:
        if t[k] - t[last] < opts.spacing - 1e-9:
            k += 1
            continue
        if t[arrive] - t[k] < opts.min_segment - 1e-9:
            notes.append(f"point at {t[k]:.3f} s dropped: {1000 * (t[arrive] - t[k]):.0f} ms before the stop at "
                         f"{t[arrive]:.3f} s (moves shorter than {1000 * opts.min_segment:.0f} ms are not "
                         f"emitted); the move to the stop takes {t[arrive] - t[last]:.3f} s")
            break
        if np.max(np.abs(q[k] - q[last])) < opts.min_move:
            merged.append(k)
            k += 1
            continue
        idx.append(k)
        fine.append(False)
        dwell.append(0.0)
        last = k
        k += 1
    if merged:
        notes.append(f"{len(merged)} point(s) from {t[merged[0]]:.3f} s to {t[merged[-1]]:.3f} s merged into the "
                     f"next move: every joint moved less than {math.degrees(opts.min_move):g} deg from the "
                     "previous point")
