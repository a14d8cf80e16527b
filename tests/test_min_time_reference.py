"""The optimal reference (``--method optimal``): the reactive QP tracks the min-time legs."""

import numpy as np
import pytest

from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.core.min_time.certified_reference import optimal_reference
from slosh_cli.core.min_time.optimal_legs import LegOptions, plan_legs, yaw_profile
from slosh_cli.core.min_time.segment import min_time_segment, trapezoid_time
from slosh_cli.core.paths import TaskLimits, Waypoint
from slosh_cli.core.reactive.planner import PlanOptions, plan
from slosh_cli.core.robot.model import Tool
from slosh_cli.io.robot_file import load_robot

LIQUID = LiquidModel(22.7, 0.008)
# 3 m/s^2: the IRB 140's joint acceleration limits do not bind on this path
LIMITS = TaskLimits.from_scalars(1.0, 3.0, 100.0, np.radians(90), np.radians(360))
Q0 = np.radians([0, 20, 10, 0, 60, 0])
WPS = [Waypoint(np.array([0.45, 0.15, 0.40]), name="a"), Waypoint(np.array([0.45, -0.15, 0.40]), name="b")]


def test_yaw_profile_is_an_exact_rest_to_rest_trapezoid():
    t = np.linspace(0, 1.2, 1201)
    p, v, a = yaw_profile(0.2, 1.0, 1.2, 1.5, 6.0, t)
    assert p[0] == pytest.approx(0.2) and p[-1] == pytest.approx(1.0)
    assert v[0] == 0 and v[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.max(np.abs(v)) <= 1.5 + 1e-12 and np.max(np.abs(a)) <= 6.0
    np.testing.assert_allclose(np.gradient(p, t)[5:-5], v[5:-5], atol=0.01)
    with pytest.raises(Exception):
        yaw_profile(0.0, 1.0, 0.5 * trapezoid_time(1.0, 1.5, 6.0), 1.5, 6.0, t)


def test_legs_are_chained_with_the_residual_oscillation():
    start = np.array([0.52, 0.0, 0.335, np.pi])
    ref = plan_legs(WPS, start, LIMITS, LIQUID, np.radians(10.0), LegOptions(dt=0.004))
    assert len(ref.legs) == 2
    first, second = ref.legs
    # leg 2 starts from leg 1's predicted slosh state; re-simulate both legs back to back
    acc = np.vstack([first.acceleration[:-1, :2], second.acceleration[:, :2]])
    t = np.arange(acc.shape[0]) * 0.004
    st = simulate_linear(LIQUID, t, acc, hold="zoh")
    assert np.max(np.linalg.norm(st[:, 0, :], axis=1)) <= np.radians(10.0) * (1 + 1e-6)
    np.testing.assert_allclose(second.position[-1, :3], WPS[1].position, atol=1e-6)
    assert ref.planned_time == pytest.approx((first.n + second.n) * 0.004)


Q_LEVEL = np.radians([29.0546, 14.44563, 6.46375, 0.0, 69.09062, 29.0546])  # at [0.45, 0.25, 0.4]


@pytest.mark.parametrize("q0, wps, ratio", [
    (Q_LEVEL, [Waypoint(np.array([0.45, -0.05, 0.40]), name="b")], 1.02),
    (Q0, WPS[1:], 1.03),
    (Q0, WPS, 1.07)], ids=["level move", "with a lift", "two stops"])
def test_planner_tracks_the_optimal_reference(q0, wps, ratio):
    """The QP follows the certified reference; the motion is never below the bound (the path's
    velocity, acceleration and jerk limits at alpha_lim itself; a second segment may start from
    any slosh state the first may leave) and within ``ratio`` of it: the 2 % target for a
    level move. Measured: level 1.009; with a 6.5 cm lift during the move 1.024 (the vertical
    acceleration changes the effective gravity, which the paper's linear model of the bound
    leaves out and the reference must respect for the nonlinear certificate); two stops 1.058
    (the second leg starts with the first one's ~9 deg residual swing, which the bound may
    choose freely; the nonlinear pendulum's amplitude-dependent period also drifts from the
    linear prediction there, and the certificate makes that leg slower)."""
    robot = load_robot("irb140", Tool((0, 0, 0.10), (180, 0, 0)))
    alpha = np.radians(10.0)
    opts = PlanOptions(dt=0.004, alpha_lim=alpha, cone="tight", margin=0.005)
    ref = optimal_reference(robot, q0, wps, LIMITS, LIQUID, opts)
    assert ref.scales == [1.0] * len(wps)  # joint limits do not bind at 3 m/s^2
    assert ref.certified <= opts.alpha_plan * (1 - 0.005) + 1e-12
    res = plan(robot, q0, wps, LIMITS, LIQUID, opts, reference=ref)
    assert res.arrived and res.fallbacks == 0
    assert all(s.arrived and s.overshoot <= 1e-3 for s in res.stops)
    assert res.alpha_max <= opts.alpha_plan * (1 + 1e-6)
    assert ref.max_deviation <= 1e-5  # the QP follows the reference
    assert res.motion_time <= ref.planned_time + 2 * opts.dt
    fs = robot.frame_state(q0)
    pts = [fs.position] + [w.position for w in wps]
    bound = sum(min_time_segment(a, b, LIQUID, 1.0, 3.0, alpha, 0.004, jerk=100.0,
                                 s0_free=k > 0).time
                for k, (a, b) in enumerate(zip(pts, pts[1:])))
    assert bound - 1e-9 <= res.motion_time <= ratio * bound, (res.motion_time, bound)


def test_a_free_initial_state_is_a_lower_bound_for_a_following_segment():
    """s0_free: the solver picks the initial swing (free oscillation <= alpha_lim); that time is
    <= the time from rest and equal to the time with that state given as s0."""
    a, p0, p1 = np.radians(10.0), [0.45, 0.15, 0.40], [0.45, -0.15, 0.40]
    rest = min_time_segment(p0, p1, LIQUID, 1.0, 3.0, a, 0.004, jerk=100.0)
    free = min_time_segment(p0, p1, LIQUID, 1.0, 3.0, a, 0.004, jerk=100.0, s0_free=True)
    assert free.time < rest.time  # a swing in the right phase helps
    s0 = np.array([free.tilt[0], free.tilt_rate[0]])
    from slosh_cli.core.liquid.cone import damped_peak

    assert damped_peak(LIQUID, s0) <= a * (1 + 1e-6)   # the free start's condition
    given = min_time_segment(p0, p1, LIQUID, 1.0, 3.0, a, 0.004, jerk=100.0, s0=s0 * (1 - 1e-7))
    assert given.time == pytest.approx(free.time, abs=0.004 + 1e-9)
    assert given.alpha_max_continuous <= a * 1.01


PATH_YAML = """robot: irb140
tool: {xyz: [0, 0, 0.10], rpy_deg: [180, 0, 0]}
start_deg: [0, 20, 10, 0, 60, 0]
waypoints:
  - {xyz: [0.45, 0.15, 0.40]}
  - {xyz: [0.45, -0.15, 0.40]}
limits: {velocity: 1.0, acceleration: 3.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 10
"""


def test_plan_method_optimal_cli_is_verified(tmp_path):
    import json

    from click.testing import CliRunner

    from slosh_cli.cli.main import main

    p = tmp_path / "path.yaml"
    p.write_text(PATH_YAML)
    out = tmp_path / "traj.csv"
    r = CliRunner().invoke(main, ["plan", str(p), "-o", str(out), "--method", "optimal", "--json",
                                  "--quiet"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["method"] == "optimal" and doc["reference_deviation_m"] < 1e-3
    assert doc["cone"] == "tight"  # the optimal method's default
    ref = doc["reference"]
    assert ref["certified_alpha_deg"] <= 10.0 * 0.995 * 0.995 + 1e-9
    assert [leg["joint_limited"] for leg in ref["legs"]] == [False, False]
    assert all(s["overshoot_m"] <= 1e-3 for s in doc["stops"])
    v = CliRunner().invoke(main, ["verify", str(out), "--json"])
    assert v.exit_code == 0, v.output
    assert json.loads(v.stdout)["models"]["nonlinear"]["alpha_max_deg"] <= 10.0


def test_next_planning_angle_ratio_then_secant_within_bounds():
    from slosh_cli.core.min_time.certified_reference import _next_angle

    target = 0.10
    # one try: the ratio rule, a hair under
    assert _next_angle([(0.10, 0.105)], target) == pytest.approx(0.999 * 0.10 * 0.10 / 0.105)
    # two tries of a model whose certificate is 1.05 x the planned angle: the secant hits it
    a = _next_angle([(0.10, 0.105), (0.0975, 0.102375)], target)
    assert a == pytest.approx(0.999 * target / 1.05, rel=1e-9)
    # a secant that would not lower the angle (certificate falling with it): the squared ratio
    b = _next_angle([(0.10, 0.104), (0.095, 0.106)], target)
    assert b == pytest.approx(0.999 * 0.095 * (target / 0.106) ** 2)
    # the ratio rule follows a large excess; the secant is clamped to at most 20 % down
    assert _next_angle([(0.10, 0.5)], target) == pytest.approx(0.999 * 0.10 * 0.2)
    assert _next_angle([(0.10, 0.2), (0.099, 0.199)], target) == pytest.approx(0.8 * 0.099)


def test_plan_says_so_when_joint_limits_bind(tmp_path):
    """The diagonal benchmark path at 10 deg: joint 3 cannot follow the min-time reference at
    5 m/s^2, the leg is slowed, and the plan says so on stderr and in the JSON; it still
    certifies and arrives without overshoot."""
    import json
    from pathlib import Path

    from click.testing import CliRunner

    from slosh_cli.cli.main import main

    path = Path(__file__).resolve().parents[1] / "bench" / "paths" / "diagonal.yaml"
    out = tmp_path / "traj.csv"
    r = CliRunner().invoke(main, ["plan", str(path), "--alpha-lim", "10", "-o", str(out),
                                  "--method", "optimal", "--json", "--quiet"])
    assert r.exit_code == 0, r.output
    assert "warning: joint limits bind on the leg to waypoint 1" in r.stderr
    leg, = json.loads(r.stdout)["reference"]["legs"]
    assert leg["joint_limited"] and 0.5 < leg["joint_time_scale"] < 1.0
    assert all(s["overshoot_m"] <= 1e-6 for s in json.loads(r.stdout)["stops"])
    v = CliRunner().invoke(main, ["verify", str(out), "--json"])
    assert v.exit_code == 0 and json.loads(v.stdout)["pass"] is True


def test_a_reference_at_the_task_limits_is_tracked_without_overshoot():
    """A vertical zig-zag at the path's full velocity (tests/data/paths/vertical_zigzag.yaml):
    its reference is planned at GEN_FILL of the limits the QP guards, so the QP can correct its
    tracking error. Planned at the full limits, the container lagged 7 mm behind the reference,
    overshot the stop by 19.4 mm and arrived 1.1 s late. Tolerances: 0.1 mm from the reference,
    0.1 mm of overshoot, arrival within 2 samples of the reference's end."""
    from pathlib import Path

    from slosh_cli.core.plan_run import RunOptions, run_plan
    from slosh_cli.core.reactive.planner import GEN_FILL
    from slosh_cli.io.path_file import read_path

    spec = read_path(Path(__file__).parent / "data" / "paths" / "vertical_zigzag.yaml")
    run = run_plan(spec, RunOptions())
    res, ref = run.plan, run.reference
    assert ref.deviation <= 1e-4
    (stop,) = res.stops
    assert stop.arrived and stop.overshoot <= 1e-4
    assert res.motion_time <= ref.time + 2 * spec.dt + 1e-9
    # the reference's vertical speed is at GEN_FILL of the limit, not above it
    vz = np.abs(res.reference_samples[:, 6])
    assert np.max(vz) <= GEN_FILL * 0.4 * (1 + 1e-6)
    assert np.max(vz) >= 0.99 * GEN_FILL * 0.4


def test_a_joint_limited_turn_on_the_spot_is_not_slowed_by_its_micrometres():
    """tests/data/paths/heading_turn.yaml: joint 6 binds the turn (x0.95), and the joint fit
    lowers the limits of what the leg barely uses (its 6 um of translation) to 1e-3 of them.
    The vertical profile of those 2 um was then solved below the solver's tolerances, reported
    infeasible at every length, and the leg lasted 5.15 s; the same turn without the angle limit
    (no joint fit) takes 0.51 s. Now it is planned as that, within 5 %."""
    from pathlib import Path

    from slosh_cli.core.plan_run import RunOptions, run_plan
    from slosh_cli.io.path_file import read_path

    spec = read_path(Path(__file__).parent / "data" / "paths" / "heading_turn.yaml")
    res = run_plan(spec, RunOptions()).plan
    assert res.arrived and res.motion_time <= 1.05 * 0.508


def test_vertical_profile_of_a_few_micrometres():
    """The gentlest vertical profile of a 1.7 um rise with limits of 1e-3 m/s, 4.9e-3 m/s^2,
    0.1 m/s^3 exists from the jerk-limited minimum length on (4 (d / 2j)^(1/3) = 0.081 s: 21
    samples of 4 ms) and reaches the height: before, the solver's absolute tolerance was larger
    than the rise and no length had a solution."""
    from slosh_cli.core.min_time.socp import _z_profile

    dz, dt = 1.7e-6, 0.004
    n_min = int(np.ceil(4 * (dz / (2 * 0.1)) ** (1 / 3) / dt))
    prof = _z_profile(0.39532169, 0.39532169 + dz, n_min + 2, dt, 1e-3, 4.9e-3, 0.1)
    assert prof is not None
    v = np.concatenate([[0.0], np.cumsum(prof) * dt])
    rise = np.sum(dt * v[:-1] + 0.5 * dt * dt * prof)
    assert rise == pytest.approx(dz, rel=1e-6)
    assert np.max(np.abs(prof)) <= 4.9e-3 * (1 + 1e-6) and abs(v[-1]) <= 1e-12
