"""The study commands: compare, simulate, sensitivity, calibrate."""

import json

import numpy as np
import pytest

from orthoglide_pin.cli import main
from orthoglide_pin.machine.gauges import READINGS


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_compare_json(capsys):
    code, out, err = run(capsys, "compare", "--samples", 2, "--grid", 2, "--params", "axis_tilt_x_a,bar_diff_y", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["units"] == "mm"
    assert data["six_parameters"]["max_tcp_difference_mm"] < 1e-9
    rows = data["beyond_assumptions"]
    assert [(r["parameter"], r["magnitude"], r["unit"]) for r in rows] == [
        ("axis_tilt_x_a", 0.05, "deg"),
        ("axis_tilt_x_a", 0.1, "deg"),
        ("axis_tilt_x_a", 0.5, "deg"),
        ("bar_diff_y", 0.05, "mm"),
        ("bar_diff_y", 0.1, "mm"),
        ("bar_diff_y", 0.5, "mm"),
    ]
    for r in rows:
        assert set(r) >= {"max_tcp_difference_mm", "max_orientation_error_mrad", "closure_residual_mm", "max_reading_change_mm"}
        assert r["max_tcp_difference_mm"] > 0
    # first order in the error: doubling 0.05 -> 0.1 (mm or deg) doubles the discrepancy
    for small, double in ((rows[0], rows[1]), (rows[3], rows[4])):
        assert double["max_tcp_difference_mm"] / small["max_tcp_difference_mm"] == pytest.approx(2.0, rel=0.02)


def test_compare_table_and_bad_parameter(capsys):
    code, out, _ = run(capsys, "compare", "--samples", 0, "--grid", 2, "--params", "short_side_diff_z")
    assert code == 0 and "TCP [mm]" in out and "short_side_diff_z" in out
    code, _, err = run(capsys, "compare", "--params", "drho_x")
    assert code == 1 and "not error parameters" in err


def test_simulate_then_calibrate_gets_the_truth_back(capsys, tmp_path):
    geometry = tmp_path / "machine.yaml"
    geometry.write_text("drho_mm: [0.3, -0.2, 0.1]\ndL_mm: [0.1, 0.4, -0.2]\n")
    readings = tmp_path / "readings.csv"
    code, out, err = run(capsys, "simulate", "--geometry", geometry, "--out", readings, "--json")
    assert code == 0, err
    assert set(json.loads(out)["readings_mm"]) == set(READINGS)
    code, out, err = run(capsys, "calibrate", readings, "--json")
    assert code == 0, err
    data = json.loads(out)
    expected = {"drho_x": 0.3, "drho_y": -0.2, "drho_z": 0.1, "dL_x": 0.1, "dL_y": 0.4, "dL_z": -0.2}
    for name, value in expected.items():
        assert data["parameters"][name] == pytest.approx(value, abs=1e-6)
    assert data["residual_rms_mm_after"] < 1e-6 < data["residual_rms_mm_before"]
    assert set(data["residuals_mm"]) == set(READINGS)
    # the input file is never modified, and simulate refuses to overwrite it
    before = readings.read_text()
    code, _, err = run(capsys, "simulate", "--out", readings)
    assert code == 1 and "refusing to overwrite" in err
    assert readings.read_text() == before


def test_simulate_with_noise_is_seeded(capsys, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run(capsys, "simulate", "--sigma", 0.01, "--seed", 4, "--out", a)[0] == 0
    assert run(capsys, "simulate", "--sigma", 0.01, "--seed", 4, "--out", b)[0] == 0
    assert a.read_text().splitlines()[1:] == b.read_text().splitlines()[1:]
    code, _, err = run(capsys, "simulate", "--sigma", -1, "--out", tmp_path / "c.csv")
    assert code == 1 and "sigma" in err
    assert not (tmp_path / "c.csv").exists()


def test_sensitivity_json(capsys):
    code, out, err = run(capsys, "sensitivity", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["readings"] == list(READINGS)
    assert data["parameters"] == ["drho_x", "drho_y", "drho_z", "dL_x", "dL_y", "dL_z"]
    assert np.allclose(data["jacobian_full"], data["jacobian_analytic"], atol=1e-12)
    assert data["rank"] == 6 and data["condition_number"] > 1
    # the six are all lengths: the printed Jacobian is mm/mm and its condition number numpy's
    assert data["condition_number"] == pytest.approx(np.linalg.cond(np.array(data["jacobian_full"])), rel=1e-9)
    assert data["std_mm"]["drho_x"] == pytest.approx(0.727, abs=0.001)
    assert data["sigma_mm"] == 0.01


def test_sensitivity_extended_reports_the_unidentifiable_directions(capsys):
    code, out, err = run(capsys, "sensitivity", "--params", "extended", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["rank"] == 12 and data["jacobian_analytic"] is None
    assert len(data["unidentifiable_directions"]) == 18
    assert data["std_mm"] == {} and data["condition_number"] is None


def test_sensitivity_bad_inputs(capsys):
    assert run(capsys, "sensitivity", "--sigma", 0)[0] == 1
    code, _, err = run(capsys, "sensitivity", "--params", "drho_q")
    assert code == 1 and "unknown parameter" in err


def test_calibrate_paper_experiment_2_reproduces_table3(capsys):
    code, out, err = run(capsys, "calibrate", "--paper-experiment", 2, "--params", "rho", "--method", "linear", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert [round(data["parameters"][k], 2) for k in ("drho_x", "drho_y", "drho_z")] == [-0.49, 0.50, -1.67]
    assert data["residual_rms_mm_after"] == pytest.approx(0.138, abs=0.001)


def test_calibrate_paper_experiment_1_uses_the_differences(capsys):
    code, out, err = run(capsys, "calibrate", "--paper-experiment", 1, "--params", "rho", "--json")
    assert code == 0, err
    assert list(json.loads(out)["residuals_mm"]) == ["xy", "xz", "yx", "yz", "zx", "zy"]
    code, _, err = run(capsys, "calibrate", "--paper-experiment", 1)
    assert code == 1 and "cannot identify" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "calibrate", "--paper-experiment", 4)
    assert code == 1


def test_calibrate_refuses_a_malformed_file(capsys, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("reading,value\nxy+,1\n")
    code, out, err = run(capsys, "calibrate", path)
    assert code == 1 and out == "" and "value_mm" in err
    assert path.read_text() == "reading,value\nxy+,1\n"


def test_simulate_with_gauges_on_the_bar_surface(capsys, tmp_path):
    mid, bar = tmp_path / "mid.csv", tmp_path / "bar.csv"
    geometry = tmp_path / "g.yaml"
    geometry.write_text("drho_mm: [1, 0, 0]\n")
    assert run(capsys, "simulate", "--geometry", geometry, "--out", mid)[0] == 0
    assert run(capsys, "simulate", "--geometry", geometry, "--bar-radius", 6, "--out", bar)[0] == 0
    from orthoglide_pin.study.measurements import read_readings

    difference = read_readings(bar) - read_readings(mid)
    assert 1e-7 < np.max(np.abs(difference)) < 1e-4  # a point tip on a 6 mm bar: off-centre contact
    assert {"# gauge_model: bar_surface", "# bar_radius_mm: 6"} <= set(bar.read_text().splitlines())  # the measurement header
    assert run(capsys, "simulate", "--bar-radius", 0, "--out", tmp_path / "x.csv")[0] == 1
