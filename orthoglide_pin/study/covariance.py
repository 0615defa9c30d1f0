"""Covariance of the identified parameters under gauge noise, eqs. (12)-(14).

Every raw gauge reading (one gauge at one posture) carries independent noise of standard
deviation ``sigma``. A reading of eq. (11) is a difference with the same gauge's Zero
reading, so the two readings of one gauge (``xy+`` and ``xy-``) are correlated: their
covariance is ``sigma^2`` and each variance ``2 sigma^2`` (eq. 14). In general the
observations are ``C @ raw`` and their covariance ``sigma^2 C C^T``
(:meth:`~orthoglide_pin.machine.gauges.ExperimentDesign.noise_covariance`).

Designs default to the paper's twelve readings (built for the prototype's limits; only
which raw readings are shared matters here, not the strokes).
"""

from __future__ import annotations

import numpy as np

from ..errors import OrthoglideError
from ..machine.gauges import ExperimentDesign, paper_design
from ..machine.geometry import PROTOTYPE


def check_sigma(sigma: float) -> None:
    """Raise unless ``sigma`` is a positive finite number."""
    if not (isinstance(sigma, (int, float)) and not isinstance(sigma, bool) and np.isfinite(sigma) and sigma > 0):
        raise OrthoglideError(f"sigma must be a positive finite number, got {sigma!r}")


#: Gauge noise std accepted at the boundary [mm]: from 1 nm to 1 mm. Outside, the
#: numbers lose their meaning (a 1e300 mm std overflows, a 1e-300 mm one underflows the
#: noise covariance to a singular matrix) long before they lose their physics.
SIGMA_RANGE_MM = (1e-6, 1.0)


def check_sigma_mm(sigma_mm: float, option: str = "sigma") -> None:
    """Raise unless ``sigma_mm`` is a gauge noise std [mm] in :data:`SIGMA_RANGE_MM`."""
    check_sigma(sigma_mm)
    low, high = SIGMA_RANGE_MM
    if not low <= sigma_mm <= high:
        raise OrthoglideError(f"{option} = {sigma_mm:g} mm is outside the gauge noise range [{low:g}, {high:g}] mm")


def _design(design: ExperimentDesign | None) -> ExperimentDesign:
    return design if design is not None else paper_design(PROTOTYPE)


def reading_noise_covariance(sigma: float = 1.0, design: ExperimentDesign | None = None) -> np.ndarray:
    """``E(ds ds^T)``: eq. (14) for the paper's design."""
    check_sigma(sigma)
    return _design(design).noise_covariance(sigma)


def least_squares_covariance(jacobian: np.ndarray, sigma: float, design: ExperimentDesign | None = None) -> np.ndarray:
    """Eq. (12): covariance of the ordinary least-squares (pseudoinverse) estimate.

    .. math:: V = (J^T J)^{-1} J^T E(\\Delta s \\Delta s^T) J (J^T J)^{-1}
    """
    P = np.linalg.pinv(np.asarray(jacobian))
    return P @ reading_noise_covariance(sigma, design) @ P.T


def gls_covariance(jacobian: np.ndarray, sigma: float, design: ExperimentDesign | None = None) -> np.ndarray:
    """Covariance of the generalised least-squares estimate, ``(J^T E^-1 J)^-1``.

    GLS weighs the readings by the inverse noise covariance; it is the best linear
    unbiased estimator, so its covariance is never larger than eq. (12)'s.
    """
    J = np.asarray(jacobian)
    E = reading_noise_covariance(sigma, design)
    return np.linalg.inv(J.T @ np.linalg.solve(E, J))


def sample_reading_noise(rng: np.random.Generator, sigma: float, n_samples: int, design: ExperimentDesign | None = None) -> np.ndarray:
    """Simulated observation errors (n_samples x observations) from independent raw-reading noise."""
    check_sigma(sigma)
    design = _design(design)
    raw = rng.normal(0.0, sigma, (n_samples, len(design.crossings)))
    return raw @ design.combination.T
