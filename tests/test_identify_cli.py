"""slosh identify end to end on synthetic recordings, and its bad-input behaviour (exit 2,
one-line error, nothing written)."""

import json
import shutil

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from slosh_cli.io.alpha_csv import read_alpha_csv
from slosh_cli.io.model_file import read_model

W, XI = 21.2, 0.02


def run(*args):
    from slosh_cli.cli.main import main

    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def rec(tmp_path_factory):
    """6 s at 30 Hz (~175 frames), cropped 160x140 around the glass, camera tilted 15 deg."""
    out = tmp_path_factory.mktemp("rec") / "glass"
    r = run("synth", out, "--omega-n", W, "--xi", XI, "--duration", 6, "--crop", "176,135,160,140",
            "--seed", 11, "--quiet")
    assert r.exit_code == 0, r.stderr
    return out


@pytest.fixture
def copy(rec, tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(rec, dst)
    return dst


def test_identify_outputs(rec, tmp_path):
    model, alpha, plot, prev = (tmp_path / n for n in ("m.yaml", "a.csv", "p.png", "roi.png"))
    r = run("identify", rec, "--json", "--quiet", "--jobs", 2, "-o", model, "--alpha-out", alpha,
            "--plot", plot, "--preview", prev)
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["omega_n"] == pytest.approx(W, rel=0.01)
    assert s["xi"] == pytest.approx(XI, rel=0.25)
    assert 0 < s["omega_n_std"] < 0.05 and 0 < s["xi_std"] < 0.005
    assert s["frames_rejected"] == 0 and s["frames_used"] > 100
    assert s["roi"]["source"] == "automatic"
    assert s["tank_theory_omega_n"] == pytest.approx(21.233, abs=1e-3)
    assert 1.1 < s["fit_region_s"][0] < 1.8       # the shake ends at 1.09 s
    mf = read_model(model)
    assert mf.model.omega_n == pytest.approx(s["omega_n"]) and mf.xi_std == pytest.approx(s["xi_std"])
    assert mf.extra["container"] == {"radius": 0.04, "fill": 0.08}
    meas = read_alpha_csv(alpha)
    assert meas.tilt_deg.shape[1] == 2 and len(meas.t) == s["frames_with_plane"]
    assert 2.5 < meas.alpha_deg.max() < 6.0       # 4 deg at the end of the shake
    assert plot.stat().st_size > 10_000 and prev.stat().st_size > 5_000


def test_identify_human_output_and_given_roi(rec):
    roi = json.loads(json.dumps(__import__("yaml").safe_load((rec / "recording.yaml").read_text())))
    cx, cy, r_ = roi["truth"]["roi_circle"]
    r = run("identify", rec, "--roi", f"{cx},{cy},{r_}", "--jobs", 1, "--start", 1.5)
    assert r.exit_code == 0, r.stderr
    assert "omega_n" in r.stdout and "tank theory" in r.stdout and "--roi" in r.stdout
    omega = float(r.stdout.split()[1])
    assert omega == pytest.approx(W, rel=0.01)


def test_corrupt_pngs_are_skipped_and_counted(copy):
    for i in (20, 40, 60):
        (copy / "depth" / f"{i:06d}.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    r = run("identify", copy, "--json", "--quiet", "--jobs", 1)
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["frames_rejected"] == 3 and s["frames_unreadable"] == 3


def test_too_many_corrupt(copy, tmp_path):
    files = sorted((copy / "depth").iterdir())
    for f in files[: int(0.6 * len(files))]:
        f.write_bytes(b"not a png")
    out = tmp_path / "m.yaml"
    r = run("identify", copy, "-o", out, "--jobs", 1, "--quiet")
    assert r.exit_code == 2 and r.stderr.startswith(f"error: {copy}: too few usable frames")
    assert "107 unreadable" in r.stderr or "unreadable" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()


def test_not_16_bit(copy):
    f = copy / "depth" / "000170.png"
    img = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
    cv2.imwrite(str(f), (img // 256).astype(np.uint8))
    r = run("identify", copy, "--jobs", 1, "--roi", "80,70,8")
    assert r.exit_code == 2 and "not a 16-bit" in r.stderr


def test_missing_intrinsics(copy, tmp_path):
    (copy / "intrinsics.json").unlink()
    out = tmp_path / "m.yaml"
    r = run("identify", copy, "-o", out)
    assert r.exit_code == 2 and "missing intrinsics" in r.stderr and not out.exists()


def test_empty_roi(rec):
    r = run("identify", rec, "--roi", "50,50,0")
    assert r.exit_code == 2 and "empty ROI" in r.stderr
    r = run("identify", rec, "--roi", "5000,5000,10")
    assert r.exit_code == 2 and "empty ROI" in r.stderr


def test_timestamps_not_increasing(copy):
    """One frame out of time order is dropped, counted and named (its line); many are a broken
    clock and refused, naming the first (io/frame_source.py ordered_frames)."""
    import json

    path = copy / "frames.csv"
    original = path.read_text().splitlines()
    lines = list(original)
    lines[5], lines[6] = lines[6], lines[5]
    path.write_text("\n".join(lines) + "\n")
    r = run("identify", copy, "--json", "--quiet")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["frames_out_of_order"] == 1 and s["frames_total"] == len(original) - 1
    assert s["reject_reasons"]["timestamp not after an earlier frame's"] == 1
    assert "1 frame(s) dropped" in r.stderr and "line 7" in r.stderr
    lines = list(original)
    lines[20:40] = lines[20:40][::-1]          # 19 frames before an earlier one
    path.write_text("\n".join(lines) + "\n")
    r = run("identify", copy)
    assert r.exit_code == 2 and "strictly increasing" in r.stderr and "frames.csv:22" in r.stderr
    assert "19 of" in r.stderr


def test_record_too_short(rec, tmp_path):
    out = tmp_path / "a.csv"
    r = run("identify", rec, "--end", 2.0, "--alpha-out", out, "--jobs", 1)
    assert r.exit_code == 2 and "too short" in r.stderr and "need at least 5 cycles" in r.stderr
    assert not out.exists()


def test_no_oscillation(tmp_path):
    out = tmp_path / "still"
    r = run("synth", out, "--omega-n", W, "--xi", XI, "--duration", 4, "--amplitude-deg", 0.002,
            "--crop", "176,135,160,140", "--quiet")
    assert r.exit_code == 0
    r = run("identify", out, "--jobs", 1)
    assert r.exit_code == 2 and "no oscillation found" in r.stderr


def test_tum_layout(rec, tmp_path):
    """The TUM RGB-D layout: depth.txt, scale 5000, intrinsics by flag."""
    tum = tmp_path / "tum"
    (tum / "depth").mkdir(parents=True)
    rows = ["# depth maps", "# timestamp filename"]
    for line in (rec / "frames.csv").read_text().splitlines()[1:]:
        t, name = line.split(",")
        img = cv2.imread(str(rec / name), cv2.IMREAD_UNCHANGED).astype(np.uint32) * 5
        cv2.imwrite(str(tum / name), np.clip(img, 0, 65535).astype(np.uint16))
        rows.append(f"{1305031102.0 + float(t):.6f} {name}")
    (tum / "depth.txt").write_text("\n".join(rows) + "\n")
    r = run("identify", tum, "--json", "--quiet", "--jobs", 1)
    assert r.exit_code == 2 and "missing intrinsics" in r.stderr
    r = run("identify", tum, "--json", "--quiet", "--jobs", 1, "--intrinsics", rec / "intrinsics.json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["format"] == "tum" and s["omega_n"] == pytest.approx(W, rel=0.01)


def test_bad_bag(tmp_path):
    bag = tmp_path / "x.bag"
    bag.write_bytes(b"not a rosbag")
    r = run("identify", bag, "--json")
    assert r.exit_code == 2 and "RealSense bag" in r.stderr and r.stdout == ""


def test_deterministic_across_workers(rec):
    a = json.loads(run("identify", rec, "--json", "--quiet", "--jobs", 1).stdout)
    b = json.loads(run("identify", rec, "--json", "--quiet", "--jobs", 2).stdout)
    assert a["omega_n"] == b["omega_n"] and a["xi"] == b["xi"] and a["roi"] == b["roi"]


def test_roi_search_skips_garbage_at_the_end_and_honours_end(copy, rec):
    """The automatic ROI is searched on the frames between --start and --end, the last window
    first, then earlier ones (core/identify/pipeline.py reference_windows): the last 12 % of the
    frames replaced by sensor garbage (or the glass lifted away) was refused, with --end too."""
    listing = (copy / "frames.csv").read_text().splitlines()[1:]
    n = len(listing)
    rng = np.random.default_rng(5)
    shape = cv2.imread(str(copy / listing[0].split(",")[1]), cv2.IMREAD_UNCHANGED).shape
    t_cut = float(listing[int(0.88 * n)].split(",")[0]) - float(listing[0].split(",")[0])
    for row in listing[int(0.88 * n):]:
        garbage = rng.integers(300, 3000, size=shape).astype(np.uint16)
        cv2.imwrite(str(copy / row.split(",")[1]), garbage)
    clean = json.loads(run("identify", rec, "--json", "--quiet", "--jobs", 1).stdout)
    for extra in ((), ("--end", round(t_cut - 0.1, 3))):
        r = run("identify", copy, "--json", "--quiet", "--jobs", 1, *extra)
        assert r.exit_code == 0, r.stderr
        s = json.loads(r.stdout)
        assert abs(s["omega_n"] / W - 1) < 0.005 and abs(s["xi"] / XI - 1) < 0.1
        assert abs(s["omega_n"] - clean["omega_n"]) < 3 * clean["omega_n_std"] + 3 * s["omega_n_std"]


def test_reference_windows_cover_the_span_from_its_end():
    from slosh_cli.core.identify.pipeline import reference_windows

    t = np.arange(100) / 10.0
    w = reference_windows(t, 11, None, None)
    assert len(w) == 5 and w[0][0] == 80 and w[0][-1] == 99 and w[-1][0] == 0
    assert all(len(x) == 11 for x in w)
    w = reference_windows(t, 11, 2.0, 6.0)       # frames 20-60
    assert w[0][-1] == 60 and w[0][0] >= 52 and w[-1][0] == 20
    assert all(20 <= i <= 60 for x in w for i in x)


def test_a_recording_of_three_frames_says_so(copy):
    """3 frames were blamed on a timestamp jump ('the frames' timestamps jump by ...')."""
    lines = (copy / "frames.csv").read_text().splitlines()
    (copy / "frames.csv").write_text("\n".join(lines[:4]) + "\n")
    r = run("identify", copy, "--roi", "80,70,10")
    assert r.exit_code == 2 and "only 3 frames: need at least 12" in r.stderr
