"""A recording whose excitation moves the container across the image (a hand shake,
`slosh synth --shake-move`): the frames whose ROI holds rim, wall or table are rejected and
counted, the free decay is found after the glass stands still, and --start restricts every
estimate. Also the checks and the motion detection on constructed data."""

import json

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from slosh_cli.core.identify.decay_fit import fit_decay
from slosh_cli.core.identify.screening import (
    ScreenParams,
    moving_frames,
    screen_surface,
    still_window,
)
from slosh_cli.core.synth.render import SynthConfig, _hand_shake, prepare
from slosh_cli.io.alpha_csv import read_alpha_csv

W, XI = 21.2, 0.02
SCREENED = {"plane off the surface", "plane too tilted", "residual above typical",
            "inliers below typical", "bad fit"}


def run(*args):
    from slosh_cli.cli.main import main

    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def shaken(tmp_path_factory):
    """7 s at 30 Hz, cropped 200x160; the glass moved by up to 10 cm for 8 periods (to 2.87 s),
    camera tilted 30 deg: a disc ROI at the glass's final place holds rim, wall and table for
    about 40 frames. The code before the checks refused it ("no oscillation found")."""
    out = tmp_path_factory.mktemp("shake") / "glass"
    r = run("synth", out, "--omega-n", W, "--xi", XI, "--duration", 7, "--shake-move", 0.1,
            "--shake-cycles", 8, "--camera-tilt-deg", 30, "--crop", "156,125,200,160", "--seed", 4,
            "--quiet")
    assert r.exit_code == 0, r.stderr
    truth = yaml.safe_load((out / "recording.yaml").read_text())["truth"]
    return out, truth


@pytest.fixture(scope="module")
def put_down_elsewhere(tmp_path_factory):
    """A hand shake (6 cm, 6 periods, to 2.28 s) after which the glass stands 3.6 cm from where
    it stood: before the shake a ROI where it finally stands holds rim and table. The code
    before the checks refused it with the automatic ROI ("no oscillation found") and, with the
    true ROI given, returned omega_n 9.3 rad/s, xi 0.61."""
    out = tmp_path_factory.mktemp("drift") / "glass"
    r = run("synth", out, "--omega-n", W, "--xi", XI, "--duration", 7, "--shake-move", 0.06,
            "--shake-cycles", 6, "--shake-end", "0.03,-0.02", "--camera-tilt-deg", 30,
            "--crop", "156,125,200,160", "--seed", 21, "--quiet")
    assert r.exit_code == 0, r.stderr
    return out, yaml.safe_load((out / "recording.yaml").read_text())["truth"]


def identify(rec, *extra):
    r = run("identify", rec, "--json", "--quiet", "--jobs", 2, *extra)
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("roi", ["given", "auto"])
def test_hand_shake_identified(shaken, roi, tmp_path):
    rec, truth = shaken
    extra = ["--roi", ",".join(map(str, truth["roi_circle"]))] if roi == "given" else []
    alpha = tmp_path / "a.csv"
    s = identify(rec, *extra, "--alpha-out", alpha)
    assert s["omega_n"] == pytest.approx(W, rel=0.005)
    assert s["xi"] == pytest.approx(XI, rel=0.10)
    # the free decay starts after the shake, however far its envelope reached
    assert s["fit_region_s"][0] >= truth["excitation_end_s"]
    assert s["frames_moving"] >= 20 and s["still_window_s"][0] > 2.0
    # frames whose ROI left the liquid are rejected with a reason and not fitted
    assert s["frames_rejected"] >= 15 and set(s["reject_reasons"]) <= SCREENED
    assert sum(s["reject_reasons"].values()) == s["frames_rejected"]
    assert len(read_alpha_csv(alpha).t) == s["frames_with_plane"] == s["frames_total"] - s[
        "frames_rejected"]


@pytest.mark.parametrize("roi", ["given", "auto"])
def test_glass_put_down_elsewhere(put_down_elsewhere, roi):
    rec, truth = put_down_elsewhere
    extra = ["--roi", ",".join(map(str, truth["roi_circle"]))] if roi == "given" else []
    s = identify(rec, *extra)
    assert s["omega_n"] == pytest.approx(W, rel=0.005)
    assert s["xi"] == pytest.approx(XI, rel=0.10)
    assert s["fit_region_s"][0] >= truth["excitation_end_s"]
    # displaced before the shake, moving during it: the still stretch is the one after
    assert s["still_window_s"][0] > 1.5 and s["frames_moving"] >= 40


def test_start_past_the_shake(shaken):
    rec, truth = shaken
    s = identify(rec, "--roi", ",".join(map(str, truth["roi_circle"])), "--start", 3.3)
    assert s["fit_region_s"][0] == pytest.approx(3.3)
    assert s["omega_n"] == pytest.approx(W, rel=0.005) and s["xi"] == pytest.approx(XI, rel=0.10)
    assert s["warnings"] == []


def test_start_inside_the_shake_warns(shaken):
    rec, _ = shaken
    r = run("identify", rec, "--jobs", 2, "--quiet", "--start", 1.5)
    assert r.exit_code in (0, 2)
    assert "the container moves in the image" in r.stderr


def test_unshaken_recording_keeps_every_frame(tmp_path):
    out = tmp_path / "still"
    r = run("synth", out, "--omega-n", W, "--xi", XI, "--duration", 5, "--camera-tilt-deg", 40,
            "--crop", "176,135,160,140", "--seed", 9, "--drop-frames", 0, "--quiet")
    assert r.exit_code == 0
    s = identify(out)
    assert s["frames_rejected"] == 0 and s["omega_n"] == pytest.approx(W, rel=0.005)


def test_start_restricts_every_estimate():
    """Whatever comes before --start (a 19 deg garbage burst that dominates the spectrum and
    the envelope) changes nothing: the fit equals the one on the samples from --start on."""
    rng = np.random.default_rng(3)
    t = np.sort(np.arange(0, 8, 1 / 30) + rng.normal(0, 0.002, 240))
    s = t - 2.0
    e = np.exp(-XI * W * s) * (s > 0)
    y = np.stack([0.06 * e * np.cos(W * s), 0.03 * e * np.cos(W * s)], 1)
    y += rng.normal(0, 0.004, y.shape)
    y[t < 2.0] = rng.normal(0, np.radians(19), ((t < 2.0).sum(), 2))
    a = fit_decay(t, y, start=2.2)
    keep = t >= 2.2
    b = fit_decay(t[keep], y[keep], start=2.2)
    # equal to rounding (the arrays' memory alignment may change BLAS's summation order)
    assert a.omega_n == pytest.approx(b.omega_n, rel=1e-10)
    assert a.xi == pytest.approx(b.xi, rel=1e-8) and a.t_end == b.t_end
    assert a.used.sum() == b.used.sum() and not a.used[~keep].any()
    assert a.omega_n == pytest.approx(W, rel=0.005) and a.xi == pytest.approx(XI, rel=0.1)


def test_screen_surface_rejects_what_is_not_the_liquid():
    rng = np.random.default_rng(0)
    n = 60
    tilt = np.radians(8) * np.sin(np.arange(n))            # a sloshing surface, up to 8 deg
    normals = np.stack([np.sin(tilt), np.zeros(n), -np.cos(tilt)], 1)
    centroids = np.tile([0.0, 0.0, 0.8], (n, 1)) + rng.normal(0, 1e-4, (n, 3))
    rms = 0.0012 + rng.normal(0, 1e-5, n)
    share = np.full(n, 0.99)
    centroids[5] += -0.08 * normals[5]                        # the table, 8 cm below
    normals[6] = [np.sin(1.2), 0.0, -np.cos(1.2)]            # a wall, 69 deg
    rms[7] = 0.006                                            # half rim, half liquid
    share[8] = 0.7
    reasons = screen_surface(normals, centroids, rms, share, np.ones(n, bool))
    assert reasons[5].startswith("plane off the surface")
    assert reasons[6].startswith("plane too tilted")
    assert reasons[7].startswith("residual above typical")
    assert reasons[8].startswith("inliers below typical")
    assert sum(bool(r) for r in reasons) == 4
    # the typical frame comes from the frames the caller names
    typical = np.zeros(n, bool)
    typical[:3] = True
    normals[:3] = [np.sin(0.7), 0.0, -np.cos(0.7)]
    assert sum(bool(r) for r in screen_surface(normals, centroids, rms, share, typical)) > 40


def test_screen_surface_takes_a_depth_step_as_the_least_typical_residual():
    """1 mm depth units with little noise: most frames (the liquid nearly still) round to one
    depth value and fit with a residual near 0; the frames that slosh across the steps fit with
    about a step's rounding error (0.29 mm). They are the liquid, not a worse fit: with the
    depth step given none is rejected; without it, every sloshing frame was."""
    n = 60
    tilt = np.radians(2) * np.exp(-0.1 * np.arange(n)) * np.sin(np.arange(n))
    normals = np.stack([np.sin(tilt), np.zeros(n), -np.cos(tilt)], 1)
    centroids = np.tile([0.0, 0.0, 0.5], (n, 1))
    rms = np.where(np.abs(tilt) > np.radians(0.2), 1e-3 / np.sqrt(12), 1e-6)
    share = np.ones(n)
    assert (rms > 1e-4).sum() >= 10 and (rms < 1e-4).sum() > n / 2
    assert sum(bool(r) for r in screen_surface(normals, centroids, rms, share, np.ones(n, bool),
                                               quantum=1e-3)) == 0
    rms[30] = 0.004                                           # half rim, half liquid
    reasons = screen_surface(normals, centroids, rms, share, np.ones(n, bool), quantum=1e-3)
    assert [i for i, r in enumerate(reasons) if r] == [30]
    assert reasons[30].startswith("residual above typical")


def test_motion_detection():
    rng = np.random.default_rng(1)
    n, m = 100, 400
    ref = np.where(np.arange(m) < 200, 0.80, 0.88)            # rim and table beside the glass
    ring = np.tile(ref, (n, 1)) + rng.normal(0, 0.002, (n, m))
    flicker = rng.random((n, m)) < 0.05                       # flying pixels at rest
    ring[flicker] += 0.05
    ring[20:40, 150:250] = ring[20:40, 250:350]               # the glass displaced
    ring[70, :100] += 0.08                                    # one noisy frame
    moving = moving_frames(ring, ref, 0.02)
    assert moving[20:40].all() and moving.sum() == 20
    assert still_window(np.arange(n) / 30.0, moving) == pytest.approx((40 / 30, 99 / 30))
    assert moving_frames(ring[:, :10], ref[:10], 0.02) is None   # too small a ring to tell
    assert still_window(np.arange(n) / 30.0, np.zeros(n, bool)) is None


def test_still_window_takes_the_longest_stretch_after_a_motion():
    mv = np.zeros(30, bool)
    mv[:4] = mv[10:12] = mv[26:28] = True
    t = np.arange(30.0)
    assert still_window(t, mv) == (12.0, 25.0)


def test_screen_params_validated():
    with pytest.raises(Exception):
        ScreenParams(max_tilt_deg=120)


def test_synth_put_down_elsewhere():
    c = SynthConfig(omega_n=W, xi=XI, duration=3, shake_move=0.05, shake_end_xy=(0.03, -0.02),
                    seed=2)
    sc = prepare(c)
    assert np.allclose(sc.glass_xy[sc.t > sc.excite_end], [0.03, -0.02], atol=1e-12)
    assert np.allclose(sc.glass_xy[sc.t < c.still_s], 0.0)
    with pytest.raises(Exception):
        SynthConfig(omega_n=W, xi=XI, shake_end_xy=(0.6, 0.0))
    r = run("synth", "unused", "--omega-n", W, "--xi", XI, "--shake-end", "0.1")
    assert r.exit_code == 2 and "--shake-end must be DX,DY" in r.stderr


def test_synth_hand_shake():
    c = SynthConfig(omega_n=W, xi=XI, duration=3, shake_move=0.05, excite_cycles=3, seed=2)
    sc = prepare(c)
    moved = np.linalg.norm(sc.glass_xy - sc.glass_xy[0], axis=1)
    assert moved.max() == pytest.approx(0.05, rel=0.05)        # frames sample the path
    assert moved[sc.t < c.still_s].max() == 0 and moved[sc.t > sc.excite_end].max() < 1e-12
    tilt = np.degrees(np.linalg.norm(sc.tau, axis=1))
    after = sc.t > sc.excite_end
    assert tilt[after][:3].max() == pytest.approx(4.0, abs=0.4)
    # the acceleration that drives the liquid is the displacement's second derivative
    s = np.linspace(-0.1, 1.0, 20001)
    x, a = _hand_shake(s, W, 0.8)
    h = s[1] - s[0]
    inside = (s > 0.01) & (s < 0.79)
    fd = (x[2:] - 2 * x[1:-1] + x[:-2]) / h**2
    assert np.allclose(fd[inside[1:-1]], a[1:-1][inside[1:-1]], atol=1e-4 * np.abs(a).max())
