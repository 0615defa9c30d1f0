import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.errors import OrthoglideError
from orthoglide_pin.machine.gauges import READINGS, full_model_readings
from orthoglide_pin.study.covariance import (
    gls_covariance,
    least_squares_covariance,
    reading_noise_covariance,
    sample_reading_noise,
)
from orthoglide_pin.study.identifiability import analyse, observability_indices, scale_to_boundary_units
from orthoglide_pin.study.identification import IdentifiabilityError, identify_linear, identify_nonlinear
from orthoglide_pin.study.sensitivity import ReadingSensitivity, analytic_jacobian

from .utils import random_six_parameters


def test_noise_covariance_is_eq14():
    G = np.array([[2, 0, 1, 0], [0, 2, 0, 1], [1, 0, 2, 0], [0, 1, 0, 2]])
    expected = np.kron(np.eye(3), G)
    np.testing.assert_array_equal(reading_noise_covariance(1.0), expected)
    np.testing.assert_allclose(reading_noise_covariance(0.5), 0.25 * expected)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(OrthoglideError, match="sigma"):
            reading_noise_covariance(bad)


def test_simulated_noise_has_the_eq14_covariance(rng):
    noise = sample_reading_noise(rng, 1.0, 40000)
    sample = np.cov(noise, rowvar=False)
    # entries of a sample covariance with N samples: std ~ sqrt(2/N) * 2 = 0.014
    np.testing.assert_allclose(sample, reading_noise_covariance(1.0), atol=0.07)


def test_monte_carlo_covariance_matches_eq12(rng):
    J = analytic_jacobian(PROTOTYPE)
    sigma = 1e-5  # 0.01 mm
    n = 4000
    truth = full_model_readings(PROTOTYPE).readings
    noise = sample_reading_noise(rng, sigma, n)
    P = np.linalg.pinv(J)
    estimates = (truth + noise) @ P.T
    predicted = np.sqrt(np.diag(least_squares_covariance(J, sigma)))
    measured = estimates.std(axis=0, ddof=1)
    # relative standard error of a sample std: 1 / sqrt(2 (n - 1)) = 1.1 %; allow 5 of them
    np.testing.assert_allclose(measured, predicted, rtol=5 / np.sqrt(2 * (n - 1)))
    # GLS is never worse than ordinary least squares
    assert np.all(np.diag(gls_covariance(J, sigma)) <= np.diag(least_squares_covariance(J, sigma)) * (1 + 1e-12))


def test_nonlinear_identification_recovers_the_truth_from_noise_free_readings(rng):
    truth = random_six_parameters(rng, 0.002)
    readings = full_model_readings(truth).readings
    for model in ("full", "pss"):
        result = identify_nonlinear(readings, "all", model=model)
        estimated = np.array(list(result.parameters.values()))
        expected = np.array([*truth.drho, *truth.dL])
        assert np.max(np.abs(estimated - expected)) < 1e-9  # 1e-6 mm
        assert result.rms_after < 1e-12 < result.rms_before


def test_linear_identification_is_within_its_linearisation_error(rng):
    truth = random_six_parameters(rng, 0.001)
    readings = full_model_readings(truth).readings
    result = identify_linear(readings, analytic_jacobian(PROTOTYPE), "all")
    estimated = np.array(list(result.parameters.values()))
    expected = np.array([*truth.drho, *truth.dL])
    # The error predicted from the readings' own second-order part: the fit returns
    # J^+ f(1) = theta + J^+ (f(1) - J theta), with f(t) the readings at t * theta. With
    # f(t) = t J theta + t^2 f''/2 + O(t^3), f(1) - J theta = 2 (f(1) - 2 f(1/2)) + O(t^3).
    J = analytic_jacobian(PROTOTYPE)
    half = full_model_readings(PROTOTYPE.replace(drho=tuple(0.5 * expected[:3]), dL=tuple(0.5 * expected[3:]))).readings
    predicted_error = np.linalg.pinv(J) @ (2.0 * (readings - 2.0 * half))
    error = estimated - expected
    assert np.max(np.abs(error)) > 1e-7  # it is a linearisation: not exact
    # the error is the predicted second-order one, to third-order terms (relative size
    # ~|theta| / L; 0.1-0.6 % of the error for draws of 1 mm)
    np.testing.assert_allclose(error, predicted_error, rtol=0, atol=0.02 * np.max(np.abs(error)))


def test_unidentifiable_sets_say_which_combination():
    readings = np.zeros(12)
    # 30 parameters from 12 readings: at least 18 null directions, named in the message
    with pytest.raises(IdentifiabilityError, match=r"rank 12 < 30; unidentifiable combination\(s\): .*axis_tilt"):
        identify_nonlinear(readings, "extended")
    # the six from the six differences of Table 1: drho + dL (all legs alike) is invisible
    from orthoglide_pin.study.paper_data import difference_matrix

    with pytest.raises(IdentifiabilityError, match=r"0.409 drho_x \+0.409 drho_y \+0.409 drho_z \+0.407 dL_x"):
        identify_linear(np.zeros(6), analytic_jacobian(PROTOTYPE), "all", combine=difference_matrix())


def test_identification_rejects_bad_readings():
    with pytest.raises(OrthoglideError, match="non-finite"):
        identify_linear(np.full(12, np.nan), analytic_jacobian(PROTOTYPE))
    with pytest.raises(OrthoglideError, match="expected 12"):
        identify_linear(np.zeros(11), analytic_jacobian(PROTOTYPE))


def test_observability_indices_on_hand_computed_cases():
    s = np.array([4.0, 2.0, 1.0])
    o = observability_indices(s, n_rows=4)
    assert o["O1"] == pytest.approx(2.0 / 2.0)  # (4 * 2 * 1)^(1/3) / sqrt(4)
    assert o["O2"] == pytest.approx(0.25)
    assert o["O3"] == pytest.approx(1.0)
    assert o["O4"] == pytest.approx(0.25)
    J = np.diag([3.0, 1.0])
    info = analyse(np.vstack([J, np.zeros((2, 2))]), ("a", "b"))
    assert info.rank == 2 and info.condition_number == pytest.approx(3.0)
    assert info.condition_number_normalised == pytest.approx(1.0)
    deficient = analyse(np.array([[1.0, 2.0], [2.0, 4.0]]), ("a", "b"))
    assert deficient.rank == 1 and deficient.condition_number == np.inf
    np.testing.assert_allclose(np.abs(deficient.unidentifiable_directions[0]), np.array([2, 1]) / np.sqrt(5))


def test_identifiability_of_the_paper_sets():
    S = ReadingSensitivity(PROTOTYPE)
    from orthoglide_pin.machine.geometry import PARAMETERS
    from orthoglide_pin.study.sensitivity import resolve_parameters

    for spec, rank in (("all", 6), ("rho", 3), ("L", 3), ("extended", 12)):
        names = resolve_parameters(spec)
        info = analyse(scale_to_boundary_units(S.jacobian(names), names), names)
        assert info.rank == rank
        assert len(info.base_parameters) == rank
        assert info.unidentifiable_directions.shape == (len(names) - rank, len(names))
    assert len(PARAMETERS) == 30


def test_readings_are_in_eq11_order_for_the_covariance():
    # by hand from the names: two readings share a raw reading (the Zero reading of one
    # gauge) exactly when they name the same gauge, direction and leg: covariance sigma^2;
    # each reading is a difference of two raw readings: variance 2 sigma^2
    E = reading_noise_covariance(1.0)
    assert E.shape == (len(READINGS), len(READINGS))
    for i, a in enumerate(READINGS):
        for j, b in enumerate(READINGS):
            assert E[i, j] == (2.0 if i == j else 1.0 if a[:2] == b[:2] else 0.0), (a, b)
