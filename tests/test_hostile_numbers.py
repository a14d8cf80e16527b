"""Hostile numbers in files and flags: one reader of a number per kind of input, so the same
spelling means the same everywhere. A YAML integer too large for a float, a boolean where a
number is expected, Python-only spellings (``1_0``), a step of 0 s, a time column in the wrong
unit for its own ``# sample_time:``, a jump in a recording's timestamps: each is one line
``error: ...`` naming the file or flag (exit 2), never a traceback (exit 3) or a silent answer.
Each test fails on the code before its fix (the reader it names accepted or crashed)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import invoke

from slosh_cli.core.certify.consistency import acceleration_discrepancy
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.traj_csv import write_trajectory

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
HUGE = "1" + "0" * 400          # an exact YAML integer; float() of it raises OverflowError
META = {"omega_n": 22.7, "xi": 0.008}


def one_line_error(res, *fragments):
    assert res.exit_code == 2, (res.exit_code, res.output)
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


# ----------------------------------------------------------------------------- YAML numbers
@pytest.mark.parametrize("old, new, field", [
    ("jerk: 100.0", f"jerk: {HUGE}", "jerk"),
    ("sample_time: 0.004", f"sample_time: {HUGE}", "sample_time"),
    ("omega_n: 22.7", f"omega_n: {HUGE}", "omega_n"),
])
def test_a_huge_yaml_integer_in_a_path_file(tmp_path, old, new, field):
    text = (DATA / "sample_path.yaml").read_text()
    assert old in text
    p = tmp_path / "path.yaml"
    p.write_text(text.replace(old, new))
    line = one_line_error(invoke("plan", p, "-o", tmp_path / "t.csv"), str(p))
    assert field in line and "finite number" in line
    assert not (tmp_path / "t.csv").exists()


def test_a_huge_yaml_integer_in_a_model_file(tmp_path):
    p = tmp_path / "model.yaml"
    p.write_text(f"omega_n: {HUGE}\nxi: 0.01\n")
    one_line_error(invoke("verify", DATA / "sample_traj.csv", "--model", p), "omega_n",
                   "finite number")


@pytest.mark.parametrize("width, matrix0, field", [
    ("true", "365", "width"),                  # a bool is an int in Python: it was read as 1
    ("1" + "0" * 5000, "365", "width"),        # int() of 5000 digits: a message about sys limits
    ("512", "1" + "0" * 5000, "intrinsic_matrix"),
    ("512.0", "365", "width"),
])
def test_intrinsics_numbers(tmp_path, width, matrix0, field):
    k = tmp_path / "k.json"
    k.write_text(f'{{"width": {width}, "height": 424, "intrinsic_matrix": '
                 f'[{matrix0},0,0,0,365,0,256,212,1]}}')
    line = one_line_error(invoke("identify", DATA / "sample_recording", "--intrinsics", k,
                                 "--quiet"), str(k), f"field '{field}'")
    assert "sys" not in line


@pytest.mark.parametrize("value", ["true", "false", HUGE, ".inf"])
def test_depth_scale_must_be_a_finite_positive_number(tmp_path, value):
    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    meta = rec / "recording.yaml"
    text = meta.read_text()
    assert "depth_scale: 1000.0" in text
    meta.write_text(text.replace("depth_scale: 1000.0", f"depth_scale: {value}"))
    one_line_error(invoke("identify", rec, "--quiet"), "depth_scale", str(meta))


# ----------------------------------------------------------------------------- flags
@pytest.fixture(scope="module")
def joint_traj(tmp_path_factory):
    """The sample path planned without a limit (quick): a joint trajectory for rapid/verify."""
    out = tmp_path_factory.mktemp("plan") / "traj.csv"
    res = invoke("plan", DATA / "sample_path.yaml", "--method", "reactive", "--alpha-lim", "inf",
                 "-o", out, "--quiet")
    assert res.exit_code == 0, res.output
    return out


@pytest.mark.parametrize("args, flag", [
    (["rapid", "TRAJ", "-o", "OUT", "--spacing", "0"], "--spacing"),
    (["rapid", "TRAJ", "-o", "OUT", "--spacing", "-0.1"], "--spacing"),
    (["rapid", "TRAJ", "-o", "OUT", "--min-segment", "-1"], "--min-segment"),
    (["verify", "TRAJ", "--position-noise-m", "inf"], "--position-noise-m"),
    (["verify", "TRAJ", "--omega-n", "2_2.7"], "--omega-n"),
    (["verify", "TRAJ", "--robot", "irb140", "--tool", "1_0,0,0.1"], "x,y,z[,roll,pitch,yaw]"),
    (["verify", "TRAJ", "--robot", "irb140", "--tool", "0,0,nan"], "x,y,z[,roll,pitch,yaw]"),
])
def test_number_flags_refuse_what_the_files_refuse(tmp_path, joint_traj, args, flag):
    out = tmp_path / "out.mod"
    args = [str(joint_traj) if a == "TRAJ" else str(out) if a == "OUT" else a for a in args]
    one_line_error(invoke(*args), flag)
    assert not out.exists()


def test_a_small_rapid_spacing_keeps_its_points(tmp_path, joint_traj):
    """--spacing below the default shortest move (0.024 s) used to be refused by that default;
    the shortest move now follows the spacing when not given."""
    import json

    out = tmp_path / "t.mod"
    fine = invoke("rapid", joint_traj, "-o", out, "--spacing", "0.012", "--quiet", "--json")
    default = invoke("rapid", joint_traj, "-o", out, "--quiet", "--json")
    assert fine.exit_code == 0 and default.exit_code == 0, fine.output
    fine, default = json.loads(fine.stdout), json.loads(default.stdout)
    assert fine["points"] > 3 * default["points"]
    assert fine["shortest_move_s"] == pytest.approx(0.012, abs=1e-6)


# ----------------------------------------------------------------------------- trajectories
def _min_jerk(t, dist=0.5, dur=1.2):
    s = np.clip(t / dur, 0, 1)
    x = dist * (10 * s**3 - 15 * s**4 + 6 * s**5)
    a = dist * (60 * s - 180 * s**2 + 120 * s**3) / dur**2
    z = 0 * t
    return np.column_stack([x, z, z]), np.column_stack([a, z, z])


@pytest.mark.parametrize("noise", [1e-4, 1e-3, 1e-2])
def test_zero_accelerations_are_refused_with_a_position_noise(noise):
    """A position noise widened the one-step second difference's tolerance (noise / dt^2) so far
    that all-zero acceleration columns on a 0.5 m move passed; the longer strides' double
    integrals keep the check (a 1 cm noise allowance still leaves the 0.5 m move visible)."""
    t = np.arange(0, 1.6, 0.004)
    pos, acc = _min_jerk(t)
    assert acceleration_discrepancy(t, pos, acc, "linear", position_noise=noise) is None
    assert acceleration_discrepancy(t, pos, 0 * acc, "linear", position_noise=noise) is not None


@pytest.mark.parametrize("rate_hz, t_decimals", [(1024, 6), (1024, 7), (300, 6), (250.03, 6)])
def test_a_time_column_rounded_to_its_digits_is_consistent(rate_hz, t_decimals):
    """A sample time the time column cannot print exactly (1024 Hz to 1 us): each printed time is
    up to half a digit off the sample's, which moves a 0.6 m/s sample by up to 0.3 um; the
    longer strides' tolerance counts it (it refused slosh plan's own output at 1024 Hz). Zero
    accelerations on the same grid are still refused."""
    t_true = np.arange(0, 1.6, 1.0 / rate_hz)
    pos, acc = _min_jerk(t_true)
    t = np.round(t_true, t_decimals)
    pos, acc = np.round(pos, 9), np.round(acc, 9)
    assert acceleration_discrepancy(t, pos, acc, "linear") is None
    assert acceleration_discrepancy(t, pos, 0 * acc, "linear") is not None


def test_a_time_column_in_ms_against_its_sample_time(tmp_path):
    t = np.arange(0, 1.6, 0.004)
    pos, _ = _min_jerk(t)
    p = tmp_path / "ms.csv"
    write_trajectory(p, Trajectory(t=1000 * t, position=pos), {**META, "sample_time": 0.004})
    one_line_error(invoke("verify", p), "sample_time", "is 't_s' in the unit its name says",
                   str(p))


@pytest.mark.parametrize("keep, line", [(2, "# sample_time: 0.004"), (10, "# sample_time: 0.004"),
                                        (1, "# sample_time: 0.004 s"), (1, "# sample_time: 0")])
def test_sample_time_is_informational_short_of_a_unit_error(tmp_path, keep, line):
    """Every keep-th row of the sample trajectory (decimated, the line kept) or a sample_time
    line that is not one number: verify certifies it as before (only a unit's factor between
    the line and the time column is refused)."""
    lines = (DATA / "sample_traj.csv").read_text().splitlines()
    head = [ln for ln in lines if ln.startswith("#")]
    header, rows = lines[len(head)], lines[len(head) + 1:]
    head = [line if ln.startswith("# sample_time:") else ln for ln in head]
    p = tmp_path / "d.csv"
    tail = [rows[-1]] if (len(rows) - 1) % keep else []
    p.write_text("\n".join(head + [header] + rows[::keep] + tail) + "\n")
    res = invoke("verify", p)
    assert res.exit_code == 0, res.output


def test_joint_columns_without_a_robot_are_said_unchecked(tmp_path):
    t = np.arange(0, 1.0, 0.004)
    q = np.zeros((t.size, 6))
    q[:, 0] = 500.0                 # far outside any IRB 140 range, deg; no robot to say so
    p = tmp_path / "q.csv"
    write_trajectory(p, Trajectory(t=t, position=np.zeros((t.size, 3)), q=np.radians(q)), META)
    res = invoke("verify", p, "--alpha-lim", 15)
    assert res.exit_code == 0, res.output
    assert "joint columns are not checked" in res.stderr and "--robot" in res.stderr


# ----------------------------------------------------------------------------- recordings
def test_a_second_of_dropped_frames_is_fitted_through(tmp_path):
    """1.2 s of frames missing in the free decay (a camera's dropout): identified as without it
    (the frames keep their own times)."""
    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    table = rec / "frames.csv"
    lines = table.read_text().splitlines()
    kept = [lines[0]] + [ln for ln in lines[1:] if not 3.0 < float(ln.split(",")[0]) < 4.2]
    assert len(lines) - len(kept) > 30
    table.write_text("\n".join(kept) + "\n")
    import json

    res = invoke("identify", rec, "--quiet", "--json")
    assert res.exit_code == 0, res.output
    fit = json.loads(res.stdout)
    assert fit["omega_n"] == pytest.approx(21.23, rel=0.005)
    assert fit["xi"] == pytest.approx(0.008, rel=0.10)


def test_a_jump_in_a_recordings_timestamps(tmp_path):
    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    table = rec / "frames.csv"
    lines = table.read_text().splitlines()
    k = len(lines) // 2
    shifted = [lines[0]] + lines[1:k] + [
        f"{float(ln.split(',')[0]) + 100.0:.6f},{ln.split(',')[1]}" for ln in lines[k:]]
    table.write_text("\n".join(shifted) + "\n")
    line = one_line_error(invoke("identify", rec, "--quiet"), f"{rec}: the frames' timestamps jump by")
    assert "--start/--end" in line


def test_joint_accelerations_beyond_any_arm_are_refused_at_once(tmp_path):
    # 1e300 deg/s^2 simulated 60 s, then blamed the limits; 1e6 still plans (checked by hand)
    text = (DATA / "sample_path.yaml").read_text().replace(
        "limits:", "joint_acceleration_deg: [1e300, 1e300, 1e300, 1e300, 1e300, 1e300]\nlimits:", 1)
    p = tmp_path / "p.yaml"
    p.write_text(text)
    one_line_error(invoke("plan", p, "-o", tmp_path / "o.csv"), "field 'joint_acceleration_deg'",
                   "at most 1e+06 deg/s^2")


def _recording(tmp_path, edit):
    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    lines = (rec / "frames.csv").read_text().splitlines()
    (rec / "frames.csv").write_text("\n".join(edit(lines)) + "\n")
    return rec


def test_frame_timestamps_in_ms_are_named_as_such(tmp_path):
    # read as seconds they are 33 s apart: it said "record too short for a spectrum"
    def ms(lines):
        return [ln if not ln[0].isdigit() else
                f"{float(ln.split(',')[0]) * 1000:.3f},{ln.split(',')[1]}" for ln in lines]
    one_line_error(invoke("identify", _recording(tmp_path, ms), "--quiet"), "frames.csv",
                   "field 't'", "frames/s", "in ms")


def test_quoted_frames_csv_cells_are_read_and_missing_frames_named(tmp_path):
    def quoted(lines):
        return ['"t","file"'] + [f'{ln.split(",")[0]},"{ln.split(",")[1]}"' for ln in lines
                                 if ln[0].isdigit()]
    r = invoke("identify", _recording(tmp_path, quoted), "--quiet", "--json")
    assert r.exit_code == 0, r.stderr
    shutil.rmtree(tmp_path / "rec")

    def moved(lines):
        return [ln.replace(",depth/", ",elsewhere/") for ln in lines]
    line = one_line_error(invoke("identify", _recording(tmp_path, moved), "--quiet"),
                          "frames.csv:2", "none of the 297 listed frame files exists",
                          "elsewhere/000000.png")
    assert "corrupt" not in line
