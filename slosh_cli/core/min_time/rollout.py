"""The exact ZOH rollout of a minimum-time solution, and the check of a solver's answer.

A solver's tolerance is not a certificate: :func:`feasible` rolls the held accelerations out
exactly (:func:`rollout`) and checks every constraint of the segment again, with a relative
tolerance ``FEAS_TOL``.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.liquid.cone import (
    ConeKind,
    damped_peak,
    free_response_coefficients,
    state_coefficients,
)
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.socp import Segment, _Discs

FEAS_TOL = 1e-6
"""Relative tolerance of the check of a solver answer."""


def rollout(model, p0, acc, dt, substeps=20, s0=None, vertical=False):
    """Exact ZOH rollout of position, velocity and tilt; also the fine-grid max of |tau|
    (``vertical``: with the vertical acceleration in the slosh model)."""
    n = acc.shape[0]
    vel = np.zeros((n + 1, 3))
    pos = np.zeros((n + 1, 3))
    pos[0] = p0
    vel[1:] = np.cumsum(acc * dt, axis=0)
    for k in range(n):
        pos[k + 1] = pos[k] + vel[k] * dt + 0.5 * acc[k] * dt * dt
    discs = _Discs(model, dt, substeps)
    s = np.zeros((2, 2)) if s0 is None else np.array(s0, dtype=float)  # [tau; tau'] x axes
    tilt = np.zeros((n + 1, 2))
    rate = np.zeros((n + 1, 2))
    tilt[0], rate[0] = s[0], s[1]
    amax_c = 0.0
    per_sample = discs.many(acc[:, 2] if vertical else np.zeros(n))
    for k in range(n):
        a = acc[k, :2]
        d, fine = per_sample[k]
        for f in fine:
            amax_c = max(amax_c, float(np.linalg.norm(f.phi[0] @ s + f.gamma0[0] * a)))
        s = d.phi @ s + np.outer(d.gamma0, a)
        tilt[k + 1], rate[k + 1] = s[0], s[1]
    return pos, vel, tilt, rate, s, amax_c


FREE_PEAK_POINTS = 2048
"""Instants per damped period at which :func:`free_max` looks for the free response's peak
(within 1 - cos(pi / 2048) = 1.2e-6 of it)."""


def free_max(model: LiquidModel, s: np.ndarray) -> float:
    """The largest tilt of the free (damped) oscillation from slosh state s (2, 2), rad."""
    return damped_peak(model, s, FREE_PEAK_POINTS)


def _arrival_max(seg: Segment, model: LiquidModel, s: np.ndarray) -> float:
    """The arrival condition's value, as the SOCP bounds it: at the damped response's instants
    (``Segment.damped_arrival``), else the tight bound (implied by the stricter cones)."""
    if seg.damped_arrival:
        return damped_peak(model, s)
    return float(ConeKind.TIGHT.bound(state_coefficients(model, s)))


def feasible(seg: Segment, acc: np.ndarray, s0: np.ndarray, n: int,
             liquids_s0: tuple[np.ndarray, ...] = ()) -> bool:
    """The solver's answer checked by an exact rollout (a solver tolerance is not a certificate);
    the slosh constraints for the model and for each further liquid of a robust plan (its
    initial state in ``liquids_s0``)."""
    model, dt, tol = seg.model, seg.dt, FEAS_TOL
    if seg.free_start and damped_peak(model, s0) > seg.alpha_lim * (1 + tol):
        return False
    pos, vel, tilt, rate, s, _ = rollout(model, seg.p0, acc, dt, substeps=1, s0=s0)
    scale = max(1.0, float(np.max(np.abs(seg.p1 - seg.p0))))
    if np.any(np.abs(acc) > seg.a_max * (1 + tol)) if seg.limit_mode == "axis" else \
            np.any(np.linalg.norm(acc, axis=1) > seg.a_max[0] * (1 + tol)):
        return False
    if seg.j_max is not None:
        steps = np.diff(np.vstack([np.zeros(3), acc, np.zeros(3)]), axis=0)
        if np.any(np.abs(steps) > seg.j_max * dt * (1 + tol) + tol * seg.a_max):
            return False
    vnorm = (np.abs(vel) / seg.v_max if seg.limit_mode == "axis"
             else np.linalg.norm(vel, axis=1)[:, None] / seg.v_max[0])
    if np.any(vnorm > 1 + tol):
        return False
    for k, w in zip(seg.via_indices(n), seg.via):
        if np.max(np.abs(pos[k] - w)) > tol * scale:
            return False
    if np.max(np.abs(pos[-1] - seg.p1)) > tol * scale or \
            np.max(np.abs(vel[-1])) > tol * float(np.max(seg.v_max)):
        return False
    if not seg.slosh:
        return True
    cases = [(model, False, s0)] + ([(model, True, s0)] if seg.vertical else [])
    cases += [(m, False, s) for m, s in zip(seg.liquids, liquids_s0 or seg.liquids_s0)]
    return all(_slosh_ok(seg, acc, *c) for c in cases)


def _slosh_ok(seg: Segment, acc: np.ndarray, model: LiquidModel, vertical: bool,
              s0: np.ndarray) -> bool:
    """One liquid's slosh constraints on the exact rollout: tilt at the samples, free
    oscillation at arrival and (``sample_bound``) after every sample."""
    lim = seg.alpha_lim
    atol = FEAS_TOL * max(lim, 1e-3)
    if seg.free_start and damped_peak(model, s0) > lim + atol:
        return False
    _, _, tilt, rate, s, _ = rollout(model, seg.p0, acc, seg.dt, substeps=1, s0=s0,
                                     vertical=vertical)
    if np.max(np.linalg.norm(tilt[1:], axis=1)) > lim + atol:
        return False
    if _arrival_max(seg, model, s) > lim + atol:
        return False
    if seg.sample_bound is not None:
        c = free_response_coefficients(model, tilt[1:], rate[1:])
        if np.max(seg.sample_bound.bound(c)) > lim + atol:
            return False
    return True
