"""Automatic region of interest: find the liquid surface in a depth image, return the part of it
well inside the rim.

Method (on a reference image: the per-pixel median of a few frames near the end of the span
analysed, where the liquid is nearly at rest, ``pipeline.reference_windows``; 0 = no data):

1. depth edges: pixels whose depth differs from a 4-neighbour by more than ``edge_m`` (the rim
   stands centimetres above the liquid and the table far below it), or without data;
2. the smooth regions between the edges (OpenCV connected components);
3. candidates: regions that do not touch the image border and are large enough;
4. in each candidate, the dominant plane (open3d RANSAC) keeps the liquid and drops the inner
   wall that a tilted camera sees; the plane (its points whose own normals agree with it) must
   be large enough and a *cavity*: most of its surround (the inner wall, the rim) is nearer to
   the camera than it is
   (:func:`cavity_share`: each surrounding pixel against the depth of the plane's pixel
   nearest to it, not the region's median, which a tilted camera spreads over centimetres; the
   surround taken as far out as the first pixels with data, past a band without depth where
   a camera looking down a glass sees its inner wall at grazing incidence); the largest such
   plane wins;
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

    import_open3d().utility.random.seed(0)   # same ROI on every run (RANSAC, _cavity_plane)
    d = depth_m.astype(np.float32)
    valid = d > 0
    pad = np.pad(d, 1, mode="edge")
    jump = np.zeros_like(d)
    for nb in (pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]):
        jump = np.maximum(jump, np.where(nb > 0, np.abs(nb - d), 0.0))
    smooth = (valid & (jump <= edge_m)).astype(np.uint8)
    best = _best_cavity(d, k, smooth, min_area, peel=False)
    if best is None:
        best = _best_cavity(d, k, smooth, min_area, peel=True)
    if best is None or best[2] * fraction < 2.0:
        raise _not_found(d)
    area, dist, rmax = best
    margin = max((1.0 - fraction) * rmax + 1.0, min_margin_px)
    inner = (dist >= margin).astype(np.uint8)
    n_in, lab_in, st_in, _ = cv2.connectedComponentsWithStats(inner, connectivity=4)
    if n_in < 2:
        raise _not_found(d)
    keep = 1 + int(np.argmax(st_in[1:, cv2.CC_STAT_AREA]))
    mask = lab_in == keep
    if mask.sum() < 12:
        raise _not_found(d)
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


def _best_cavity(d: np.ndarray, k: Intrinsics, smooth: np.ndarray, min_area: int, peel: bool
                 ) -> tuple[int, np.ndarray, float] | None:
    """The largest cavity plane among the smooth regions (step 3-4 of the module docstring):
    (its pixels, its distance transform, its largest inscribed radius), or None.

    ``peel``: the regions that touch the image border instead, each with its dominant plane
    (:func:`_peeled`) taken out first. A camera close to the glass or of high resolution sees
    the walls in depth steps below ``edge_m`` per pixel, and the liquid's region then runs over
    the inner wall, the rim and the outer wall into the table, to the border; without the
    table's plane it is a region of its own again."""
    import cv2

    h, w = d.shape
    regions = []
    n_lab, labels, stats, _ = cv2.connectedComponentsWithStats(smooth, connectivity=4)
    for lab in range(1, n_lab):
        x, y, bw, bh, area = stats[lab]
        border = x == 0 or y == 0 or x + bw >= w or y + bh >= h
        if area < min_area or border != peel:
            continue
        if not peel:
            regions.append((labels == lab).astype(np.uint8))
            continue
        rest = _peeled(d, k, labels == lab)
        n_sub, sub, st_sub, _ = cv2.connectedComponentsWithStats(rest, connectivity=4)
        for j in range(1, n_sub):
            x, y, bw, bh, area = st_sub[j]
            if area >= min_area and not (x == 0 or y == 0 or x + bw >= w or y + bh >= h):
                regions.append((sub == j).astype(np.uint8))
    best = None
    for region in regions:
        plane = _cavity_plane(d, k, region, min_area)
        if plane is None:
            continue
        dist = cv2.distanceTransform(plane, cv2.DIST_L2, 5)
        if best is None or plane.sum() > best[0]:
            best = (int(plane.sum()), dist, float(dist.max()))
    return best


PEEL_POINTS = 20000
"""Points of a border region its dominant plane is looked for on (every n-th pixel): the table
of a 1280x720 frame is ~0.5 M."""
PEEL_M = 0.01
"""Pixels within this of the dominant plane are taken out with it (the table's noise and the
foot of the glass's outer wall; the liquid stands centimetres above the table)."""


def _peeled(d: np.ndarray, k: Intrinsics, region: np.ndarray) -> np.ndarray:
    """The pixels of ``region`` (bool) farther than PEEL_M from its dominant plane (open3d
    RANSAC on at most PEEL_POINTS of them, the plane refined by least squares on its
    inliers), as uint8."""
    from slosh_cli.core.identify.open3d_import import import_open3d

    o3d = import_open3d()
    rows, cols = np.nonzero(region)
    z = d[rows, cols].astype(float)
    pts = np.stack([(cols - k.cx) / k.fx * z, (rows - k.cy) / k.fy * z, z], axis=1)
    step = max(1, pts.shape[0] // PEEL_POINTS)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts[::step]))
    model, _ = pc.segment_plane(0.004, 3, 200)
    normal, offset = np.asarray(model[:3]), float(model[3])
    near = np.abs(pts @ normal + offset) <= 0.004
    if near.sum() >= 3:   # least squares through the inliers: the plane of all the pixels
        centre = pts[near].mean(axis=0)
        normal = np.linalg.svd(pts[near] - centre, full_matrices=False)[2][-1]
        offset = -float(normal @ centre)
    keep = np.abs(pts @ normal + offset) > PEEL_M
    out = np.zeros(region.shape, np.uint8)
    out[rows[keep], cols[keep]] = 1
    return out


NORMAL_AGREE_DEG = 25.0
"""The plane is tested by its inliers whose own normal (open3d, from their neighbours) is
within this of the plane's: where RANSAC's plane runs through the line where the inner wall
meets the liquid, it holds a strip of each."""


def _cavity_plane(d: np.ndarray, k: Intrinsics, mask: np.ndarray, min_area: int
                  ) -> np.ndarray | None:
    """The dominant plane of the region ``mask`` (open3d RANSAC) if it is a cavity
    (:func:`cavity_share`), as a uint8 mask; None if it is not. The cavity test is on the
    plane, not the region: the region of a tilted camera holds the inner wall up to the rim,
    beyond which lies the table.

    One plane per region: a deep glass seen 35 deg from the vertical shows more of its far
    inner wall than of the liquid, RANSAC's dominant plane is then a strip of wall, and the
    search says it found no surface (tests/test_identify_roi.py). Trying the next planes on the
    points left found the liquid on some runs and not on others (open3d's parallel RANSAC does
    not repeat its draws within a process), and an automatic ROI must be the same on every run."""
    import cv2

    from slosh_cli.core.identify.open3d_import import import_open3d

    o3d = import_open3d()
    rows, cols = np.nonzero(mask)
    z = d[rows, cols].astype(float)
    pts = np.stack([(cols - k.cx) / k.fx * z, (rows - k.cy) / k.fy * z, z], axis=1)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    model, idx = pc.segment_plane(0.004, 3, 200)
    idx = np.asarray(idx, dtype=np.int64)
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(20))
    normals = np.asarray(pc.normals)[idx]
    agree = np.abs(normals @ np.asarray(model[:3])) >= np.cos(np.radians(NORMAL_AGREE_DEG))
    core = idx[agree] if agree.sum() >= 3 else idx
    tested = _opened(mask, rows[core], cols[core])
    if tested.sum() < min_area:
        return None
    share = cavity_share(d, tested, cv2.boundingRect(tested))
    if share is None or share < CAVITY_SHARE:
        return None
    # the ROI from all the plane's points (the normals of its edge pixels see the wall)
    return _opened(mask, rows[idx], cols[idx])


def _opened(like: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The pixels (rows, cols) as a uint8 mask shaped as ``like``, morphologically opened (3x3):
    the isolated inliers of another surface dropped."""
    import cv2

    out = np.zeros_like(like)
    out[rows, cols] = 1
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
    return cv2.morphologyEx(out, cv2.MORPH_OPEN, kernel)


CAVITY_SHARE = 0.85
"""A candidate is a cavity when at least this share of its surround is nearer than it."""
CAVITY_STEP_M = 0.005
"""A surrounding pixel within this of the region's nearest pixel is neither nearer nor farther
(the region's own edge: a mixed or flying pixel, cut off by the depth-edge test)."""
SURROUND_PX = (2, 3, 5, 8, 12)
"""How far out the surround is looked for, px: the first distance that finds enough pixels."""
SURROUND_LEAST = 8
SURROUND_PERIMETER = 0.25
"""The surround needs at least SURROUND_LEAST pixels and this share of the region's outline."""


def cavity_share(d: np.ndarray, mask: np.ndarray, bbox: tuple[int, int, int, int]
                 ) -> float | None:
    """The share of the region's surround that is nearer to the camera than the region where
    it adjoins it (see the module docstring, step 3); None if no surround with data is found
    within SURROUND_PX. ``d``: depth, m (0 = none); ``mask``: the region (uint8); ``bbox``:
    its bounding box (x, y, w, h)."""
    import cv2

    x, y, bw, bh = bbox
    pad = SURROUND_PX[-1] + 1
    y0, y1 = max(y - pad, 0), min(y + bh + pad, d.shape[0])
    x0, x1 = max(x - pad, 0), min(x + bw + pad, d.shape[1])
    dc, mc = d[y0:y1, x0:x1], mask[y0:y1, x0:x1]
    # distance to the region and, per pixel, the label of the region pixel nearest to it
    dist, near = cv2.distanceTransformWithLabels((mc == 0).astype(np.uint8), cv2.DIST_L2, 5,
                                                 labelType=cv2.DIST_LABEL_PIXEL)
    depth_of = np.zeros(int(near.max()) + 1, np.float32)
    depth_of[near[mc > 0]] = dc[mc > 0]
    local = depth_of[near]
    outline = int(np.count_nonzero((dist > 0) & (dist <= 1.0)))
    need = max(SURROUND_LEAST, SURROUND_PERIMETER * outline)
    for r in SURROUND_PX:
        ring = (mc == 0) & (dc > 0) & (dist <= r)
        nearer = ring & (dc < local - CAVITY_STEP_M)
        farther = ring & (dc > local + CAVITY_STEP_M)
        decided = int(np.count_nonzero(nearer | farther))
        if decided >= need:
            return float(np.count_nonzero(nearer)) / decided
    return None


def _not_found(depth_m: np.ndarray) -> IdentificationError:
    """The refusal, with the scene's median depth: the search's steps and tolerances are in
    metres, so depth units read wrongly (2000 per m for 1 mm units) also end here."""
    valid = depth_m[depth_m > 0]
    seen = (f" (the scene's median depth, with these depth units: {float(np.median(valid)):.3g} "
            "m; if that is wrong, give --depth-scale UNITS_PER_M)" if valid.size else "")
    return IdentificationError(
        "could not find the liquid surface automatically (no flat region enclosed by a rim)"
        f"{seen}; give --roi CX,CY,R in pixels (check it with --preview OUT.png)")
