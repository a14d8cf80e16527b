"""Passage shares: when, as a share of a leg's time, a good timing passes the leg's interior
waypoints.

The minimum-time SOCP through pass-through waypoints stays convex only with the time at which
it passes each of them fixed (:func:`slosh_cli.core.min_time.segment.min_time_segment`,
``via_fractions``). Shares of the polyline's length ignore that the container must slow down
where the path turns; the time-optimal TOPP-RA timing along the spline through the points, with
the quasi-static tilt limit (:func:`slosh_cli.core.baselines.toppra.toppra_segment`), does not.
Its passage shares are what the optimal reference (:mod:`slosh_cli.core.min_time.optimal_legs`)
and the path bound's time through the waypoints (:mod:`slosh_cli.core.min_time.path_bound`) use;
``docs/bound.md`` compares the two choices.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.baselines.toppra import toppra_segment
from slosh_cli.errors import InfeasibleError, ModelError


def passage_fractions(points, velocity, acceleration, alpha_lim: float,
                      dt: float = 0.001) -> np.ndarray | None:
    """Shares of the motion time at which a good timing passes the interior points.

    The time-optimal TOPP-RA timing along the spline through ``points`` (rest to rest, the
    quasi-static tilt limit ``|a_xy| <= g tan(alpha_lim)``, see
    :func:`slosh_cli.core.baselines.toppra.toppra_segment`) passes each interior point at some
    time; these times over the total are returned, (M-2,), strictly increasing in (0, 1). The
    minimum-time SOCP with pass-through points needs such shares fixed to stay convex
    (``min_time_segment(via_fractions=...)``): this timing slows down where the path turns,
    unlike shares of the polyline's length. None if TOPP-RA fails or the shares are not
    increasing, or the points do not make a spline (the caller keeps its default).

    Args:
        points: (M, 3 or 4) the leg's start, its interior points and its end (m [, rad]).
        velocity, acceleration: per-coordinate limits (scalar or per coordinate), SI.
        alpha_lim: quasi-static tilt limit, rad (inf: none).
        dt: sample step of the TOPP-RA timing the passages are read from, s.
    """
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] < 3:
        return np.zeros(0)
    try:
        res = toppra_segment(pts, velocity, acceleration, alpha_lim, dt=dt)
    except (InfeasibleError, ModelError):  # e.g. two equal consecutive points: keep the default
        return None
    out, start = [], 0
    for v in pts[1:-1]:
        if start >= res.coords.shape[0]:   # more points than samples of the timing: no shares
            return None
        k = start + int(np.argmin(np.linalg.norm(res.coords[start:, :3] - v[:3], axis=1)))
        out.append(res.t[k] / res.time)
        start = k + 1
    f = np.asarray(out)
    if np.any(f <= 0) or np.any(f >= 1) or np.any(np.diff(f) <= 0):
        return None
    return f
