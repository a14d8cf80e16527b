"""`slosh plan` through the CLI: outputs, verify round trip, RAPID structure, bad input."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from slosh_cli.cli.main import main
from slosh_cli.io.rapid import parse_replay
from slosh_cli.io.traj_csv import read_trajectory

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "data" / "sample_path.yaml"
STRAIGHT = ROOT / "bench" / "paths" / "straight.yaml"


def run(args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    d = tmp_path_factory.mktemp("plan")
    out, mod, png = d / "traj.csv", d / "traj.mod", d / "plan.png"
    r = run(["plan", STRAIGHT, "--alpha-lim", "12", "-o", out, "--rapid", mod, "--plot", png, "--json"])
    return r, out, mod, png


def test_plan_writes_outputs_and_verify_passes(planned):
    r, out, mod, png = planned
    assert r.exit_code == 0, r.output
    import json

    summary = json.loads(r.stdout)
    assert summary["alpha_max_deg"] <= 12 and summary["fallbacks"] == 0
    assert all(s["overshoot_m"] <= 1e-3 for s in summary["stops"])
    assert png.stat().st_size > 10000
    tf = read_trajectory(out)
    for key in ("robot", "tool", "omega_n", "xi", "alpha_lim_deg", "sample_time"):
        assert key in tf.meta
    v = run(["verify", out, "--json"])
    assert v.exit_code == 0, v.output
    res = json.loads(v.stdout)
    assert res["pass"] is True
    assert res["models"]["nonlinear"]["alpha_max_deg"] <= 12.0 + 0.05


def test_plan_csv_carries_the_simulated_container_motion(planned):
    """Container velocity (J q-dot, from the joint columns: 1e-6 m/s) and the ZOH acceleration the
    slosh model was propagated with (the mean over each sample); verify's linear model then
    certifies the planner's own prediction: its maximum is the prediction plus at most the
    between-samples margin (0.5 % here)."""
    import json

    from slosh_cli.core.robot.model import Tool
    from slosh_cli.io.robot_file import load_robot

    r, out, _, _ = planned
    tf = read_trajectory(out)
    traj = tf.traj
    assert tf.meta["acceleration_hold"] == "zoh" and traj.acc_hold == "zoh"
    dt = float(tf.meta["sample_time"])
    np.testing.assert_allclose(traj.acceleration[:-1], np.diff(traj.velocity, axis=0) / dt, atol=1e-5)
    robot = load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))
    for k in range(0, traj.n, 37):
        fs = robot.frame_state(traj.q[k], traj.qd[k])
        np.testing.assert_allclose(traj.velocity[k], fs.velocity[:3], atol=1e-6)
    predicted = json.loads(r.stdout)["alpha_max_deg"]
    lin = json.loads(run(["verify", out, "--json"]).stdout)["models"]["linear"]["alpha_max_deg"]
    assert predicted - 1e-6 <= lin <= predicted * 1.005


def test_rapid_module_matches_the_csv(planned):
    """plan --rapid: the replay's points are samples of the CSV, its times add up to theirs
    (the module's own structure is tested in test_rapid.py)."""
    _, out, mod, _ = planned
    text = mod.read_text()
    lines = [ln.strip() for ln in text.strip().splitlines()]
    assert lines[0] == "MODULE slosh_traj_mod" and lines[-1] == "ENDMODULE"
    d = parse_replay(text)
    q, dur, dwell = d["jt"], d["dur"], d["dwell"]
    assert len(q) == len(dur) == len(dwell) and int(re.search(r"n_points := (\d+);", text).group(1)) == len(q)
    tf = read_trajectory(out)
    t = np.cumsum(dur) + np.concatenate([[0.0], np.cumsum(dwell)[:-1]])
    assert np.all(dur[1:] > 0) and np.max(dur) <= 0.048 + 0.024 + 1e-9
    k = np.round(t / float(tf.meta["sample_time"])).astype(int)
    assert np.allclose(tf.traj.t[k], t, atol=1e-6)
    assert np.allclose(np.degrees(tf.traj.q[k]), q, atol=1e-4)
    assert t[-1] == pytest.approx(float(tf.meta["motion_end_s"]), abs=1e-6)


def _write(tmp_path, **changes):
    doc = yaml.safe_load(SAMPLE.read_text())
    for k, v in changes.items():
        if v is None:
            doc.pop(k, None)
        else:
            doc[k] = v
    p = tmp_path / "path.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


@pytest.mark.parametrize("changes, message", [
    ({"limits": {"velocity": 0, "acceleration": 5.0, "jerk": 100.0, "yaw_velocity_deg": 90,
                 "yaw_acceleration_deg": 360}}, "limit 'velocity' must be > 0"),
    ({"liquid": None}, "either inline"),
    ({"liquid": {"omega_n": 22.7, "xi": 1.5}}, "xi must satisfy"),
    ({"liquid": None, "model": "missing_model.yaml"}, "missing_model.yaml' not found"),
    ({"waypoints": [{"xyz": [0.45, 0.25, 0.40]}, {"xyz": [1.5, 0.0, 0.4]}]}, "waypoint 2 at (1.5, 0, 0.4)"),
    ({"start_deg": [0, 20, 10, 0, 30, 0]}, "not upright"),
])
def test_bad_input_is_one_line_exit_2_and_leaves_files_alone(tmp_path, changes, message):
    p = _write(tmp_path, **changes)
    out = tmp_path / "traj.csv"
    out.write_text("precious\n")
    r = run(["plan", p, "-o", out])
    assert r.exit_code == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0], r.stderr
    assert out.read_text() == "precious\n"
    assert sorted(x.name for x in tmp_path.iterdir()) == sorted(["path.yaml", "traj.csv"])


def test_unreachable_waypoint_names_it_and_why(tmp_path):
    p = _write(tmp_path, waypoints=[{"xyz": [0.45, 0.25, 0.40]}, {"xyz": [1.5, 0.0, 0.4], "name": "far"}])
    r = run(["plan", p, "-o", tmp_path / "t.csv"])
    assert r.exit_code == 2 and "'far'" in r.stderr and "out of reach" in r.stderr
    assert re.search(r"path.yaml:\d+", r.stderr)


def test_qp_infeasible_during_the_run_writes_nothing(tmp_path, monkeypatch):
    from slosh_cli.core.reactive import controller

    calls = {"n": 0}
    orig = controller.Controller._solve

    def failing(self, *a, **k):
        calls["n"] += 1
        if calls["n"] > 50:
            return False, None, (None, None), "PrimalInfeasible"
        return orig(self, *a, **k)

    monkeypatch.setattr(controller.Controller, "_solve", failing)
    out = tmp_path / "t.csv"
    r = run(["plan", STRAIGHT, "--method", "reactive", "--mode", "paper", "-o", out, "--rapid",
             tmp_path / "t.mod"])
    assert r.exit_code == 2 and "QP is infeasible" in r.stderr
    assert not out.exists() and not (tmp_path / "t.mod").exists()


def test_path_file_with_a_urdf_robot_and_a_model_file(tmp_path):
    from importlib import resources

    from slosh_cli.io.path_file import read_path

    urdf = tmp_path / "robot.urdf"
    urdf.write_text(resources.files("slosh_cli.robots").joinpath("irb140.urdf").read_text())
    (tmp_path / "model.yaml").write_text("omega_n: 20.0\nxi: 0.01\n")
    p = _write(tmp_path, robot={"urdf": "robot.urdf", "flange": "tool0"}, liquid=None, model="model.yaml",
               alpha_lim_deg=None)
    spec = read_path(p)
    assert spec.liquid.omega_n == 20.0 and spec.liquid.xi == 0.01
    assert math.isinf(spec.alpha_lim) and "alpha_lim_deg" not in spec.meta()
    assert spec.meta()["flange"] == "tool0" and spec.meta()["robot"].endswith("robot.urdf")
    assert read_path(p, alpha_lim_deg=7.5).alpha_lim == pytest.approx(math.radians(7.5))


def test_model_flag_overrides_the_path_files_liquid(tmp_path):
    (tmp_path / "model.yaml").write_text("omega_n: 15.0\nxi: 0.02\n")
    out = tmp_path / "t.csv"
    r = run(["plan", STRAIGHT, "--model", tmp_path / "model.yaml", "--alpha-lim", "10", "-o", out, "--quiet"])
    assert r.exit_code == 0, r.output
    tf = read_trajectory(out)
    assert float(tf.meta["omega_n"]) == 15.0 and float(tf.meta["xi"]) == 0.02
    r = run(["plan", STRAIGHT, "--model", tmp_path / "nope.yaml", "-o", tmp_path / "u.csv"])
    assert r.exit_code == 2 and "nope.yaml" in r.stderr and not (tmp_path / "u.csv").exists()


def test_default_is_the_certified_optimal_method_with_a_progress_line_on_a_terminal(tmp_path,
                                                                                   monkeypatch):
    import json

    from slosh_cli.cli import common

    out = tmp_path / "t.csv"
    r = run(["plan", STRAIGHT, "--alpha-lim", "15", "-o", out, "--json"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    assert summary["method"] == "optimal" and summary["cone"] == "tight"
    assert summary["reference"]["certified_alpha_deg"] <= 15.0
    assert "optimal reference, build" not in r.stderr  # stderr is not a terminal here
    monkeypatch.setattr(common, "is_terminal", lambda: True)
    r = run(["plan", STRAIGHT, "--alpha-lim", "15", "-o", out, "--json"])
    assert r.exit_code == 0, r.output
    # one line rewritten in place (click drops the erase-line code when not writing to a tty)
    assert "\rplanning: optimal reference, build 1" in r.stderr
    assert "simulating the controller" in r.stderr and r.stderr.count("\r") >= 3
    assert json.loads(r.stdout)["method"] == "optimal"  # stdout: the one JSON object only
    r = run(["plan", STRAIGHT, "--alpha-lim", "15", "-o", out, "--json", "--quiet"])
    assert r.exit_code == 0 and "\r" not in r.stderr


@pytest.mark.parametrize("waypoints, where, field", [
    ([{"xyz": [0.45, 0.0, 0.40], "pass": True}, {"xyz": [0.45, 0.0, 0.40]}], "after", 1),
    ([{"xyz": [0.45, 0.1, 0.40]}, {"xyz": [0.45, 0.1, 0.40005], "pass": True},
      {"xyz": [0.45, -0.1, 0.40]}], "before", 2),
])
def test_a_pass_through_point_on_top_of_its_neighbour_is_refused_with_its_field(
        tmp_path, waypoints, where, field):
    """Two points at one place have no passage time each: named in the file, not an error
    about the planner's internal passage shares."""
    p = _write(tmp_path, waypoints=waypoints)
    r = run(["plan", p, "-o", tmp_path / "t.csv"])
    assert r.exit_code == 2, r.output
    assert f"field 'waypoints[{field}]'" in r.stderr and f"the point {where} it" in r.stderr
    assert "via_fractions" not in r.stderr and not (tmp_path / "t.csv").exists()


def test_no_plan_in_either_orientation_is_exit_2_as_upright(monkeypatch, tmp_path):
    """--orientation tilt without any plan: the same one line and exit code as an upright plan
    that cannot be found (it was exit 1, which means a limit exceeded by a given motion)."""
    from slosh_cli.core.tilt_plan import fastest
    from slosh_cli.errors import InfeasibleError

    def no_plan(*args, **kwargs):
        raise InfeasibleError("no plan in either orientation (test)")

    monkeypatch.setattr(fastest, "fastest_orientation", no_plan)
    out = tmp_path / "t.csv"
    r = run(["plan", STRAIGHT, "--orientation", "tilt", "--alpha-lim", 10, "-o", out, "--quiet"])
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.exit_code == 2 and lines == [f"error: {STRAIGHT}: no plan in either orientation (test)"], r.stderr
    assert not out.exists()


def test_a_plan_verify_would_fail_is_not_written(tmp_path):
    """A fast first lift (a fuzzed path): the reactive controller, which predicts with the linear
    model, planned 8.7 deg against 9.2, and verify's nonlinear model (vertical acceleration
    included) gave 10.2 deg; plan wrote it and exited 0. Now every plan is certified before it is
    written; the default method plans it within the limit."""
    p = _write(tmp_path, waypoints=[{"xyz": [0.6388, -0.2283, 0.4949]},
                                    {"xyz": [0.633, -0.2251, 0.4938], "yaw_deg": -90, "pass": True},
                                    {"xyz": [0.6279, -0.2332, 0.4964]}],
               limits={"velocity": 1.88, "acceleration": 16.4, "jerk": 67.0,
                       "yaw_velocity_deg": 45, "yaw_acceleration_deg": 720},
               liquid={"omega_n": 22.48, "xi": 0.0025}, alpha_lim_deg=9.2)
    out = tmp_path / "t.csv"
    r = run(["plan", p, "-o", out, "--method", "reactive"])
    assert r.exit_code == 2 and not out.exists()
    lines = r.stderr.strip().splitlines()
    err = [ln for ln in lines if ln.startswith("error:")]
    assert len(err) == 1 and err[0].startswith(f"error: {p}: slosh verify would not certify")
    # besides it only the vertical limit's note (16.4 m/s^2 is planned as 0.8 g)
    assert [ln for ln in lines if not ln.startswith("error:")] == [
        f"{p}: limits.acceleration 16.4 m/s^2 is planned as 7.85 m/s^2 vertically (0.8 g: "
        "accelerated downward at g or more, a container does not hold its liquid)"]
    assert "nonlinear" in err[0] and "over the limit 9.2 deg" in err[0]
    assert run(["plan", p, "-o", out]).exit_code == 0
    import json

    v = run(["verify", out, "--json"])
    assert v.exit_code == 0 and json.loads(v.stdout)["pass"] is True


def test_a_reactive_dry_run_that_does_not_settle_says_so_and_names_the_file(tmp_path):
    # it said "the robot cannot follow the path to it", naming no file, for a path the default
    # method plans (a fuzzed near-collinear path with pass-through points and turns)
    wps = [{"xyz": [0.4459, 0.3911, 0.3131], "pass": True},
           {"xyz": [0.4305, 0.2956, 0.3109], "pass": True},
           {"xyz": [0.4175, 0.1997, 0.3093], "yaw_deg": 90, "pass": True},
           {"xyz": [0.4047, 0.1065, 0.3057], "pass": True},
           {"xyz": [0.3908, 0.0109, 0.3026], "yaw_deg": -90, "pass": True},
           {"xyz": [0.3742, -0.0868, 0.3011]}]
    p = _write(tmp_path, waypoints=wps, liquid={"omega_n": 29.28, "xi": 0.0058},
               limits={"velocity": 1.73, "acceleration": 8.7, "jerk": 82.0,
                       "yaw_velocity_deg": 180, "yaw_acceleration_deg": 720})
    r = run(["plan", p, "-o", tmp_path / "t.csv", "--method", "reactive"])
    assert r.exit_code == 2
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: {p}: waypoint 6: the reactive controller's joint dry run")
    assert "--method optimal" in last


def test_an_overshoot_of_more_than_a_millimetre_is_warned(tmp_path):
    # a fuzzed near-collinear path of stops (at 20.2 deg; at 20 it does not overshoot, so a
    # controller change may need another case): --method reactive passes the last one by 6.6 mm
    # before it arrives (docs/plan.md promises arrival without overshoot in consistent mode)
    wps = [{"xyz": [0.4459, 0.3911, 0.3131]}, {"xyz": [0.4305, 0.2956, 0.3109]},
           {"xyz": [0.4175, 0.1997, 0.3093], "yaw_deg": 90}, {"xyz": [0.4047, 0.1065, 0.3057]},
           {"xyz": [0.3908, 0.0109, 0.3026], "yaw_deg": -90}, {"xyz": [0.3742, -0.0868, 0.3011]}]
    p = _write(tmp_path, waypoints=wps, liquid={"omega_n": 29.28, "xi": 0.0058},
               limits={"velocity": 1.73, "acceleration": 8.7, "jerk": 82.0,
                       "yaw_velocity_deg": 180, "yaw_acceleration_deg": 720}, alpha_lim_deg=20.2)
    r = run(["plan", p, "-o", tmp_path / "t.csv", "--method", "reactive", "--quiet"])
    assert r.exit_code == 0, r.stderr
    over = [ln for ln in r.stderr.splitlines() if "overshoots" in ln]
    assert len(over) == 1 and over[0].startswith("warning: the container overshoots waypoint 6 by")


def test_a_vertical_acceleration_limit_above_g_is_planned_below_it(tmp_path):
    """tests/data/paths/lift_fast.yaml (12 m/s^2): the lift brakes downward, and at more than g
    the container would leave its liquid behind; the plan was refused ("a vertical acceleration
    of -9.89345814305636 m/s^2 cancels gravity", naming no file). It is planned at 0.8 g
    vertically (said on stderr), arrives and verifies; the container's vertical acceleration
    stays within 0.8 g (1 % for the finite differences of the written samples)."""
    out = tmp_path / "lift.csv"
    r = run(["plan", Path(__file__).parent / "data" / "paths" / "lift_fast.yaml", "-o", out])
    assert r.exit_code == 0, r.output
    assert "is planned as 7.85 m/s^2 vertically" in r.stderr
    tf = read_trajectory(out)
    t, z = tf.traj.t, tf.traj.position[:, 2]
    az = np.diff(z, 2) / np.diff(t)[1:] ** 2
    assert np.min(az) >= -0.8 * 9.80665 * 1.01
    assert z[-1] == pytest.approx(0.48529, abs=1e-4)
    assert run(["verify", out]).exit_code == 0


def test_json_numbers_without_the_last_bits_noise(tmp_path):
    """--json prints 15 significant digits: "alpha_lim_deg": 6.000000000000001 (degrees of the
    radians of 6) and "motion_time_s": 2.2800000000000002 (570 samples of 4 ms) were printed."""
    from slosh_cli.cli.common import _jsonable

    assert _jsonable({"a": np.degrees(np.radians(6.0)), "t": 570 * 0.004}) == {"a": 6.0, "t": 2.28}
    assert _jsonable([1.0 / 3.0])[0] == pytest.approx(1.0 / 3.0, rel=1e-15)
    assert _jsonable(1.0 / 3.0) != 1.0 / 3.0   # 15 digits, not the full 17
    assert _jsonable(1712345678.123456) == 1712345678.123456   # a Unix time keeps its us


def test_a_start_at_the_wrist_singularity_is_named(tmp_path):
    """q5 = 0 with the tool pointing down (axes 4 and 6 in line): the controller inverts the
    Jacobian every cycle, which is singular there. It was refused as "the optimal reference
    crosses a singular pose", not naming the start, while a start at q5 = 5 deg that crosses 0 is
    planned. Now the path file's start_deg is named, with what to change (exit 2)."""
    path = tmp_path / "sing.yaml"
    doc = {"robot": "irb140", "tool": {"xyz": [0, 0, 0.1], "rpy_deg": [180, 0, 0]},
           "start_deg": [0, 55, 35, 0, 0, 0], "waypoints": [{"xyz": [0.60, 0.0, 0.45]}],
           "limits": {"velocity": 1.0, "acceleration": 5.0, "jerk": 100.0,
                      "yaw_velocity_deg": 90, "yaw_acceleration_deg": 360},
           "liquid": {"omega_n": 22.7, "xi": 0.008}, "alpha_lim_deg": 15}
    path.write_text(yaml.safe_dump(doc))
    r = run(["plan", path, "-o", tmp_path / "x.csv"])
    assert r.exit_code == 2
    assert "field 'start_deg'" in r.stderr and "singular pose" in r.stderr and "q5" in r.stderr
    assert not (tmp_path / "x.csv").exists()


def test_a_path_file_from_stdin_says_where_its_relative_model_file_was_looked_for(tmp_path,
                                                                                  monkeypatch):
    """A path file read from '-' has no folder: its relative 'model:' is taken from the current
    one, and the refusal says so (it only said 'not found')."""
    from click.testing import CliRunner

    from slosh_cli.cli.main import main

    text = (ROOT / "data" / "sample_path.yaml").read_text().replace(
        "liquid: {omega_n: 22.7, xi: 0.008}", "model: my_model.yaml")
    assert "model: my_model.yaml" in text
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(main, ["plan", "-", "-o", str(tmp_path / "t.csv")], input=text)
    assert r.exit_code == 2
    (line,) = r.stderr.splitlines()
    assert "field 'model'" in line and "taken from the current one" in line
    assert str(tmp_path) in line and not (tmp_path / "t.csv").exists()


def test_a_path_file_from_stdin_says_where_its_relative_urdf_was_looked_for(tmp_path,
                                                                          monkeypatch):
    from click.testing import CliRunner

    from slosh_cli.cli.main import main

    text = (ROOT / "data" / "sample_path.yaml").read_text().replace(
        "robot: irb140", "robot: {urdf: my_robot.urdf, flange: tool0}", 1)
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(main, ["plan", "-", "-o", str(tmp_path / "t.csv")], input=text)
    assert r.exit_code == 2
    (line,) = r.stderr.splitlines()
    assert "field 'robot'" in line and "taken from the current one" in line
