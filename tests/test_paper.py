"""The paper's Tables 1-3 recomputed from its own data; every disagreement is named here."""

import numpy as np
import pytest

from orthoglide_pin.study.paper_data import experiment_differences, experiment_readings
from orthoglide_pin.study.reproduction import PRINT_ROUNDING_MM, section_3_4, table1, table2_and_3

# Entries of Table 2's "expected improvement" printed with the wrong sign (experiment, set, row).
SIGN_TYPOS = {(2, "all", "zy+"), (2, "rho", "yz-"), (2, "L", "zx+"), (3, "L", "zx+")}
# Entries of experiment 3 that do not reproduce within the rounding of the data (0.015-0.026 mm off).
NOT_REPRODUCED = {(3, s, "xy-") for s in ("all", "rho", "L")} | {(3, s, "xz-") for s in ("all", "rho", "L")} | {(3, "rho", "xz+")}


def _differences_of_table2(e):
    from orthoglide_pin.study.paper_data import difference_matrix

    return difference_matrix() @ experiment_readings(e)


def test_table1_and_table2_agree_for_experiment_2_only():
    # Experiment 2: the differences of Table 2's readings are Table 1's, to 0.02 mm (xy: -0.41 vs -0.43).
    assert np.max(np.abs(_differences_of_table2(2) - experiment_differences(2))) <= 0.02 + 1e-12
    # Experiment 3: the two tables disagree (zx: +0.14 from Table 2, -0.09 in Table 1; zy: -0.48 vs +0.11).
    assert np.max(np.abs(_differences_of_table2(3) - experiment_differences(3))) > 0.5


def test_table1_expected_improvement_is_the_drho_fit_of_the_differences():
    t = table1()
    for e in (2, 3):
        diff = np.abs(np.array(t[e]["expected"]) - t[e]["printed_expected"])
        assert np.all(diff <= np.array(t[e]["rounding_bound"]) + PRINT_ROUNDING_MM)
        assert t[e]["rms_expected"] == pytest.approx(t[e]["printed_rms_expected"], abs=0.01)
        assert t[e]["rms_measured"] == pytest.approx(t[e]["printed_rms_measured"], abs=0.005)
    # Experiment 1 does not reproduce: up to 0.05 mm off, rms 0.76 mm against 0.74 mm printed.
    diff1 = np.abs(np.array(t[1]["expected"]) - t[1]["printed_expected"])
    assert 0.03 < diff1.max() < 0.06
    assert t[1]["rms_expected"] == pytest.approx(0.76, abs=0.005)


def test_table2_expected_improvement_is_the_fitted_readings():
    t = table2_and_3()
    for e in (2, 3):
        for name, s in t[e]["sets"].items():
            ours, printed = np.array(s["expected"]), np.array(s["printed_expected"])
            bound = np.array(s["expected_rounding_bound"]) + PRINT_ROUNDING_MM
            for row, a, b, tol in zip(t[e]["rows"], ours, printed, bound):
                if (e, name, row) in SIGN_TYPOS:
                    assert abs(a + b) <= tol and abs(a - b) > 2 * tol
                elif (e, name, row) in NOT_REPRODUCED:
                    assert 0.01 < abs(a - b) < 0.03
                else:
                    assert abs(a - b) <= tol, (e, name, row, a, b)
            # the "Average" row is the rms residual after calibration
            assert s["rms_after"] == pytest.approx(s["printed_average"], abs=0.01)
        assert t[e]["rms_measured"] == pytest.approx(t[e]["printed_average_measured"], abs=0.005)


def test_table3_estimates():
    sets = table2_and_3()[2]["sets"]
    for name in ("all", "rho", "L"):
        s = sets[name]
        diff = np.abs(np.array(s["estimate"]) - s["printed_estimate"])
        assert np.all(diff <= np.array(s["estimate_rounding_bound"]) + PRINT_ROUNDING_MM)
    # the reduced sets are well conditioned: within 0.01 mm of the print
    for name in ("rho", "L"):
        assert np.allclose(sets[name]["estimate"], sets[name]["printed_estimate"], atol=0.01)
    # the full set is not: 0.3 mm apart, inside the 0.49 mm that the data's rounding allows
    assert np.max(np.abs(np.array(sets["all"]["estimate"]) - sets["all"]["printed_estimate"])) > 0.1


def test_section_3_4_figure_disagrees_by_a_factor_ten():
    s = section_3_4()
    assert s["alpha_1_deg"] == pytest.approx(11.15, abs=0.01)
    assert s["alpha_2_deg"] == pytest.approx(-18.80, abs=0.01)
    # sigma = 0.01 mm gives 0.73 mm, not the printed 0.07 mm; 0.07 mm needs sigma = 0.001 mm
    assert s["rms_std_mm"] == pytest.approx(0.726, abs=0.002)
    assert s["sigma_giving_printed_std_mm"] == pytest.approx(0.001, rel=0.05)
