"""Covariances of the estimates checked by a second formulation and by simulation.

The raw gauge noise is built here from the reading names alone: reading ``<d><l><s>`` is
gauge ``<d><l>`` at posture ``<s>`` minus the same gauge at Zero, each raw reading with its
own independent noise (18 raw readings: 6 gauges at Zero, Max and Min).
"""

import numpy as np
import pytest
import scipy.linalg

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import READINGS, Crossing, ExperimentDesign, Observation, two_gauge_design
from orthoglide_pin.study.covariance import gls_covariance, least_squares_covariance, reading_noise_covariance, sample_reading_noise
from orthoglide_pin.study.sensitivity import ReadingSensitivity, analytic_jacobian

from .utils import random_six_parameters

SIGMA = 1e-5  # 0.01 mm


def raw_reading_matrix() -> np.ndarray:
    """C (12 x 18) with readings = C @ raw, from the reading names."""
    gauges = sorted({name[:2] for name in READINGS})
    raw = [(g, p) for g in gauges for p in ("0", "+", "-")]
    C = np.zeros((len(READINGS), len(raw)))
    for i, name in enumerate(READINGS):
        C[i, raw.index((name[:2], name[2]))] = 1.0
        C[i, raw.index((name[:2], "0"))] = -1.0
    return C


@pytest.fixture(scope="module", params=["eq11", "away_from_nominal"])
def jacobian(request):
    if request.param == "eq11":
        return analytic_jacobian(PROTOTYPE)
    return ReadingSensitivity(random_six_parameters(np.random.default_rng(4))).jacobian("all")


def test_gls_covariance_is_ordinary_least_squares_of_whitened_readings(jacobian):
    C = raw_reading_matrix()
    E = SIGMA**2 * C @ C.T
    W = scipy.linalg.cholesky(E, lower=True)
    P = np.linalg.pinv(scipy.linalg.solve_triangular(W, jacobian, lower=True))  # whitened OLS
    np.testing.assert_allclose(gls_covariance(jacobian, SIGMA), P @ P.T, rtol=1e-9)
    # eq. (12) by its definition: the pseudoinverse's covariance under E
    Q = np.linalg.pinv(jacobian)
    np.testing.assert_allclose(least_squares_covariance(jacobian, SIGMA), Q @ E @ Q.T, rtol=1e-9)


def test_gls_is_the_best_linear_unbiased_estimator(jacobian, rng):
    # Gauss-Markov: any K with K J = I has covariance K E K^T >= the GLS one (Loewner order)
    C = raw_reading_matrix()
    E = SIGMA**2 * C @ C.T
    V = gls_covariance(jacobian, SIGMA)
    null = scipy.linalg.null_space(jacobian.T).T  # rows orthogonal to the columns of J
    for _ in range(5):
        K = np.linalg.pinv(jacobian) + rng.normal(size=(6, null.shape[0])) @ null
        np.testing.assert_allclose(K @ jacobian, np.eye(6), atol=1e-9)
        assert np.min(np.linalg.eigvalsh(K @ E @ K.T - V)) > -1e-9 * np.max(np.abs(V))
    # and the bound is attained by the GLS estimator itself
    K_gls = V @ jacobian.T @ np.linalg.inv(E)
    np.testing.assert_allclose(K_gls @ E @ K_gls.T, V, rtol=1e-8)


def test_simulated_gls_estimates_have_the_gls_covariance(rng):
    J = analytic_jacobian(PROTOTYPE)
    C = raw_reading_matrix()
    n = 4000
    noise = rng.normal(0.0, SIGMA, (n, C.shape[1])) @ C.T
    W = scipy.linalg.cholesky(C @ C.T, lower=True)
    Jw = scipy.linalg.solve_triangular(W, J, lower=True)
    estimates = np.linalg.lstsq(Jw, scipy.linalg.solve_triangular(W, noise.T, lower=True), rcond=None)[0].T
    measured = estimates.std(axis=0, ddof=1)
    predicted = np.sqrt(np.diag(gls_covariance(J, SIGMA)))
    # relative standard error of a sample std: 1 / sqrt(2 (n - 1)) = 1.1 %; allow 5 of them
    np.testing.assert_allclose(measured, predicted, rtol=5 / np.sqrt(2 * (n - 1)))


def test_the_default_is_the_paper_design_at_unit_sigma():
    C = raw_reading_matrix()
    np.testing.assert_array_equal(reading_noise_covariance(), C @ C.T)


def test_covariances_follow_the_given_design(rng):
    # Fig. 4a's two-gauge design: six observations, each the difference of two raw
    # readings that no other observation shares: covariance 2 sigma^2 I, by hand
    design = two_gauge_design(PROTOTYPE)
    sigma = 0.5
    np.testing.assert_array_equal(reading_noise_covariance(sigma, design), 2 * sigma**2 * np.eye(6))
    J = rng.normal(size=(6, 3))
    P = np.linalg.pinv(J)
    np.testing.assert_allclose(least_squares_covariance(J, sigma, design), 2 * sigma**2 * P @ P.T, rtol=1e-12)
    np.testing.assert_allclose(gls_covariance(J, sigma, design), 2 * sigma**2 * np.linalg.inv(J.T @ J), rtol=1e-12)
    assert sample_reading_noise(rng, sigma, 3, design).shape == (3, 6)


def test_sampled_raw_noise_has_zero_mean_and_sigma(rng):
    # one observation that is a single raw reading (no difference to cancel a bias)
    single = ExperimentDesign((Observation("xy@+50 absolute", ((Crossing(1, 0, 0.05), 1.0),)),))
    n, sigma = 20000, 0.5
    noise = sample_reading_noise(rng, sigma, n, single)
    assert noise.shape == (n, 1)
    # standard error of the mean sigma / sqrt(n) = 0.0035; of the std ~ sigma / sqrt(2n) = 0.0025
    assert abs(noise.mean()) < 5 * sigma / np.sqrt(n)
    assert noise.std(ddof=1) == pytest.approx(sigma, abs=5 * sigma / np.sqrt(2 * n))
