"""Core numerics of slosh identify: per-frame plane fit, tilt components, free-decay fit, ROI."""

import numpy as np
import pytest

from slosh_cli.core.identify.decay_fit import fit_decay, spectrum_peak
from slosh_cli.core.identify.plane_fit import (
    PlaneFitParams,
    fit_points,
    rest_normal,
    rotate_rest,
    tilt_basis,
    tilt_components,
)
from slosh_cli.errors import IdentificationError


def _plane_points(rng, normal, n=3000, noise=0.002, outliers=0.1, half=0.03):
    normal = normal / np.linalg.norm(normal)
    u, v = tilt_basis(normal)
    ab = rng.uniform(-half, half, (n, 2))
    p = np.array([0, 0, 0.8]) + ab[:, :1] * u + ab[:, 1:] * v
    p += rng.normal(0, noise, (n, 1)) * normal
    k = int(outliers * n)
    p[:k] += rng.uniform(0.005, 0.03, (k, 1)) * normal * np.sign(rng.uniform(-1, 1, (k, 1)))
    return p


def test_plane_fit_refined_accuracy():
    """10k points over 20 cm, 2 mm noise, 10 % outliers 5-30 mm off the plane (flying pixels):
    refined normal within 0.1 deg (the noise alone gives ~0.02 deg; RANSAC alone ~0.4 deg)."""
    rng = np.random.default_rng(0)
    errs = []
    for i in range(10):
        n_true = np.array([0.05 * np.sin(i), 0.04 * np.cos(i), -1.0])
        f = fit_points(_plane_points(rng, n_true, n=10000, half=0.1), 10000)
        assert f.ok
        n_true = n_true / np.linalg.norm(n_true)
        errs.append(np.degrees(np.arccos(min(1.0, abs(f.normal @ n_true)))))
        assert f.normal @ f.centroid < 0         # oriented towards the camera
        assert f.rms == pytest.approx(0.002, rel=0.25)
    assert np.max(errs) < 0.1


def _quantised_disc(tilt_deg, seed, step=1e-3, noise=0.4e-3):
    """A 3 cm disc of liquid seen straight down from 0.5 m plus a random fraction of a step,
    its plane tilted by ``tilt_deg`` about the camera's y axis, depth noise ``noise`` along the
    rays, rounded to ``step``. (At a fixed height the rounding itself has a gain: 0.91 with the
    surface centred on a step and 0.4 steps of noise; over heights it averages out.)"""
    rng = np.random.default_rng(seed)
    z0 = 0.5 + rng.uniform(0, step)
    v, u = np.mgrid[-36:37, -36:37]
    keep = u**2 + v**2 <= 36**2
    xr, yr = u[keep] / 600.0, v[keep] / 600.0
    n = np.array([np.sin(np.radians(tilt_deg)), 0.0, -np.cos(np.radians(tilt_deg))])
    z = (n[2] * z0) / (n[0] * xr + n[1] * yr + n[2])
    z = np.round((z + rng.normal(0, noise, z.size)) / step) * step
    return np.stack([xr * z, yr * z, z], axis=1)


@pytest.mark.parametrize("tilt_deg", [0.02, 0.1, 0.3, 1.0])
def test_plane_fit_sees_tilts_below_the_depth_step(tilt_deg):
    """1 mm depth units, 0.4 mm of noise at 0.5 m (a still surface rounds to one value, so the
    residuals' MAD is 0): with the depth step given the fit keeps the neighbouring steps and
    recovers the tilt, on average over 40 frames within 3 % + 0.005 deg; with a band of 3 MAD
    alone it kept one step and saw a tilt of 0 (or of a step's worth) instead."""
    params = PlaneFitParams(quantum=1e-3)
    got = []
    for seed in range(40):
        f = fit_points(_quantised_disc(tilt_deg, seed), 4000, params)
        assert f.ok and f.n_inliers >= 0.97 * f.n_points
        got.append(np.degrees(np.arctan2(-f.normal[0], f.normal[2])) if f.normal[2] > 0 else
                   np.degrees(np.arctan2(f.normal[0], -f.normal[2])))
    assert np.mean(got) == pytest.approx(tilt_deg, rel=0.03, abs=0.005)


def test_plane_fit_rejects():
    rng = np.random.default_rng(1)
    f = fit_points(_plane_points(rng, np.array([0, 0, -1.0]), n=20), 400)
    assert not f.ok and "too few points" in f.reason
    junk = rng.uniform(-0.05, 0.05, (400, 3)) + [0, 0, 0.8]
    f = fit_points(junk, 400, PlaneFitParams(max_rms=0.005))
    assert not f.ok and "bad fit" in f.reason


def test_tilt_components_and_rest():
    rest = np.array([0.1, -0.3, -1.0])
    rest /= np.linalg.norm(rest)
    ea, eb = tilt_basis(rest)
    assert abs(ea @ rest) < 1e-12 and abs(eb @ rest) < 1e-12 and abs(ea @ eb) < 1e-12
    ang = np.radians([[2.0, 0.0], [0.0, -3.0], [1.0, 1.0]])
    normals = np.array([rest + np.tan(a) * ea + np.tan(b) * eb for a, b in ang])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    assert np.allclose(tilt_components(normals, rest), ang, atol=1e-12)
    moved = rotate_rest(rest, np.radians([0.5, -0.2]))
    assert np.allclose(tilt_components(moved[None], rest)[0], np.radians([0.5, -0.2]), atol=1e-9)
    assert np.allclose(rest_normal(np.vstack([normals, [rest] * 5])), rest, atol=0.02)


def _decay(rng, w=21.2, z=0.01, t_exc=1.5, dur=10.0, amp=0.06, noise=0.0035, fps=30.0):
    t = np.sort(np.arange(0, dur, 1 / fps) + rng.normal(0, 0.002, int(dur * fps)))
    s = t - t_exc
    e = np.where(s > 0, np.exp(-z * w * s), 0.0)
    ph = w * np.sqrt(1 - z * z) * s
    y = np.stack([amp * e * np.cos(ph) + 0.01, 0.6 * amp * e * np.sin(ph + 0.4) - 0.004], 1)
    pre = s <= 0
    y[pre] = rng.normal(0, 0.3 * amp, (pre.sum(), 2))      # the shake: not a free decay
    return t, y + rng.normal(0, noise, y.shape)


@pytest.mark.parametrize("z", [0.005, 0.02, 0.05])
def test_decay_fit_accuracy_and_error_bars(z):
    """6 % noise (of the initial amplitude): omega_n within 1 %, xi within 15 %, and the reported
    standard errors cover the truth (|error| < 4 sd) over 6 noise draws."""
    rng = np.random.default_rng(7)
    for _ in range(6):
        t, y = _decay(rng, z=z, dur=16.0 if z < 0.01 else 8.0)
        f = fit_decay(t, y)
        assert f.omega_n == pytest.approx(21.2, rel=1e-2)
        assert f.xi == pytest.approx(z, rel=0.15)
        assert abs(f.omega_n - 21.2) < 4 * f.omega_n_std
        assert abs(f.xi - z) < 4 * f.xi_std
        assert 1.5 <= f.t_start <= 2.2           # found the end of the shake
        assert f.offset == pytest.approx([0.01, -0.004], abs=1e-3)


def test_decay_region_stops_at_new_excitation():
    rng = np.random.default_rng(3)
    t, y = _decay(rng, z=0.03, dur=12.0)
    t2 = t[t > 7.0]
    y[t > 7.0] += 0.02 * np.sin(13.0 * t2)[:, None]          # someone shakes it again at 7 s
    f = fit_decay(t, y)
    assert f.t_end < 7.2
    assert f.xi == pytest.approx(0.03, rel=0.15)


def test_decay_errors():
    rng = np.random.default_rng(4)
    t, y = _decay(rng, dur=2.3)                               # 0.8 s of decay: 2.7 cycles
    with pytest.raises(IdentificationError, match=r"too short.*cycles.*need at least 5"):
        fit_decay(t, y)
    t = np.arange(0, 10, 1 / 30)
    with pytest.raises(IdentificationError, match="no oscillation"):
        fit_decay(t, rng.normal(0, 0.003, (t.size, 2)))


def test_spectrum_nonuniform_samples():
    rng = np.random.default_rng(5)
    t = np.sort(rng.uniform(0, 10, 280))
    w, ratio = spectrum_peak(t, np.stack([np.sin(20.0 * t), np.cos(20.0 * t)], 1))
    assert w == pytest.approx(20.0, rel=2e-3) and ratio > 50


def _calibration(rng, noise_fn, n=30, z=0.02):
    """Scatter of the xi errors over n draws, the mean reported xi_std and the mean iid one."""
    errs, sds, iid = [], [], []
    for _ in range(n):
        t, y = _decay(rng, z=z, dur=6.5, noise=0.0)
        y = y + noise_fn(t, y)
        f = fit_decay(t, y)
        errs.append(f.xi - z)
        sds.append(f.xi_std)
        iid.append(f.xi_std_iid)
    return np.sqrt(np.mean(np.square(errs))), np.mean(sds), np.mean(iid)


def test_error_bars_unequal_components():
    """Component b 3x noisier than a (a tilted camera): each is weighted by its own noise, and
    the reported xi_std matches the scatter over 30 draws (within the draws' own ~15 %)."""
    rng = np.random.default_rng(11)
    rms, sd, _ = _calibration(rng, lambda t, y: rng.normal(0, 1, y.shape) * [0.0015, 0.0045])
    assert 0.7 < rms / sd < 1.35


def test_error_bars_noise_growing_with_tilt():
    """Noise growing with the tilt (large early in the decay, small in the tail): s^2 (J^T J)^-1
    is too optimistic, the Newey-West sandwich that the fit reports is not."""
    rng = np.random.default_rng(12)
    rms, sd, iid = _calibration(
        rng, lambda t, y: rng.normal(0, 1, y.shape) * (0.0005 + 0.12 * np.abs(y - [0.01, -0.004])))
    assert sd > 1.1 * iid
    assert 0.7 < rms / sd < 1.35


def test_a_decay_near_the_noise_is_warned():
    """A free decay starting ~4x the per-frame noise: the fit's xi error bar is optimistic
    there (an independent set: z-scores of rms 1.5); warned, not refused. 20x: no warning."""
    from slosh_cli.core.identify.decay_fit import fit_decay

    rng = np.random.default_rng(3)
    t = np.arange(0, 12, 1 / 30)
    w, z = 21.0, 0.01
    clean = np.exp(-z * w * t)[:, None] * np.stack([np.cos(w * t), 0.5 * np.sin(w * t)], 1)
    for noise, warned in ((0.25, True), (0.05, False)):
        y = np.radians(clean + noise * rng.standard_normal(clean.shape))
        fit = fit_decay(t, y, start=0.0)
        said = [m for m in fit.warnings if "per-frame noise" in m]
        assert bool(said) == warned, fit.warnings
