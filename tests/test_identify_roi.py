"""The automatic ROI (and the renderer's true ROI) lie on the liquid surface, well inside the rim;
with a tilted camera the automatic region uses the foreshortened surface, not just an inscribed
disc."""

import numpy as np
import pytest

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.core.identify.plane_fit import mask_rays, roi_rays
from slosh_cli.core.identify.roi import find_surface, reference_image
from slosh_cli.core.synth.render import SynthConfig, prepare, render_clean, render_frame
from slosh_cli.errors import IdentificationError, ModelError


def _on_surface(scene, k, rays):
    """Fraction of the ROI pixels whose clean depth is the liquid plane's (not rim or wall)."""
    c = scene.config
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
    k = sc.config.intrinsics
    ref = reference_image([render_frame(sc, i) for i in range(n - 15, n)]) / 1000.0
    auto = find_surface(ref, k)
    # every ROI pixel is liquid surface, in the last frame and at the end of the shake (the
    # largest free-decay tilt), and the region keeps its margin from the liquid region's edge
    for frame in (n - 1, int(np.searchsorted(sc.t, 1.15))):
        size, frac = _on_surface(sc, frame, mask_rays(k, auto.mask))
        assert frac == 1.0
    assert auto.margin_px >= 2.0 and auto.pixels < auto.region_pixels
    _, frac_t = _on_surface(sc, n - 1, roi_rays(k, *sc.roi_truth()))
    assert frac_t == 1.0
    # more surface than the old inscribed disc (85 % of the inscribed radius), clearly so when
    # the camera is tilted (the surface is an ellipse / lens in the image)
    disc = np.pi * (0.85 * auto.inscribed_radius - 1.0) ** 2
    assert auto.pixels >= (1.6 if tilt >= 40 else 1.0) * disc
    assert size >= 200
    ex, ey, a, b, ang = auto.ellipse
    assert abs(ex - auto.cx) < 1.5 and abs(ey - auto.cy) < 1.5 and a >= b > 0
    if tilt >= 25:   # foreshortened along the tilt (image v): major axis along u
        assert a > 1.3 * b and min(ang, 180 - ang) < 10


def test_no_surface_found():
    flat = np.full((120, 160), 0.9)
    with pytest.raises(IdentificationError, match="--roi"):
        find_surface(flat, Intrinsics(160, 120, 365.0, 365.0, 80.0, 60.0))


def test_mask_rays_shape_checked():
    k = Intrinsics(16, 12, 365.0, 365.0, 8.0, 6.0)
    m = np.zeros((12, 16), bool)
    m[5:7, 6:9] = True
    r = mask_rays(k, m)
    assert r.size == 6 and np.allclose(r.xr, (r.cols - 8.0) / 365.0)
    with pytest.raises(ModelError):
        mask_rays(k, m.T)
