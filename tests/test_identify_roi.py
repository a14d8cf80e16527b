"""The automatic ROI (and the renderer's true ROI) lie on the liquid surface, well inside the rim."""

import numpy as np
import pytest

from slosh_cli.core.plane_fit import roi_rays
from slosh_cli.core.roi import find_surface, reference_image
from slosh_cli.core.synth import SynthConfig, prepare, render_clean, render_frame
from slosh_cli.errors import IdentificationError


def _on_surface(scene, k, roi):
    """Fraction of the ROI pixels whose clean depth is the liquid plane's (not rim or wall)."""
    c = scene.config
    rays = roi_rays(c.intrinsics, *roi)
    depth, _ = render_clean(scene, k)
    d_cam = np.stack([rays.xr, rays.yr, np.ones(rays.size)], 1)
    D = d_cam @ scene.cam_rot.T
    tau = scene.tau[k]
    n = np.array([tau[0], tau[1], np.sqrt(1 - tau @ tau)])
    p0 = np.array([*scene.glass_xy[k], c.fill])
    s = (n @ (p0 - scene.cam_pos)) / (D @ n)
    return rays.size, np.mean(np.abs(depth[rays.rows, rays.cols] - s) < 1e-6)


@pytest.mark.parametrize("tilt,dist", [(0.0, 0.7), (40.0, 0.9), (25.0, 0.8)])
def test_auto_roi_on_liquid(tilt, dist):
    sc = prepare(SynthConfig(omega_n=21.2, xi=0.02, duration=4.0, camera_tilt_deg=tilt,
                             distance=dist, seed=5))
    n = len(sc.t)
    ref = reference_image([render_frame(sc, k) for k in range(n - 15, n)]) / 1000.0
    auto = find_surface(ref, sc.config.intrinsics)
    size, frac = _on_surface(sc, n - 1, (auto.cx, auto.cy, auto.r))
    assert size >= 80 and frac == 1.0
    size_t, frac_t = _on_surface(sc, n - 1, sc.roi_truth())
    assert frac_t == 1.0
    assert auto.r <= auto.inscribed_radius


def test_no_surface_found():
    flat = np.full((120, 160), 0.9)
    from slosh_cli.core.plane_fit import Intrinsics

    with pytest.raises(IdentificationError, match="--roi"):
        find_surface(flat, Intrinsics(160, 120, 365.0, 365.0, 80.0, 60.0))
