"""Uncertainty of identified parameters: covariance, std, correlation, identifiable combinations.

The identification is an ordinary least-squares fit; for observation noise of covariance
``E`` (eq. 14 for the paper's design: raw gauge readings with independent noise of std
``sigma``, the readings differences of them) the estimate's covariance is eq. (12),

.. math:: V = J^+ E J^{+T},

with ``J`` the Jacobian of the observations at the estimate, in mm per parameter unit
(mm or deg), so ``V`` is in mm^2, mm deg or deg^2.

Besides the std of each estimate, a few *combinations* ``c^T theta`` are well determined
even when the parameters are not (the readings see ``drho_i - dL_i`` and hardly
``drho_i + dL_i``): their std is ``sqrt(c^T V c)``. :func:`estimate_uncertainty` gives
the differences ``drho_i - dL_i`` present in the set and the right singular vectors of
``J`` (the directions the readings observe, best first).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import OrthoglideError


class Combination(NamedTuple):
    """A linear combination of the parameters and its precision.

    Attributes:
        name: Readable form, e.g. ``"drho_x - dL_x"`` or ``"+0.71 drho_x -0.71 dL_x"``.
        coefficients: One per parameter (set order).
        value: ``coefficients @ estimate`` (boundary units: mm or deg).
        std: Its standard deviation (same unit).
        singular_value: For an SVD direction, its singular value [mm per unit]; else None.
    """

    name: str
    coefficients: np.ndarray
    value: float
    std: float
    singular_value: float | None = None


class Uncertainty(NamedTuple):
    """Precision of an estimate (boundary units: mm or deg).

    Attributes:
        parameters: Parameter names.
        covariance: Eq. (12) covariance (k x k).
        std: Standard deviation of each estimate (k,).
        correlation: Correlation matrix (k x k), ones on the diagonal.
        differences: ``drho_i - dL_i`` for each leg with both in the set.
        directions: The SVD directions of the Jacobian, largest singular value first.
        sigma_mm: Raw gauge-reading noise std used [mm].
    """

    parameters: tuple[str, ...]
    covariance: np.ndarray
    std: np.ndarray
    correlation: np.ndarray
    differences: tuple[Combination, ...]
    directions: tuple[Combination, ...]
    sigma_mm: float

    def not_significant(self, estimate: np.ndarray) -> tuple[str, ...]:
        """Names whose |estimate| is smaller than its std."""
        return tuple(n for n, v, s in zip(self.parameters, np.asarray(estimate), self.std) if abs(v) < s)


def estimate_uncertainty(
    jacobian: np.ndarray,
    noise_covariance: np.ndarray,
    parameters: tuple[str, ...],
    estimate: np.ndarray,
    sigma_mm: float,
) -> Uncertainty:
    """Covariance, std, correlation and well-determined combinations of an estimate.

    Args:
        jacobian: Observations [mm] per parameter unit (mm or deg), (m x k), full column rank.
        noise_covariance: Covariance of the observations [mm^2], (m x m).
        parameters: Names of the k parameters.
        estimate: The estimate (k,), boundary units.
        sigma_mm: The raw-reading noise std behind ``noise_covariance`` [mm] (recorded).

    Raises:
        OrthoglideError: shapes that do not match, or a rank-deficient Jacobian.
    """
    J = np.asarray(jacobian, dtype=float)
    E = np.asarray(noise_covariance, dtype=float)
    theta = np.asarray(estimate, dtype=float)
    m, k = J.shape
    if E.shape != (m, m) or theta.shape != (k,) or len(parameters) != k:
        raise OrthoglideError(f"uncertainty: Jacobian {J.shape}, noise covariance {E.shape}, estimate {theta.shape} do not match")
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    if s.size < k or s[-1] <= 1e-9 * s[0]:
        raise OrthoglideError("uncertainty: the Jacobian is rank deficient; no finite covariance")
    P = (Vt.T / s) @ U.T  # pseudoinverse
    V = P @ E @ P.T
    V = 0.5 * (V + V.T)
    std = np.sqrt(np.diag(V))
    correlation = V / np.outer(std, std)
    return Uncertainty(
        tuple(parameters), V, std, correlation, _differences(parameters, theta, V), _directions(parameters, theta, V, s, Vt), sigma_mm
    )


def combination_std(covariance: np.ndarray, coefficients: np.ndarray) -> float:
    """``sqrt(c^T V c)``."""
    c = np.asarray(coefficients, dtype=float)
    return math.sqrt(max(float(c @ covariance @ c), 0.0))


def _differences(parameters, theta, V) -> tuple[Combination, ...]:
    out = []
    for leg in "xyz":
        a, b = f"drho_{leg}", f"dL_{leg}"
        if a in parameters and b in parameters:
            c = np.zeros(len(parameters))
            c[parameters.index(a)], c[parameters.index(b)] = 1.0, -1.0
            out.append(Combination(f"{a} - {b}", c, float(c @ theta), combination_std(V, c)))
    return tuple(out)


def _directions(parameters, theta, V, s, Vt) -> tuple[Combination, ...]:
    out = []
    for sv, v in zip(s, Vt):
        v = v * (1.0 if v[int(np.argmax(np.abs(v)))] > 0 else -1.0)
        name = " ".join(f"{c:+.3f} {p}" for c, p in zip(v, parameters) if abs(c) >= 5e-4)
        out.append(Combination(name, v, float(v @ theta), combination_std(V, v), float(sv)))
    return tuple(out)
