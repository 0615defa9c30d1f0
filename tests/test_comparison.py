import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.geometry import ERROR_PARAMETERS
from orthoglide_pin.study.comparison import beyond_assumptions, discrepancy, six_parameter_agreement, workspace_samples


def test_six_parameters_full_model_equals_pss_to_solver_precision():
    d = six_parameter_agreement(samples=6, seed=3, grid=3)
    assert d.postures == 7 * (27 + 7)
    assert d.max_tcp_difference_m < 1e-12  # 1e-9 mm
    assert d.max_orientation_error_rad < 1e-12
    assert d.max_closure_residual_m < 1e-12
    assert d.max_reading_difference_m < 1e-12


def test_workspace_samples_cover_the_actuator_box():
    s = workspace_samples(PROTOTYPE, grid=3)
    assert s.shape == (34, 3)
    assert s.min() == pytest.approx(PROTOTYPE.L + PROTOTYPE.rho_min)
    assert s.max() == pytest.approx(PROTOTYPE.L + PROTOTYPE.rho_max)


@pytest.mark.parametrize("name", ERROR_PARAMETERS)
def test_every_error_parameter_moves_the_full_model_off_the_pss_prediction_linearly(name):
    small, double = beyond_assumptions(parameters=(name,), magnitudes={"mm": (0.05, 0.1), "deg": (0.05, 0.1)}, grid=2)
    a, b = small.discrepancy, double.discrepancy
    assert a.max_tcp_difference_m > 1e-7  # visible: > 1e-4 mm at 0.05 mm / 0.05 deg
    # first order: doubling the error doubles the TCP discrepancy (to 2 %)
    assert b.max_tcp_difference_m / a.max_tcp_difference_m == pytest.approx(2.0, rel=0.02)
    assert b.max_reading_difference_m / a.max_reading_difference_m == pytest.approx(2.0, rel=0.02)


def test_actuator_tilt_breaks_the_assembly_and_an_axis_offset_does_not():
    tilt = discrepancy(PROTOTYPE.with_parameter("axis_tilt_x_a", np.radians(0.1)), grid=2, pss_geometry=PROTOTYPE)
    offset = discrepancy(PROTOTYPE.with_parameter("axis_offset_y_b", 1e-4), grid=2, pss_geometry=PROTOTYPE)
    assert tilt.max_closure_residual_m > 1e-6 and tilt.max_orientation_error_rad > 1e-4
    # a shifted axis keeps every assumption but the common intersection: the loops still close
    assert offset.max_closure_residual_m < 1e-12 and offset.max_orientation_error_rad < 1e-12
    assert offset.max_tcp_difference_m > 1e-5
