"""The liquid surface in the depth frames: back-projection, inliers, least-squares refinement;
the rest normal and the two tilt components.

Per frame: the ROI pixels are back-projected with the pinhole intrinsics (camera frame: x right,
y down, z along the optical axis, metres); the inliers of the surface plane are the points within
``ransac_threshold`` (loose on purpose) of a first hypothesis, the rest plane moved to the frame's
median offset (why not a RANSAC search per frame: :mod:`~slosh_cli.core.identify.plane_batch`,
which fits all frames at once); then ``refine_rounds`` rounds of total least squares on the
inliers, each round re-selecting as inliers the points within 3 robust sigmas (1.4826 MAD) of
the current plane (~0.05 deg at 2 mm noise; the loose first plane alone ~0.4 deg).
The normal is oriented towards the camera (out of the liquid). A frame is rejected, with a reason,
when it has too few valid points, too few inliers or too large a residual.

Tilt components: with the rest normal ``n0`` and the basis ``e_a`` (the camera x axis made
perpendicular to ``n0``), ``e_b = n0 x e_a``, the components of a normal ``n`` are
``atan2(n.e_a, n.n0)`` and ``atan2(n.e_b, n.n0)`` (rad): the tilt towards ``e_a`` (a rotation about
``e_b``) and towards ``e_b`` (about ``-e_a``). No camera calibration (extrinsics) is needed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.errors import IdentificationError, ModelError


@dataclass(frozen=True)
class PlaneFitParams:
    """Settings of the per-frame fit (metres)."""

    ransac_threshold: float = 0.008
    ransac_iterations: int = 100
    refine_rounds: int = 5
    min_points: int = 30
    min_valid_fraction: float = 0.3
    min_inlier_fraction: float = 0.5
    max_rms: float = 0.008
    quantum: float = 0.0
    """The depth step, m (1 / the depth scale; 0: unknown). The refinement's inlier band is at
    least QUANTUM_BAND steps: 1 mm units on a camera whose noise is a fraction of a step round
    most of a still surface to one value, whose robust sigma (MAD) is then 0 -- a band of 3
    such sigmas keeps only the points of that one value, a plane with no tilt at all, and drops
    the neighbouring steps that carry the slosh (plane_batch.py)."""

    def __post_init__(self) -> None:
        if not (self.ransac_threshold > 0 and self.ransac_iterations >= 1 and self.refine_rounds >= 0
                and self.min_points >= 3 and 0 <= self.min_valid_fraction <= 1
                and 0 <= self.min_inlier_fraction <= 1 and self.max_rms > 0
                and self.quantum >= 0):
            raise ModelError("invalid plane-fit parameters")


@dataclass(frozen=True)
class FrameFit:
    """Result of one frame. ``normal`` is NaN when ``ok`` is False; ``reason`` says why."""

    ok: bool
    normal: np.ndarray          # (3,) unit, camera frame, towards the camera
    centroid: np.ndarray        # (3,) m
    rms: float                  # m, residual RMS over the inliers
    n_points: int
    n_inliers: int
    reason: str = ""


@dataclass(frozen=True)
class RoiRays:
    """The ROI pixels and their rays (z = 1) - computed once per recording."""

    rows: np.ndarray
    cols: np.ndarray
    xr: np.ndarray
    yr: np.ndarray

    @property
    def size(self) -> int:
        return int(self.rows.size)


def roi_rays(k: Intrinsics, cx: float, cy: float, r: float) -> RoiRays:
    """Pixels whose centre lies in the disc (cx, cy, r); may be empty (the caller checks)."""
    v, u = np.mgrid[0:k.height, 0:k.width]
    return mask_rays(k, (u - cx) ** 2 + (v - cy) ** 2 <= r * r)


def mask_rays(k: Intrinsics, mask: np.ndarray) -> RoiRays:
    """The pixels of a boolean (height, width) mask (e.g. the automatic ROI)."""
    if mask.shape != (k.height, k.width):
        raise ModelError(f"ROI mask is {mask.shape[1]}x{mask.shape[0]}, the image {k.width}x{k.height}")
    rows, cols = np.nonzero(mask)
    return RoiRays(rows, cols, (cols - k.cx) / k.fx, (rows - k.cy) / k.fy)


def fit_points(points: np.ndarray, roi_size: int, params: PlaneFitParams = PlaneFitParams(),
               normal0: np.ndarray | None = None) -> FrameFit:
    """Fit the surface plane to back-projected points (M, 3), camera frame (the fit of
    :mod:`~slosh_cli.core.identify.plane_batch` on one frame)."""
    from slosh_cli.core.identify.plane_batch import fit_point_stack

    p = np.asarray(points, dtype=float).reshape(1, -1, 3)
    st = fit_point_stack(p, np.ones(p.shape[:2], dtype=bool), roi_size, params, normal0)
    return FrameFit(not st.reasons[0], st.normals[0], st.centroids[0], float(st.rms[0]),
                    int(st.n_points[0]), int(st.n_inliers[0]), st.reasons[0])


def reason_counts(reasons: list[str]) -> dict[str, int]:
    """Frames per reason (the reason's text up to its details: "bad fit: ..." counts as "bad
    fit")."""
    out: dict[str, int] = {}
    for r in reasons:
        if r:
            key = r.split(" (")[0].split(":")[0]
            out[key] = out.get(key, 0) + 1
    return out


@dataclass(frozen=True)
class FrameTask:
    """What is measured in every frame: the plane of the ROI, the depths of a ring around it."""

    rays: RoiRays
    ring: RoiRays | None = None
    params: PlaneFitParams = PlaneFitParams()
    normal0: np.ndarray | None = None     # the rest plane's normal: first hypothesis per frame


@dataclass(frozen=True)
class FrameResults:
    """The planes of every frame of a recording (NaN normal where a frame gave none)."""

    normals: np.ndarray        # (N, 3), NaN where no plane
    rms: np.ndarray            # (N,) m
    n_points: np.ndarray       # (N,)
    reasons: list[str]         # "" where ok
    unreadable: np.ndarray     # (N,) bool: the frame could not be decoded
    centroids: np.ndarray | None = None   # (N, 3) m, NaN where no plane
    n_inliers: np.ndarray | None = None   # (N,)
    ring: np.ndarray | None = None        # (N, M) raw depth of the ring pixels (0: none)

    @property
    def ok(self) -> np.ndarray:
        return np.all(np.isfinite(self.normals), axis=1)

    def counts(self) -> dict[str, int]:
        """Rejected frames per reason (the reason's text up to its details)."""
        return reason_counts(self.reasons)


def measure_frames(roi_depth: np.ndarray, ring: np.ndarray | None, unreadable: list[str],
                   depth_scale: float, task: FrameTask) -> FrameResults:
    """The planes of every frame from the raw depths of the ROI pixels ``roi_depth`` (N, M)
    (units ``1/depth_scale`` m, 0 = none) and of the ring (N, K); ``unreadable`` (N,) the
    reason a frame could not be decoded ("" if it was; its depths are then ignored)."""
    from slosh_cli.core.identify.plane_batch import fit_planes

    bad = np.array([bool(u) for u in unreadable], dtype=bool)
    z = np.asarray(roi_depth, dtype=float) / depth_scale
    z[bad] = 0.0
    st = fit_planes(z, task.rays.xr, task.rays.yr, task.rays.size, task.params, task.normal0)
    reasons = [u or r for u, r in zip(unreadable, st.reasons)]
    normals, centroids = st.normals.copy(), st.centroids.copy()
    normals[bad] = np.nan
    centroids[bad] = np.nan
    rms = np.where(bad, np.nan, st.rms)
    return FrameResults(normals, rms, np.where(bad, 0, st.n_points), reasons, bad, centroids,
                        np.where(bad, 0, st.n_inliers), ring)


# ----------------------------------------------------------------------------- rest normal, tilt
def tilt_basis(rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two orthonormal axes perpendicular to the rest normal: e_a from the camera x axis."""
    rest = rest / np.linalg.norm(rest)
    ref = np.array([1.0, 0.0, 0.0])
    if abs(ref @ rest) > 0.9:
        ref = np.array([0.0, 1.0, 0.0])
    ea = ref - (ref @ rest) * rest
    ea /= np.linalg.norm(ea)
    return ea, np.cross(rest, ea)


def tilt_components(normals: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Tilt of each normal (N, 3) about the two axes perpendicular to ``rest``: (N, 2) rad."""
    rest = rest / np.linalg.norm(rest)
    ea, eb = tilt_basis(rest)
    nz = normals @ rest
    return np.stack([np.arctan2(normals @ ea, nz), np.arctan2(normals @ eb, nz)], axis=1)


def rest_normal(normals: np.ndarray) -> np.ndarray:
    """First estimate of the rest normal: the component-wise median of the frame normals,
    normalised (the oscillation is centred on it). The decay fit refines it with its offsets."""
    good = normals[np.all(np.isfinite(normals), axis=1)]
    if good.shape[0] == 0:
        raise IdentificationError("no frame gave a surface plane")
    n = np.median(good, axis=0)
    return n / np.linalg.norm(n)


def rotate_rest(rest: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The rest normal moved by a tilt offset (2,) rad expressed in its own basis."""
    ea, eb = tilt_basis(rest)
    n = rest + np.tan(offset[0]) * ea + np.tan(offset[1]) * eb
    return n / np.linalg.norm(n)
