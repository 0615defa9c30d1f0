"""Batched PSS readings and the stacked Gauss-Newton against the one-machine, one-trial paths."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, GeometryError, OrthoglideError
from orthoglide_pin.machine.gauges import full_model_readings, paper_design, pss_readings, pss_readings_jacobian, stroke_design
from orthoglide_pin.machine.pss_batch import pss_readings_batch
from orthoglide_pin.study.batch_identification import identify_pss_batch
from orthoglide_pin.study.covariance import sample_reading_noise
from orthoglide_pin.study.identification import IdentifiabilityError, identify_nonlinear
from orthoglide_pin.study.paper_data import difference_matrix

DESIGNS = {"paper": paper_design(PROTOTYPE), "strokes": stroke_design(PROTOTYPE, (0.04, -0.07))}


def _geometry(theta: np.ndarray, base=PROTOTYPE):
    return base.replace(drho=tuple(theta[:3]), dL=tuple(theta[3:]))


@pytest.mark.parametrize("design", DESIGNS.values(), ids=DESIGNS.keys())
def test_batched_pss_readings_equal_one_machine_at_a_time(rng, design):
    theta = rng.uniform(-5e-3, 5e-3, (25, 6))
    readings, jacobian = pss_readings_batch(theta, PROTOTYPE, design, with_jacobian=True)
    assert readings.shape == (25, len(design.observations)) and jacobian.shape == (25, len(design.observations), 6)
    for k in range(theta.shape[0]):
        g = _geometry(theta[k])
        np.testing.assert_allclose(readings[k], pss_readings(g, design), rtol=0, atol=1e-15)  # m: 1e-12 mm
        np.testing.assert_allclose(jacobian[k], pss_readings_jacobian(g, design), rtol=0, atol=1e-13)
    np.testing.assert_array_equal(pss_readings_batch(theta, PROTOTYPE, design), readings)


def _noisy_trials(rng, n: int, sigma: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    truths = rng.uniform(-1e-3, 1e-3, (n, 6))
    clean = np.array([full_model_readings(_geometry(t)).readings for t in truths])
    return truths, clean + (sample_reading_noise(rng, sigma, n) if sigma > 0.0 else 0.0)


def _gauss_newton_one_trial(readings: np.ndarray, iterations: int = 60) -> np.ndarray:
    """The one-at-a-time path: Geometry, PSSModel and numpy's SVD least squares per step."""
    theta = np.zeros(6)
    for _ in range(iterations):
        g = _geometry(theta)
        theta = theta - np.linalg.lstsq(pss_readings_jacobian(g), pss_readings(g) - readings, rcond=None)[0]
    return theta


def test_batched_gauss_newton_equals_one_trial_at_a_time(rng):
    _, readings = _noisy_trials(rng, 12)
    batch = identify_pss_batch(readings, "all", start=PROTOTYPE, tolerance=1e-12)
    one_at_a_time = np.array([_gauss_newton_one_trial(y) for y in readings])
    # Estimates equal to 1e-9 mm.
    np.testing.assert_allclose(batch.parameters * 1e3, one_at_a_time * 1e3, rtol=0, atol=1e-9)
    # The least-squares optimum: zero gradient (to rounding) at every batched estimate.
    for theta, y, after in zip(batch.parameters, readings, batch.residuals_after):
        g = _geometry(theta)
        np.testing.assert_allclose(after, y - pss_readings(g), rtol=0, atol=1e-15)
        assert np.linalg.norm(pss_readings_jacobian(g).T @ after) < 1e-15


def test_batched_gauss_newton_agrees_with_scipy_least_squares_to_its_tolerance(rng):
    # Today's path, one scipy least_squares (Levenberg-Marquardt) per trial, stops on its
    # ftol test about 1e-6 mm short of the optimum (the smallest singular value of the
    # reading Jacobian is 0.016: Gauss-Newton converges linearly here).
    _, readings = _noisy_trials(rng, 6)
    batch = identify_pss_batch(readings, "all", start=PROTOTYPE, tolerance=1e-12)
    for y, theta in zip(readings, batch.parameters):
        fit = identify_nonlinear(y, "all", start=PROTOTYPE, model="pss", tolerance=1e-12)
        np.testing.assert_allclose(np.array(list(fit.parameters.values())) * 1e3, theta * 1e3, rtol=0, atol=1e-5)


def test_a_trial_does_not_depend_on_its_batch(rng):
    _, readings = _noisy_trials(rng, 9)
    whole = identify_pss_batch(readings, "all", start=PROTOTYPE, tolerance=1e-12)
    pieces = [identify_pss_batch(readings[s], "all", start=PROTOTYPE, tolerance=1e-12) for s in (slice(0, 1), slice(1, 5), slice(5, 9))]
    np.testing.assert_array_equal(np.vstack([p.parameters for p in pieces]), whole.parameters)
    np.testing.assert_array_equal(np.concatenate([p.iterations for p in pieces]), whole.iterations)


def test_subsets_and_combinations_of_readings(rng):
    truths, readings = _noisy_trials(rng, 4, sigma=0.0)
    # Noise-free readings of six-parameter machines: the fit finds the truth (the full
    # model equals the PSS model for the six parameters).
    fit = identify_pss_batch(readings, "all", start=PROTOTYPE, tolerance=1e-12)
    np.testing.assert_allclose(fit.parameters, truths, rtol=0, atol=1e-11)
    only_rho = truths.copy()
    only_rho[:, 3:] = 0.0
    y = pss_readings_batch(only_rho, PROTOTYPE, paper_design(PROTOTYPE))
    fit = identify_pss_batch(y, "rho", start=PROTOTYPE, tolerance=1e-12)
    np.testing.assert_allclose(fit.parameters, only_rho[:, :3], rtol=0, atol=1e-12)
    S = difference_matrix()  # the six differences of Table 1: they identify {drho}
    fit = identify_pss_batch(y @ S.T, "rho", start=PROTOTYPE, combine=S, tolerance=1e-12)
    np.testing.assert_allclose(fit.parameters, only_rho[:, :3], rtol=0, atol=1e-11)
    with pytest.raises(IdentifiabilityError):
        identify_pss_batch(y @ S.T, "all", start=PROTOTYPE, combine=S)


def test_bad_input_is_refused_with_a_clear_error():
    design = paper_design(PROTOTYPE)
    with pytest.raises(GeometryError, match="shape"):
        pss_readings_batch(np.zeros(6), PROTOTYPE, design)
    with pytest.raises(GeometryError, match="row"):
        pss_readings_batch(np.array([[0.0] * 5 + [np.nan]]), PROTOTYPE, design)
    with pytest.raises(OrthoglideError, match="non-finite"):
        identify_pss_batch(np.full((2, 12), np.nan))
    with pytest.raises(OrthoglideError, match="shape"):
        identify_pss_batch(np.zeros((2, 11)))
    with pytest.raises(OrthoglideError, match="only the six"):
        identify_pss_batch(np.zeros((2, 12)), ("drho_x", "axis_tilt_x_a"))
