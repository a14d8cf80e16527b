"""``slosh verify --omega-n LO:HI --xi LO:HI`` and ``--robust K``: report, exit codes, errors."""

import json
from pathlib import Path

import numpy as np
from conftest import invoke
from cli_checks import one_line_error

DATA = Path(__file__).resolve().parents[1] / "data"
SAMPLE = DATA / "sample_traj.csv"
TANK_MODEL = DATA / "sample_model.yaml"




def test_ranges_report_the_box_and_fail_above_the_limit():
    res = invoke("verify", SAMPLE, "--omega-n", "22:23.4", "--xi", "0.006:0.009", "--json")
    assert res.exit_code == 0, res.output
    r = json.loads(res.stdout)["robust"]
    assert r["omega_n_range"] == [22.0, 23.4] and r["xi_range"] == [0.006, 0.009]
    assert r["linear_worst_deg"] <= r["linear_bound_deg"] <= 1.01 * r["linear_worst_deg"]
    assert 22.0 <= r["worst_omega_n"] <= 23.4 and r["corner_worst_deg"] <= r["linear_worst_deg"]
    # the point certificate is at the box's centre
    assert json.loads(res.stdout)["model"]["omega_n"] == np.float64(22.7)
    lim = 0.5 * (r["linear_worst_deg"] + json.loads(res.stdout)["models"]["linear"]["alpha_max_deg"])
    res2 = invoke("verify", SAMPLE, "--omega-n", "22:23.4", "--xi", "0.006:0.009",
                  "--alpha-lim", f"{lim:.4f}")
    # less damping than the centre in the box: its worst case is above the point's certificate
    assert r["linear_worst_deg"] > json.loads(res.stdout)["models"]["linear"]["alpha_max_deg"]
    assert res2.exit_code == 1, res2.output           # the point passes, the box does not
    assert "PASS: both models" in res2.stdout and "robust result: FAIL" in res2.stdout


def test_robust_k_on_a_tank_theory_model_uses_its_documented_spreads():
    res = invoke("verify", SAMPLE, "--model", TANK_MODEL, "--robust", "1", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    w, z = out["model"]["omega_n"], out["model"]["xi"]
    assert np.allclose(out["robust"]["omega_n_range"], [w * 0.98, w * 1.02], rtol=1e-12)
    assert np.allclose(out["robust"]["xi_range"], [z * 0.7, z * 1.3])


def test_robust_k_scales_the_standard_errors(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("omega_n: 22.7\nxi: 0.008\nomega_n_std: 0.1\nxi_std: 0.001\n")
    res = invoke("verify", SAMPLE, "--model", m, "--robust", "2", "--json")
    assert res.exit_code == 0, res.output
    r = json.loads(res.stdout)["robust"]
    assert np.allclose(r["omega_n_range"], [22.5, 22.9]) and np.allclose(r["xi_range"], [0.006, 0.010])


def test_bad_boxes_are_one_line_errors(tmp_path):
    one_line_error(invoke("verify", SAMPLE, "--omega-n", "23:22", "--xi", "0.01"), "LO <= HI")
    one_line_error(invoke("verify", SAMPLE, "--omega-n", "22:23", "--xi", "0:0.01"), "undamped")
    one_line_error(invoke("verify", SAMPLE, "--omega-n", "22:23", "--xi", "0.01", "--robust", "1"),
                   "not both")
    m = tmp_path / "m.yaml"
    m.write_text("omega_n: 22.7\nxi: 0.008\n")
    one_line_error(invoke("verify", SAMPLE, "--model", m, "--robust", "1"), "omega_n_std")


def test_robust_k_must_be_a_finite_number():
    """--robust nan and inf were accepted (a passing robust result from a tank-theory model)."""
    for k in ("nan", "inf", "-inf", "-1"):
        r = invoke("verify", DATA / "sample_traj.csv", "--robust", k, "--json")
        assert r.exit_code == 2 and "'--robust'" in r.stderr and r.stdout == ""
