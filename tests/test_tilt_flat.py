"""The flat candidate of --orientation tilt (core/tilt_plan/flat.py): certified, at the least
time scale the certificate and the joints allow, and chosen only where it is the fastest."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from slosh_cli.cli.main import main
from slosh_cli.cli.plan_tilt import tilt_options
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.tilt_plan import flat
from slosh_cli.core.tilt_plan.planner import NotFaster
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.path_file import read_path

ROOT = Path(__file__).resolve().parents[1]
DIAGONAL = ROOT / "bench" / "paths" / "diagonal.yaml"


@pytest.fixture(scope="module")
def diagonal_5():
    spec = read_path(DIAGONAL, alpha_lim_deg=5)
    opts = tilt_options(spec)
    return spec, opts, flat.plan_flat(spec.robot, spec.q0, spec.waypoints, spec.limits,
                                      spec.liquid, opts)


def _checks(spec, opts, slow):
    """Whether the flat reference at ``slow`` passes (flat._certified, the planner's checks)."""
    fs = spec.robot.frame_state(spec.q0)
    start = np.array([*fs.position, fs.yaw])
    return flat._certified(spec.robot, spec.q0, start, spec.waypoints, spec.limits, spec.liquid,
                           opts, slow) is not None


def test_the_flat_plan_is_certified_and_keeps_the_joint_limits(diagonal_5):
    spec, opts, plan = diagonal_5
    assert plan.planner == "flat" and plan.time_scale > 1.0     # the joints bind at the task limits
    traj = Trajectory(t=plan.t, position=plan.position, velocity=plan.velocity,
                      acceleration=plan.acceleration, rotation=plan.rotation)
    cert = certify(traj, spec.liquid, spec.alpha_lim, rotations=plan.rotation)
    assert cert.passed and cert.relative
    assert plan.joint_velocity_ratio.max() <= 1.0 and plan.joint_acceleration_ratio.max() <= 1.0
    assert np.linalg.norm(plan.position[plan.stop_samples[0]] - spec.waypoints[0].position) < 1e-6
    assert plan.tilt.max() <= spec.tilt_max


def test_the_time_scale_is_the_least_that_passes(diagonal_5):
    """0.5 % faster than the scale found, a check fails (the search resolves 0.2 %)."""
    spec, opts, plan = diagonal_5
    assert _checks(spec, opts, plan.time_scale)
    assert not _checks(spec, opts, plan.time_scale / 1.005)


def test_a_cap_below_the_flat_time_gives_up_before_any_ik(monkeypatch):
    spec = read_path(DIAGONAL, alpha_lim_deg=5)
    calls = []
    monkeypatch.setattr(flat, "track_poses", lambda *a, **k: calls.append(1))
    with pytest.raises(NotFaster, match="takes 0.988 s at the task limits"):
        flat.plan_flat(spec.robot, spec.q0, spec.waypoints, spec.limits, spec.liquid,
                       replace(tilt_options(spec), time_cap=0.9))
    assert calls == []


@pytest.mark.slow
def test_orientation_tilt_keeps_the_flat_plan_where_it_is_the_fastest(tmp_path):
    """diagonal at 5 deg: the flat plan (1.168 s measured) beats the upright one (1.572 s) and
    the QP's (1.304 s before the flat candidate); the CSV says so and verifies on alpha_rel."""
    out = tmp_path / "t.csv"
    r = CliRunner().invoke(main, ["plan", str(DIAGONAL), "--alpha-lim", "5", "--orientation",
                                  "tilt", "-o", str(out), "--json", "--quiet"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["plan_orientation"] == "tilt" and doc["tilt_planner"] == "flat"
    assert doc["motion_time_s"] < doc["upright_motion_time_s"]
    assert "tilt QP:" in doc["tilt_plan_note"]
    assert "# tilt_planner: the flat reference" in out.read_text()
    v = CliRunner().invoke(main, ["verify", str(out), "--alpha-lim", "5", "--json"])
    assert v.exit_code == 0, v.output
    assert json.loads(v.stdout)["models"]["nonlinear"]["alpha_max_deg"] <= 5.0
