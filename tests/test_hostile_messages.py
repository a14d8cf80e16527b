"""Class D of hostile input: every failure is one clear line, and --debug changes no exit code.

Library chatter (urdfdom's ``Error:`` lines, Python warnings), a UTF-8 byte-order mark, range
errors without the flag or the line, a Unix-epoch time column. Each test fails on the code
before the fix.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import invoke

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"


def _cli(*args, cwd=None):
    """The real CLI in a subprocess: what a library writes to fd 2 itself is seen too."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "slosh_cli", *map(str, args)], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=120)


def _only_error_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), stderr
    return lines[0]


# ----------------------------------------------------------------------------- chatter
def test_urdfdom_parse_errors_become_part_of_the_one_line(tmp_path):
    urdf = tmp_path / "r.urdf"
    urdf.write_text('<robot name="x"><link name="a"/><joint name="j" type="revolute">'
                    '<parent link="a"/><child link="b"/></joint></robot>')
    traj = tmp_path / "j.csv"
    traj.write_text("t_s,q1_deg\n0,0\n1,0\n")
    r = _cli("verify", traj, "--robot", urdf, "--flange", "tool0", "--omega-n", 22, "--xi", 0.01)
    line = _only_error_line(r.stderr)
    assert r.returncode == 2 and "urdfdom: Joint [j] is of type REVOLUTE" in line


def test_python_warnings_are_silent_unless_debug(tmp_path):
    """A trajectory that is one long rest: scipy and numpy are asked nothing that warns, yet a
    library warning anywhere would print two lines; the filter is checked directly."""
    import warnings

    from slosh_cli.cli.main import quiet_libraries

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        quiet_libraries(debug=False)
        warnings.warn("chatter", RuntimeWarning)
    assert seen == []


# ----------------------------------------------------------------------------- BOM
def test_a_byte_order_mark_is_ignored_in_every_text_format(tmp_path):
    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    for name in ("frames.csv", "intrinsics.json"):
        f = rec / name
        f.write_bytes(b"\xef\xbb\xbf" + f.read_bytes())
    from slosh_cli.io.recording import open_recording

    assert len(open_recording(rec)) > 100            # "header must be 't,file', got 't,file'"
    for src in ("sample_traj.csv", "sample_path.yaml", "sample_model.yaml"):
        f = tmp_path / src
        f.write_bytes(b"\xef\xbb\xbf" + (DATA / src).read_bytes())
    r = invoke("verify", tmp_path / "sample_traj.csv", "--model", tmp_path / "sample_model.yaml")
    assert r.exit_code in (0, 1), r.stderr
    from slosh_cli.io.path_file import read_path

    assert read_path(tmp_path / "sample_path.yaml").dt == 0.004


# ----------------------------------------------------------------------------- flags and lines
def test_model_fill_far_too_shallow_names_the_flag():
    """Reported as "xi must satisfy 0 <= xi < 1, got 69234665" without a flag."""
    r = invoke("model", "--radius", "0.035", "--fill", "1e-12")
    line = _only_error_line(r.stderr)
    assert r.exit_code == 2 and "--fill" in line and "--radius" in line


def test_metadata_range_errors_carry_the_line(tmp_path):
    lines = (DATA / "sample_traj.csv").read_text().splitlines()
    assert lines[2].startswith("# xi:")
    lines[2] = "# xi: 5"
    t = tmp_path / "t.csv"
    t.write_text("\n".join(lines) + "\n")
    r = invoke("verify", t)
    assert r.exit_code == 2 and f"{t}:3, field 'xi'" in _only_error_line(r.stderr)


def test_flag_range_errors_name_the_flag():
    r = invoke("verify", DATA / "sample_traj.csv", "--omega-n", "22", "--xi", "1.5")
    assert r.exit_code == 2 and "field '--xi'" in _only_error_line(r.stderr)


@pytest.mark.parametrize("args, blamed", [
    # a flag's value is not the path file's line (was "sample_path.yaml:12, field 'alpha_lim_deg'")
    (["plan", DATA / "sample_path.yaml", "--alpha-lim", "89", "-o", "OUT"], "field '--alpha-lim'"),
    # --max-time is what made the segment impossible as much as the limit (was '--alpha-lim' only)
    (["bound", DATA / "sample_path.yaml", "--alpha-lim", "15", "--max-time", "0.01"],
     "raise --max-time or the limit"),
    (["verify", DATA / "sample_traj.csv", "--omega-n", "22", "--xi", "0:0.01"], "field '--xi'"),
    (["synth", "OUT", "--omega-n", "20", "--xi", "0.01", "--shake-cycles", "-1"],
     "field '--shake-cycles'"),
])
def test_errors_blame_what_the_user_gave(tmp_path, args, blamed):
    out = tmp_path / "out"
    r = invoke(*[str(out) if a == "OUT" else a for a in args])
    line = _only_error_line(r.stderr)
    assert r.exit_code == 2 and blamed in line, line
    assert not out.exists()
    if args[0] == "plan":
        assert "sample_path.yaml" not in line


def test_a_robust_box_past_zero_blames_robust(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("omega_n: 22.7\nxi: 0.008\nxi_std: 0.002\nomega_n_std: 0.02\n")
    line = _only_error_line(invoke("verify", DATA / "sample_traj.csv", "--model", m,
                                   "--robust", 5).stderr)
    assert "field '--robust'" in line and "-0.002:0.018 " in line and "smaller K" in line


def test_an_empty_robot_is_not_the_working_directory(tmp_path):
    text = (DATA / "sample_path.yaml").read_text()
    p = tmp_path / "p.yaml"
    p.write_text(text.replace("robot: irb140", "robot: ''", 1))
    line = _only_error_line(invoke("plan", p, "-o", tmp_path / "t.csv").stderr)
    assert "robot '' is not a built-in robot" in line and "irb140" in line and "folder" not in line


def test_model_file_range_errors_carry_the_line(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("# a model\nomega_n: 22.7\n\nxi: 1.5\n")
    r = invoke("verify", DATA / "sample_traj.csv", "--model", m)
    assert r.exit_code == 2 and f"{m}:4, field 'xi'" in _only_error_line(r.stderr)


# ----------------------------------------------------------------------------- --debug
def test_debug_keeps_the_exit_code_of_a_failed_limit():
    r = _cli("--debug", "verify", DATA / "sample_traj.csv", "--alpha-lim", "5")
    assert r.returncode == 1 and "FAIL" in r.stdout


def test_debug_keeps_the_exit_code_of_a_usage_error():
    r = _cli("--debug", "verify", DATA / "sample_traj.csv", "--no-such-flag")
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1].startswith("error: ")


def test_debug_keeps_the_exit_code_of_an_input_error(tmp_path):
    r = _cli("--debug", "verify", tmp_path / "missing.csv")
    assert r.returncode == 2 and "Traceback" in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("error: ")


# ----------------------------------------------------------------------------- epoch time
def test_unix_epoch_timestamps_give_the_same_certificate(tmp_path):
    lines = (DATA / "sample_traj.csv").read_text().splitlines()
    k0 = next(i for i, ln in enumerate(lines) if ln.startswith("t_s"))
    shifted = lines[:k0 + 1]
    for ln in lines[k0 + 1:]:
        cells = ln.split(",")
        cells[0] = f"{float(cells[0]) + 1.7e9:.6f}"
        shifted.append(",".join(cells))
    t = tmp_path / "epoch.csv"
    t.write_text("\n".join(shifted) + "\n")
    import json

    ref = json.loads(invoke("verify", DATA / "sample_traj.csv", "--json").stdout)
    r = invoke("verify", t, "--json")
    assert r.exit_code == 0, r.stderr
    got = json.loads(r.stdout)
    for name in ("linear", "nonlinear"):
        assert got["models"][name]["alpha_max_deg"] == pytest.approx(
            ref["models"][name]["alpha_max_deg"], abs=1e-3)
        assert got["models"][name]["t_max_s"] == pytest.approx(
            ref["models"][name]["t_max_s"] + 1.7e9, abs=1e-3)
    assert got["motion_end_s"] == pytest.approx(ref["motion_end_s"] + 1.7e9, abs=1e-3)


@pytest.mark.parametrize("sep", [";", "\t"])
def test_a_csv_with_another_separator_says_so(tmp_path, sep):
    """It was "'0;0;0;0' is not a number" with the whole header as the field."""
    p = tmp_path / "t.csv"
    p.write_text(sep.join(["t_s", "x_m", "y_m", "z_m"]) + "\n"
                 + "\n".join(sep.join([str(0.004 * i), "0", "0", "0"]) for i in range(5)) + "\n")
    line = _only_error_line(invoke("verify", p, "--omega-n", 22.7, "--xi", 0.01).stderr)
    assert f"{p}:1" in line and "not commas" in line


def _joint_file(tmp_path, tool="0,0,0.1,180,0,0", rows=None):
    lines = ["# robot: irb140", f"# tool: {tool}", "# omega_n: 22.7", "# xi: 0.008",
             "t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg"]
    lines += rows or [f"{0.004 * k:.3f},{0.01 * min(k, 50):.4f},20,10,0,60,0" for k in range(300)]
    p = tmp_path / "j.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("command", [["verify"], ["rapid", "-o", "x.mod"]])
def test_a_bad_tool_line_is_named_with_its_file_and_line(tmp_path, command):
    p = _joint_file(tmp_path, tool="1,2")
    r = invoke(command[0], p, *[str(tmp_path / a) if a.endswith(".mod") else a for a in command[1:]])
    assert r.exit_code == 2
    assert r.stderr.strip().splitlines()[-1].startswith(f"error: {p}:2, field 'tool': tool must have 3 or 6")


def test_a_rapid_replay_of_too_few_points_says_why(tmp_path):
    p = _joint_file(tmp_path, rows=["0,0,20,10,0,60,0", "0.004,0,20,10,0,60,0"])
    r = invoke("rapid", p, "-o", tmp_path / "x.mod")
    assert r.exit_code == 2
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: {p}: the trajectory does not move") and "2 rows" in last


def test_synth_onto_an_existing_realsense_file_says_file_not_folder(tmp_path):
    pytest.importorskip("pyrealsense2")
    out = tmp_path / "x.db3"
    out.write_bytes(b"keep")
    r = invoke("synth", out, "--omega-n", "22", "--xi", "0.01", "--duration", "1", "--quiet")
    assert r.exit_code == 2 and out.read_bytes() == b"keep"
    assert "folder" not in r.stderr and "file" in r.stderr, r.stderr
