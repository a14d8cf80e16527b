"""Which frames show the liquid's free decay: per-frame checks that the ROI still sees the liquid
surface, and when the container moves in the image.

A shake by hand moves the glass across the image: for a while a fixed ROI holds the rim, the
inner wall or the table, and the plane fitted there is not the liquid's. Such a plane differs
from the liquid's in ways a sloshing surface cannot: it lies centimetres from where the surface
is at rest (the rim stands above the liquid, the table below it), or is tilted far beyond any
sloshing angle (a wall), or fits worse, or holds fewer of the ROI's points, than the surface
does in the rest of the record. Each check compares a frame with the typical frame (medians and
robust spreads, 1.4826 MAD, over the frames the caller names: so a shake that lasts less than
half the record cannot shift them); a frame that fails one is rejected with the reason.

Container motion is seen in a ring of pixels around the ROI (the rim, the wall, the table next
to the glass): the share of the ring whose depth differs by more than ``jump_m`` from the
reference image (the glass where it finally stands) or from the previous frame (the glass
moving) rises far above its level at rest (flying pixels at the depth edges) while the glass is
displaced or moving. The free decay can only start after the container stands still: the search
window is the longest still stretch that follows a motion (the whole record if none is seen).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.core.identify.plane_fit import RoiRays, mask_rays
from slosh_cli.errors import ModelError


@dataclass(frozen=True)
class ScreenParams:
    """Thresholds of the per-frame checks and of the motion detection."""

    max_tilt_deg: float = 30.0        # a plane tilted more than this from the rest normal
    offset_floor_m: float = 0.005     # an offset jump is at least this...
    spread_sigmas: float = 6.0        # ...and this many robust sigmas of the typical frames
    rms_factor: float = 3.0           # residual above this times the typical residual
    inlier_drop: float = 0.15         # inlier share this far below the typical share
    jump_m: float = 0.02              # a ring pixel whose depth changes by more has moved
    moving_floor: float = 0.03        # motion: ring share above rest by at least this...
    min_ring: int = 20                # fewer valid ring pixels: no motion detection

    def __post_init__(self) -> None:
        if not (0 < self.max_tilt_deg < 90 and self.offset_floor_m > 0 and self.spread_sigmas > 0
                and self.rms_factor > 1 and 0 < self.inlier_drop < 1 and self.jump_m > 0
                and 0 < self.moving_floor < 1 and self.min_ring >= 1):
            raise ModelError("invalid screening parameters")


def motion_ring(k: Intrinsics, roi: RoiRays, reference_m: np.ndarray) -> RoiRays:
    """The pixels around the ROI (farther than 1 px from it, nearer than its equivalent radius)
    that have a depth in the reference image."""
    import cv2

    mask = np.zeros((k.height, k.width), np.uint8)
    mask[roi.rows, roi.cols] = 1
    dist = cv2.distanceTransform(1 - mask, cv2.DIST_L2, 5)
    radius = max(np.sqrt(roi.size / np.pi), 4.0)
    return mask_rays(k, (dist > 1.0) & (dist <= radius) & (reference_m > 0))


def _spread(x: np.ndarray) -> tuple[float, float]:
    med = float(np.median(x))
    return med, float(1.4826 * np.median(np.abs(x - med)))


def screen_surface(normals: np.ndarray, centroids: np.ndarray, rms: np.ndarray,
                   share: np.ndarray, typical: np.ndarray,
                   params: ScreenParams = ScreenParams(), quantum: float = 0.0) -> list[str]:
    """The reason each frame's plane is not the liquid surface ("" if it is); frames with a
    NaN normal are left alone. ``typical`` marks the frames the medians come from.

    ``quantum``: the depth step, m. The typical residual is taken as at least a step's rounding
    error, quantum / sqrt(12): a still surface rounded to one depth value fits with a residual
    near 0, a sloshing one across the steps with about that much, which is not a worse fit."""
    n = normals.shape[0]
    reasons = [""] * n
    have = np.all(np.isfinite(normals), axis=1)
    base = have & typical
    if base.sum() < 3:
        base = have
    if base.sum() < 3:
        return reasons
    n0 = np.median(normals[base], axis=0)
    n0 /= np.linalg.norm(n0)
    c0 = np.median(centroids[base], axis=0)
    tilt = np.degrees(np.arccos(np.clip(normals @ n0, -1.0, 1.0)))
    offset = np.abs(np.einsum("ij,ij->i", normals, c0[None, :] - centroids))
    off_med, off_sd = _spread(offset[base])
    off_lim = off_med + max(params.offset_floor_m, params.spread_sigmas * off_sd)
    rms_med = max(float(np.median(rms[base])), quantum / np.sqrt(12.0))
    share_med, share_sd = _spread(share[base])
    share_lim = share_med - max(params.inlier_drop, params.spread_sigmas * share_sd)
    for i in np.nonzero(have)[0]:
        if tilt[i] > params.max_tilt_deg:
            reasons[i] = (f"plane too tilted: {tilt[i]:.0f} deg from the typical normal "
                          f"(limit {params.max_tilt_deg:g})")
        elif offset[i] > off_lim:
            reasons[i] = (f"plane off the surface: {1e3 * offset[i]:.0f} mm from where it "
                          f"typically is (limit {1e3 * off_lim:.1f} mm)")
        elif rms[i] > params.rms_factor * rms_med:
            reasons[i] = (f"residual above typical: {1e3 * rms[i]:.1f} mm (typical "
                          f"{1e3 * rms_med:.1f} mm)")
        elif share[i] < share_lim:
            reasons[i] = (f"inliers below typical: {100 * share[i]:.0f} % of the points "
                          f"(typical {100 * share_med:.0f} %)")
    return reasons


def moving_frames(ring: np.ndarray, reference: np.ndarray, jump: float,
                  params: ScreenParams = ScreenParams()) -> np.ndarray | None:
    """Frames in which the container is displaced from where it finally stands or is moving,
    from the ring's depths ``ring`` (N, M) and ``reference`` (M,) (same units, 0: no data);
    None if the ring is too small to tell."""
    n = ring.shape[0]
    if ring.shape[1] < params.min_ring or n < 3:
        return None

    def changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        both = (a > 0) & (b > 0)
        count = both.sum(axis=1)
        big = (np.abs(a.astype(np.float64) - b) > jump) & both
        return np.where(count >= params.min_ring, big.sum(axis=1) / np.maximum(count, 1), np.nan)

    to_ref = changed(ring, reference[None, :])
    to_prev = np.concatenate([[np.nan], changed(ring[1:], ring[:-1])])
    moving = np.zeros(n, dtype=bool)
    # a single bad frame (a burst of flying pixels) differs from the reference once and from its
    # neighbours twice: motion is two displaced frames running, or three changing ones
    for frac, least in ((to_ref, 2), (to_prev, 3)):
        ok = np.isfinite(frac)
        if ok.sum() < 3:
            continue
        med, sd = _spread(frac[ok])
        moving |= _runs(ok & (frac > med + max(params.moving_floor, params.spread_sigmas * sd)),
                        least)
    return moving


def _runs(flag: np.ndarray, least: int) -> np.ndarray:
    """``flag`` where it holds for at least ``least`` consecutive samples."""
    out = np.zeros_like(flag)
    i, n = 0, flag.size
    while i < n:
        if not flag[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and flag[j + 1]:
            j += 1
        if j - i + 1 >= least:
            out[i:j + 1] = True
        i = j + 1
    return out


def still_window(t: np.ndarray, moving: np.ndarray | None) -> tuple[float, float] | None:
    """The longest stretch (t_first, t_last) of still frames that follows a motion; None if
    no motion is seen (the whole record may hold the decay)."""
    if moving is None or not moving.any():
        return None
    best = None
    i, n = 0, len(t)
    while i < n:
        if moving[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and not moving[j + 1]:
            j += 1
        if i > 0 and (best is None or t[j] - t[i] > best[1] - best[0]):
            best = (float(t[i]), float(t[j]))
        i = j + 1
    return best


__all__ = ["ScreenParams", "motion_ring", "screen_surface", "moving_frames", "still_window"]
