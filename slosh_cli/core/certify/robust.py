"""The robust certificate: a bound of the sloshing angle for every liquid in a box of (omega_n, xi).

The linear model (paper eq. 10) is bounded for every liquid of the box, for all time, by a branch
and bound over cells of the box: each cell's bound holds for every liquid in it
(:mod:`slosh_cli.core.certify.robust_cells` states and proves it: the first-order expansion in
(omega^2, 2 xi omega) around the cell's centre, maximised exactly over the cell at each time,
plus a proven bound of the second-order remainder; after the last sample the free oscillation's
bound). The cell with the largest bound is split (along omega, xi or both, by the size of the
first-order swings) until the largest bound is within ``rel_tol`` of the largest angle attained
at an evaluated liquid (a true lower bound of the worst case). The argument needs xi > 0 on the
whole box (the remainder's filter decays at xi omega).

The nonlinear model is not bounded over the box: it is certified by ``certify`` at the liquid
where the linear model is worst (and reported as such).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.certify.robust_cells import CellBounds, LinearResponse, cell_bounds
from slosh_cli.core.certify.verify import Certificate, certify
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError


@dataclass(frozen=True)
class ParamBox:
    """A box of liquids: omega_n in [omega_lo, omega_hi] rad/s, xi in [xi_lo, xi_hi]."""

    omega_lo: float
    omega_hi: float
    xi_lo: float
    xi_hi: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.omega_lo) and 0 < self.omega_lo <= self.omega_hi < np.inf):
            raise ModelError(f"omega_n range must satisfy 0 < lo <= hi, got {self.omega_lo:.6g}:{self.omega_hi:.6g}")
        if not (0 < self.xi_lo <= self.xi_hi < 1):
            raise ModelError(f"xi range must satisfy 0 < lo <= hi < 1, got {self.xi_lo:.6g}:{self.xi_hi:.6g} "
                             "(an undamped liquid: the bound between liquids uses the decay)")

    @classmethod
    def around(cls, model: LiquidModel, omega_rel: float, xi_rel: float) -> ParamBox:
        """omega_n * (1 +- omega_rel), xi * (1 +- xi_rel)."""
        return cls(model.omega_n * (1 - omega_rel), model.omega_n * (1 + omega_rel),
                   model.xi * (1 - xi_rel), model.xi * (1 + xi_rel))

    @property
    def corners(self) -> tuple[tuple[float, float], ...]:
        return tuple((w, z) for w in (self.omega_lo, self.omega_hi) for z in (self.xi_lo, self.xi_hi))


@dataclass(frozen=True)
class RobustCertificate:
    """Result over a box. Angles in rad.

    Attributes:
        linear_bound: bound of the linear model's angle for every liquid of the box, all time.
        linear_worst: the largest angle attained at an evaluated liquid (a lower bound of the
            true worst case), at ``omega_worst``, ``xi_worst``.
        corner_worst: the largest attained at the box's four corners.
        point_bound: the largest single-liquid certificate (``verify``'s linear bound) among
            the evaluated liquids: the floor the time grid's between-sample margins put under
            any bound.
        cells: number of liquids evaluated by the branch and bound.
        converged: the bound is within the requested tolerance of ``linear_worst`` or of
            ``point_bound``.
        at_worst: the full certificate (both models) at the worst liquid.
        nonlinear_worst: the largest nonlinear angle of the liquids it is certified at (the
            worst liquid of the linear model and the box's four corners), at
            ``nonlinear_omega``, ``nonlinear_xi``. Not a bound over the box: the nonlinear
            pendulum's parametric resonance (a vertical shake at twice omega_n) is not the
            linear model's worst liquid, and may lie between the corners.
    """

    box: ParamBox
    linear_bound: float
    linear_worst: float
    omega_worst: float
    xi_worst: float
    corner_worst: float
    point_bound: float
    cells: int
    converged: bool
    at_worst: Certificate
    alpha_lim: float | None
    nonlinear_worst: float = float("nan")
    nonlinear_omega: float = float("nan")
    nonlinear_xi: float = float("nan")

    @property
    def passed(self) -> bool | None:
        """The linear bound over the box and the nonlinear model at the liquids it is certified
        at within the limit."""
        if self.alpha_lim is None:
            return None
        return bool(self.at_worst.ends_at_rest and self.at_worst.starts_at_rest
                    and self.linear_bound <= self.alpha_lim
                    and max(self.at_worst.nonlinear.alpha_max, self.nonlinear_worst)
                    <= self.alpha_lim)


class _BranchAndBound:
    """Cells of the box in a heap ordered by their bound; the best attained angle so far and
    the largest single-liquid certificate (verify's bound of an evaluated liquid)."""

    def __init__(self, resp: LinearResponse) -> None:
        self.resp = resp
        self.heap: list[tuple[float, float, float, float, float, float, float]] = []
        self.best = (-1.0, 0.0, 0.0)
        self.own = 0.0
        self.cells = 0

    def _record(self, cb: CellBounds, w: np.ndarray, z: np.ndarray) -> None:
        self.cells += w.size
        k = int(np.argmax(cb.lower))
        if cb.lower[k] > self.best[0]:
            self.best = (float(cb.lower[k]), float(w[k]), float(z[k]))
        self.own = max(self.own, float(np.max(cb.own)))

    def attained(self, w: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The largest angle at the grid points of single liquids (zero-width cells)."""
        cb = cell_bounds(self.resp, w, z, 0 * w, 0 * z)
        self._record(cb, w, z)
        return cb.lower

    def push(self, w: np.ndarray, z: np.ndarray, dw: np.ndarray, dz: np.ndarray) -> None:
        cb = cell_bounds(self.resp, w, z, dw, dz)
        self._record(cb, w, z)
        for item in zip(-cb.bound, w, z, dw, dz, cb.swing_w, cb.swing_c):
            heapq.heappush(self.heap, tuple(float(x) for x in item))

    def target(self, rel_tol: float) -> float:
        """A cell whose bound is below this is not split: within rel_tol of the worst angle
        attained, or within rel_tol / 5 of the largest single-liquid certificate (the time
        grid's between-sample margins are a floor under any bound, the same as for ``verify``;
        where they exceed rel_tol no refinement in (omega, xi) could reach it)."""
        return max(self.best[0] * (1 + rel_tol), self.own * (1 + rel_tol / 5))

    def refine(self, rel_tol: float, max_cells: int, batch: int = 64) -> None:
        """Split the cells with the largest bounds until the top one is below the target."""
        while self.cells < max_cells and -self.heap[0][0] > self.target(rel_tol):
            kids = []
            while self.heap and len(kids) < batch and -self.heap[0][0] > self.target(rel_tol):
                _, wc, zc, dw, dz, e_w, e_c = heapq.heappop(self.heap)
                # along the axis with the larger first-order swing (both when comparable); a
                # zero-width axis (a range given as one number) is never split
                split_w = dw > 0 and (e_w >= 0.5 * e_c or dz == 0)
                split_z = dz > 0 and (e_c >= 0.5 * e_w or dw == 0)
                hw, hz = (dw / 2 if split_w else dw), (dz / 2 if split_z else dz)
                for w in ((wc - hw, wc + hw) if split_w else (wc,)):
                    for z in ((zc - hz, zc + hz) if split_z else (zc,)):
                        kids.append((w, z, hw, hz))
            self.push(*(np.array(c) for c in zip(*kids)))

    @property
    def bound(self) -> float:
        """The largest cell bound (valid for the box); never reported below an evaluated
        liquid's own certificate (the larger of two valid bounds is valid)."""
        return max(-self.heap[0][0], self.best[0], self.own)


def robust_certify(traj: Trajectory, box: ParamBox, alpha_lim: float | None = None,
                   positions: np.ndarray | None = None, rotations: np.ndarray | None = None,
                   points_per_period: int = 50, rel_tol: float = 0.005,
                   max_cells: int = 20000) -> RobustCertificate:
    """Certify the trajectory for every liquid of ``box`` (see the module docstring).

    Args:
        traj, alpha_lim, positions, rotations, points_per_period: as for ``certify``.
        box: the liquids.
        rel_tol: stop when the bound is within this fraction above the worst attained angle (or
            above the largest single-liquid certificate, when the time grid's margins exceed it).
        max_cells: the most liquids evaluated (the bound stays valid, only looser, if reached).
    """
    pos = traj.position if positions is None else np.asarray(positions, dtype=float)
    if pos is None or pos.shape != (traj.n, 3):
        raise ModelError("robust_certify needs container positions (N, 3)")
    if not rel_tol > 0:
        raise ModelError(f"rel_tol must be > 0, got {rel_tol}")
    bb = _BranchAndBound(LinearResponse(traj, pos, box.omega_hi, points_per_period))
    cw, cz = (np.array(c) for c in zip(*box.corners))
    corner_worst = float(np.max(bb.attained(cw, cz)))
    n_w, n_z = 8, 2
    dw0, dz0 = (box.omega_hi - box.omega_lo) / (2 * n_w), (box.xi_hi - box.xi_lo) / (2 * n_z)
    w0, z0 = np.meshgrid(box.omega_lo + (2 * np.arange(n_w) + 1) * dw0,
                         box.xi_lo + (2 * np.arange(n_z) + 1) * dz0)
    bb.push(w0.ravel(), z0.ravel(), np.full(w0.size, dw0), np.full(w0.size, dz0))
    bb.refine(rel_tol, max_cells)
    best, w_best, z_best = bb.best
    at_worst = certify(traj, LiquidModel(w_best, z_best), alpha_lim, positions=pos,
                       rotations=rotations, points_per_period=points_per_period)
    nonlinear = [(at_worst.nonlinear.alpha_max, w_best, z_best)]
    for w, z in box.corners:   # the nonlinear model where the linear one does not look
        c = certify(traj, LiquidModel(w, z), alpha_lim, positions=pos, rotations=rotations,
                    points_per_period=points_per_period)
        nonlinear.append((c.nonlinear.alpha_max, w, z))
    nl, nl_w, nl_z = max(nonlinear)
    return RobustCertificate(box=box, linear_bound=bb.bound, linear_worst=best, omega_worst=w_best,
                             xi_worst=z_best, corner_worst=corner_worst, cells=bb.cells,
                             point_bound=bb.own,
                             converged=bool(bb.bound <= bb.target(rel_tol)), at_worst=at_worst,
                             alpha_lim=alpha_lim, nonlinear_worst=nl, nonlinear_omega=nl_w,
                             nonlinear_xi=nl_z)


def worse_robust(a: RobustCertificate, b: RobustCertificate) -> RobustCertificate:
    """Of two readings' robust certificates of one file (its position columns and the forward
    kinematics of its joints: :func:`slosh_cli.core.certify.verify.worse_of`), the one to report:
    a failing one, else the one with the larger linear bound."""
    failed_a, failed_b = a.passed is False, b.passed is False
    if failed_a != failed_b:
        return a if failed_a else b
    return b if b.linear_bound > a.linear_bound else a
