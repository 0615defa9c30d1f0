"""Report section: a Monte Carlo check of the covariance of eq. (12)."""

from __future__ import annotations

import math

import numpy as np

from ...machine.geometry import SIX_PARAMETERS, Geometry
from ...machine.machine import Machine
from ...study.batch_identification import identify_pss_batch
from ...study.covariance import least_squares_covariance, sample_reading_noise
from ...study.sensitivity import analytic_jacobian
from .. import markdown as md
from .. import plots
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

#: The six estimates and the three well-determined differences drho_i - dL_i.
LABELS = (*SIX_PARAMETERS, "drho_x - dL_x", "drho_y - dL_y", "drho_z - dL_z")
_DIFFERENCES = np.hstack([np.eye(3), -np.eye(3)])


def estimate_errors(geometry: Geometry, sigma_mm: float, trials: int, seed: int, machine: Machine | None = None) -> np.ndarray:
    """Estimate minus truth [mm] (trials x 6) of the PSS fit of noisy full-model readings.

    The truth is a random machine (six parameters in +-1 mm around ``geometry``'s nominal),
    drawn, like the noise, from ``seed``; ``machine`` is moved to it (in place) to simulate
    the readings (default: one built here).
    """
    rng = np.random.default_rng(seed)
    truth_geometry = geometry.nominal_with(drho=tuple(rng.uniform(-1e-3, 1e-3, 3)), dL=tuple(rng.uniform(-1e-3, 1e-3, 3)))
    machine = machine or Machine(truth_geometry)
    machine.set_geometry(truth_geometry)
    clean = machine.readings().readings
    truth = np.array([*truth_geometry.drho, *truth_geometry.dL])
    noise = sample_reading_noise(rng, sigma_mm * 1e-3, trials)
    # One stacked Gauss-Newton over every trial (the same fit as identify_nonlinear with model="pss").
    fit = identify_pss_batch(clean + noise, "all", start=geometry.nominal(), tolerance=1e-12)
    return (fit.parameters - truth) * 1e3


def predicted_std_mm(geometry: Geometry, sigma_mm: float) -> np.ndarray:
    """Eq. (12) std [mm] of the :data:`LABELS` (eq. 11 Jacobian at the nominal geometry)."""
    V = least_squares_covariance(analytic_jacobian(geometry.nominal()), sigma_mm)
    return np.concatenate([np.sqrt(np.diag(V)), np.sqrt(np.diag(_DIFFERENCES @ V @ _DIFFERENCES.T))])


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Sample std of the estimates against eq. (12), as a table and histograms."""
    sigma_mm, n = context.sigma_mm, settings.monte_carlo_trials
    errors = estimate_errors(context.geometry, sigma_mm, n, settings.seed, context.scratch_machine)
    all_errors = np.hstack([errors, errors @ _DIFFERENCES.T])
    predicted = predicted_std_mm(context.geometry, sigma_mm)
    figure = "monte_carlo.png"
    plots.monte_carlo_histograms(all_errors, predicted, list(LABELS), context.folder / figure)
    sample_std = all_errors.std(axis=0, ddof=1)
    mean_error = all_errors.mean(axis=0)
    data = {
        "monte_carlo": {
            "trials": n,
            "labels": list(LABELS),
            "sample_std_mm": sample_std.tolist(),
            "predicted_std_mm": predicted.tolist(),
            "mean_error_mm": mean_error.tolist(),
            "relative_standard_error": 1 / math.sqrt(2 * (n - 1)),
        }
    }
    text = md.join(
        f"{n} simulated experiments: readings of the full model of a random machine (six parameters in +-1 mm) plus gauge noise "
        f"(sigma = {sigma_mm:g} mm on every raw reading), identified by the nonlinear fit of the PSS model (equal to the full "
        "model for the six parameters, and faster). The sample std of a normal sample has a "
        f"relative standard error of {100 / math.sqrt(2 * (n - 1)):.1f} %.",
        md.table(
            ("estimate", "sample std [mm]", "eq. (12) std [mm]", "ratio", "mean error [mm]"),
            [[lab, float(s), float(p), float(s / p), float(m)] for lab, s, p, m in zip(LABELS, sample_std, predicted, mean_error)],
        ),
        md.image(figure, "Monte Carlo estimate errors against the normal law of eq. (12)"),
    )
    where = report_geometry(context, ": a random machine with six parameters in +-1 mm about its nominal dimensions (seeded)")
    return Section("Monte Carlo check of the covariance", text, data, (figure,), geometry=where)
