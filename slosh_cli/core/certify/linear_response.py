"""The linear model (paper eq. 10) on an evaluation grid, exactly, for the certificate's input.

The input on each grid interval is linear in time, from its value at the interval's start to its
value at the interval's end, both taken from the interval's own polynomial piece
(:func:`slosh_cli.core.certify.pivot.interval_inputs`): so a jump of the input at a grid point
(a held sample, the step to rest after the last sample) is represented exactly, which a list of
point values cannot do. Over a step ``h`` with input ``a0 + (a1 - a0) s / h``::

    x1 = Phi(h) x0 + Gamma0(h) a0 + Gamma1(h) (a1 - a0)

with Phi, Gamma0, Gamma1 from one matrix exponential of the augmented system — the construction
of :func:`slosh_cli.core.liquid.model.discretise`, here for all distinct step lengths at once.
The recurrence runs compiled (numba; import this module lazily).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.linalg import expm

from slosh_cli.core.liquid.model import LiquidModel


def _discretisations(model: LiquidModel, dts: np.ndarray) -> np.ndarray:
    """(K, 2, 3): [Phi | Gamma0 | Gamma1] per step length (batched form of model.discretise)."""
    a_mat, b_vec = model.state_matrices()
    m = np.zeros((dts.size, 4, 4))
    m[:, :2, :2] = a_mat[None] * dts[:, None, None]
    m[:, :2, 2] = b_vec[None] * dts[:, None]
    m[:, 2, 3] = 1.0
    e = expm(m)
    return np.ascontiguousarray(e[:, :2, :])


@njit(cache=True)
def _run(phi_idx, mats, a_start, a_end, out):
    for k in range(phi_idx.size):
        d = mats[phi_idx[k]]
        for ax in range(a_start.shape[1]):
            x0 = out[k, 0, ax]
            x1 = out[k, 1, ax]
            a0 = a_start[k, ax]
            da = a_end[k, ax] - a0
            out[k + 1, 0, ax] = d[0, 0] * x0 + d[0, 1] * x1 + d[0, 2] * a0 + d[0, 3] * da
            out[k + 1, 1, ax] = d[1, 0] * x0 + d[1, 1] * x1 + d[1, 2] * a0 + d[1, 3] * da


def linear_on_grid(model: LiquidModel, grid: np.ndarray, a_start: np.ndarray,
                   a_end: np.ndarray) -> np.ndarray:
    """States of the linear model at the grid points, from rest at grid[0].

    Args:
        grid: (M,) increasing times, s.
        a_start, a_end: (M-1, k) input at the start and at the end of each interval, m/s^2.

    Returns:
        (M, 2, k): [:, 0] = tau, [:, 1] = tau'.
    """
    dts = np.diff(grid)
    # step lengths equal to 1e-12 relative share one discretisation (a 1e-12 shift of a step
    # changes the state by ~1e-12 of its change over the step)
    keys = np.round(dts / np.max(dts), 12)
    uniq, phi_idx = np.unique(keys, return_inverse=True)
    first = np.zeros(uniq.size, dtype=np.int64)
    first[phi_idx[::-1]] = np.arange(dts.size)[::-1]
    mats = _discretisations(model, dts[first])
    out = np.zeros((grid.size, 2, a_start.shape[1]))
    _run(phi_idx.astype(np.int64), mats, np.ascontiguousarray(a_start, dtype=float),
         np.ascontiguousarray(a_end, dtype=float), out)
    return out
