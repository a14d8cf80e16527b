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


ROI_DATA = __import__("pathlib").Path(__file__).parent / "data" / "roi"


def _case(name):
    import json

    import cv2

    spec = json.loads((ROI_DATA / "cases.json").read_text())[name]
    k = Intrinsics(spec["width"], spec["height"], spec["fx"], spec["fy"], spec["cx"], spec["cy"])
    depth = cv2.imread(str(ROI_DATA / f"{name}.png"), cv2.IMREAD_UNCHANGED)
    return depth.astype(np.float32) / spec["depth_scale"], k, spec["liquid_disc_px"]


@pytest.mark.parametrize("name", ["down_055m_grazing_wall", "tilt15_small"])
def test_auto_roi_where_the_wall_gives_no_depth_or_rises_from_the_liquid(name):
    """Reference images of independent ray casters (tests/data/roi, synthetic): a camera
    0.55 m straight above a glass, which sees the inner wall at grazing incidence and gets no
    depth there (a band of 2-4 px between liquid and rim), and a small glass seen 15 deg from
    the vertical, whose region runs from the liquid up the inner wall. The ROI lies inside the
    largest disc of liquid (``liquid_disc_px`` is 0.75 of it), centred within 3 px. Before,
    both were refused ("could not find the liquid surface")."""
    depth, k, (cx, cy, r) = _case(name)
    roi = find_surface(depth, k)
    rows, cols = np.nonzero(roi.mask)
    assert np.hypot(roi.cx - cx, roi.cy - cy) <= 3.0
    assert np.max(np.hypot(cols - cx, rows - cy)) <= r / 0.75
    assert roi.pixels >= 0.5 * np.pi * r * r


@pytest.mark.parametrize("name", ["d435_05m_tilt20", "d415_07m_tilt20"])
def test_auto_roi_where_the_walls_are_seen_in_small_depth_steps(name):
    """A D435 (848x480) 0.5 m and a D415 (1280x720) 0.7 m from an opaque glass, 20 deg from the
    vertical (tests/data/roi: crops of the reference images of an independent ray caster's
    recordings): the walls are seen in depth steps below 1 cm per pixel, and the liquid's smooth
    region runs over the inner wall, the rim and the outer wall into the table, to the image
    border (roi.py ``_peeled``). Every ROI pixel is liquid at rest (``liquid_mask``) and the
    ROI holds at least half of it. Before, both were refused."""
    import json

    import cv2

    from slosh_cli.io.surface_process import single_threaded_ransac

    single_threaded_ransac()   # as slosh identify runs the search: the same ROI on every run
    depth, k, _ = _case(name)
    spec = json.loads((ROI_DATA / "cases.json").read_text())[name]
    liquid = cv2.imread(str(ROI_DATA / spec["liquid_mask"]), cv2.IMREAD_UNCHANGED) > 0
    roi = find_surface(depth, k)
    assert liquid[roi.mask].all()
    assert roi.pixels >= 0.5 * liquid.sum()
    again = find_surface(depth, k)                 # the same on every run
    assert np.array_equal(again.mask, roi.mask)


def test_auto_roi_does_not_take_the_inner_wall():
    """A deep glass (liquid 60 mm below the rim) seen 35 deg from the vertical: more of the far
    inner wall is seen than of the liquid, and RANSAC's dominant plane is a strip of wall. It is
    not a cavity (share of the surround nearer than it 0.06; the liquids' 0.94-1.0 on every
    render looked at): the search says it found no surface and asks for --roi."""
    depth, k, _ = _case("tilt35_deep")
    with pytest.raises(IdentificationError, match="--roi"):
        find_surface(depth, k)


def test_a_failed_search_names_the_depth_its_depth_units_give():
    """Depth units read wrongly (2000 per m for a 1 mm recording) halve every depth step the
    search measures in metres; the refusal says what depth the units put the scene at."""
    from slosh_cli.core.identify.roi import _not_found

    depth = np.zeros((4, 4))
    depth[1:3, 1:3] = 0.4
    assert "median depth, with these depth units: 0.4 m" in str(_not_found(depth))
    assert "median depth" not in str(_not_found(np.zeros((4, 4))))
