"""RAPID modules: every generated module passes a RAPID grammar checker (rapidchecker); the
replay's timing, zones, stops, guard, LOCAL data and tooldata; the EGM module."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from rapidchecker.check import check_format
from rapidchecker.whitespace_checks import check_whitespace

from slosh_cli.core.execute.replay_points import ReplayOptions, replay_points
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.rapid import parse_replay
from slosh_cli.io.traj_csv import read_trajectory, trajectory_to_csv
from tests.conftest import invoke

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "data" / "sample_path.yaml"
META = {"robot": "irb140", "tool": "0,0,0.1,180,0,0", "omega_n": "22.7", "xi": "0.008", "alpha_lim_deg": "15"}
START = np.radians([0.0, 20.0, 10.0, 0.0, 60.0, 0.0])


def assert_rapid_ok(text: str) -> None:
    errors = check_format(text) + check_whitespace(text)
    assert not errors, "\n".join(str(e) for e in errors)


def _move(t, t0, t1, amp):
    """A cosine rest-to-rest move of joint 1 from t0 to t1 by amp (rad): (q, qd) at times t."""
    s = np.clip((t - t0) / (t1 - t0), 0, 1)
    return amp * (1 - np.cos(np.pi * s)) / 2, np.where((t > t0) & (t < t1), amp * np.pi / (2 * (t1 - t0)) * np.sin(np.pi * s), 0.0)


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    """The sample path with a payload, planned (CSV + module from plan --rapid)."""
    d = tmp_path_factory.mktemp("rapid")
    doc = yaml.safe_load(SAMPLE.read_text())
    doc["tool"]["mass_kg"] = 0.6
    doc["tool"]["cog_m"] = [0, 0, 0.08]
    path = d / "glass.yaml"
    path.write_text(yaml.safe_dump(doc))
    out, mod = d / "traj.csv", d / "glass_move.mod"
    r = invoke("plan", path, "-o", out, "--rapid", mod, "--json", "--quiet", "--method", "reactive")
    assert r.exit_code == 0, r.output
    return out, mod, json.loads(r.stdout), r.stderr


@pytest.fixture(scope="module")
def dwell_traj(tmp_path_factory):
    """Two moves with a 0.3 s rest between them, then a 0.2 s settling hold; no mass given."""
    t = np.arange(0, 2.0 + 1e-9, 0.004)
    q = np.tile(START, (t.size, 1))
    qd = np.zeros_like(q)
    for t0, t1, a in ((0.1, 0.8, np.radians(10)), (1.1, 1.8, np.radians(-6))):
        dq, dqd = _move(t, t0, t1, a)
        q[:, 0] += dq
        qd[:, 0] += dqd
    p = tmp_path_factory.mktemp("dwell") / "dwell.csv"
    p.write_text(trajectory_to_csv(Trajectory(t=t, q=q, qd=qd), {**META, "motion_end_s": "1.8"}))
    return p


def _proc_body(text: str) -> list[str]:
    m = re.search(r"^  PROC (\w+)\(\)\n(.*?)^  ENDPROC", text, re.DOTALL | re.MULTILINE)
    return [ln.strip() for ln in m.group(2).splitlines()]


def _check_timing_and_zones(text: str, tf, stops_s: list[float], min_segment: float) -> dict:
    d = parse_replay(text)
    t = tf.traj.t
    # cumulative move times + waits land on the samples whose joints the points are
    arrive = np.cumsum(d["dur"]) + np.concatenate([[0.0], np.cumsum(d["dwell"])[:-1]])
    k = np.round(arrive / 0.004).astype(int)
    np.testing.assert_allclose(t[k], arrive, atol=1e-6)
    np.testing.assert_allclose(np.degrees(tf.traj.q[k]), d["jt"], atol=1e-4)
    assert np.all(d["dur"][1:] >= min_segment - 1e-9)
    # fine exactly at the planned stops (and the start), a zone everywhere else
    np.testing.assert_allclose(t[k][d["stop"]], [0.0] + stops_s, atol=0.0041)
    speed = np.degrees(np.max(np.abs(tf.traj.qd[k]), axis=1))
    assert np.all(speed[~d["stop"]] > 0.1) and np.all(speed[d["stop"]] < 0.1)
    body = _proc_body(text)
    assert "MoveAbsJ jt{i}, v1000 \\T:=dur{i}, fine, " in "\n".join(body)
    i_if = body.index("IF at_stop{i} THEN")
    assert "fine" in body[i_if + 1] and body[i_if + 3] == "ELSE" and "z1" in body[i_if + 4]
    return d


def _check_guard_and_local(text: str, name: str, first: str = "jt{1}") -> None:
    body = _proc_body(text)
    assert body[2] == "now := CJointT();"
    for ax in range(1, 7):
        assert f"IF Abs(now.robax.rax_{ax} - {first}.robax.rax_{ax}) > off" in body[2 + ax]
    i_stop = body.index("Stop;")
    assert body[i_stop + 1] == "RETURN;" and "TPWrite" in body[i_stop - 1]
    first_move = min(i for i, ln in enumerate(body) if ln.startswith(("MoveAbsJ", "EGM")))
    assert i_stop < first_move
    assert "MoveAbsJ jt{1}" not in text  # never a joint move to the start
    decls = [ln.strip() for ln in text.splitlines() if re.match(r"\s*(LOCAL |TASK )?(CONST|VAR|PERS) ", ln)
             and not ln.startswith("    ")]
    assert decls and all(ln.startswith("LOCAL ") for ln in decls)
    assert re.findall(r"^  PROC (\w+)\(\)", text, re.MULTILINE) == [name]
    assert text.startswith(f"MODULE {name}_mod\n")


def test_plan_rapid_module_fits_a_cell(sample):
    out, mod, summary, stderr = sample
    text = mod.read_text()
    assert_rapid_ok(text)
    stops = [s["time_s"] for s in summary["stops"]]
    _check_timing_and_zones(text, read_trajectory(out), stops, 0.024)
    _check_guard_and_local(text, "slosh_glass_move")
    # tooldata: TCP 100 mm along tool0 z, container z up (rpy 180,0,0), mass and cog from the path file
    assert "LOCAL PERS tooldata slosh_glass_move_tool := [TRUE,[[0,0,100],[0,1,0,0]],[0.6,[0,0,80],[1,0,0,0],0,0,0]];" in text
    assert "no tool mass for" not in stderr and "ASSUMED" not in text
    assert "alpha_max 14.255 deg (linear)" in text and "limit 15 deg: PASS" in text
    assert "NOT the certified motion" in text


@pytest.mark.parametrize("spacing", [0.032, 0.048, 0.1])
def test_every_spacing_keeps_the_stops_and_no_short_move(sample, tmp_path, spacing):
    out, _, summary, _ = sample
    mod = tmp_path / "m.mod"
    r = invoke("rapid", out, "-o", mod, "--spacing", spacing, "--name", "carry_glass", "--json", "--quiet")
    assert r.exit_code == 0, r.output
    text = mod.read_text()
    assert_rapid_ok(text)
    d = _check_timing_and_zones(text, read_trajectory(out), [s["time_s"] for s in summary["stops"]], 0.024)
    assert np.max(d["dur"]) <= spacing + 0.024 + 1e-9
    _check_guard_and_local(text, "carry_glass")
    assert "error 50078" not in r.stderr


def test_a_spacing_below_the_shortest_move_is_warned(sample, tmp_path):
    """--spacing 0.004 keeps a point per sample (the shortest move follows the spacing): written,
    with a warning that the controller may not keep up with moves that short."""
    out, _, _, _ = sample
    r = invoke("rapid", out, "-o", tmp_path / "d.mod", "--spacing", "0.004")
    assert r.exit_code == 0, r.output
    assert "error 50078" in r.stderr and (tmp_path / "d.mod").exists()


def test_a_rest_is_a_fine_point_with_a_wait_and_the_default_mass_warns(dwell_traj, tmp_path):
    mod = tmp_path / "dwell.mod"
    r = invoke("rapid", dwell_traj, "-o", mod, "--json")
    assert r.exit_code == 0, r.output
    assert "no tool mass for" in r.stderr and "assumes 1 kg at the container frame" in r.stderr
    text = mod.read_text()
    assert_rapid_ok(text)
    assert "mass 1 kg (ASSUMED" in text
    d = _check_timing_and_zones(text, read_trajectory(dwell_traj), [0.8, 1.8], 0.024)
    assert d["dwell"][0] == pytest.approx(0.1, abs=0.0041)       # the plan starts after 0.1 s at rest
    mid = np.flatnonzero(d["dwell"] > 0.2)
    assert mid.size == 1 and d["dwell"][mid[0]] == pytest.approx(0.3, abs=0.0081) and d["stop"][mid[0]]
    assert d["dwell"][-1] == 0.0                                    # the settling hold is not replayed
    _check_guard_and_local(text, "slosh_dwell")


def test_a_point_too_close_before_a_stop_is_merged_and_said():
    """Regular points every 48 ms from the start put one 8 ms before a stop at 0.728 s."""
    t = np.arange(0, 1.2 + 1e-9, 0.004)
    dq, dqd = _move(t, 0.0, 0.728, 0.2)
    q = np.tile(START, (t.size, 1))
    qd = np.zeros_like(q)
    q[:, 0] += dq
    qd[:, 0] += dqd
    p = replay_points(t, q, qd, ReplayOptions())
    assert np.all(p.dur[1:] >= 0.024 - 1e-9)
    assert any("dropped: 8 ms before the stop at 0.728 s" in n for n in p.notes)
    assert p.index[p.fine].tolist() == [0, 182] and p.dur[-1] == pytest.approx(0.056)
    # without the merge the move would have been 8 ms
    p0 = replay_points(t, q, qd, ReplayOptions(min_segment=0.0))
    assert np.min(p0.dur[1:]) == pytest.approx(0.008, abs=1e-9)


def test_egm_module(sample, tmp_path):
    out, _, _, _ = sample
    mod = tmp_path / "egm.mod"
    r = invoke("rapid", out, "--egm", "-o", mod, "--name", "glass_egm", "--quiet")
    assert r.exit_code == 0, r.output
    text = mod.read_text()
    assert_rapid_ok(text)
    _check_guard_and_local(text, "glass_egm", first="jt_start")
    body = "\n".join(_proc_body(text))
    assert "EGMGetId egm_id;" in body
    assert re.search(r'EGMSetupUC ROB_1, egm_id, "default", "UCdevice" \\Joint', body)
    act = re.search(r"EGMActJoint egm_id (.*);", body).group(1)
    assert all(f"\\J{j}:=conv" in act for j in range(1, 7)) and "\\LpFilter:=100" in act and "\\SampleRate:=4" in act
    assert "LOCAL CONST egm_minmax conv := [-0.1,0.1];" in text
    assert re.search(r"EGMRunJoint egm_id, EGM_STOP_HOLD \\J1 \\J2 \\J3 \\J4 \\J5 \\J6 \\CondTime:=run_time", body)
    run_time = float(re.search(r"LOCAL CONST num run_time := ([0-9.]+);", text).group(1))
    tf = read_trajectory(out)
    assert run_time >= tf.traj.t[-1] + 2.1 + 1.0 - 0.1
    assert "689-1 Externally Guided Motion" in text and "ERR_UDPUC_COMM" in text
    jt = re.search(r"jt_start := \[\[([-0-9.,]+)\]", text).group(1)
    np.testing.assert_allclose([float(v) for v in jt.split(",")], np.degrees(tf.traj.q[0]), atol=1e-4)


def _no_data_hides_an_instruction(text: str) -> None:
    """RAPID is case-insensitive and a module's data hides an instruction or routine of the same
    name in the module (ABB, Technical reference manual - RAPID overview, "Scope of data"): a
    datum ``stop`` beside the guard's ``Stop;`` makes that a reference to data, and the module
    does not load. The names each declaration introduces against every instruction called."""
    declared = {m.upper() for m in re.findall(
        r"^\s*(?:LOCAL\s+)?(?:CONST|VAR|PERS)\s+\w+\s+(\w+)", text, re.MULTILINE)}
    declared |= {m.upper() for m in re.findall(r"\bFOR\s+(\w+)\s+FROM", text)}
    called = {m.upper() for m in re.findall(
        r"^\s*(?:IF .* THEN\s+|IF .*\) )?([A-Za-z]\w*)(?!\s*:=)[\s;]", text, re.MULTILINE)}
    called |= {m.upper() for m in re.findall(r"\b([A-Za-z]\w*)\(", text)}
    called -= {"IF", "ELSE", "ENDIF", "FOR", "ENDFOR", "WHILE", "ENDWHILE", "PROC", "ENDPROC",
               "MODULE", "ENDMODULE", "LOCAL", "CONST", "VAR", "PERS", "ERROR", "RETURN",
               "RAISE", "RETRY", "TRYNEXT", "NOT", "AND", "OR"}
    assert {"MOVEABSJ", "STOP"} & called, called           # the parse found the instructions
    assert not declared & called, declared & called


def test_no_module_datum_hides_an_instruction_it_calls(sample, tmp_path):
    out, mod, _, _ = sample
    _no_data_hides_an_instruction(mod.read_text())
    egm = tmp_path / "egm.mod"
    assert invoke("rapid", out, "--egm", "-o", egm, "--quiet").exit_code == 0
    _no_data_hides_an_instruction(egm.read_text())


def test_bad_name_and_missing_joints(sample, tmp_path):
    out, _, _, _ = sample
    r = invoke("rapid", out, "-o", tmp_path / "x.mod", "--name", "9lives")
    assert r.exit_code == 2 and "RAPID identifier" in r.stderr and not (tmp_path / "x.mod").exists()
    r = invoke("rapid", ROOT / "data" / "sample_traj.csv", "-o", tmp_path / "y.mod")
    assert r.exit_code == 2 and "joint positions" in r.stderr


def test_path_file_payload_keys_are_validated(tmp_path):
    doc = yaml.safe_load(SAMPLE.read_text())
    doc["tool"]["mass_kg"] = -0.5
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(doc))
    r = invoke("plan", p, "-o", tmp_path / "t.csv")
    assert r.exit_code == 2 and "tool.mass_kg" in r.stderr and "> 0" in r.stderr
    doc["tool"]["mass_kg"] = 0.5
    doc["tool"]["cog_m"] = [0, 0]
    p.write_text(yaml.safe_dump(doc))
    r = invoke("plan", p, "-o", tmp_path / "t.csv")
    assert r.exit_code == 2 and "tool.cog_m" in r.stderr and not (tmp_path / "t.csv").exists()


def test_tooldata_keeps_a_tiny_mass_and_large_offsets_to_nine_digits():
    """A mass that rounds to 0 at 4 decimals is written as it is (0 would be no payload), and
    lengths keep 9 significant digits (``:g`` wrote 1234567.8 mm as 1.23457e+06)."""
    from slosh_cli.io.rapid import ToolData
    from slosh_cli.io.robot_file import parse_tool

    tool = parse_tool("0,0,0.1,180,0,0")
    text = ToolData(tool=tool, mass=1e-9, cog=(1234.5678, 0.0, -0.0000123), assumed=False).rapid()
    mass, cog = re.search(r"\],\[([^,]+),\[([^\]]+)\]", text).groups()
    assert float(mass) == 1e-9
    assert [float(v) for v in cog.split(",")] == [1234567.8, 0.0, -0.0123]
    assert_rapid_ok(f"MODULE m\n  LOCAL PERS tooldata t := {text};\nENDMODULE\n")


def _joints_only(src, dst, drop=()):
    """The trajectory file ``src`` with its time and joint columns only (what a controller log
    or ``slosh stream --log`` gives), without the columns in ``drop``."""
    lines = src.read_text().splitlines()
    hi = next(i for i, line in enumerate(lines) if line.startswith("t_s"))
    head = lines[hi].split(",")
    keep = [head.index(c) for c in ["t_s"] + [f"q{i}_deg" for i in range(1, 7)] if c not in drop]
    rows = [",".join(r.split(",")[i] for i in keep) for r in lines[hi:]]
    dst.write_text("\n".join(lines[:hi] + rows) + "\n")
    return dst


def test_a_joint_only_file_keeps_the_planned_stops(tmp_path):
    """Without rate columns the rates come from differences, which read a momentary stop as
    a dt / 2 (0.6 deg/s at 5 rad/s^2): the stop on the way became a blended point (2 stops of
    3). It now keeps the plan's stops and points, a sample away at most."""
    out = tmp_path / "plan.csv"      # the default (optimal) plan: its stops are momentary
    r = invoke("plan", SAMPLE, "-o", out, "--json", "--quiet")
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    joints = _joints_only(out, tmp_path / "joints.csv")
    targets = []
    for src in (out, joints):
        mod = tmp_path / f"{src.stem}.mod"
        r = invoke("rapid", src, "-o", mod, "--json", "--quiet")
        assert r.exit_code == 0, r.output
        assert json.loads(r.stdout)["stops"] == len(summary["stops"]) + 1 == 3   # and the start
        rows = [line for line in mod.read_text().splitlines() if line.lstrip().startswith("[[")]
        targets.append(np.array([[float(v) for v in row.split("]")[0].strip(" [").split(",")]
                                 for row in rows]))
    assert targets[0].shape == targets[1].shape
    # a point a sample away at most: the joints move < 1 deg in 4 ms (IRB 140: <= 450 deg/s)
    assert np.max(np.abs(targets[0] - targets[1])) < 1.0


def test_a_missing_joint_column_is_refused_by_every_irc5_output(sample, tmp_path):
    """A joint file without its q6_deg column: RAPID wrote joint 6 as 0 deg at every point and
    the ROS export had 5 joints, exit 0; now rapid, ros and stream refuse it (exit 2), naming
    the column, and write nothing."""
    out, _, _, _ = sample
    five = _joints_only(out, tmp_path / "five.csv", drop=("q6_deg",))
    for args in (("rapid", five, "-o", tmp_path / "f.mod"),
                 ("rapid", five, "-o", tmp_path / "e.mod", "--egm"),
                 ("ros", five, "--yaml", tmp_path / "f.yaml"),
                 ("stream", five, "--port", 1, "--wait-robot", 0.1)):
        r = invoke(*args)
        assert r.exit_code == 2, (args, r.output)
        assert "q6_deg" in r.stderr and "6 joint columns" in r.stderr and "five.csv" in r.stderr
    assert not any(p.exists() for p in (tmp_path / "f.mod", tmp_path / "e.mod", tmp_path / "f.yaml"))


@pytest.mark.parametrize("mass, cog, field, says", [
    (1e9, [0, 0, 0.05], "mass_kg", "rated payload of 6 kg"),
    (6.5, [0, 0, 0.05], "mass_kg", "rated payload of 6 kg"),
    (1.0, [0, 0, 1e6], "cog_m", "at most 1 m"),
])
def test_a_payload_the_robot_cannot_carry_is_refused(tmp_path, sample, mass, cog, field, says):
    """A tooldata of 1e9 kg, or a centre of gravity 1000 km away, was written into the module,
    exit 0; refused by plan (the path file's line) and by rapid (the trajectory file's)."""
    doc = yaml.safe_load(SAMPLE.read_text())
    doc["tool"]["mass_kg"], doc["tool"]["cog_m"] = mass, cog
    p = tmp_path / "heavy.yaml"
    p.write_text(yaml.safe_dump(doc))
    r = invoke("plan", p, "-o", tmp_path / "t.csv", "--rapid", tmp_path / "t.mod")
    assert r.exit_code == 2 and f"tool.{field}" in r.stderr and says in r.stderr
    assert not (tmp_path / "t.csv").exists() and not (tmp_path / "t.mod").exists()
    out, _, _, _ = sample
    text = out.read_text().replace("# tool_mass_kg: 0.6", f"# tool_mass_kg: {mass:g}").replace(
        "# tool_cog_m: 0,0,0.08", "# tool_cog_m: " + ",".join(f"{v:g}" for v in cog))
    assert text != out.read_text()
    csv = tmp_path / "heavy.csv"
    csv.write_text(text)
    r = invoke("rapid", csv, "-o", tmp_path / "h.mod")
    assert r.exit_code == 2 and f"tool_{field}" in r.stderr and says in r.stderr
    assert not (tmp_path / "h.mod").exists()


def test_noisy_joint_positions_keep_the_plain_rest_rule(tmp_path):
    """On positions with noise the differences' slack is the noise's: 0.001 deg of it gave
    4-6 stops where the plan keeps moving. Noisy positions keep the plain rule (stops where
    every joint is below 0.1 deg/s); a plan's own positions are smooth."""
    from slosh_cli.core.execute.replay_points import smooth_positions

    out = tmp_path / "plan.csv"
    assert invoke("plan", SAMPLE, "-o", out, "--quiet").exit_code == 0
    tf = read_trajectory(out)
    assert smooth_positions(tf.traj.q)
    rng = np.random.default_rng(1)
    for noise_deg in (1e-4, 1e-3, 1e-2):
        noisy = tf.traj.q + np.radians(noise_deg) * rng.standard_normal(tf.traj.q.shape)
        assert not smooth_positions(noisy)
        p = replay_points(tf.traj.t, noisy, None, ReplayOptions())
        assert int(p.fine.sum()) <= 3


def test_a_trajectory_that_does_not_move_says_so(tmp_path):
    """A plan whose only waypoint is its start (0.004 s of motion): rapid said 'needs at least
    2 points ... moves too little or too briefly'; it says there is nothing to replay."""
    t = np.arange(0, 0.5, 0.004)
    q = np.tile(START, (t.size, 1))
    p = tmp_path / "still.csv"
    p.write_text(trajectory_to_csv(Trajectory(t=t, q=q, qd=np.zeros_like(q)), META))
    r = invoke("rapid", p, "-o", tmp_path / "s.mod")
    assert r.exit_code == 2 and "does not move" in r.stderr and not (tmp_path / "s.mod").exists()
