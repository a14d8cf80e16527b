"""The surface plane of many frames at once: the per-frame fit as array operations on a stack.

Each frame's ROI points are fitted as in the paper's "RANSAC + least squares": find the points
that lie on one plane, then total least squares on them, here with ``refine_rounds`` rounds that
re-select as inliers the points within 3 robust sigmas (1.4826 MAD) of the current plane, and
at least QUANTUM_BAND depth steps (a still surface rounded to one value has a MAD of 0).

The inliers are found without a random search per frame. RANSAC's job is to find the dominant
plane among points of several surfaces; the ROI lies on the liquid's resting surface (the
automatic ROI is cut out of a RANSAC plane of the reference image, :mod:`.roi`), so in every
frame that plane is known up to the slosh: the first hypothesis is the rest plane's normal
``normal0`` (the plane of the reference image's ROI) moved to the frame's median offset along
it, and its inliers are the points within ``ransac_threshold`` of it. A sloshing surface tilts a
few degrees (a 10 deg tilt moves the edge of a 3 cm ROI by 5 mm, inside the 8 mm threshold; the
refinement then re-selects from all points). A frame whose ROI holds mostly rim or table (a
shake that moves the glass) gets that surface's offset from the median, as RANSAC would pick
the dominant plane, and the checks downstream (:mod:`.screening`) reject it. Without
``normal0`` the first hypothesis is each frame's own least-squares plane. The refinement mostly
reaches the very same inliers as from RANSAC's, else a plane a fraction of the noise away
(tests/test_identify_fast_paths.py; on the renders of bench/bench_identify.py the normals agree
to 1e-5 deg), at microseconds per frame instead of a PointCloud and a random search, and
deterministically.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CHUNK = 128   # frames per block of array operations (bounds the temporaries' memory)


@dataclass(frozen=True)
class PlaneStack:
    """One plane per frame; ``normal`` is NaN where ``reason`` says why there is none."""

    normals: np.ndarray        # (N, 3) unit, camera frame, towards the camera
    centroids: np.ndarray      # (N, 3) m
    rms: np.ndarray            # (N,) m, residual RMS over the inliers
    n_points: np.ndarray       # (N,) valid points
    n_inliers: np.ndarray      # (N,)
    reasons: list[str]         # "" where a plane was found


def masked_median(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Median of each row of ``x`` over ``mask`` (NaN for an empty row): what ``np.median`` of
    ``x[i][mask[i]]`` gives, from one sort of the stack (the masked values sort last)."""
    s = np.where(mask, x, np.inf)
    s.sort(axis=1)
    k = mask.sum(axis=1)
    top = max(s.shape[1] - 1, 0)
    lo = np.take_along_axis(s, np.minimum(np.maximum(k - 1, 0) // 2, top)[:, None], 1)[:, 0]
    hi = np.take_along_axis(s, np.minimum(k // 2, top)[:, None], 1)[:, 0]
    with np.errstate(invalid="ignore"):
        return np.where(k > 0, 0.5 * (lo + hi), np.nan)


def _tls(p: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Total-least-squares plane of the points ``p`` (N, M, 3) where ``w`` (N, M): unit normals
    (N, 3) (the covariance's smallest eigenvector) and centroids (N, 3)."""
    wf = w.astype(float)
    cnt = np.maximum(wf.sum(axis=1), 1.0)
    c = np.einsum("nm,nmk->nk", wf, p) / cnt[:, None]
    q = (p - c[:, None, :]) * wf[..., None]
    _, v = np.linalg.eigh(np.matmul(q.transpose(0, 2, 1), q))
    return v[:, :, 0], c


QUANTUM_BAND = 2.5
"""The least inlier band of the refinement, in depth steps (``PlaneFitParams.quantum``): the
points one or two steps from a still surface are noise rounded, not outliers."""
BAND_FLOOR_M = 1e-4
"""The least inlier band where the depth step is unknown or finer, m."""


def _refine(p: np.ndarray, valid: np.ndarray, inl: np.ndarray, rounds: int,
            band_floor: float = BAND_FLOOR_M) -> np.ndarray:
    """Up to ``rounds`` rounds of TLS and re-selection within 3 robust sigmas (at least
    ``band_floor``, m); a frame stops when its inliers no longer change or fall below 3 points.
    Returns the final inliers."""
    active = inl.sum(axis=1) >= 3
    for _ in range(rounds):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        n, c = _tls(p[idx], inl[idx])
        res = np.abs(np.einsum("nmk,nk->nm", p[idx] - c[:, None, :], n))
        sig = 1.4826 * masked_median(res, inl[idx])
        new = valid[idx] & (res <= np.maximum(3.0 * sig, band_floor)[:, None])
        same = np.all(new == inl[idx], axis=1)
        inl[idx[~same]] = new[~same]
        active[idx[same]] = False
        active[idx] &= inl[idx].sum(axis=1) >= 3
    return inl


def fit_point_stack(p: np.ndarray, valid: np.ndarray, roi_size: int, params,
                    normal0: np.ndarray | None = None) -> PlaneStack:
    """The plane of each frame's points ``p`` (N, M, 3), camera frame, where ``valid`` (N, M);
    ``roi_size`` the ROI's pixels (for the least share of valid points)."""
    n_frames = p.shape[0]
    m = valid.sum(axis=1)
    need = max(params.min_points, int(np.ceil(params.min_valid_fraction * roi_size)))
    few = m < need
    if normal0 is None:
        n0, _ = _tls(p, valid)
    else:
        n0 = np.broadcast_to(normal0 / np.linalg.norm(normal0), (n_frames, 3))
    h = np.einsum("nmk,nk->nm", p, n0)
    d = masked_median(h, valid)
    inl = valid & (np.abs(h - d[:, None]) <= params.ransac_threshold) & ~few[:, None]
    # (never wider than the first plane's own band: 1 m depth units make every point an inlier)
    inl = _refine(p, valid, inl, params.refine_rounds,
                  min(params.ransac_threshold, max(BAND_FLOOR_M, QUANTUM_BAND * params.quantum)))
    ni = inl.sum(axis=1)
    n, c = _tls(p, inl)
    flip = np.einsum("nk,nk->n", n, c) > 0       # orient towards the camera (at the origin)
    n[flip] = -n[flip]
    res = np.einsum("nmk,nk->nm", p - c[:, None, :], n)
    rms = np.sqrt(np.sum(np.where(inl, res * res, 0.0), axis=1) / np.maximum(ni, 1))
    reasons = []
    for i in range(n_frames):
        reasons.append(_reason(int(m[i]), need, int(ni[i]), float(rms[i]), params))
    bad = np.array([bool(r) for r in reasons], dtype=bool)
    rms = np.where(few | (ni < 3), np.nan, rms)
    n[bad] = np.nan
    c[bad] = np.nan
    return PlaneStack(n, c, rms, m, np.where(few, 0, ni), reasons)


def _reason(m: int, need: int, ni: int, rms: float, params) -> str:
    """Why a frame has no plane ("" if it has one): the messages of the single-frame fit."""
    if m < need:
        return f"too few points ({m} < {need})"
    if ni < 3:
        return "plane fit failed"
    if ni < params.min_inlier_fraction * m:
        return f"bad fit: only {ni} of {m} points on the plane"
    if rms > params.max_rms:
        return f"bad fit: residual {rms * 1e3:.1f} mm"
    return ""


def fit_planes(depth_m: np.ndarray, xr: np.ndarray, yr: np.ndarray, roi_size: int, params,
               normal0: np.ndarray | None = None) -> PlaneStack:
    """The plane of every frame from the ROI depths ``depth_m`` (N, M) m (0: no data) and the
    ROI's rays ``xr``, ``yr`` (M,) (z = 1); ``params`` a PlaneFitParams; ``normal0`` the rest
    plane's normal (the first hypothesis, see the module docstring)."""
    depth_m = np.asarray(depth_m, dtype=float)
    n_frames = depth_m.shape[0]
    out = [np.full((n_frames, 3), np.nan), np.full((n_frames, 3), np.nan),
           np.full(n_frames, np.nan), np.zeros(n_frames, int), np.zeros(n_frames, int)]
    reasons: list[str] = []
    for a in range(0, n_frames, CHUNK):
        z = depth_m[a:a + CHUNK]
        p = np.stack([xr[None, :] * z, yr[None, :] * z, z], axis=2)
        block = fit_point_stack(p, z > 0, roi_size, params, normal0)
        for arr, val in zip(out, (block.normals, block.centroids, block.rms, block.n_points,
                                  block.n_inliers)):
            arr[a:a + CHUNK] = val
        reasons += block.reasons
    return PlaneStack(*out, reasons)


__all__ = ["PlaneStack", "fit_planes", "fit_point_stack", "masked_median"]
