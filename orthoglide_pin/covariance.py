"""Covariance of the identified parameters under gauge noise, eqs. (12)-(14).

Each gauge is read at Zero and at its leg's Max and Min postures, each reading with
independent noise of standard deviation ``sigma``. A reading of eq. (11) is a difference
with the shared Zero reading, so the two readings of one gauge (``xy+`` and ``xy-``) are
correlated: their covariance is ``sigma^2`` and each variance ``2 sigma^2`` (eq. 14).
"""

from __future__ import annotations

import numpy as np

from .errors import OrthoglideError
from .gauges import READINGS


def reading_noise_covariance(sigma: float = 1.0) -> np.ndarray:
    """``E(ds ds^T)`` of eq. (14), built from the reading names (12 x 12).

    Two readings share a Zero reading when they are taken by the same gauge (same
    direction and leg, opposite posture).
    """
    check_sigma(sigma)
    n = len(READINGS)
    E = np.zeros((n, n))
    for i, a in enumerate(READINGS):
        for j, b in enumerate(READINGS):
            if a == b:
                E[i, j] = 2.0
            elif a[:2] == b[:2]:
                E[i, j] = 1.0
    return sigma * sigma * E


def check_sigma(sigma: float) -> None:
    if not (isinstance(sigma, (int, float)) and np.isfinite(sigma) and sigma > 0):
        raise OrthoglideError(f"sigma must be a positive finite number, got {sigma!r}")


def least_squares_covariance(jacobian: np.ndarray, sigma: float) -> np.ndarray:
    """Eq. (12): covariance of the ordinary least-squares (pseudoinverse) estimate.

    .. math:: V = (J^T J)^{-1} J^T E(\\Delta s \\Delta s^T) J (J^T J)^{-1}
    """
    P = np.linalg.pinv(np.asarray(jacobian))
    return P @ reading_noise_covariance(sigma) @ P.T


def gls_covariance(jacobian: np.ndarray, sigma: float) -> np.ndarray:
    """Covariance of the generalised least-squares estimate, ``(J^T E^-1 J)^-1``.

    GLS weighs the readings by the inverse noise covariance; it is the best linear
    unbiased estimator, so its covariance is never larger than eq. (12)'s.
    """
    J = np.asarray(jacobian)
    E = reading_noise_covariance(sigma)
    return np.linalg.inv(J.T @ np.linalg.solve(E, J))


def sample_reading_noise(rng: np.random.Generator, sigma: float, n_samples: int) -> np.ndarray:
    """Simulated reading errors (n_samples x 12): raw gauge noise, minus the Zero reading's."""
    check_sigma(sigma)
    raw_zero = rng.normal(0.0, sigma, (n_samples, len(READINGS)))
    raw_posture = rng.normal(0.0, sigma, (n_samples, len(READINGS)))
    # Both readings of one gauge subtract that gauge's single Zero reading.
    gauge = {name[:2]: k for k, name in enumerate(READINGS) if name.endswith("+")}
    zero = raw_zero[:, [gauge[name[:2]] for name in READINGS]]
    return raw_posture - zero
