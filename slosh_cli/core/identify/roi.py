"""Automatic region of interest: find the liquid surface in a depth image, return the part of it
well inside the rim.

Method (on a reference image: the per-pixel median of a few frames near the end of the record,
where the liquid is nearly at rest; 0 = no data):

1. depth edges: pixels whose depth differs from a 4-neighbour by more than ``edge_m`` (the rim
   stands centimetres above the liquid and the table far below it), or without data;
2. the smooth regions between the edges (OpenCV connected components);
3. candidates: regions that do not touch the image border, are large enough, and are *cavities*:
   most of their surrounding ring (the rim, the inner wall) is nearer to the camera than they are;
4. in each candidate, the dominant plane (open3d RANSAC) keeps the liquid and drops the inner
   wall that a tilted camera sees; the largest candidate wins;
5. the ROI: the pixels of that plane region farther than a margin from its boundary (OpenCV
   distance transform; margin ``(1 - fraction)`` of the largest inscribed radius + 1 px, at least
   ``min_margin_px``), the largest connected piece. Not a disc in the image: a tilted camera sees
   the circular surface as an ellipse, partly hidden by the near rim (a lens shape), and a disc
   inscribed in that wastes most of it (at 40 deg: ~2x fewer pixels, and narrower). The ellipse
   fitted to the ROI's outline (OpenCV ``fitEllipse``) is reported and drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.errors import IdentificationError


@dataclass(frozen=True)
class AutoRoi:
    mask: np.ndarray            # (H, W) bool: the ROI pixels
    cx: float                   # px, centroid of the ROI
    cy: float
    ellipse: tuple[float, float, float, float, float]   # cx, cy, semi-axes a >= b (px), angle (deg)
    margin_px: float            # distance kept from the liquid region's boundary
    region_pixels: int          # size of the liquid region found
    inscribed_radius: float     # px, the largest disc inside it

    def __post_init__(self) -> None:
        if self.mask.ndim != 2 or self.mask.dtype != bool or not self.mask.any():
            raise IdentificationError("the automatic ROI is empty")

    @property
    def pixels(self) -> int:
        return int(self.mask.sum())


def reference_image(frames: list[np.ndarray]) -> np.ndarray:
    """Per-pixel median of the valid (non-zero) depths of a few frames; 0 where none.

    (What ``np.nanmedian`` over the stack gives, computed from one sort along the frames: the
    invalid values sort last, the median is the middle of the valid ones.)"""
    stack = np.stack([f.astype(np.float32) for f in frames])
    stack[stack == 0] = np.inf
    stack.sort(axis=0)
    count = np.sum(np.isfinite(stack), axis=0)
    lo = np.take_along_axis(stack, np.maximum(count - 1, 0)[None] // 2, axis=0)[0]
    hi = np.take_along_axis(stack, (count // 2)[None], axis=0)[0]
    with np.errstate(invalid="ignore"):
        med = (lo + hi) / np.float32(2)
    return np.where(count > 0, med, np.float32(0))


def find_surface(depth_m: np.ndarray, k: Intrinsics, edge_m: float = 0.01, min_area: int = 30,
                 fraction: float = 0.85, min_margin_px: float = 2.0) -> AutoRoi:
    """Find the liquid surface in a depth image (metres, 0 = none) and the part of it well inside
    the rim."""
    import cv2

    from slosh_cli.core.identify.open3d_import import import_open3d

    o3d = import_open3d()

    o3d.utility.random.seed(0)   # same ROI on every run (RANSAC below)
    d = depth_m.astype(np.float32)
    valid = d > 0
    pad = np.pad(d, 1, mode="edge")
    jump = np.zeros_like(d)
    for nb in (pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]):
        jump = np.maximum(jump, np.where(nb > 0, np.abs(nb - d), 0.0))
    smooth = (valid & (jump <= edge_m)).astype(np.uint8)
    n_lab, labels, stats, _ = cv2.connectedComponentsWithStats(smooth, connectivity=4)
    h, w = d.shape
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    v, u = np.mgrid[0:h, 0:w]
    best = None
    for lab in range(1, n_lab):
        x, y, bw, bh, area = stats[lab]
        if area < min_area or x == 0 or y == 0 or x + bw >= w or y + bh >= h:
            continue
        mask = (labels == lab).astype(np.uint8)
        ring = (cv2.dilate(mask, kernel) > 0) & (mask == 0) & valid
        if ring.sum() < 8:
            continue
        inner = np.median(d[mask > 0])
        nearer = np.mean(d[ring] < inner - 0.005)
        if nearer < 0.6:
            continue
        # the dominant plane of the region (drops the inner wall seen by a tilted camera)
        rows, cols = np.nonzero(mask)
        z = d[rows, cols].astype(float)
        pts = np.stack([(cols - k.cx) / k.fx * z, (rows - k.cy) / k.fy * z, z], axis=1)
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        _, idx = pc.segment_plane(0.004, 3, 200)
        plane = np.zeros_like(mask)
        idx = np.asarray(idx, dtype=np.int64)
        plane[rows[idx], cols[idx]] = 1
        plane = cv2.morphologyEx(plane, cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3)))
        if plane.sum() < min_area:
            continue
        dist = cv2.distanceTransform(plane, cv2.DIST_L2, 5)
        rmax = float(dist.max())
        if best is None or plane.sum() > best[0]:
            best = (int(plane.sum()), dist, rmax)
    if best is None or best[2] * fraction < 2.0:
        raise _not_found()
    area, dist, rmax = best
    margin = max((1.0 - fraction) * rmax + 1.0, min_margin_px)
    inner = (dist >= margin).astype(np.uint8)
    n_in, lab_in, st_in, _ = cv2.connectedComponentsWithStats(inner, connectivity=4)
    if n_in < 2:
        raise _not_found()
    keep = 1 + int(np.argmax(st_in[1:, cv2.CC_STAT_AREA]))
    mask = lab_in == keep
    if mask.sum() < 12:
        raise _not_found()
    rows, cols = np.nonzero(mask)
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cnt = max(contours, key=len)
    if len(cnt) >= 5:
        (ex, ey), (d1, d2), ang = cv2.fitEllipse(cnt)
        a, b = max(d1, d2) / 2, min(d1, d2) / 2
        ang = float(ang + (90.0 if d2 > d1 else 0.0)) % 180.0   # angle of the major axis
    else:
        ex, ey, a, b, ang = float(cols.mean()), float(rows.mean()), 1.0, 1.0, 0.0
    return AutoRoi(mask, float(cols.mean()), float(rows.mean()),
                   (float(ex), float(ey), float(a), float(b), ang), float(margin), area, rmax)


def _not_found() -> IdentificationError:
    return IdentificationError(
        "could not find the liquid surface automatically (no flat region enclosed by a rim); "
        "give --roi CX,CY,R in pixels (check it with --preview OUT.png)")
