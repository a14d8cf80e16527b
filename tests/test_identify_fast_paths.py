"""The fast paths of slosh identify against the library code they stand in for: the PNG row band
against OpenCV, the batched plane fit against open3d's RANSAC plus the same refinement, the
Lomb-Scargle periodogram and the least-squares solver against scipy; and the imports a run
costs."""

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slosh_cli.core.identify.decay_fit import _model, _model_jac
from slosh_cli.core.identify.lsq import least_squares
from slosh_cli.core.identify.plane_batch import fit_planes, masked_median
from slosh_cli.core.identify.plane_fit import PlaneFitParams, tilt_basis
from slosh_cli.core.identify.spectrum import lomb_scargle
from slosh_cli.io.png_rows import read_band

ROOT = Path(__file__).resolve().parents[1]


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 60), st.integers(1, 60), st.integers(0, 2**32 - 1), st.booleans(),
       st.data())
def test_png_band_equals_opencv(h, w, seed, smooth, data):
    rng = np.random.default_rng(seed)
    img = (rng.integers(0, 65536, (h, w)) if not smooth else
           700 + 3 * np.add.outer(np.arange(h), np.arange(w)) + rng.integers(0, 3, (h, w)))
    img = img.astype(np.uint16)
    ok, buf = cv2.imencode(".png", img)
    y0 = data.draw(st.integers(0, h - 1))
    y1 = data.draw(st.integers(y0 + 1, h))
    x0 = data.draw(st.integers(0, w - 1))
    x1 = data.draw(st.integers(x0 + 1, w))
    band = read_band(buf.tobytes(), y0, y1, x0, x1)
    assert band is not None and band.dtype == np.uint16
    assert np.array_equal(band, img[y0:y1, x0:x1])


def test_png_band_declines_what_it_does_not_handle(tmp_path):
    img = (np.add.outer(np.arange(40), np.arange(50)) * 300).astype(np.uint16)
    ok, buf = cv2.imencode(".png", img)
    data = bytearray(buf.tobytes())
    assert read_band(bytes(data), 0, 40, 0, 50) is not None
    bad = bytearray(data)
    bad[60] ^= 0xFF                                  # a flipped byte: the chunk's CRC fails
    assert read_band(bytes(bad), 0, 5, 0, 50) is None
    assert read_band(bytes(data[:-30]), 0, 5, 0, 50) is None      # cut short: no IEND
    ok8, buf8 = cv2.imencode(".png", (img // 256).astype(np.uint8))
    assert read_band(buf8.tobytes(), 0, 5, 0, 50) is None         # 8-bit
    ok3, buf3 = cv2.imencode(".png", np.dstack([img] * 3))
    assert read_band(buf3.tobytes(), 0, 5, 0, 50) is None         # colour
    assert read_band(bytes(data), 0, 41, 0, 50) is None           # past the image
    # rows with the "Up" filter (a writer with adaptive filters): not handled, OpenCV's job
    import zlib

    lines = [np.frombuffer(row.astype(">u2").tobytes(), np.uint8) for row in img]
    raw = b"".join(b"\x02" + (cur - prev).astype(np.uint8).tobytes()
                   for prev, cur in zip([np.zeros_like(lines[0])] + lines[:-1], lines))
    ihdr = (50).to_bytes(4, "big") + (40).to_bytes(4, "big") + bytes([16, 0, 0, 0, 0])

    def chunk(kind, payload):
        return (len(payload).to_bytes(4, "big") + kind + payload
                + zlib.crc32(kind + payload).to_bytes(4, "big"))

    up = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw))
          + chunk(b"IEND", b""))
    assert np.array_equal(cv2.imdecode(np.frombuffer(up, np.uint8), cv2.IMREAD_UNCHANGED), img)
    assert read_band(up, 0, 5, 0, 50) is None


def test_masked_median_equals_numpy():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(50, 31))
    mask = rng.uniform(size=x.shape) < 0.6
    mask[0] = False
    med = masked_median(x, mask)
    assert np.isnan(med[0])
    for i in range(1, 50):
        assert med[i] == pytest.approx(np.median(x[i][mask[i]]), abs=1e-15)


def _reference_fit(points, params=PlaneFitParams()):
    """open3d's RANSAC, then the refinement rounds of the single-frame fit (the code before the
    batched fit, as an independent reference)."""
    import open3d as o3d

    o3d.utility.random.seed(0)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    plane, idx = pc.segment_plane(params.ransac_threshold, 3, params.ransac_iterations)
    inl = np.zeros(len(points), dtype=bool)
    inl[np.asarray(idx)] = True
    for _ in range(params.refine_rounds):
        c = points[inl].mean(axis=0)
        n = np.linalg.eigh((points[inl] - c).T @ (points[inl] - c))[1][:, 0]
        res = (points - c) @ n
        new = np.abs(res) <= max(3 * 1.4826 * np.median(np.abs(res[inl])), 1e-4)
        if np.array_equal(new, inl):
            break
        inl = new
    c = points[inl].mean(axis=0)
    n = np.linalg.eigh((points[inl] - c).T @ (points[inl] - c))[1][:, 0]
    return n if n @ c < 0 else -n


def _angle_deg(a, b):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))


def test_batched_planes_equal_ransac_then_refinement():
    """Sloshing frames (tilt up to 8 deg, 2 mm noise, 1 mm quantisation, 5 % flying pixels up to
    3 cm off, dropouts) and frames whose ROI holds mostly another plane 3 cm lower (the table):
    the batched fit, started from the rest normal, finds the same plane as RANSAC does."""
    rng = np.random.default_rng(7)
    v, u = np.mgrid[0:30, 0:30]
    keep = (u - 14.5) ** 2 + (v - 14.5) ** 2 <= 15**2
    xr, yr = ((u[keep] - 14.5) / 365.0), ((v[keep] - 14.5) / 365.0)
    rest = np.array([0.0, -0.5, -1.0]) / np.sqrt(1.25)
    ea, eb = tilt_basis(rest)
    depth, truth = [], []
    for i in range(60):
        a, b = np.radians(rng.uniform(-8, 8, 2))
        n = rest + np.tan(a) * ea + np.tan(b) * eb
        n /= np.linalg.norm(n)
        d = 0.8 * n[2]                            # the plane n . p = d through (0, 0, 0.8)
        z = d / (n[0] * xr + n[1] * yr + n[2])    # depth along each ray
        if i % 10 == 9:                           # 70 % of the ROI on the table, 3 cm farther
            far = np.arange(z.size) >= int(0.3 * z.size)
            z[far] = (d - 0.03) / (n[0] * xr + n[1] * yr + n[2])[far]
        z = z + rng.normal(0, 0.002, z.size)
        fly = rng.uniform(size=z.size) < 0.05
        z[fly] += rng.uniform(-0.03, 0.03, fly.sum())
        z = np.round(z * 1000) / 1000
        z[rng.uniform(size=z.size) < 0.03] = 0.0
        depth.append(z)
        truth.append(n)
    depth = np.array(depth)
    got = fit_planes(depth, xr, yr, xr.size, PlaneFitParams(), rest)
    diff, err_got, err_ref = [], [], []
    for i in range(len(depth)):
        ok = depth[i] > 0
        pts = np.stack([xr[ok] * depth[i][ok], yr[ok] * depth[i][ok], depth[i][ok]], axis=1)
        ref = _reference_fit(pts)
        diff.append(_angle_deg(got.normals[i], ref))
        if i % 10 != 9:
            err_got.append(_angle_deg(got.normals[i], truth[i]))
            err_ref.append(_angle_deg(ref, truth[i]))
    diff = np.array(diff)
    rms_got, rms_ref = np.sqrt(np.mean(np.square(err_got))), np.sqrt(np.mean(np.square(err_ref)))
    # most frames reach the very same inliers; the others (5 refinement rounds, not always to
    # the fixed point with 5 % flying pixels) a plane a fraction of the noise away
    assert np.mean(diff < 1e-6) >= 0.8
    assert diff.max() < 0.25 * rms_ref
    assert rms_got == pytest.approx(rms_ref, rel=0.05) and rms_got < 0.6


def test_lomb_scargle_equals_scipy():
    from scipy.signal import lombscargle

    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 12, 333))
    y = np.sin(21.2 * t) * np.exp(-0.2 * t) + rng.normal(0, 0.3, t.size)
    y -= y.mean()
    w = np.linspace(0.5, 90, 700)
    ref = lombscargle(t, y, w)
    assert np.allclose(lomb_scargle(t, y, w), ref, rtol=1e-10, atol=1e-12 * ref.max())


@pytest.mark.parametrize("robust", [False, True])
def test_least_squares_equals_scipy(robust):
    """The decay model with outliers, from the same start: the same minimum as scipy's trf."""
    from scipy.optimize import least_squares as scipy_lsq

    rng = np.random.default_rng(2)
    s = np.sort(rng.uniform(0, 8, 240))
    p_true = np.array([21.2, 0.02, 0.01, 0.05, -0.03, -0.004, 0.02, 0.04])
    y = _model(p_true, s) + rng.normal(0, 0.004, (s.size, 2))
    y[::17] += rng.normal(0, 0.05, y[::17].shape)
    p0 = p_true * np.array([1.01, 1.3, 1, 0.8, 1.2, 1, 1.1, 0.9])
    lb = np.array([0.8 * 21, 0.0] + [-np.inf] * 6)
    ub = np.array([1.2 * 21, 0.95] + [np.inf] * 6)

    def fun(p):
        return (y - _model(p, s)).ravel()

    def jac(p):
        return -_model_jac(p, s).reshape(-1, 8)

    f = 0.008 if robust else None
    ours = least_squares(fun, jac, p0, lb, ub, f)
    ref = scipy_lsq(fun, p0, bounds=(lb, ub), loss="soft_l1" if robust else "linear",
                    f_scale=f or 1.0, x_scale="jac", method="trf", xtol=1e-14, ftol=1e-14,
                    gtol=1e-14)
    assert np.allclose(ours.x, ref.x, rtol=1e-7, atol=1e-9)
    assert ours.cost == pytest.approx(ref.cost, rel=1e-9)


def test_identify_imports_neither_scipy_nor_open3d_with_a_given_roi(tmp_path):
    """With the ROI given a run imports neither scipy nor open3d (their imports alone would cost
    more CPU than a 10 s recording's frames); with it found automatically, open3d is imported in
    the helper process only."""
    code = (
        "import sys, json\n"
        "from click.testing import CliRunner\n"
        "from slosh_cli.cli.main import main\n"
        f"args = ['identify', {str(ROOT / 'data' / 'sample_recording')!r}, '--json', '--quiet']\n"
        "r = CliRunner().invoke(main, args + sys.argv[1:])\n"
        "print(json.dumps({'code': r.exit_code, 'mods': sorted(m for m in sys.modules\n"
        "      if m.split('.')[0] in ('scipy', 'open3d', 'matplotlib'))}))\n")
    for extra in (["--roi", "64,56,12"], []):
        out = subprocess.run([sys.executable, "-c", code, *extra], capture_output=True,
                             text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        res = json.loads(out.stdout.strip().splitlines()[-1])
        assert res == {"code": 0, "mods": []}, (extra, res, out.stderr[-500:])
