"""``orthoglide stiffness``: JSON keys and units, loads, bad input."""

import json
import math

import numpy as np
import pytest
import yaml

from orthoglide_pin.cli import EXIT_FAILURE, main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _series_axial_stiffness_N_per_mm(E_Pa, outer_m, wall_m, length_m, actuator_N_per_m):
    # At Zero every leg lies along its actuator axis: a TCP force along x loads the X
    # actuator and the X leg's two bars axially, in series; the other legs let it pass.
    area = math.pi * ((outer_m / 2) ** 2 - (outer_m / 2 - wall_m) ** 2)
    return 1e-3 / (1 / actuator_N_per_m + length_m / (2 * E_Pa * area))


def test_json_at_zero_gives_the_series_stiffness_of_actuator_and_bars(capsys):
    code, out, err = run(capsys, "stiffness", "--posture", "Zero", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["units"]["lengths"] == "mm" and data["closure"] == "elastostatic"
    (zero,) = data["postures"]
    for key in (
        "name",
        "tcp_mm",
        "stiffness_matrix",
        "translational_stiffness_N_per_mm",
        "deflection_mm",
        "rotation_mrad",
        "elastic_energy_J",
    ):
        assert key in zero
    expected = _series_axial_stiffness_N_per_mm(68.9e9, 0.016, 0.002, 0.31025, 50e6)
    np.testing.assert_allclose(zero["translational_stiffness_N_per_mm"], expected * np.eye(3), rtol=0, atol=1e-9 * expected)
    np.testing.assert_allclose(zero["translational_eigenvalues_N_per_um"], [expected * 1e-3] * 3, rtol=1e-12)
    assert set(zero["stiffness_matrix"]) == {
        "force_per_translation_N_per_mm",
        "force_per_rotation_N_per_rad",
        "moment_per_translation_Nmm_per_mm",
        "moment_per_rotation_Nmm_per_rad",
    }
    assert zero["deflection_mm"] == [0.0, 0.0, 0.0] and zero["elastic_energy_J"] < 1e-20


def test_wrench_deflection_matches_the_stiffness_and_the_file_changes_it(capsys, tmp_path):
    code, out, _ = run(capsys, "stiffness", "--posture", "Zero", "--wrench", "0,0,-50,0,0,0", "--json")
    (zero,) = json.loads(out)["postures"]
    k = zero["translational_stiffness_N_per_mm"][2][2]
    assert zero["deflection_mm"][2] == pytest.approx(-50.0 / k, rel=1e-6)
    # The load pulls the Z leg towards -z; its actuator holds the carriage with +50 N along +z.
    assert zero["actuator_forces_N"] == pytest.approx([0.0, 0.0, 50.0], abs=1e-6)
    # ... and the platform, pulled away from the Z carriage, puts both Z bars in tension.
    assert zero["bar_axial_forces_N"]["z_bar1_spring"] == pytest.approx(25.0, rel=1e-6)
    assert zero["bar_axial_forces_N"]["z_bar2_spring"] == pytest.approx(25.0, rel=1e-6)
    assert abs(zero["bar_axial_forces_N"]["x_bar1_spring"]) < 1e-6
    path = tmp_path / "stiff.yaml"
    path.write_text(yaml.safe_dump({"stiffness": {"actuator_stiffness_N_per_um": 500}}))
    code, out, _ = run(capsys, "stiffness", "--geometry", str(path), "--posture", "Zero", "--json")
    (stiffer,) = json.loads(out)["postures"]
    expected = _series_axial_stiffness_N_per_mm(68.9e9, 0.016, 0.002, 0.31025, 500e6)
    assert stiffer["translational_eigenvalues_N_per_um"][0] == pytest.approx(expected * 1e-3, rel=1e-12)


def test_grid_and_table(capsys):
    code, out, _ = run(capsys, "stiffness", "--grid", "2", "--gravity")
    assert code == 0
    lines = out.splitlines()
    assert "[N/um]" in lines[2] and "deflection [mm]" in lines[2] and "energy [J]" in lines[2]
    assert len(lines) == 3 + 8


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (("--wrench", "1,2,3"), "needs 6 components"),
        (("--wrench", "1,2,3,4,5,nan"), "must be finite"),
        (("--wrench", "a,b"), "not a comma list"),
        (("--posture", "Nowhere"), "unknown posture"),
        (("--grid", "1"), "at least 2"),
        (("--posture", "XMax", "--wrench", "0,0,-1e7,0,0,0"), "XMax"),
    ],
)
def test_bad_input_is_one_line_and_exit_status_1(capsys, argv, needle):
    code, out, err = run(capsys, "stiffness", *argv)
    assert code == EXIT_FAILURE and out == ""
    assert needle in err and err.count("\n") == 1
