"""Identification of the liquid from a depth recording: a plane per frame, the surface's tilt,
and the free decay's omega_n and xi with standard errors.

Contract: depth frames with the camera's :class:`Intrinsics` in, reached through
:class:`Frames` (callables that ``slosh_cli.io`` builds: nothing here reads a file); a fit with
its errors out; frames that cannot be fitted are rejected with a reason, never silently fitted.
"""

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.core.identify.decay_fit import (
    MIN_CYCLES,
    DecayFit,
    detect_region,
    envelope,
    fit_decay,
    spectrum_peak,
)
from slosh_cli.core.identify.pipeline import (
    Frames,
    Identification,
    IdentifyOptions,
    Located,
    Roi,
    identify,
    locate,
)
from slosh_cli.core.identify.plane_fit import (
    FrameFit,
    FrameResults,
    PlaneFitParams,
    RoiRays,
    measure_frames,
    fit_points,
    mask_rays,
    rest_normal,
    roi_rays,
    rotate_rest,
    tilt_basis,
    tilt_components,
)
from slosh_cli.core.identify.roi import AutoRoi, find_surface, reference_image
from slosh_cli.core.identify.screening import ScreenParams, moving_frames, screen_surface

__all__ = [
    "Intrinsics",
    "DecayFit",
    "spectrum_peak",
    "envelope",
    "detect_region",
    "fit_decay",
    "MIN_CYCLES",
    "PlaneFitParams",
    "FrameFit",
    "RoiRays",
    "roi_rays",
    "mask_rays",
    "fit_points",
    "measure_frames",
    "tilt_basis",
    "tilt_components",
    "rest_normal",
    "rotate_rest",
    "AutoRoi",
    "reference_image",
    "find_surface",
    "FrameResults",
    "IdentifyOptions",
    "Frames",
    "Roi",
    "Located",
    "Identification",
    "locate",
    "identify",
    "ScreenParams",
    "screen_surface",
    "moving_frames",
]
