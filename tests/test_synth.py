"""slosh synth: geometry of the rendered frames, sensor effects, the recording layout, bad input."""

import json

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from slosh_cli.core.synth.render import SynthConfig, prepare, render_clean, render_frame
from slosh_cli.errors import ModelError


def run(*args):
    from slosh_cli.cli.main import main

    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def scene():
    return prepare(SynthConfig(omega_n=21.2, xi=0.01, duration=3.0, camera_tilt_deg=0.0,
                               distance=0.8, seed=3))


def test_geometry_depths(scene):
    """Vertical camera 0.8 m above the surface: centre pixel sees the surface at 0.8 m, the table
    (fill 8 cm lower) at 0.88 m at the image corner along the ray."""
    depth, _ = render_clean(scene, 0)   # frame 0: liquid at rest
    k = scene.config.intrinsics
    assert depth[int(k.cy), int(k.cx)] == pytest.approx(0.8, abs=1e-6)
    assert depth[5, 5] == pytest.approx(0.88, abs=1e-6)   # depth = z for a vertical camera
    rim = depth[int(k.cy), :]
    assert rim.min() == pytest.approx(0.8 - 0.03, abs=1e-6)  # rim 3 cm above the surface


def test_surface_tilt_in_depth(scene):
    """The rendered surface's depth slope equals the tilt vector (vertical camera: x_cam = world x,
    y_cam = -world y)."""
    k = max(range(len(scene.t)), key=lambda i: abs(scene.tau[i, 0]))
    depth, _ = render_clean(scene, k)
    cy, cx = int(round(scene.config.intrinsics.cy)), int(round(scene.config.intrinsics.cx))
    d = depth[cy - 5:cy + 6, cx - 5:cx + 6]
    xs = (np.arange(cx - 5, cx + 6) - scene.config.intrinsics.cx) / 365.0 * d[5]
    slope = np.polyfit(xs, d[5], 1)[0]
    # surface z = fill - tau_x x: depth (= -z + const) grows with x by tau_x
    assert slope == pytest.approx(scene.tau[k, 0] / np.sqrt(1 - scene.tau[k] @ scene.tau[k]), rel=0.02)


def test_sensor_effects_and_determinism(scene):
    a, b = render_frame(scene, 10), render_frame(scene, 10)
    assert a.dtype == np.uint16 and np.array_equal(a, b)
    clean, _ = render_clean(scene, 10)
    valid = (a > 0) & (clean > 0)
    err = a[valid] / 1000.0 - clean[valid]
    sig = 1.4826 * np.median(np.abs(err - np.median(err)))
    assert 1.0e-3 < sig < 1.8e-3            # Kinect v2 model ~1.3 mm at 0.8-0.9 m, + 1 mm steps
    assert 0.002 < np.mean(a == 0) < 0.03   # dropouts
    assert np.all(a[valid] % 1 == 0)


def test_timestamps_jitter_and_drops():
    sc = prepare(SynthConfig(omega_n=21.2, xi=0.01, duration=20.0, seed=1))
    dt = np.diff(sc.t)
    assert np.all(dt > 0)
    assert 580 < len(sc.t) < 601                 # 2 % dropped
    assert np.max(dt) > 1.9 / 30                 # a gap
    frac = sc.t * 30 - np.round(sc.t * 30)
    assert 0.03 < np.std(frac) < 0.09           # 2 ms jitter = 0.06 frame


def test_tilt_amplitude_at_end_of_shake():
    sc = prepare(SynthConfig(omega_n=21.2, xi=0.02, duration=4.0, amplitude_deg=4.0, jitter_s=0,
                             drop_frames=0))
    after = sc.t > sc.excite_end
    amp = np.degrees(np.max(np.hypot(sc.tau[after, 0], sc.tau[after, 1])))
    assert amp == pytest.approx(4.0, rel=0.05)
    assert np.ptp(sc.glass_xy[after], axis=0).max() == 0.0   # the glass stands still


def test_config_validation():
    with pytest.raises(ModelError):
        SynthConfig(omega_n=-1, xi=0.01)
    with pytest.raises(ModelError):
        SynthConfig(omega_n=20, xi=0.01, camera_tilt_deg=80)


def test_cli_writes_labelled_recording(tmp_path):
    out = tmp_path / "rec"
    r = run("synth", out, "--omega-n", 21.2, "--xi", 0.01, "--duration", 0.5, "--crop",
            "200,150,120,110", "--with-roi", "--json", "--quiet")
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    meta = yaml.safe_load((out / "recording.yaml").read_text())
    assert meta["source"] == "synthetic" and meta["truth"]["omega_n"] == 21.2
    assert len(meta["roi"]["circle"]) == 3
    k = json.loads((out / "intrinsics.json").read_text())
    assert (k["width"], k["height"]) == (120, 110)
    assert k["intrinsic_matrix"][6] == pytest.approx(255.5 - 200)
    lines = (out / "frames.csv").read_text().splitlines()
    assert lines[0] == "t,file" and len(lines) - 1 == summary["frames"]


def test_cli_bad_input(tmp_path):
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    r = run("synth", tmp_path / "full", "--omega-n", 21.2, "--xi", 0.01, "--duration", 0.3)
    assert r.exit_code == 2 and "not an empty folder" in r.stderr
    r = run("synth", tmp_path / "a", "--omega-n", 21.2, "--xi", 1.5)
    assert r.exit_code == 2 and "xi" in r.stderr and not (tmp_path / "a").exists()
    r = run("synth", tmp_path / "b", "--omega-n", 21.2, "--xi", 0.01, "--crop", "500,400,100,100")
    assert r.exit_code == 2 and "--crop" in r.stderr and not (tmp_path / "b").exists()


def test_synth_warns_of_a_recording_that_cannot_show_its_truth(tmp_path):
    """An aliased slosh (999 rad/s at 30 fps), a record ending before the shake does, and a crop
    without the glass were written without a word."""
    from tests.conftest import invoke

    cases = [(["--omega-n", "999", "--duration", "1"], "shows an alias"),
             (["--omega-n", "21", "--duration", "0.3"], "no free decay in it"),
             (["--omega-n", "21", "--duration", "1", "--crop", "0,0,20,20"], "outside the 20x20")]
    for k, (args, said) in enumerate(cases):
        r = invoke("synth", tmp_path / f"r{k}", "--xi", "0.01", "--quiet", *args)
        assert r.exit_code == 0, r.output
        assert said in r.stderr, (args, r.stderr)
    r = invoke("synth", tmp_path / "ok", "--omega-n", "21", "--xi", "0.01", "--duration", "2",
               "--quiet")
    assert r.exit_code == 0 and "warning" not in r.stderr
