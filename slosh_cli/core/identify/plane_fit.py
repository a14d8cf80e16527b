"""The liquid surface in one depth frame: back-projection, RANSAC plane, least-squares refinement;
the rest normal and the two tilt components.

Per frame: the ROI pixels are back-projected with the pinhole intrinsics (camera frame: x right,
y down, z along the optical axis, metres); open3d's RANSAC ``segment_plane`` finds the plane
(threshold ``ransac_threshold``, loose on purpose); then ``refine_rounds`` rounds of total least
squares on the inliers, each round re-selecting as inliers the points within 3 robust sigmas
(1.4826 MAD) of the current plane. RANSAC alone is ~0.4 deg off at 2 mm noise; refined ~0.05 deg.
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

    def __post_init__(self) -> None:
        if not (self.ransac_threshold > 0 and self.ransac_iterations >= 1 and self.refine_rounds >= 0
                and self.min_points >= 3 and 0 <= self.min_valid_fraction <= 1
                and 0 <= self.min_inlier_fraction <= 1 and self.max_rms > 0):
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


def _tls_plane(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = p.mean(axis=0)
    q = p - c
    w, v = np.linalg.eigh(q.T @ q)
    return v[:, 0], c


def fit_points(points: np.ndarray, roi_size: int, params: PlaneFitParams = PlaneFitParams()) -> FrameFit:
    """Fit the surface plane to back-projected points (M, 3), camera frame."""
    import open3d as o3d

    nan3 = np.full(3, np.nan)
    m = points.shape[0]
    need = max(params.min_points, int(np.ceil(params.min_valid_fraction * roi_size)))
    if m < need:
        return FrameFit(False, nan3, nan3, float("nan"), m, 0, f"too few points ({m} < {need})")
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    try:
        plane, idx = pc.segment_plane(params.ransac_threshold, 3, params.ransac_iterations)
    except RuntimeError as exc:
        return FrameFit(False, nan3, nan3, float("nan"), m, 0, f"RANSAC failed: {exc}")
    inl = np.zeros(m, dtype=bool)
    inl[np.asarray(idx, dtype=np.int64)] = True
    n = np.asarray(plane[:3], dtype=float)
    n /= np.linalg.norm(n)
    for _ in range(params.refine_rounds):
        if inl.sum() < 3:
            break
        n, c = _tls_plane(points[inl])
        res = (points - c) @ n
        sig = 1.4826 * np.median(np.abs(res[inl]))
        new = np.abs(res) <= max(3.0 * sig, 1e-4)
        if np.array_equal(new, inl):
            break
        inl = new
    if inl.sum() < 3:
        return FrameFit(False, nan3, nan3, float("nan"), m, int(inl.sum()), "plane fit failed")
    n, c = _tls_plane(points[inl])
    if n @ c > 0:  # orient towards the camera (camera at the origin)
        n = -n
    rms = float(np.sqrt(np.mean(((points[inl] - c) @ n) ** 2)))
    ni = int(inl.sum())
    if ni < params.min_inlier_fraction * m:
        return FrameFit(False, nan3, nan3, rms, m, ni, f"bad fit: only {ni} of {m} points on the plane")
    if rms > params.max_rms:
        return FrameFit(False, nan3, nan3, rms, m, ni, f"bad fit: residual {rms * 1e3:.1f} mm")
    return FrameFit(True, n, c, rms, m, ni)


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


def fit_depth(depth: np.ndarray, rays: RoiRays, depth_scale: float,
              params: PlaneFitParams = PlaneFitParams()) -> FrameFit:
    """Back-project the ROI of a raw depth image (units ``1/depth_scale`` m, 0 = none) and fit."""
    z = depth[rays.rows, rays.cols].astype(float) / depth_scale
    ok = z > 0
    z = z[ok]
    pts = np.stack([rays.xr[ok] * z, rays.yr[ok] * z, z], axis=1)
    return fit_points(pts, rays.size, params)


def measure_frame(depth: np.ndarray, depth_scale: float, task: FrameTask
                  ) -> tuple[FrameFit, np.ndarray | None]:
    """The plane of the ROI of a raw depth image and the raw depths of the ring pixels."""
    ring = None if task.ring is None else depth[task.ring.rows, task.ring.cols]
    return fit_depth(depth, task.rays, depth_scale, task.params), ring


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
