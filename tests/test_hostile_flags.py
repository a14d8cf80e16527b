"""Hostile flag values and paths, second round: each is refused at once with one line naming
the flag (exit 2), never an internal error (exit 3), a run of minutes or a silent export. Each
case failed on the code before its fix (exit 3, a hang, the wrong flag named, or no word)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from conftest import invoke

DATA = Path(__file__).resolve().parents[1] / "data"
START = "0,20,10,0,60,0"


def one_line(res) -> str:
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    return lines[0]


@pytest.mark.parametrize("args, named", [
    (["egm-sim", "--start-deg", START, "--duration", "1e300"], "'--duration'"),   # was exit 3
    (["egm-sim", "--start-deg", START, "--seed", "-1"], "'--seed'"),              # was exit 3
    (["egm-sim", "--start-deg", START, "--kp", "-1"], "'--kp'"),
    (["egm-sim", "--start-deg", "0,0,0", "--duration", "0.1"], "field '--start-deg'"),
    (["egm-sim", "--start-deg", "0,0,0,0,0,1e9", "--duration", "0.1"], "field '--start-deg'"),
    (["synth", "OUT", "--omega-n", "20", "--xi", "0.01", "--seed", "-1"], "'--seed'"),
    # 100000 shake cycles in a 2 s recording ran for minutes
    (["synth", "OUT", "--omega-n", "20", "--xi", "0.01", "--duration", "2",
      "--shake-cycles", "100000"], "field '--shake-cycles'"),
    (["stream", DATA / "sample_traj.csv", "--wait-robot", "1e300"], "'--wait-robot'"),
    (["stream", DATA / "sample_traj.csv", "--start-tol", "-1"], "'--start-tol'"),
    (["model", "--radius", "0.03", "--fill", "0.05", "--nu", "1e9"], "field '--nu'"),
    (["bound", DATA / "sample_path.yaml", "--max-time", "1e9"], "field '--max-time/--dt'"),
    (["identify", DATA / "sample_recording", "--depth-scale", "1e300"], "'--depth-scale'"),
    (["identify", DATA / "sample_recording", "--depth-scale", "1e-300"], "'--depth-scale'"),
])
def test_flag_values_refused_at_once(tmp_path, args, named):
    out = tmp_path / "out"
    t0 = time.monotonic()
    res = invoke(*[out if a == "OUT" else a for a in args])
    line = one_line(res)
    assert res.exit_code == 2 and named in line, line
    assert time.monotonic() - t0 < 20 and not out.exists()


def test_a_path_too_long_for_the_system_is_bad_input(tmp_path):
    """ENAMETOOLONG from a path the user gave (checking it exists raises it): exit 2 naming it."""
    long_name = tmp_path / ("y" * 300 + ".csv")
    res = invoke("verify", long_name)
    line = one_line(res)
    assert res.exit_code == 2 and "File name too long" in line and "internal" not in line


def test_a_jerk_limit_that_needs_hours_names_the_limits(tmp_path):
    """limits.jerk 1e-9 m/s^3: the rest-to-rest time it allows (32 d / j)^(1/3) is over an hour;
    said at once, naming the path file's limits (it was a search of the whole planner)."""
    p = tmp_path / "p.yaml"
    text = (DATA / "sample_path.yaml").read_text()
    assert "jerk: 100.0," in text
    p.write_text(text.replace("jerk: 100.0,", "jerk: 1.0e-9,"))
    t0 = time.monotonic()
    line = one_line(invoke("plan", p, "-o", tmp_path / "t.csv"))
    assert "field 'limits'" in line and "jerk" in line and str(p) in line
    assert time.monotonic() - t0 < 20


def test_ros_export_says_when_the_joints_are_beyond_the_robot(tmp_path):
    """Joint columns in deg labelled _rad: ros exported them without a word (rapid warned)."""
    traj = tmp_path / "traj.csv"
    assert invoke("plan", DATA / "sample_path.yaml", "--method", "reactive", "-o", traj,
                  "--quiet").exit_code == 0
    lines = traj.read_text().splitlines()
    meta = [ln for ln in lines if ln.startswith("#")]
    body = [ln.split(",") for ln in lines if not ln.startswith("#")]
    keep = ["t_s"] + [f"q{i}_deg" for i in range(1, 7)]
    idx = [body[0].index(k) for k in keep]
    header = ["t_s"] + [f"q{i}_rad" for i in range(1, 7)]
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(meta + [",".join(header)]
                             + [",".join(r[i] for i in idx) for r in body[1:]]) + "\n")
    res = invoke("ros", bad, "--yaml", tmp_path / "bad.yaml", "--quiet")
    assert res.exit_code == 0, res.output
    assert "joints beyond the robot's limits" in res.stderr
    assert "joints beyond the robot's limits" in (tmp_path / "bad.yaml").read_text()


def test_a_missing_listed_frame_is_named(tmp_path):
    """A file frames.csv lists but the folder lacks: still skipped and counted, now named."""
    import shutil

    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    (rec / "depth" / "000010.png").unlink()
    res = invoke("identify", rec, "--quiet", "--json")
    assert res.exit_code == 0, res.output
    assert "1 listed frame file(s) missing" in res.stderr and "000010.png" in res.stderr


def test_a_quoted_number_in_a_path_file_says_so(tmp_path):
    p = tmp_path / "p.yaml"
    text = (DATA / "sample_path.yaml").read_text()
    assert "alpha_lim_deg: 15 " in text
    p.write_text(text.replace("alpha_lim_deg: 15 ", "alpha_lim_deg: '15' "))
    line = one_line(invoke("plan", p, "-o", tmp_path / "t.csv"))
    assert "field 'alpha_lim_deg'" in line and "a quoted number" in line


@pytest.mark.parametrize("old, new, command", [
    ("velocity: 1.0,", "velocity: 1.0e9,", ["plan", "--alpha-lim", "inf", "--method", "optimal"]),
    ("acceleration: 5.0,", "acceleration: 1.0e9,", ["bound"]),
])
def test_a_limit_far_beyond_reach_plans_as_the_reachable_one(tmp_path, old, new, command):
    """A velocity or acceleration limit no motion of the path can come near (1e9) plans and
    bounds as one at 10x the reachable value: the SOCP said 'no rest-to-rest motion' for it."""
    import json

    p = tmp_path / "p.yaml"
    text = (DATA / "sample_path.yaml").read_text()
    assert old in text
    p.write_text(text.replace(old, new))
    name, *flags = command
    out = ["-o", tmp_path / "t.csv"] if name == "plan" else []
    res = invoke(name, p, *flags, *out, "--json", *(["--quiet"] if name == "plan" else []))
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)
