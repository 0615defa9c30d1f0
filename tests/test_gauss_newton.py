"""The nonlinear fit's Gauss-Newton against scipy's least_squares and an independent optimality check.

The reference is the previous path, ``least_squares(method="lm")`` (``method="lm"``) on the
same machine. Its stopping test (a relative decrease of the cost below ``ftol``) ends the
paper's fits up to 7e-11 m (7e-8 mm) short of the optimum even at ``tolerance=1e-15`` (3e-9 m
without a machine): one Gauss-Newton step from its answer is that long. The estimates are therefore compared to within that step
(measured at scipy's answer, plus 1e-12 m), and the new path is held to the tight bound by
an independent check: one Gauss-Newton step at its estimate, with the readings and the
Jacobian of freshly built models (no machine moved in place, no closures reused), is below
1e-12 m (1e-9 mm).
"""

import numpy as np
import pytest
import scipy.optimize

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import full_model_readings
from orthoglide_pin.machine.machine import Machine
from orthoglide_pin.study.calibration_example import PARAMETER_SETS, example_truth
from orthoglide_pin.study.covariance import sample_reading_noise
from orthoglide_pin.study.gauss_newton import GaussNewtonError, gauss_newton
from orthoglide_pin.study.identification import identify_nonlinear
from orthoglide_pin.study.measurement_model import MeasurementModel
from orthoglide_pin.study.paper_data import experiment_readings
from orthoglide_pin.study.sensitivity import ReadingSensitivity, resolve_parameters

#: The paper's fits: experiment, parameter set.
PAPER_FITS = [(e, spec) for e in (2, 3) for spec in ("all", "rho", "L")]


def exact_step(readings: np.ndarray, names, geometry) -> float:
    """Length of one Gauss-Newton step at ``geometry`` [m or rad], from fresh models."""
    r = full_model_readings(geometry).readings - readings
    J = ReadingSensitivity(geometry).jacobian(resolve_parameters(names))
    return float(np.linalg.norm(np.linalg.lstsq(J, r, rcond=None)[0]))


def estimates(result) -> np.ndarray:
    return np.array(list(result.parameters.values()))


def check_against_scipy(readings, names, start, machine):
    new = identify_nonlinear(readings, names, start=start, tolerance=1e-12, machine=machine, method="gauss-newton")
    old = identify_nonlinear(readings, names, start=start, tolerance=1e-15, machine=machine, method="lm")
    assert exact_step(readings, names, new.geometry) < 1e-12
    # scipy's answer is off the optimum by about the step at it (see the module docstring)
    allowed = 1e-12 + 2.0 * exact_step(readings, names, old.geometry)
    assert np.max(np.abs(estimates(new) - estimates(old))) < allowed
    assert allowed < 2e-10  # and that is far below any printed digit (1e-7 mm)
    np.testing.assert_allclose(new.residuals_before, old.residuals_before, rtol=0, atol=1e-15)
    np.testing.assert_allclose(new.residuals_after, old.residuals_after, rtol=0, atol=1e-12)
    # the reported Jacobian is the one at the estimate
    expected = ReadingSensitivity(new.geometry).jacobian(resolve_parameters(names))
    np.testing.assert_allclose(new.jacobian, expected, rtol=0, atol=1e-12)
    # scipy's too (least_squares' own evaluation at its answer)
    np.testing.assert_allclose(old.jacobian, ReadingSensitivity(old.geometry).jacobian(resolve_parameters(names)), rtol=0, atol=1e-12)
    return new


@pytest.fixture(scope="module")
def machine():
    return Machine(PROTOTYPE)


@pytest.mark.parametrize("experiment, spec", PAPER_FITS)
def test_paper_fits_match_scipy(machine, experiment, spec):
    # six-parameter fits: the PSS fit warm-starts the full model's, which then needs one step
    result = check_against_scipy(experiment_readings(experiment) * 1e-3, spec, PROTOTYPE.nominal(), machine)
    assert result.iterations <= 2


@pytest.mark.parametrize("sigma_mm", [0.0, 0.01])
@pytest.mark.parametrize("label", list(PARAMETER_SETS))
def test_example_fits_match_scipy(machine, sigma_mm, label):
    # the built-in example: a machine with actuator tilts, six or twelve parameters
    truth = example_truth(PROTOTYPE)
    noise = sample_reading_noise(np.random.default_rng(0), 1.0, 1)[0]
    readings = full_model_readings(truth).readings + sigma_mm * 1e-3 * noise
    check_against_scipy(readings, PARAMETER_SETS[label], truth.nominal(), machine)


def test_fits_from_another_start_on_the_same_machine_start_there(machine):
    # the machine keeps the start points of its fits: a fit from another start must not reuse them
    readings = experiment_readings(2) * 1e-3
    nominal = PROTOTYPE.nominal()
    other = nominal.with_parameter("axis_tilt_x_a", 1e-3)
    for start in (nominal, other, nominal):
        result = identify_nonlinear(readings, "all", start=start, tolerance=1e-12, machine=machine, method="gauss-newton")
        np.testing.assert_allclose(result.residuals_before, readings - full_model_readings(start).readings, rtol=0, atol=1e-15)
        assert exact_step(readings, "all", result.geometry) < 1e-12


def test_machine_jacobian_is_that_of_its_current_geometry(machine):
    # the Jacobian reuses the closures of the readings at the same geometry, and only those
    measurement = MeasurementModel()
    names = PARAMETER_SETS["six + actuator tilts"]
    truth = example_truth(PROTOTYPE)
    for geometry in (truth, truth.nominal(), truth):
        measurement.readings(truth.nominal(), machine)  # closures of another geometry first
        measurement.readings(geometry, machine)
        expected = ReadingSensitivity(geometry).jacobian(names)
        np.testing.assert_allclose(measurement.jacobian(geometry, names, machine), expected, rtol=0, atol=1e-14)


def test_gauss_newton_on_a_curve_fit_matches_scipy():
    # a nonlinear problem with a non-zero residual, independent of the machine
    t = np.linspace(0.0, 2.0, 15)
    y = 1.5 * np.exp(-0.8 * t) + 0.2 * np.sin(3.0 * t)

    def residual(x):
        return x[0] * np.exp(-x[1] * t) + x[2] - y

    def jacobian(x):
        e = np.exp(-x[1] * t)
        return np.column_stack([e, -x[0] * t * e, np.ones_like(t)])

    x0 = np.array([1.0, 0.5, 0.0])
    result = gauss_newton(residual, jacobian, x0, residual(x0), jacobian(x0), tolerance=1e-15)
    reference = scipy.optimize.least_squares(residual, x0, jac=jacobian, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)

    def step(x):  # one Gauss-Newton step at x: its distance to the optimum, about
        return np.linalg.norm(np.linalg.lstsq(jacobian(x), residual(x), rcond=None)[0])

    assert step(result.x) < 1e-12 and np.linalg.norm(jacobian(result.x).T @ residual(result.x)) < 1e-13
    assert 1e-9 < step(reference.x) < 1e-6  # scipy's stopping test leaves more here (4e-8)
    assert np.max(np.abs(result.x - reference.x)) < 2.0 * step(reference.x)
    np.testing.assert_allclose(result.jacobian, jacobian(result.x), rtol=0, atol=1e-15)  # at the answer
    # and a wrong Jacobian does not pass for a right one: it fails or lands elsewhere
    try:
        wrong = gauss_newton(residual, lambda x: -jacobian(x), x0, residual(x0), -jacobian(x0), tolerance=1e-15)
    except GaussNewtonError:
        return
    assert np.max(np.abs(wrong.x - reference.x)) > 1e-6
