"""The identification pipeline: ROI, a plane per frame, the tilt components, the decay fit.

It reaches the recording only through :class:`Frames` (timestamps, intrinsics, depth scale and
three callables that ``slosh_cli.io`` builds from a frame source: read a few reference frames,
fit the plane of every frame, find the liquid surface), so it never reads a file and never asks
which format a recording is in.

Steps: (1) the ROI: a disc given, else found on the reference image (the per-pixel median of a
few frames from the last 20 % of the span analysed, where the liquid is nearest to rest, or
of an earlier window where the surface is not found there; :mod:`~slosh_cli.core.identify.roi`); (2) the plane of every frame and the depths of a ring
around the ROI (:mod:`~slosh_cli.core.identify.plane_fit`), frames without a plane rejected with
a reason; (3) the checks that the plane is the liquid surface, and the container's motion
(:mod:`~slosh_cli.core.identify.screening`): frames that fail are rejected and counted, the
free decay is searched for after the container stands still; (4) the tilt components about a
first rest normal (the median normal of the accepted frames in the search span); (5) the decay
fit (:mod:`~slosh_cli.core.identify.decay_fit`) on that span only, whose offsets refine the rest
normal; (6) the components about the refined rest normal, as reported. ``start``/``end``, when
given, bound the reference image, the search span, the typical frame of the checks and the rest
normal too.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.core.identify.decay_fit import MIN_CYCLES, DecayFit, fit_decay
from slosh_cli.core.identify.plane_fit import (
    FrameResults,
    FrameTask,
    PlaneFitParams,
    RoiRays,
    fit_points,
    mask_rays,
    reason_counts,
    rest_normal,
    roi_rays,
    rotate_rest,
    tilt_components,
)
from slosh_cli.core.identify.roi import AutoRoi, find_surface, reference_image
from slosh_cli.core.identify.sampling import check_sampling
from slosh_cli.core.identify.screening import (
    ScreenParams,
    motion_ring,
    moving_frames,
    screen_surface,
    still_window,
)
from slosh_cli.errors import IdentificationError, InputError, ModelError

Progress = Callable[[int], None]


@dataclass(frozen=True)
class IdentifyOptions:
    """What the caller chooses (times in s after the first frame; the ROI disc in pixels)."""

    roi_circle: tuple[float, float, float] | None = None   # None: found automatically
    roi_source: str = "automatic"                         # where the disc came from (reported)
    start: float | None = None                            # free decay start; None: detected
    end: float | None = None                              # free decay end; None: detected
    min_cycles: float = MIN_CYCLES
    plane: PlaneFitParams = field(default_factory=PlaneFitParams)
    screen: ScreenParams = field(default_factory=ScreenParams)
    min_usable_fraction: float = 0.5                      # of the frames must give a plane
    reference_frames: int = 11                            # for the automatic ROI
    expected_omega: float | None = None                   # rad/s, tank theory (aliasing check)

    def __post_init__(self) -> None:
        if self.roi_circle is not None and not self.roi_circle[2] > 0:
            raise ModelError(f"ROI radius must be > 0 pixels, got {self.roi_circle[2]:g}")
        if self.start is not None and self.end is not None and self.end <= self.start:
            raise ModelError(f"the free decay must end after it starts ({self.start:g} s, "
                             f"{self.end:g} s)")


@dataclass(frozen=True)
class Frames:
    """The pipeline's view of a recording (built in ``slosh_cli.io.frame_fit``)."""

    t: np.ndarray                                           # (N,) capture timestamps, s
    intrinsics: Intrinsics
    depth_scale: float                                      # depth units per metre
    reference: Callable[[list[int]], list[np.ndarray]]      # raw depth of the readable ones
    fit_planes: Callable[[FrameTask, Progress | None], FrameResults]   # every frame
    find_surface: Callable[[np.ndarray, Intrinsics], AutoRoi] = find_surface

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclass(frozen=True)
class Roi:
    """The pixels fitted in every frame: a disc given, or the region found automatically."""

    rays: RoiRays
    source: str
    circle: tuple[float, float, float] | None = None
    auto: AutoRoi | None = None

    def info(self) -> dict:
        """Its shape, as the JSON summary and the model file report it."""
        if self.auto is None:
            return {"shape": "circle", "cx": self.circle[0], "cy": self.circle[1],
                    "r": self.circle[2]}
        a = self.auto
        return {"shape": "region", "cx": a.cx, "cy": a.cy,
                "ellipse": [round(v, 2) for v in a.ellipse], "margin_px": a.margin_px,
                "liquid_region_pixels": a.region_pixels}

    def describe(self) -> str:
        if self.auto is None:
            cx, cy, r = self.circle
            return f"disc ({cx:.1f}, {cy:.1f}) r={r:.1f} px"
        a, ell = self.auto, [round(v, 2) for v in self.auto.ellipse]
        return (f"region at ({a.cx:.1f}, {a.cy:.1f}), ~ellipse semi-axes {ell[2]:.1f} x "
                f"{ell[3]:.1f} px at {ell[4]:.0f} deg, {a.margin_px:.1f} px inside the liquid "
                "region")

    def short(self) -> str:
        if self.auto is None:
            return ",".join(f"{v:.1f}" for v in self.circle) + " px"
        return f"region centred {self.auto.cx:.1f},{self.auto.cy:.1f}, {self.rays.size} px"


@dataclass(frozen=True)
class Identification:
    """Everything the pipeline found; times relative to the first frame."""

    roi: Roi
    reference_m: np.ndarray      # (H, W) the reference depth image, m (0: no data)
    planes: FrameResults         # every frame, as measured
    t_rel: np.ndarray            # (N,) s after the first frame
    accepted: np.ndarray         # (N,) bool: a plane that is the liquid surface
    reasons: list[str]           # (N,) why a frame was rejected ("" if accepted)
    moving: np.ndarray | None    # (N,) bool: the container displaced or moving (None: not seen)
    window: tuple[float, float] | None   # the still stretch searched for the decay, s
    fit: DecayFit                # on the accepted frames
    rest: np.ndarray             # (3,) rest normal, camera frame
    tilt: np.ndarray             # (n_ok, 2) rad, tilt components of the accepted frames
    stamps: dict[str, float]     # time.perf_counter() at the end of "roi", "planes", "fit"
    warnings: tuple[str, ...] = ()

    @property
    def n_frames(self) -> int:
        return int(self.t_rel.size)

    @property
    def ok(self) -> np.ndarray:
        return self.accepted

    @property
    def n_ok(self) -> int:
        return int(self.accepted.sum())

    @property
    def frames_used(self) -> int:
        return int(self.fit.used.sum())

    @property
    def n_unreadable(self) -> int:
        return int(self.planes.unreadable.sum())

    @property
    def n_moving(self) -> int:
        return 0 if self.moving is None else int(self.moving.sum())

    def counts(self) -> dict[str, int]:
        """Rejected frames per reason."""
        return reason_counts(self.reasons)

    def fitted_curve(self) -> tuple[np.ndarray, np.ndarray]:
        """The fitted model over the free decay, about the rest normal: (t s, tilt (M, 2) rad)."""
        f = self.fit
        t = np.linspace(f.t_start, f.t_end, max(200, int((f.t_end - f.t_start) * 200)))
        return t, f.predict(t) - f.offset


REFERENCE_SHARE = 0.2
"""The reference image is the median of frames spread over this share of the analysed span, at
its end (the liquid nearest to rest); where the ROI search finds no surface there (the glass
lifted out of view before the recording stopped, garbage frames at its end), each earlier
window of the same length in turn."""


def reference_windows(t_rel: np.ndarray, count: int, start: float | None = None,
                      end: float | None = None) -> list[list[int]]:
    """Frames for the reference image, in the order they are tried: ``count`` spread over each
    window of REFERENCE_SHARE of the frames between ``start`` and ``end`` (s after the first
    frame; None: the record's), the last window first."""
    span = np.nonzero((t_rel >= (-np.inf if start is None else start))
                      & (t_rel <= (np.inf if end is None else end)))[0]
    if span.size == 0:
        span = np.arange(t_rel.size)
    n = span.size
    width = max(n - int((1.0 - REFERENCE_SHARE) * n), 1)
    out = []
    hi = n
    while hi > 0:
        lo = max(hi - width, 0)
        pick = np.unique(np.linspace(lo, hi - 1, min(count, hi - lo)).astype(int))
        out.append([int(span[i]) for i in pick])
        hi = lo
    return out


def disc_roi(k: Intrinsics, circle: tuple[float, float, float], source: str) -> Roi:
    """The pixels of a disc (cx, cy, r) given in pixels; may be empty (the caller checks)."""
    return Roi(roi_rays(k, *circle), source, circle=tuple(circle))


def choose_roi(frames: Frames, ref_m: np.ndarray, opts: IdentifyOptions) -> Roi:
    """The disc of ``opts``, or the liquid surface found on the reference image."""
    k = frames.intrinsics
    if opts.roi_circle is not None:
        return disc_roi(k, opts.roi_circle, opts.roi_source)
    auto = frames.find_surface(ref_m, k)
    return Roi(mask_rays(k, auto.mask), opts.roi_source, auto=auto)


@dataclass(frozen=True)
class Located:
    """The first stage: the reference image and the ROI chosen on it."""

    roi: Roi
    reference_m: np.ndarray      # (H, W) m (0: no data)
    stamp: float                 # time.perf_counter() when it was done


def locate(frames: Frames, opts: IdentifyOptions = IdentifyOptions()) -> Located:
    """The reference image and the ROI (the disc of ``opts``, else found on the image), both
    from the frames between ``opts.start`` and ``opts.end`` (:func:`reference_windows`: the
    last window in which the search finds the surface)."""
    windows = reference_windows(frames.t - frames.t[0], opts.reference_frames, opts.start,
                                opts.end)
    if not windows:
        raise IdentificationError("the recording holds no frames")
    failed = None
    for indices in windows:
        try:
            ref_m = reference_image(frames.reference(indices)) / frames.depth_scale
            return Located(choose_roi(frames, ref_m, opts), ref_m, time.perf_counter())
        except (IdentificationError, InputError) as exc:
            if opts.roi_circle is not None and isinstance(exc, IdentificationError):
                raise
            failed = failed or exc   # the message of the window at the end
    raise failed


MIN_FRAMES = 12
"""Fewest frames a decay fit takes (core/identify/decay_fit.py asks the same of its span)."""
MAX_GAP_SHARE = 0.5
"""Largest share of the analysed span one step between two frames may take. Dropped frames,
even a second of them, are fitted through (the model is evaluated at the frames' own times:
a 1.2 s dropout in the sample recording gives omega_n and xi as without it); a span that is
mostly one jump is a clock or listing error or two recordings joined, and a fit across it
reports a decay over the whole jump (a listing with its times shifted by 100 s from frame 150
on gave xi 0.0003 for 0.008)."""


def _check_gaps(t_rel: np.ndarray, span: np.ndarray) -> None:
    """IdentificationError if one jump in the frames' timestamps is most of ``span``."""
    t = t_rel[span]
    if t.size < 3:
        return
    steps = np.diff(t)
    k = int(np.argmax(steps))
    if steps[k] > MAX_GAP_SHARE * (t[-1] - t[0]):
        raise IdentificationError(
            f"the frames' timestamps jump by {steps[k]:.3f} s between {t[k]:.3f} and "
            f"{t[k + 1]:.3f} s after the first frame, more than the {t[-1] - t[0] - steps[k]:.3f} s "
            "recorded around it: a free decay needs one recording on one clock; fix the "
            "timestamps or give --start/--end on one side of the jump")


def identify(frames: Frames, opts: IdentifyOptions = IdentifyOptions(),
             located: Located | None = None, on_progress: Progress | None = None
             ) -> Identification:
    """Run the pipeline on ``frames`` (from :func:`locate` on if ``located`` is not given);
    ``on_progress`` is told the number of frames fitted as they complete.

    Raises:
        IdentificationError: an empty ROI, too few frames with a plane, or a failed decay fit
            (the message names the ROI).
    """
    k = frames.intrinsics
    loc = locate(frames, opts) if located is None else located
    roi = loc.roi
    if roi.rays.size < 3:
        raise IdentificationError(f"empty ROI: the {roi.describe()} holds {roi.rays.size} pixels "
                                  f"of the {k.width}x{k.height} image")
    ring = motion_ring(k, roi.rays, loc.reference_m)
    quantum = 1.0 / frames.depth_scale   # the depth step, m (plane_fit.PlaneFitParams.quantum)
    plane = replace(opts.plane, quantum=max(opts.plane.quantum, quantum))
    normal0 = reference_plane(loc.reference_m, roi.rays, plane)
    planes = frames.fit_planes(FrameTask(roi.rays, ring, plane, normal0), on_progress)
    stamps = {"roi": loc.stamp, "planes": time.perf_counter()}
    t_rel = frames.t - frames.t[0]
    span = (t_rel >= (-np.inf if opts.start is None else opts.start)) & (
        t_rel <= (np.inf if opts.end is None else opts.end))
    if int(span.sum()) < MIN_FRAMES:   # before the gap check: 3 frames are not a "jump"
        raise IdentificationError(
            f"only {int(span.sum())} frames" + (" between --start and --end" if
                                               opts.start is not None or opts.end is not None
                                               else "") +
            f": need at least {MIN_FRAMES} for a fit (and {opts.min_cycles:g} cycles of the slosh)")
    _check_gaps(t_rel, span)
    ok, reasons = _accepted(planes, span, opts, plane.quantum)
    moving = None if planes.ring is None else moving_frames(
        planes.ring / frames.depth_scale, loc.reference_m[ring.rows, ring.cols],
        opts.screen.jump_m, opts.screen)
    window = still_window(t_rel, moving)
    warns = _motion_warnings(t_rel, moving, opts)
    search = ok & span & (True if window is None else (t_rel >= window[0]) & (t_rel <= window[1]))
    n0 = rest_normal(planes.normals[search if search.sum() >= 3 else ok])
    try:
        fit = fit_decay(t_rel[ok], tilt_components(planes.normals[ok], n0), start=opts.start,
                        end=opts.end, min_cycles=opts.min_cycles, window=window)
    except IdentificationError as exc:
        raise IdentificationError(f"{exc} [ROI ({roi.source}) {roi.short()}]") from exc
    warns += check_sampling(t_rel[ok], fit.omega_n, opts.expected_omega)
    rest = rotate_rest(n0, fit.offset)
    tilt = tilt_components(planes.normals[ok], rest)
    stamps["fit"] = time.perf_counter()
    return Identification(roi, loc.reference_m, planes, t_rel, ok, reasons, moving, window, fit,
                          rest, tilt, stamps, tuple(fit.warnings) + warns)


def reference_plane(reference_m: np.ndarray, rays: RoiRays, params: PlaneFitParams
                    ) -> np.ndarray | None:
    """The normal of the ROI's plane in the reference image (the liquid near rest): every
    frame's first plane hypothesis (:mod:`~slosh_cli.core.identify.plane_batch`); None if the
    reference gives no plane there."""
    z = reference_m[rays.rows, rays.cols].astype(float)
    ok = z > 0
    if ok.sum() < 3:
        return None
    pts = np.stack([rays.xr[ok] * z[ok], rays.yr[ok] * z[ok], z[ok]], axis=1)
    fit = fit_points(pts, rays.size, params)
    return fit.normal if fit.ok else None


def _accepted(planes: FrameResults, span: np.ndarray, opts: IdentifyOptions, quantum: float
              ) -> tuple[np.ndarray, list[str]]:
    """The frames whose plane is the liquid surface, and why each other one is not; an
    IdentificationError if fewer than the options require are left."""
    share = planes.n_inliers / np.maximum(planes.n_points, 1)
    screened = screen_surface(planes.normals, planes.centroids, planes.rms, share, span,
                              opts.screen, quantum)
    reasons = [a or b for a, b in zip(planes.reasons, screened)]
    ok = planes.ok & np.array([not r for r in screened])
    n, n_ok = ok.size, int(ok.sum())
    need = max(12, opts.min_usable_fraction * n)
    if n_ok < need:
        detail = ", ".join(f"{v} {k_}" for k_, v in reason_counts(reasons).items()) or "none"
        raise IdentificationError(f"too few usable frames: {n_ok} of {n} gave a surface plane "
                                  f"(rejected: {detail}); need at least {math.ceil(need)}")
    return ok, reasons


def _motion_warnings(t_rel: np.ndarray, moving: np.ndarray | None,
                     opts: IdentifyOptions) -> tuple[str, ...]:
    """A warning when the container moves inside the span the caller fixed."""
    if moving is None or (opts.start is None and opts.end is None):
        return ()
    lo = -np.inf if opts.start is None else opts.start
    hi = np.inf if opts.end is None else opts.end
    inside = moving & (t_rel >= lo) & (t_rel <= hi)
    if not inside.any():
        return ()
    when = t_rel[inside]
    return (f"the container moves in the image between {when[0]:.2f} and {when[-1]:.2f} s, "
            "inside the free decay given by --start/--end: those frames are fitted as if the "
            "liquid decayed freely",)


__all__ = ["IdentifyOptions", "Frames", "Roi", "Located", "Identification", "reference_windows",
           "disc_roi", "choose_roi", "locate", "identify"]
