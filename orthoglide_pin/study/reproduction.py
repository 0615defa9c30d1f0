"""The paper's Tables 1-3 and the section 3.4 figure, recomputed from its own data.

What the printed columns are (found by recomputing them):

* Table 1 "expected improvement": the residuals of the six differences ``xy = xy+ - xy-``
  after fitting the encoder offsets ``{drho}`` to them;
* Table 2 "expected improvement": the *fitted* readings ``J theta`` (the part of each
  deviation the calibration explains), for each parameter set; its "Average" row is
  the rms of the residual after calibration;
* Table 3: the least-squares estimates of eq. (11) on the readings of experiment 2.

Every computation is linear in the readings (eq. 11, at the nominal geometry, as in the
paper) and uses the posture angles ``asin(rho_max / L)``, ``asin(rho_min / L)``.
"""

from __future__ import annotations

import numpy as np

from ..machine.gauges import READINGS
from ..machine.geometry import PROTOTYPE, SIX_PARAMETERS, Geometry
from ..machine.postures import posture_angle
from .covariance import least_squares_covariance
from .paper_data import DIFFERENCES, difference_matrix, experiment_differences, experiment_readings, tables
from .sensitivity import analytic_jacobian

#: Parameter sets of Tables 2 and 3: name -> columns of eq. (11).
SETS = {"all": SIX_PARAMETERS, "rho": SIX_PARAMETERS[:3], "L": SIX_PARAMETERS[3:]}

#: Input rounding of the printed readings [mm].
PRINT_ROUNDING_MM = 0.005


def _fit(J: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    P = np.linalg.pinv(J)
    theta = P @ y
    fitted = J @ theta
    return theta, fitted, P


def rounding_bound(matrix: np.ndarray) -> np.ndarray:
    """Worst-case effect [mm] of rounding every input to 0.01 mm, per output row."""
    return np.abs(matrix).sum(axis=1) * PRINT_ROUNDING_MM


def table1(geometry: Geometry = PROTOTYPE) -> dict:
    """Residuals of the six differences after fitting ``{drho}`` (mm), per experiment."""
    J = difference_matrix() @ analytic_jacobian(geometry)[:, :3]
    out = {}
    for e in (1, 2, 3):
        y = experiment_differences(e)
        _, fitted, P = _fit(J, y)
        residual = y - fitted
        printed = tables()["table1"]["experiments"][str(e)]
        out[e] = {
            "columns": list(DIFFERENCES),
            "measured": y.tolist(),
            "rms_measured": float(np.sqrt(np.mean(y**2))),
            "printed_rms_measured": printed["rms_measured"],
            "expected": residual.tolist(),
            "printed_expected": printed["expected"],
            "rms_expected": float(np.sqrt(np.mean(residual**2))),
            "printed_rms_expected": printed["rms_expected"],
            "rounding_bound": rounding_bound(np.eye(6) - J @ P).tolist(),
        }
    return out


def table2_and_3(geometry: Geometry = PROTOTYPE) -> dict:
    """Fitted readings, residual rms and estimates for each set (mm), experiments 2 and 3."""
    A = analytic_jacobian(geometry)
    data = tables()
    rows = data["table2"]["rows"]
    order = [READINGS.index(r) for r in rows]
    out: dict = {}
    for e in (2, 3):
        y = experiment_readings(e)
        printed = data["table2"]["experiments"][str(e)]
        entry = {"rows": rows, "measured": y[order].tolist(), "sets": {}}
        for name, params in SETS.items():
            J = A[:, [SIX_PARAMETERS.index(p) for p in params]]
            theta, fitted, P = _fit(J, y)
            entry["sets"][name] = {
                "parameters": list(params),
                "estimate": theta.tolist(),
                "estimate_rounding_bound": rounding_bound(P).tolist(),
                "expected": fitted[order].tolist(),
                "printed_expected": printed["expected"][name],
                "expected_rounding_bound": rounding_bound(J @ P)[order].tolist(),
                "rms_after": float(np.sqrt(np.mean((y - fitted) ** 2))),
                "printed_average": printed["average"][name],
            }
        entry["rms_measured"] = float(np.sqrt(np.mean(y**2)))
        entry["printed_average_measured"] = printed["average"]["measured"]
        out[e] = entry
    for name, printed in data["table3"]["sets"].items():
        out[2]["sets"][name]["printed_estimate"] = printed["values"]
    return out


def section_3_4(geometry: Geometry = PROTOTYPE, sigma_mm: float = 0.01) -> dict:
    """Std of the six estimates (eq. 12 with eq. 14) for the paper's sigma (mm)."""
    J = analytic_jacobian(geometry)
    std = np.sqrt(np.diag(least_squares_covariance(J, sigma_mm)))
    printed = tables()["section_3_4"]
    return {
        "alpha_1_deg": float(np.degrees(posture_angle(geometry, "XMax"))),
        "alpha_2_deg": float(np.degrees(posture_angle(geometry, "XMin"))),
        "printed_alpha_deg": [printed["alpha_1_deg"], printed["alpha_2_deg"]],
        "sigma_mm": sigma_mm,
        "std_mm": dict(zip(SIX_PARAMETERS, std.tolist())),
        "rms_std_mm": float(np.sqrt(np.mean(std**2))),
        "printed_std_mm": printed["parameter_std_mm"],
        "sigma_giving_printed_std_mm": float(printed["parameter_std_mm"] / np.sqrt(np.mean(std**2)) * sigma_mm),
    }
