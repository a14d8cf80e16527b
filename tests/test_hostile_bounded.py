"""Class B of hostile input: no traceback, no exit 3, no hang, no memory blow-up.

Every case ends in exit 2 with one ``error:`` line naming what is wrong, quickly: the work a file
or a flag asks for is estimated before it is done (slosh_cli/budget.py). Each test fails on the
code before the fix (a traceback or exit 3, or minutes of work).
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import invoke

from slosh_cli.errors import InputError

DATA = Path(__file__).resolve().parents[1] / "data"
QUICK_S = 20.0
"""A refusal comes at once; this allows for a loaded test machine and the IK of a path file."""


def _refused(r, *needles: str) -> None:
    assert r.exit_code == 2, (r.exit_code, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert sum(ln.startswith("error: ") for ln in lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    for n in needles:
        assert n in r.stderr, (n, r.stderr)


def _timed(*args):
    t0 = time.perf_counter()
    r = invoke(*args)
    assert time.perf_counter() - t0 < QUICK_S, (args, r.stderr)
    return r


def _path(tmp_path, old: str, new: str, name: str = "p.yaml") -> Path:
    text = (DATA / "sample_path.yaml").read_text()
    assert old in text
    p = tmp_path / name
    p.write_text(text.replace(old, new))
    return p


def _traj(tmp_path, edit, name: str = "t.csv") -> Path:
    lines = (DATA / "sample_traj.csv").read_text().splitlines()
    p = tmp_path / name
    p.write_text("\n".join(edit(lines)) + "\n")
    return p


# ----------------------------------------------------------------------------- huge values
def test_a_position_of_1e308_is_refused_with_its_line(tmp_path):
    def edit(lines):
        k = next(i for i, ln in enumerate(lines) if ln.startswith("t_s")) + 100
        cells = lines[k].split(",")
        cells[1] = "1e308"
        lines[k] = ",".join(cells)
        return lines

    _refused(_timed("verify", _traj(tmp_path, edit)), ":106", "x_m", "out of range")


def test_two_samples_a_million_seconds_apart_are_refused_before_the_grid(tmp_path):
    def edit(lines):
        k0 = next(i for i, ln in enumerate(lines) if ln.startswith("t_s"))
        out = []
        for i, ln in enumerate(lines):
            if i > k0 + 450:                 # at rest by then (the motion ends at 1.46 s)
                cells = ln.split(",")
                cells[0] = f"{float(cells[0]) + 1e6:.6f}"
                ln = ",".join(cells)
            out.append(ln)
        return out

    _refused(_timed("verify", _traj(tmp_path, edit)), "evaluation points", "longest gap")


def test_the_evaluation_budget_counts_the_grid(glass):
    from slosh_cli import budget

    t = np.linspace(0.0, 60.0, 15001)           # 60 s at 250 Hz: well inside
    budget.check_eval_points(t, glass.period, 50, 3.0)
    with pytest.raises(InputError, match="evaluation points"):
        budget.check_eval_points(np.array([0.0, 1e5]), glass.period, 50, 3.0)


@pytest.mark.parametrize("meta, needle", [("# omega_n: 1e6", "omega_n must be within"),
                                          ("# omega_n: 1e-9", "omega_n must be within")])
def test_omega_n_far_outside_sloshing_is_refused_with_its_line(tmp_path, meta, needle):
    def edit(lines):
        lines[1] = meta
        return lines

    _refused(_timed("verify", _traj(tmp_path, edit)), needle, ":2", "omega_n")


# ----------------------------------------------------------------------------- plan and bound
def test_plan_sample_time_of_a_microsecond_is_refused(tmp_path):
    p = _path(tmp_path, "sample_time: 0.004", "sample_time: 0.000001")
    _refused(_timed("plan", p, "-o", tmp_path / "o.csv"), "sample_time", "controller cycles")
    assert not (tmp_path / "o.csv").exists()


def test_plan_with_a_micrometre_per_second_limit_is_refused(tmp_path):
    p = _path(tmp_path, "limits: {velocity: 1.0", "limits: {velocity: 1.0e-6")
    _refused(_timed("plan", p, "-o", tmp_path / "o.csv"), "with the path's velocity, acceleration and jerk limits")


def test_bound_dt_of_ten_microseconds_is_refused():
    _refused(_timed("bound", DATA / "sample_path.yaml", "--dt", "1e-5"), "--dt", "samples")


def _many_pass_through(tmp_path, n: int, stops: bool = False) -> Path:
    text = (DATA / "sample_path.yaml").read_text().splitlines()
    out, skip = [], False
    for ln in text:
        if ln.startswith("waypoints:"):
            out.append("waypoints:")
            flag = "" if stops else ", pass: true"
            out += [f"  - {{xyz: [0.45, {0.25 - 0.5 * (i + 1) / n:.6f}, 0.40]{flag}}}"
                    for i in range(n - 1)]
            out.append("  - {xyz: [0.45, -0.25, 0.40]}")
            skip = True
            continue
        if skip and ln.startswith("  - "):
            continue
        skip = False
        out.append(ln)
    p = tmp_path / f"p{n}.yaml"
    p.write_text("\n".join(out) + "\n")
    return p


def test_999_pass_through_waypoints_are_refused_by_bound_and_optimal(tmp_path):
    p = _many_pass_through(tmp_path, 999)
    _refused(_timed("bound", p), "998 pass-through waypoints")
    _refused(_timed("plan", p, "-o", tmp_path / "o.csv", "--method", "optimal"),
             "998 pass-through waypoints")


def test_999_stops_are_refused_by_bound_and_optimal(tmp_path):
    """Each stop-to-stop segment is its own minimum-time search: 999 stops took more than 300 s
    (plan) and 120 s (bound) before the segment budget."""
    p = _many_pass_through(tmp_path, 999, stops=True)
    _refused(_timed("bound", p), "999 stops", "split the path")
    _refused(_timed("plan", p, "-o", tmp_path / "o.csv"), "999 stops", "--method reactive")
    assert not (tmp_path / "o.csv").exists()


def test_segment_budget_counts_stops_only():
    from slosh_cli import budget
    from slosh_cli.core.paths import Waypoint

    budget.check_segments([Waypoint(np.zeros(3), pass_through=(i % 2 == 0)) for i in range(100)])
    with pytest.raises(InputError, match="51 stops"):
        budget.check_segments([Waypoint(np.zeros(3))] * 51)


def test_pass_through_budget_counts_the_longest_run():
    from slosh_cli import budget
    from slosh_cli.core.paths import Waypoint

    limit = budget.MAX_PASS_THROUGH
    ok = [Waypoint(np.zeros(3), pass_through=(i % (limit + 1) != limit)) for i in range(200)]
    budget.check_pass_through(ok)
    with pytest.raises(InputError, match=f"{limit + 1} pass-through"):
        budget.check_pass_through([Waypoint(np.zeros(3), pass_through=True)] * (limit + 1)
                                  + [Waypoint(np.zeros(3))])


@pytest.mark.slow
def test_passage_fractions_with_more_points_than_timing_samples():
    """999 points over 0.5 m: the TOPP-RA timing has fewer samples than points (argmin of an
    empty sequence before); the caller then keeps its length shares."""
    from slosh_cli.core.min_time.passage import passage_fractions

    pts = np.column_stack([np.full(999, 0.45), np.linspace(0.25, -0.25, 999), np.full(999, 0.4)])
    assert passage_fractions(pts, np.ones(3), 5 * np.ones(3), np.radians(15)) is None


def test_ruckig_result_codes_without_an_enum_member_are_an_infeasible_error():
    """ruckig 0.19 returns -101 (trajectory duration beyond its numerical limit) for a
    micrometre per second over half a metre; its Python enum has no member for it."""
    from slosh_cli.core.paths import TaskLimits
    from slosh_cli.core.reactive.otg import TaskOtg
    from slosh_cli.errors import InfeasibleError

    otg = TaskOtg(0.004, TaskLimits.from_scalars(1e-12, 5.0, 100.0, 1.0, 5.0))
    with pytest.raises(InfeasibleError, match="ruckig result -1"):
        otg.step(np.zeros(4), np.zeros(4), np.zeros(4), np.array([0.5, 0.0, 0.0, 0.0]))


def test_yaml_alias_bomb_is_refused_quickly_without_memory(tmp_path):
    """Nine levels of nine aliases: 387 million values if expanded (the path file's waypoint
    name is formatted into messages, which expanded it)."""
    import resource

    levels = ["&a [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 10):
        prev, cur = "abcdefghij"[i - 1], "abcdefghij"[i]
        levels.append(f"&{cur} [" + ", ".join([f"*{prev}"] * 9) + "]")
    bomb = "[" + ", ".join(levels) + "]"
    p = _path(tmp_path, "  - {xyz: [0.45, -0.25, 0.40]}",
              f"  - {{xyz: [0.45, -0.25, 0.40], name: {bomb}}}")
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    _refused(_timed("plan", p, "-o", tmp_path / "o.csv"), "expands to more than")
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000   # KiB


def test_recursive_and_deep_yaml_are_refused(tmp_path):
    from slosh_cli.io.yaml_doc import read_yaml

    p = tmp_path / "x.yaml"
    p.write_text("a: &a [1, *a]\n")
    with pytest.raises(InputError, match="contains it"):
        read_yaml(p, "test file")
    p.write_text("a: " + "[" * 3000 + "]" * 3000 + "\n")
    with pytest.raises(InputError, match="nested too deeply|not valid YAML"):
        read_yaml(p, "test file")


def test_model_radius_of_a_nanometre_names_the_flags():
    _refused(_timed("model", "--radius", "1e-9", "--fill", "0.08"), "--radius", "omega_n")


@pytest.mark.parametrize("flags, needle", [(("--fps", "0"), "--fps"),
                                           (("--duration", "1e7"), "frames")])
def test_synth_zero_fps_and_huge_duration_are_refused(tmp_path, flags, needle):
    _refused(_timed("synth", tmp_path / "s", "--omega-n", "22", "--xi", "0.01", *flags), needle)
    assert not (tmp_path / "s").exists()


# ----------------------------------------------------------------------------- files
def test_a_binary_urdf_is_refused_as_not_text(tmp_path):
    urdf = tmp_path / "r.urdf"
    urdf.write_bytes(bytes(range(256)) * 10)
    traj = tmp_path / "j.csv"
    traj.write_text("t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n")
    _refused(_timed("verify", traj, "--robot", urdf, "--flange", "tool0", "--omega-n", "22",
                    "--xi", "0.01"), "not a text file", str(urdf))


def test_a_fifo_listed_in_frames_csv_is_refused_without_blocking(tmp_path):
    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    os.mkfifo(rec / "depth" / "fifo.png")
    lines = (rec / "frames.csv").read_text().splitlines()
    lines[5] = lines[5].split(",")[0] + ",depth/fifo.png"
    (rec / "frames.csv").write_text("\n".join(lines) + "\n")
    _refused(_timed("identify", rec, "--jobs", "1"), "not a regular file", "frames.csv:6")


@pytest.mark.parametrize("key, line", [("model", "model: fifo"),
                                       ("robot", "robot: {urdf: fifo, flange: tool0}")])
def test_a_fifo_named_in_a_path_file_is_refused_without_blocking(tmp_path, key, line):
    # files named inside files must be regular (io/input_file.py): the read blocked forever
    os.mkfifo(tmp_path / "fifo")
    text = (DATA / "sample_path.yaml").read_text().splitlines()
    prefix = "liquid:" if key == "model" else "robot:"
    k = next(i for i, ln in enumerate(text) if ln.startswith(prefix))
    text[k] = line
    path = tmp_path / "p.yaml"
    path.write_text("\n".join(text) + "\n")
    _refused(_timed("plan", path, "-o", tmp_path / "o.csv"), "not a regular file",
             f"p.yaml:{k + 1}")


def test_a_4_mb_header_line_is_read_in_linear_time(tmp_path):
    from slosh_cli.io.csv_table import read_table

    names = [f"c{i}_m" for i in range(400_000)]
    p = tmp_path / "wide.csv"
    p.write_text(",".join(names + ["c7_m"]) + "\n")
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="duplicate column") as err:
        read_table(p)
    assert time.perf_counter() - t0 < 5.0
    assert len(str(err.value)) < 300


@pytest.mark.parametrize("out, needle", [("", "empty output path"), (".", "is a folder")])
def test_empty_and_folder_outputs_are_refused_before_the_work(tmp_path, out, needle):
    r = _timed("identify", DATA / "sample_recording", "-o", out)
    _refused(r, needle, "--output")


@pytest.mark.parametrize("xi", [0.008, 0.2])
def test_the_sloshing_time_bound_is_below_the_minimum_time(xi):
    """min_move_time against the minimum-time SOCP of the same move (no jerk, fast limits: the
    sloshing limit alone decides): a lower bound, and at least half of it."""
    from slosh_cli.core.liquid.bounds import min_move_time
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.core.min_time.segment import min_time_segment

    model = LiquidModel(22.7, xi)
    for deg in (1.0, 5.0, 15.0):
        best = min_time_segment(np.zeros(3), np.array([0.5, 0.0, 0.0]), model, 20.0, 200.0,
                                np.radians(deg), 0.005, jerk=None).time
        tight = min_move_time(model, 0.5, np.radians(deg), slack=1.0)
        assert 0.5 * best < min_move_time(model, 0.5, np.radians(deg)) < tight <= best


def test_a_sloshing_limit_too_small_to_move_is_refused_at_once(tmp_path):
    """plan --alpha-lim 0.0001 searched for minutes before giving up (optimal method)."""
    out = tmp_path / "o.csv"
    out.write_text("good\n")
    _refused(_timed("plan", DATA / "sample_path.yaml", "-o", out, "--alpha-lim", "0.0001"),
             "cannot travel")
    _refused(_timed("bound", DATA / "sample_path.yaml", "--alpha-lim", "0.0001"), "cannot travel")
    assert out.read_text() == "good\n"
