"""The CLI: exit codes, one-line errors, JSON, plots, joint files through forward kinematics."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import invoke

from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.robot_file import load_robot, parse_tool
from slosh_cli.io.traj_csv import write_trajectory

DATA = Path(__file__).resolve().parents[1] / "data"
SAMPLE = DATA / "sample_traj.csv"


def assert_one_line_error(res, *fragments):
    assert res.exit_code == 2, res.output
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.output
    for f in fragments:
        assert f in err[0], err[0]


def test_help_and_version():
    res = invoke("--help")
    assert res.exit_code == 0
    for cmd in ("verify", "model", "identify", "plan"):
        assert cmd in res.stdout
    res = invoke("--version")
    assert res.exit_code == 0 and "0.1.0" in res.stdout


def test_importing_the_cli_pulls_in_nothing_heavy():
    code = ("import sys, slosh_cli, slosh_cli.cli.main; "
            "heavy = [m for m in ('numpy', 'scipy', 'open3d', 'pinocchio', 'matplotlib', 'clarabel', 'cv2', 'control')"
            " if m in sys.modules]; print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_sample_passes_with_json():
    res = invoke("verify", SAMPLE, "--json")
    assert res.exit_code == 0, res.output
    r = json.loads(res.stdout)
    for model in ("linear", "nonlinear"):
        m = r["models"][model]
        assert set(m) >= {"alpha_max_deg", "t_max_s", "after_motion_bound_deg"}
        assert 0 < m["alpha_max_deg"] < r["alpha_lim_deg"]
    assert r["pass"] is True and r["alpha_lim_deg"] == 15.0
    assert r["motion_end_s"] > 1.0


def test_limit_exceeded_exits_1_and_table_says_fail():
    res = invoke("verify", SAMPLE, "--alpha-lim", "5")
    assert res.exit_code == 1
    assert "FAIL" in res.stdout and "nonlinear" in res.stdout


def test_no_limit_exits_0_with_null_pass(tmp_path):
    text = "\n".join(l for l in SAMPLE.read_text().splitlines() if not l.startswith("# alpha_lim"))
    p = tmp_path / "nolim.csv"
    p.write_text(text + "\n")
    res = invoke("verify", p, "--json")
    assert res.exit_code == 0
    assert json.loads(res.stdout)["pass"] is None


def test_flags_override_metadata(tmp_path):
    base = json.loads(invoke("verify", SAMPLE, "--json").stdout)
    res = invoke("verify", SAMPLE, "--json", "--omega-n", "15", "--xi", "0.02")
    r = json.loads(res.stdout)
    assert r["model"]["omega_n"] == 15 and r["model"]["source"] == "from flags"
    assert r["models"]["linear"]["alpha_max_deg"] != base["models"]["linear"]["alpha_max_deg"]


def test_plot_and_measured(tmp_path):
    from slosh_cli.io.alpha_csv import write_alpha_csv
    t = np.linspace(0, 2, 61)
    write_alpha_csv(tmp_path / "alpha.csv", t, np.column_stack([5 * np.sin(20 * t), 0 * t]))
    out = tmp_path / "v.png"
    res = invoke("verify", SAMPLE, "--plot", out, "--measured", tmp_path / "alpha.csv")
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _joint_file(tmp_path, with_meta=True):
    """A joint-space trajectory of the IRB140 with the container upright (joint 1 swing)."""
    t = np.arange(0, 2.0, 0.004)
    s = np.clip(t / 1.2, 0, 1)
    prof = 10 * s**3 - 15 * s**4 + 6 * s**5
    q = np.tile(np.radians([0, 20, 10, 0, 60, 0]), (t.size, 1))
    q[:, 0] = np.radians(30) * prof     # a joint-1 swing keeps the container upright
    meta = {"robot": "irb140", "tool": "0,0,0.10,180,0,0", "omega_n": 22.7, "xi": 0.008} if with_meta else {}
    p = tmp_path / ("joints.csv" if with_meta else "joints_bare.csv")
    write_trajectory(p, Trajectory(t=t, q=q), meta)
    return p, q, t


def test_joint_only_file_uses_forward_kinematics(tmp_path):
    p, q, t = _joint_file(tmp_path)
    r_joint = json.loads(invoke("verify", p, "--json").stdout)
    rob = load_robot("irb140", parse_tool("0,0,0.10,180,0,0"))
    pos, rot = rob.positions(q)
    p2 = tmp_path / "pos.csv"
    write_trajectory(p2, Trajectory(t=t, position=pos, rotation=rot), {"omega_n": 22.7, "xi": 0.008})
    r_pos = json.loads(invoke("verify", p2, "--json").stdout)
    # the positions alone: the container turns about its (vertical) axis with joint 1, and the
    # damping acts on the motion relative to the container, which changes alpha by ~2e-6
    p3 = tmp_path / "pos_only.csv"
    write_trajectory(p3, Trajectory(t=t, position=pos), {"omega_n": 22.7, "xi": 0.008})
    r_only = json.loads(invoke("verify", p3, "--json").stdout)
    for m in ("linear", "nonlinear"):
        assert r_joint["models"][m]["alpha_max_deg"] == pytest.approx(r_pos["models"][m]["alpha_max_deg"], rel=1e-6)
        assert r_joint["models"][m]["alpha_max_deg"] == pytest.approx(r_only["models"][m]["alpha_max_deg"], rel=1e-4)
    assert r_joint["max_tilt_deg"] < 1e-6


def test_joint_only_file_without_robot(tmp_path):
    p, _, _ = _joint_file(tmp_path, with_meta=False)
    res = invoke("verify", p, "--omega-n", "22.7", "--xi", "0.01")
    assert_one_line_error(res, str(p), "--robot")
    # given by flags, it works
    res = invoke("verify", p, "--omega-n", "22.7", "--xi", "0.01", "--robot", "irb140", "--tool", "0,0,0.1,180,0,0")
    assert res.exit_code == 0, res.output


def test_tilting_joint_trajectory_is_certified_relative_to_the_container(tmp_path):
    t = np.arange(0, 1.5, 0.004)
    q = np.tile(np.radians([0, 20, 10, 0, 60, 0]), (t.size, 1))
    q[:, 4] += np.radians(10) * np.clip((t - 0.1) / 1.0, 0, 1)   # from rest: a log starts before
    p = tmp_path / "tilt.csv"
    write_trajectory(p, Trajectory(t=t, q=q), {"robot": "irb140", "tool": "0,0,0.10,180,0,0",
                                                 "omega_n": 22.7, "xi": 0.008})
    res = invoke("verify", p, "--json")
    r = json.loads(res.stdout)
    assert r["max_tilt_deg"] == pytest.approx(10.0, abs=1e-6)
    assert r["alpha_relative_to"] == "container_axis" and res.stderr == ""
    # the container ends tilted 10 deg with the liquid level: alpha_rel is at least that
    for m in ("linear", "nonlinear"):
        assert r["models"][m]["alpha_rel_max_deg"] >= 10.0 - 1e-6


@pytest.mark.parametrize("args, fragments", [
    (["verify", "nope.csv", "--omega-n", "20", "--xi", "0.01"], ["nope.csv", "file not found"]),
    (["verify", SAMPLE, "--model", "nope.yaml"], ["nope.yaml", "not found"]),
    (["verify", SAMPLE, "--model", SAMPLE, "--omega-n", "3"], ["either --model or --omega-n"]),
    (["verify", SAMPLE, "--omega-n", "-3", "--xi", "0.1"], ["omega_n must be"]),
    (["verify", SAMPLE, "--alpha-lim", "-3"], ["alpha limit"]),
    (["verify", SAMPLE, "--robot", "irb9999"], []),  # positions given: the robot is not needed
    (["verify"], ["Missing argument"]),
    (["verify", SAMPLE, "--bogus"], ["No such option"]),
])
def test_bad_input_is_one_line_exit_2(args, fragments):
    res = invoke(*args)
    if not fragments:
        assert res.exit_code == 0
        return
    assert_one_line_error(res, *fragments)


def test_bad_trajectory_names_line_and_column(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("# omega_n: 22.7\n# xi: 0.01\nt_s,x_m,y_m,z_m\n0,0,0,0\n0.004,0,nan,0\n")
    assert_one_line_error(invoke("verify", p), f"{p}:5", "field 'y_m'", "not finite")


def test_model_without_values_in_file(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("omega_n: 22.7\n")
    assert_one_line_error(invoke("verify", SAMPLE, "--model", m), "missing required key 'xi'")
    bare = tmp_path / "bare.csv"
    bare.write_text("t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n")
    assert_one_line_error(invoke("verify", bare), "no liquid model")


def test_plot_into_missing_folder_writes_nothing(tmp_path):
    res = invoke("verify", SAMPLE, "--plot", tmp_path / "no" / "v.png")
    assert_one_line_error(res, "does not exist")


def test_model_command_writes_and_never_clobbers(tmp_path):
    out = tmp_path / "m.yaml"
    res = invoke("model", "--radius", "0.035", "--fill", "0.08", "--liquid", "milk", "-o", out)
    assert res.exit_code == 0, res.output
    from slosh_cli.io.model_file import read_model
    mf = read_model(out)
    assert mf.model.omega_n == pytest.approx(22.708, abs=1e-3)   # sloshing-physics.md: 22.7 rad/s
    assert 0.005 < mf.model.xi < 0.01 and mf.xi_is_estimate
    good = out.read_text()
    res = invoke("model", "--radius", "-1", "--fill", "0.08", "-o", out)
    assert_one_line_error(res, "radius must be > 0")
    assert out.read_text() == good
    res = invoke("model", "--radius", "0.035", "--fill", "0.08", "--liquid", "milk", "--nu", "1e-6")
    assert_one_line_error(res, "either --liquid or --nu")


def test_dash_reads_the_trajectory_from_standard_input(tmp_path):
    # '-' is the standard input, as for cat: a pipeline's output verifies as its file does
    cmd = [sys.executable, "-m", "slosh_cli", "verify", "-", "--json"]
    piped = subprocess.run(cmd, input=Path(SAMPLE).read_bytes(), capture_output=True, timeout=120)
    assert piped.returncode == 0, piped.stderr
    direct = invoke("verify", SAMPLE, "--json")
    a, b = json.loads(direct.output), json.loads(piped.stdout)
    assert a["models"] == b["models"] and b["file"] == "-"
    empty = subprocess.run(cmd, input=b"", capture_output=True, timeout=120)
    assert empty.returncode == 2 and empty.stderr.decode().startswith("error: -: empty file")


def test_position_and_joint_columns_are_both_certified(tmp_path):
    """Joints that shake the container 0.3 mm at the liquid's frequency beside position columns
    without the shake (accepted: within 1 mm of the joints' forward kinematics). The models were
    driven by the position columns only (an independent integrator of a fuzzer's file found the
    joints' motion 1.8 % above what verify reported). Both readings are certified now: the
    file's figures are at least those of its joints alone and of its positions alone."""
    rob = load_robot("irb140", parse_tool("0,0,0.1,180,0,0"))
    t = np.arange(0, 3.0, 0.004)
    s = np.clip(t / 0.6, 0, 1)
    blend = s**3 * (10 - 15 * s + 6 * s * s)
    q0, q1 = np.radians([0, 20, 10, 0, 60, 0]), np.radians([2, 20.5, 9.5, 0, 60, 2])
    smooth = q0 + blend[:, None] * (q1 - q0)
    shake = np.zeros_like(smooth)
    on = (t > 0.7) & (t < 1.5)
    shake[:, 0] = np.where(on, 6e-4 * np.sin(22.7 * (t - 0.7)) * np.sin(np.pi * (t - 0.7) / 0.8), 0)
    shake[:, 5] = shake[:, 0]   # the heading kept
    q = smooth + shake
    pos, _ = rob.positions(smooth)
    fk, _ = rob.positions(q)
    assert 1e-4 < np.max(np.linalg.norm(fk - pos, axis=1)) < 1e-3
    meta = {"robot": "irb140", "tool": "0,0,0.1,180,0,0", "omega_n": "22.7", "xi": "0.008"}
    files = {"both": Trajectory(t=t, position=pos, q=q), "joints": Trajectory(t=t, q=q),
             "positions": Trajectory(t=t, position=pos)}
    got = {}
    for name, traj in files.items():
        write_trajectory(tmp_path / f"{name}.csv", traj, meta)
        r = invoke("verify", tmp_path / f"{name}.csv", "--json")
        assert r.exit_code == 0, r.output
        got[name] = json.loads(r.stdout)["models"]
    for model in ("linear", "nonlinear"):
        both = got["both"][model]["alpha_max_deg"]
        assert both >= got["joints"][model]["alpha_max_deg"] * (1 - 1e-9)
        assert both >= got["positions"][model]["alpha_max_deg"] * (1 - 1e-9)
    # the shake is what the position columns do not show
    assert got["joints"]["nonlinear"]["alpha_max_deg"] > 1.2 * got["positions"]["nonlinear"][
        "alpha_max_deg"]
    # and the certificate over a box of liquids too
    box = {}
    for name in ("both", "joints"):
        r = invoke("verify", tmp_path / f"{name}.csv", "--omega-n", "22:23.4", "--xi",
                   "0.006:0.01", "--json")
        assert r.exit_code == 0, r.output
        box[name] = json.loads(r.stdout)["robust"]["linear_bound_deg"]
    assert box["both"] >= box["joints"] * (1 - 1e-9)


@pytest.mark.parametrize("spelling", ["none", "inf", "None"])
def test_alpha_lim_none_drops_the_files_limit(spelling):
    """--alpha-lim none (as --help says; 'inf' as plan and bound take it): the angles without a
    pass/fail, even where the file's metadata has a limit; a number still fails at exit 1."""
    r = invoke("verify", SAMPLE, "--alpha-lim", spelling, "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["pass"] is None and doc["alpha_lim_deg"] is None
    assert invoke("verify", SAMPLE, "--alpha-lim", "1").exit_code == 1


def test_an_upside_down_container_is_warned_with_the_tools_rotation(tmp_path):
    """--tool X,Y,Z (rotation 0) on the IRB 140, whose flange points down, turns the container
    upside down: 180 deg FAIL, which now comes with a warning naming the tool's rotation."""
    from slosh_cli.io.traj_csv import read_trajectory

    tf = read_trajectory(SAMPLE)
    assert tf.traj.q is None   # positions only: no rotation, no warning
    r = invoke("verify", SAMPLE)
    assert "from upright" not in r.stderr
    joint = tmp_path / "joints.csv"
    plan = invoke("plan", DATA / "sample_path.yaml", "-o", joint, "--method", "reactive", "--quiet")
    assert plan.exit_code == 0, plan.output
    r = invoke("verify", joint, "--tool", "0,0,0.1")
    assert r.exit_code == 1 and "starts 180 deg from upright" in r.stderr
    assert "from upright" not in invoke("verify", joint).stderr


def test_one_liquid_flag_overrides_one_metadata_value(tmp_path):
    """--omega-n alone (a sensitivity check) takes xi from the file's metadata, and says so;
    without the metadata it needs --xi too."""
    r = invoke("verify", SAMPLE, "--omega-n", "20", "--json")
    assert r.exit_code in (0, 1), r.output
    m = json.loads(r.stdout)["model"]
    assert m["omega_n"] == 20.0 and "xi from the metadata" in m["source"]
    bare = tmp_path / "bare.csv"
    bare.write_text("".join(line for line in SAMPLE.read_text().splitlines(keepends=True)
                            if not line.startswith(("# omega_n", "# xi"))))
    r = invoke("verify", bare, "--omega-n", "20")
    assert r.exit_code == 2 and "--omega-n needs --xi too" in r.stderr
