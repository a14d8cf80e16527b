"""Plans and bounds for a box of liquids: ``slosh plan/bound --robust K`` and
``--omega-n LO:HI --xi LO:HI`` (docs/robust.md, "Plans that pass the robust certificate")."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import invoke

from slosh_cli.core.certify.robust import ParamBox
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.liquid_grid import GRID_PHASE, liquid_grid, omega_values
from slosh_cli.core.liquid.cone import damped_peak
from slosh_cli.core.min_time.rollout import free_max, rollout
from slosh_cli.core.min_time.segment import min_time_segment
from cli_checks import one_line_error

TANK_MODEL = Path(__file__).resolve().parents[1] / "data" / "sample_model.yaml"
# a short straight move (0.2 m) at a coarse sample time: small SOCPs
PATH = """robot: irb140
tool:
  xyz: [0, 0, 0.1]
  rpy_deg: [180, 0, 0]
start_deg: [29.0546, 14.44563, 6.46375, 0.0, 69.09062, 29.0546]
waypoints:
- xyz: [0.45, 0.05, 0.4]
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.01
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 10
"""
BOX = ("--omega-n", "21.565:23.835", "--xi", "0.0056:0.0104")   # omega_n +-5 %, xi +-30 %


@pytest.fixture
def path_file(tmp_path):
    p = tmp_path / "path.yaml"
    p.write_text(PATH)
    return p




# -- the grid ------------------------------------------------------------------------------------
def test_grid_holds_the_corners_and_interior_omegas_spaced_for_the_horizon():
    box = ParamBox(21.0, 24.0, 0.005, 0.01)
    grid = liquid_grid(box, horizon=1.0, max_omegas=50)
    pts = {(m.omega_n, m.xi) for m in grid}
    assert set(box.corners) <= pts
    w = np.sort([m.omega_n for m in grid if m.xi == 0.005])
    assert w[0] == 21.0 and w[-1] == 24.0
    assert np.max(np.diff(w)) * 1.0 <= GRID_PHASE * (1 + 1e-12)       # h H <= GRID_PHASE
    assert np.max(np.diff(w)) > 0.5 * GRID_PHASE                        # not denser than needed
    assert len(omega_values(21.0, 24.0, 10.0, max_omegas=9)) == 9       # capped
    # a duplicate of a corner is not added twice
    assert len(liquid_grid(box, 1.0, extra=(LiquidModel(21.0, 0.005),), max_omegas=50)) == len(grid)


# -- the SOCP with several liquids -------------------------------------------------------------
def test_min_time_with_further_liquids_keeps_each_of_them_within_the_limit():
    """Each liquid's own exact rollout of the robust solution stays within the limit (samples
    and the free oscillation after arrival); it is at least as long as the plan for each
    liquid alone; and a liquid equal to the model changes nothing."""
    lim, dt = math.radians(8.0), 0.02
    a, b = LiquidModel(21.5, 0.0056), LiquidModel(23.9, 0.0056)
    p0, p1 = np.zeros(3), np.array([0.3, 0.0, 0.0])

    def solve(model, liquids=()):
        return min_time_segment(p0, p1, model, 1.0, 5.0, lim, dt, liquids=liquids)

    alone_a, alone_b = solve(a), solve(b)
    both = solve(a, (b,))
    assert both.n >= max(alone_a.n, alone_b.n)
    acc = both.acceleration[:-1]
    for m in (a, b):
        _, _, tilt, _, s, _ = rollout(m, p0, acc, dt, substeps=1)
        assert np.max(np.linalg.norm(tilt, axis=1)) <= lim * (1 + 1e-6)
        assert damped_peak(m, s) <= lim * (1 + 1e-6)   # the arrival the bound asks for
    # the nominal plan alone exceeds the limit at the other liquid (what the copy prevents)
    _, _, tilt_b, _, s_b, _ = rollout(b, p0, alone_a.acceleration[:-1], dt, substeps=1)
    assert max(np.max(np.linalg.norm(tilt_b, axis=1)), free_max(b, s_b)) > lim * 1.01
    assert solve(a, (a,)).n == alone_a.n


# -- bound --------------------------------------------------------------------------------------
def test_bound_robust_is_at_least_the_nominal_bound(path_file):
    res_n = invoke("bound", path_file, "--dt", "0.02", "--json")
    res_r = invoke("bound", path_file, "--dt", "0.02", "--json", *BOX)
    assert res_n.exit_code == 0 and res_r.exit_code == 0, res_r.output
    nom, rob = json.loads(res_n.stdout), json.loads(res_r.stdout)
    assert nom["robust"] is None
    assert rob["total_time_s"] >= nom["total_time_s"]
    assert rob["total_time_s"] > nom["total_time_s"]  # at least one sample more for +-5 %
    r = rob["robust"]
    assert r["omega_n_range"] == [21.565, 23.835] and r["xi_range"] == [0.0056, 0.0104]
    assert [21.565, 0.0056] in r["liquids"] and [23.835, 0.0104] in r["liquids"]
    assert rob["liquid"] == {"omega_n": pytest.approx(22.7), "xi": pytest.approx(0.008)}


def test_bound_robust_k_of_a_tank_theory_model_is_its_documented_spread(tmp_path):
    p = tmp_path / "path.yaml"
    p.write_text(PATH.replace("liquid: {omega_n: 22.7, xi: 0.008}", f"model: {TANK_MODEL}"))
    res = invoke("bound", p, "--dt", "0.02", "--json", "--robust", "1")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    w, z = doc["liquid"]["omega_n"], doc["liquid"]["xi"]
    assert np.allclose(doc["robust"]["omega_n_range"], [0.98 * w, 1.02 * w], rtol=1e-12)
    assert np.allclose(doc["robust"]["xi_range"], [0.7 * z, 1.3 * z], rtol=1e-12)


# -- plan ---------------------------------------------------------------------------------------
@pytest.mark.slow
def test_robust_plan_passes_the_robust_certificate_where_the_nominal_plan_fails(path_file,
                                                                                 tmp_path):
    nominal, robust = tmp_path / "nominal.csv", tmp_path / "robust.csv"
    res = invoke("plan", path_file, "-o", nominal, "--json", "--quiet")
    assert res.exit_code == 0, res.output
    t_nom = json.loads(res.stdout)["motion_time_s"]
    res = invoke("plan", path_file, "-o", robust, "--json", "--quiet", *BOX)
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    cert = doc["robust"]["certificate"]
    assert cert["pass"] is True and cert["linear_bound_deg"] <= 10.0
    assert len(doc["robust"]["liquids"]) >= 4                        # corners and more
    v_nom = invoke("verify", nominal, *BOX, "--json")
    v_rob = invoke("verify", robust, *BOX, "--json")
    assert v_nom.exit_code == 1 and json.loads(v_nom.stdout)["robust"]["pass"] is False
    assert v_rob.exit_code == 0, v_rob.output
    assert json.loads(v_rob.stdout)["robust"]["pass"] is True
    # robustness costs time, and no motion that passes the certificate beats the robust bound
    bound = json.loads(invoke("bound", path_file, "--dt", "0.01", "--json", *BOX).stdout)
    assert t_nom < doc["motion_time_s"]
    assert bound["total_time_s"] <= doc["motion_time_s"] + 1e-9


# -- flags and errors ---------------------------------------------------------------------------
def test_robust_k_without_standard_errors_is_an_input_error(path_file, tmp_path):
    for cmd in (("plan", path_file, "-o", tmp_path / "x.csv"), ("bound", path_file)):
        one_line_error(invoke(*cmd, "--robust", "1"), "omega_n_std", "--omega-n LO:HI")
    assert not (tmp_path / "x.csv").exists()


def test_box_flag_usage_errors(path_file, tmp_path):
    out = tmp_path / "x.csv"
    res = invoke("plan", path_file, "-o", out, "--robust", "1", *BOX)
    assert res.exit_code == 2 and "not both" in res.output
    res = invoke("bound", path_file, "--omega-n", "21:23")
    assert res.exit_code == 2 and "go together" in res.output
    res = invoke("plan", path_file, "-o", out, "--method", "reactive", *BOX)
    assert res.exit_code == 2 and "--method optimal" in res.output
    res = invoke("plan", path_file, "-o", out, "--model", TANK_MODEL, *BOX)
    assert res.exit_code == 2 and "not both" in res.output
    one_line_error(invoke("bound", path_file, "--omega-n", "21:23", "--xi", "0:0.01"), "undamped")
    one_line_error(invoke("bound", path_file, "--omega-n", "23:21", "--xi", "0.01"), "LO <= HI")
    assert not out.exists()


def test_a_box_is_planned_upright_only(path_file, tmp_path):
    out = tmp_path / "x.csv"
    one_line_error(invoke("plan", path_file, "-o", out, "--orientation", "tilt", *BOX),
                   "upright only", "--orientation tilt")
    assert not out.exists()
