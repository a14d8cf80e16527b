"""`slosh bound`: per-segment minimum times from a path file, JSON, errors."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from slosh_cli.cli.main import main
from slosh_cli.core.liquid.cone import damped_excess
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.segment import min_time_segment

PATH = """robot: irb140
tool: {xyz: [0, 0, 0.10], rpy_deg: [180, 0, 0]}
start_deg: [0, 20, 10, 0, 60, 0]
waypoints:
  - {xyz: [0.45, 0.25, 0.40], yaw_deg: 180}
  - {xyz: [0.45, 0.0, 0.45], pass: true}
  - {xyz: [0.45, -0.25, 0.40], yaw_deg: 150}
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 10
"""


@pytest.fixture
def path_file(tmp_path):
    p = tmp_path / "path.yaml"
    p.write_text(PATH)
    return str(p)


def run(*args):
    return CliRunner().invoke(main, ["bound", *args])


def test_json_per_segment_times_match_the_core(path_file):
    r = run(path_file, "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    segs = doc["segments"]
    assert [s["to"] for s in segs] == ["waypoint 1", "waypoint 3"]
    assert segs[1]["pass_through_ignored"] == 1
    assert doc["alpha_lim_deg"] == pytest.approx(10.0)
    assert doc["total_time_s"] == pytest.approx(sum(s["time_s"] for s in segs))
    assert doc["jerk_limited"] is True
    # the second segment, recomputed with the core (straight: via ignored; the path's jerk limit
    # of 100 m/s^3 on the acceleration steps; it may start from any swing the first one leaves)
    args = ([0.45, 0.25, 0.40], [0.45, -0.25, 0.40], LiquidModel(22.7, 0.008), 1.0, 5.0,
            np.radians(10.0), 0.01)
    ref = min_time_segment(*args, jerk=100.0, s0_free=True)
    rest = min_time_segment(*args, jerk=100.0)
    assert segs[1]["translation_time_s"] == pytest.approx(ref.time)
    assert [s["initial_slosh"] for s in segs] == ["rest", "free"]
    assert segs[1]["time_from_rest_s"] == pytest.approx(max(rest.time, segs[1]["yaw_time_s"]))
    assert segs[1]["time_s"] < segs[1]["time_from_rest_s"]  # a swing in the right phase helps
    assert segs[0]["time_from_rest_s"] == segs[0]["time_s"]
    # through the pass-through waypoint (at TOPP-RA's passage share): a feasible timing, so no
    # faster than the straight segment
    assert segs[0]["through_waypoints_time_s"] is None
    assert segs[1]["through_waypoints_time_s"] >= segs[1]["time_s"]
    assert doc["total_through_waypoints_time_s"] == pytest.approx(
        segs[0]["time_s"] + segs[1]["through_waypoints_time_s"])
    # the 30 deg heading change: trapezoid at 90 deg/s, 360 deg/s^2 (30/90 + 90/360 s)
    assert segs[1]["yaw_time_s"] == pytest.approx(30 / 90 + 90 / 360)
    assert segs[1]["time_s"] == pytest.approx(max(ref.time, segs[1]["yaw_time_s"]))
    # after arrival: the bound asks only what every motion within the limit meets (the damped
    # response at instants, cone.damped_rows), so its motion may swing up to damped_excess above
    excess = damped_excess(LiquidModel(22.7, 0.008))
    for s in segs:
        assert s["alpha_max_deg"] <= 10.0 * (1 + 1e-6)
        assert s["alpha_after_arrival_deg"] <= 10.0 * excess * (1 + 1e-6)
        assert s["time_s"] >= s["kinematic_time_s"]


def test_no_jerk_is_the_looser_velocity_acceleration_bound(path_file):
    r = run(path_file, "--json", "--no-jerk")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["jerk_limited"] is False and doc["limits"]["jerk"] is None
    ref = min_time_segment([0.45, 0.25, 0.40], [0.45, -0.25, 0.40], LiquidModel(22.7, 0.008),
                           1.0, 5.0, np.radians(10.0), 0.01, s0_free=True)
    assert doc["segments"][1]["translation_time_s"] == pytest.approx(ref.time)
    jerk = json.loads(run(path_file, "--json").stdout)
    # the jerk limit only removes motions: never faster, and here measurably slower
    for a, b in zip(doc["segments"], jerk["segments"]):
        assert b["translation_time_s"] >= a["translation_time_s"] - 1e-12
    assert jerk["total_time_s"] > doc["total_time_s"] + 0.01


def test_smaller_limit_longer_bound_and_override(path_file):
    t = {}
    for a in ("inf", "15", "5"):
        r = run(path_file, "--json", "--alpha-lim", a)
        assert r.exit_code == 0, r.output
        t[a] = json.loads(r.stdout)["total_time_s"]
    assert t["inf"] < t["15"] < t["5"]
    r = run(path_file, "--json", "--alpha-lim", "inf", "--no-jerk")
    for s in json.loads(r.stdout)["segments"]:  # no slosh limit: the plain trapezoid
        assert s["translation_time_s"] <= s["kinematic_time_s"] + 0.01 + 1e-9


def test_no_slosh_limit_with_jerk_is_ruckigs_time_optimal_profile(path_file):
    """Without a slosh limit the per-axis bound is the slowest axis's time-optimal jerk-limited
    rest-to-rest profile, which ruckig computes in continuous time (ZOH samples: within 2 dt)."""
    from ruckig import InputParameter, Ruckig, Trajectory

    doc = json.loads(run(path_file, "--json", "--alpha-lim", "inf").stdout)
    for seg, delta in zip(doc["segments"], _axis_deltas(path_file)):
        times = []
        for d in delta:
            if abs(d) < 1e-12:
                continue
            inp = InputParameter(1)
            inp.current_position, inp.target_position = [0.0], [float(d)]
            inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0], [5.0], [100.0]
            traj = Trajectory(1)
            Ruckig(1).calculate(inp, traj)
            times.append(traj.duration)
        assert abs(seg["translation_time_s"] - max(times)) <= 2 * doc["dt_s"] + 1e-9, (seg, times)


def _axis_deltas(path_file):
    from slosh_cli.core.paths import task_targets
    from slosh_cli.io.path_file import read_path

    spec = read_path(path_file)
    fs = spec.robot.frame_state(spec.q0)
    tg = task_targets(spec.waypoints, np.array([*fs.position, fs.yaw]))
    stops = [np.array(fs.position)] + [t[:3] for t, w in zip(tg, spec.waypoints) if not w.pass_through]
    return [b - a for a, b in zip(stops[:-1], stops[1:])]


def test_human_table(path_file):
    r = run(path_file)
    assert r.exit_code == 0, r.output
    assert "lower bound" in r.stdout and "total" in r.stdout
    assert "1 pass-through ignored" in r.stdout


def test_infeasible_and_bad_input_exit_2(path_file, tmp_path):
    r = run(path_file, "--alpha-lim", "1", "--max-time", "1")
    assert r.exit_code == 2          # refused before the search (budget.check_slosh_time)
    assert "the liquid cannot travel a segment" in r.stderr and r.stderr.count("\n") == 1
    r = run(path_file, "--alpha-lim", "1", "--max-time", "2.2")
    assert r.exit_code == 2          # passes that lower bound, but no motion exists
    assert r.stderr.startswith("error: no rest-to-rest motion") and r.stderr.count("\n") == 1
    r = run(path_file, "--dt", "0")
    assert r.exit_code == 2 and "--dt" in r.stderr
    r = run(str(tmp_path / "missing.yaml"))
    assert r.exit_code == 2 and r.stderr.startswith("error:")
    bad = tmp_path / "bad.yaml"
    bad.write_text(PATH.replace("acceleration: 5.0", "acceleration: -5.0"))
    r = run(str(bad))
    assert r.exit_code == 2 and r.stderr.startswith("error:")


def test_a_coarse_dt_is_warned_and_a_max_time_suggestion_stays_possible(path_file):
    """--dt above a quarter of the slosh period samples the angle too sparsely to mean much,
    and --max-time 1e308 suggested a --dt of 3e303 s where --dt must be <= 1 s."""
    r = run(path_file, "--dt", "0.1")
    assert r.exit_code == 0 and "less than 4 times per slosh period" in r.stderr
    r = run(path_file, "--max-time", "1e308")
    assert r.exit_code == 2 and "lower --max-time (<= 300 s at this --dt)" in r.stderr
    assert "warning" not in run(path_file).stderr


def test_a_stop_at_the_place_it_starts_from_is_bound_zero_whether_first_or_repeated(tmp_path):
    """The start pose is the forward kinematics of start_deg, 6e-9 m from a waypoint given at the
    same place: that first segment got one 10 ms sample, a repeated stop later 0."""
    p = tmp_path / "zero.yaml"
    p.write_text(PATH.split("waypoints:")[0] + """waypoints:
  - {xyz: [0.52221690, 0.0, 0.33528934]}
  - {xyz: [0.45, 0.25, 0.40]}
  - {xyz: [0.45, 0.25, 0.40]}
""" + "limits:" + PATH.split("limits:")[1])
    r = run(str(p), "--json")
    assert r.exit_code == 0, r.output
    segs = json.loads(r.stdout)["segments"]
    assert segs[0]["distance_m"] < 1e-7 and segs[0]["translation_time_s"] == 0.0
    assert segs[2]["translation_time_s"] == 0.0 and segs[1]["translation_time_s"] > 0.5
