"""Class A of hostile input: a wrong result must never be accepted silently.

Duplicate keys in every YAML (and JSON) the tool reads, Python-only number syntax in CSV cells,
YAML 1.1 scalars, an identification window before the first frame, a jerk limit so large that it
broke the minimum-time solver. Each test fails on the code before the fix.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import invoke

from slosh_cli.errors import InputError

DATA = Path(__file__).resolve().parents[1] / "data"


# ----------------------------------------------------------------------------- duplicate keys
def test_path_file_with_limits_twice_is_refused_naming_both_lines(tmp_path):
    from slosh_cli.io.path_file import read_path

    text = (DATA / "sample_path.yaml").read_text()
    line = text.splitlines().index(next(ln for ln in text.splitlines() if ln.startswith("limits:"))) + 1
    n = len(text.splitlines())
    p = tmp_path / "p.yaml"
    p.write_text(text + "limits: {velocity: 50.0, acceleration: 250.0, jerk: 5000.0, "
                 "yaw_velocity_deg: 90, yaw_acceleration_deg: 360}\n")
    with pytest.raises(InputError) as err:
        read_path(p)
    msg = str(err.value)
    assert "limits" in msg and "twice" in msg
    assert f"lines {line} and {n + 1}" in msg and err.value.line == n + 1


def test_model_file_with_omega_n_twice_is_refused(tmp_path):
    from slosh_cli.io.model_file import read_model

    p = tmp_path / "m.yaml"
    p.write_text("omega_n: 22.7\nxi: 0.008\nomega_n: 2.27\n")
    with pytest.raises(InputError, match=r"'omega_n' is given twice \(lines 1 and 3\)"):
        read_model(p)


def test_nested_duplicate_key_is_refused(tmp_path):
    from slosh_cli.io.yaml_doc import read_yaml

    p = tmp_path / "x.yaml"
    p.write_text("liquid:\n  omega_n: 22.7\n  xi: 0.01\n  xi: 0.5\n")
    with pytest.raises(InputError, match=r"'xi' is given twice \(lines 3 and 4\)"):
        read_yaml(p, "path file")


def test_recording_yaml_and_intrinsics_json_duplicates_are_refused(tmp_path):
    from slosh_cli.io.recording import open_recording

    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    (rec / "recording.yaml").write_text("depth_scale: 1000\ndepth_scale: 5000\n")
    with pytest.raises(InputError, match="depth_scale' is given twice"):
        open_recording(rec)
    (rec / "recording.yaml").unlink()
    k = json.loads((rec / "intrinsics.json").read_text())
    body = json.dumps(k)[:-1] + ', "width": 1}'
    (rec / "intrinsics.json").write_text(body)
    with pytest.raises(InputError, match="width' is given twice"):
        open_recording(rec)


def test_csv_metadata_twice_is_refused(tmp_path):
    from slosh_cli.io.traj_csv import read_trajectory

    text = (DATA / "sample_traj.csv").read_text()
    p = tmp_path / "t.csv"
    p.write_text("# omega_n: 2.27\n" + text)
    with pytest.raises(InputError, match="metadata 'omega_n' is given twice"):
        read_trajectory(p)


# ----------------------------------------------------------------------------- number syntax
@pytest.mark.parametrize("cell", ["1_000", "0_450", "\u0661\u0662", "１", "0x10", "1e", "--1", ". 5"])
def test_python_only_number_syntax_in_a_csv_cell_is_refused(tmp_path, cell):
    from slosh_cli.io.csv_table import read_table

    p = tmp_path / "a.csv"
    p.write_text(f"t_s,x_m\n0,0\n1,{cell}\n")
    with pytest.raises(InputError, match="not a number") as err:
        read_table(p)
    assert err.value.line == 3 and err.value.field == "x_m"


@pytest.mark.parametrize("cell, value", [("1e3", 1e3), ("-.5", -0.5), ("+2.", 2.0), ("1E-3", 1e-3),
                                         ("007", 7.0)])
def test_plain_numbers_are_read(tmp_path, cell, value):
    from slosh_cli.io.csv_table import read_table

    p = tmp_path / "a.csv"
    p.write_text(f"t_s,x_m\n0,0\n1, {cell} \n")
    assert read_table(p).data[1, 1] == value


def test_timestamps_in_frames_csv_use_the_same_number_syntax(tmp_path):
    from slosh_cli.io.recording import open_recording

    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    lines = (rec / "frames.csv").read_text().splitlines()
    t, f = lines[2].split(",")
    lines[2] = f"0_{t.replace('.', '')},{f}"
    (rec / "frames.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="not a timestamp") as err:
        open_recording(rec)
    assert err.value.line == 3


def test_yaml_numbers_follow_yaml_1_2(tmp_path):
    from slosh_cli.io.yaml_doc import read_yaml

    p = tmp_path / "x.yaml"
    p.write_text("a: 1.0e12\nb: 1e-3\nc: 017\nd: 1_000\ne: 0:30\nf: yes\ng: 2024-01-01\n"
                 "h: .inf\ni: 0x1F\nj: true\nk: ~\nl: '1e3'\n")
    _, doc = read_yaml(p, "test file")
    assert doc == {"a": 1e12, "b": 1e-3, "c": 17, "d": "1_000", "e": "0:30", "f": "yes",
                   "g": "2024-01-01", "h": float("inf"), "i": 31, "j": True, "k": None, "l": "1e3"}
    assert isinstance(doc["a"], float) and isinstance(doc["c"], int)


def test_path_limit_written_1e12_is_a_number(tmp_path):
    """YAML 1.1 read ``jerk: 1.0e12`` as a string ("must be a finite number, got '1.0e12'")."""
    from slosh_cli.io.path_file import read_path

    p = tmp_path / "p.yaml"
    p.write_text((DATA / "sample_path.yaml").read_text().replace("jerk: 100.0", "jerk: 1.0e12"))
    assert read_path(p).limits.jerk[0] == 1e12


def test_a_number_flag_refuses_python_only_syntax_and_nan():
    r = invoke("model", "--radius", "1_0", "--fill", "0.08")
    assert r.exit_code == 2 and "not a number" in r.stderr and "--radius" in r.stderr
    r = invoke("verify", DATA / "sample_traj.csv", "--alpha-lim", "nan")
    assert r.exit_code == 2 and "not a finite number" in r.stderr


# ----------------------------------------------------------------------------- identify window
def test_identify_start_before_the_first_frame_is_refused():
    r = invoke("identify", DATA / "sample_recording", "--start", "-5")
    assert r.exit_code == 2
    assert "--start must be >= 0 s" in r.stderr and r.stdout == ""


def test_identify_end_at_or_before_the_first_frame_is_refused():
    r = invoke("identify", DATA / "sample_recording", "--end", "0")
    assert r.exit_code == 2 and "--end" in r.stderr


# ----------------------------------------------------------------------------- jerk limit
def test_a_jerk_limit_too_large_to_bind_gives_the_no_jerk_time(glass):
    """|a_k+1 - a_k| <= 2 a_max holds anyway: a jerk limit of 1e12 m/s^3 is no constraint at
    all, and the bound must equal the bound without jerk (it claimed no motion existed)."""
    from slosh_cli.core.min_time.segment import min_time_segment

    args = (np.zeros(3), np.array([0.5, 0.0, 0.0]), glass, 1.0, 5.0, np.radians(15.0), 0.01)
    free = min_time_segment(*args, jerk=None)
    huge = min_time_segment(*args, jerk=1e12)
    assert huge.n == free.n
    assert np.max(np.abs(np.diff(huge.acceleration, axis=0))) <= 2 * 5.0 * (1 + 1e-6)
