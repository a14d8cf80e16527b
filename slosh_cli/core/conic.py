"""Constraints as values in clarabel's conic form, and the solver's verdict.

Every optimisation problem of slosh is clarabel's standard form (Goulart and Chen, "Clarabel: An
interior-point solver for conic programs with quadratic objectives", 2024)::

    minimise 1/2 x' P x + q' x   subject to   A x + s = b,   s in K,

with K a product of cones in row order. A :class:`Block` is one named family of rows of A and b
with the cones its slack lives in; a problem is the :func:`stack` of its blocks, so no row offset
is kept by hand and every block can be tested without solving.

Cone specs are ``(kind, size)`` with kind ``"zero"`` (s = 0: equalities), ``"nonneg"`` (s >= 0)
or ``"soc"`` (second-order cone ``s[0] >= ||s[1:]||``).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

ConeSpec = tuple[tuple[str, int], ...]


class Block(NamedTuple):
    """Rows of ``A x + s = b, s in cones``: the matrix (dense or scipy sparse), the right-hand
    side and the cone spec in row order (sizes summing to the number of rows)."""

    a: np.ndarray | sp.spmatrix
    b: np.ndarray
    cones: ConeSpec


@lru_cache(maxsize=64)
def _merge(cones: ConeSpec) -> ConeSpec:
    """Adjacent zero or nonnegative cones as one (the same set; fewer cone objects). Cached: a
    controller stacks the same spec every cycle."""
    out: list[tuple[str, int]] = []
    for kind, size in cones:
        if size == 0:
            continue
        if out and kind == out[-1][0] and kind in ("zero", "nonneg"):
            out[-1] = (kind, out[-1][1] + size)
        else:
            out.append((kind, size))
    return tuple(out)


def stack(blocks: Sequence[Block]) -> Block:
    """The blocks one under the other (sparse if any block is), cones merged where adjacent."""
    mats = [blk.a for blk in blocks]
    if any(map(sp.issparse, mats)):
        a = sp.vstack([sp.csc_matrix(m) for m in mats], format="csc")
    else:
        a = np.vstack(mats)
    b = np.concatenate([blk.b for blk in blocks])
    return Block(a, b, _merge(sum([blk.cones for blk in blocks], ())))


def margins(s: np.ndarray, cones: ConeSpec) -> np.ndarray:
    """How far inside its cone each slack piece is (>= 0 inside): ``-|s_i|`` per row of a zero
    cone, ``s_i`` per row of a nonnegative cone, ``s[0] - ||s[1:]||`` per second-order cone."""
    out, r = [], 0
    for kind, size in cones:
        piece = s[r:r + size]
        if kind == "zero":
            out.extend(-np.abs(piece))
        elif kind == "nonneg":
            out.extend(piece)
        else:
            out.append(piece[0] - np.linalg.norm(piece[1:]))
        r += size
    return np.asarray(out, dtype=float)


def clarabel_cones(cones: ConeSpec) -> list:
    """The spec as clarabel's cone objects."""
    import clarabel  # local: keep the core import cheap

    make = {"zero": clarabel.ZeroConeT, "nonneg": clarabel.NonnegativeConeT,
            "soc": clarabel.SecondOrderConeT}
    return [make[kind](size) for kind, size in cones]


def quiet_settings(**fields):
    """clarabel's default settings, silent and on one thread (the machine is shared and the
    problems are small), with ``fields`` set on them (e.g. ``max_iter=200``)."""
    import clarabel

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_threads = 1
    for name, value in fields.items():
        setattr(settings, name, value)
    return settings


def solved(status) -> bool:
    """clarabel found a solution (to full or reduced accuracy)."""
    import clarabel

    return status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)


def primal_infeasible(status) -> bool:
    """clarabel certified that no point satisfies the constraints (to full or reduced accuracy)."""
    import clarabel

    return status in (clarabel.SolverStatus.PrimalInfeasible,
                      clarabel.SolverStatus.AlmostPrimalInfeasible)
