"""The liquids a robust plan is constrained at: a grid of (omega_n, xi) bounding a box.

The slosh dynamics are linear in the state for each fixed (omega_n, xi), so the minimum-time
SOCP (:mod:`slosh_cli.core.min_time.socp`) and the controller's cone
(:mod:`slosh_cli.core.reactive.controller`) take one copy of the slosh state and its constraints
per liquid and stay convex. Which liquids:

* the four corners of the box;
* omega_n values inside the range, at the lowest xi: around a resonance the worst liquid of a
  box lies *inside* the omega range (BENCHMARKS.md, "The robust certificate": the corners
  alone are 28 % low for omega_n +-10 %). The spacing: two liquids omega and omega + h driven
  by the same motion for a time H differ mainly in phase, their states by about (h t) times
  the amplitude at time t. The constraints are convex in the state, so a state on the chord
  between the two grid states is feasible; the state of a liquid in between departs from the
  chord by at most h^2/8 max|d^2 s / d omega^2| ~ (h H)^2 / 8 of the amplitude. With
  ``h H <= GRID_PHASE = 0.4`` rad that is <= 2 % of the limit. An estimate, not a proof;
  ``max_omegas`` caps the grid;
* damping: the response falls with xi (the lightly damped end is the worst; xi_hi only at the
  corners).

The proof is the robust certificate (:func:`slosh_cli.core.certify.robust.robust_certify`) of
the planned motion over the whole box; where it fails,
:func:`slosh_cli.core.min_time.certified_reference.certified_plan` adds the liquid it found worst
to the grid (or, if that one is already on it, lowers the planning angle) and plans again.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel

GRID_PHASE = 0.4
"""Largest phase drift, rad, between neighbouring grid omegas over the motion (h H)."""
MAX_OMEGAS = 9
"""Most omega values on the grid (the certificate's cuts add more where needed)."""
SAME_REL = 1e-6
"""Liquids closer than this (relative) count as the same."""


def omega_values(lo: float, hi: float, horizon: float, max_omegas: int = MAX_OMEGAS) -> np.ndarray:
    """Evenly spaced omega_n values from ``lo`` to ``hi`` (both included), spaced at most
    ``GRID_PHASE / horizon`` (``horizon``: the motion's duration, s), at most ``max_omegas``."""
    if hi <= lo:
        return np.array([lo])
    n = int(np.ceil((hi - lo) * max(horizon, 1e-9) / GRID_PHASE - 1e-9)) + 1
    return np.linspace(lo, hi, int(np.clip(n, 2, max(max_omegas, 2))))


def liquid_grid(box, horizon: float, extra: tuple[LiquidModel, ...] = (),
                max_omegas: int = MAX_OMEGAS) -> tuple[LiquidModel, ...]:
    """The grid of a box (``ParamBox``) for a motion of about ``horizon`` s, plus ``extra``
    liquids (the certificate's cuts), without duplicates (see the module docstring)."""
    out: list[LiquidModel] = []
    for w, z in box.corners:
        out.append(LiquidModel(w, z))
    for w in omega_values(box.omega_lo, box.omega_hi, horizon, max_omegas)[1:-1]:
        out.append(LiquidModel(float(w), box.xi_lo))
    out += list(extra)
    return unique(out)


def grid_besides(box, nominal: LiquidModel, horizon: float,
                 extra: tuple[LiquidModel, ...] = ()) -> tuple[LiquidModel, ...]:
    """The grid without the nominal model (which the SOCP and the controller hold anyway)."""
    return unique(liquid_grid(box, horizon, extra), without=(nominal,))


def unique(liquids, without: tuple[LiquidModel, ...] = (),
           rel: float = SAME_REL) -> tuple[LiquidModel, ...]:
    """``liquids`` in order without (near-)duplicates, and without those in ``without``
    (closer than ``rel``, relative, in both omega_n and xi)."""
    kept: list[LiquidModel] = []
    for m in liquids:
        if not any(_same(m, k, rel) for k in (*kept, *without)):
            kept.append(m)
    return tuple(kept)


def _same(a: LiquidModel, b: LiquidModel, rel: float) -> bool:
    return (abs(a.omega_n - b.omega_n) <= rel * b.omega_n
            and abs(a.xi - b.xi) <= rel * max(b.xi, 1e-12))
