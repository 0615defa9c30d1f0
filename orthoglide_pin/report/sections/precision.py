"""Report section: the standard deviation of the estimates against the gauge noise."""

from __future__ import annotations

import math

import numpy as np

from ...machine.geometry import SIX_PARAMETERS, Geometry
from ...study.covariance import least_squares_covariance
from ...study.sensitivity import analytic_jacobian
from .. import markdown as md
from .. import plots
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

#: Gauge noise values of the curves [mm].
SIGMAS_MM = np.logspace(-3, -1, 9)


def std_curves(geometry: Geometry, sigmas_mm: np.ndarray = SIGMAS_MM) -> dict[str, np.ndarray]:
    """Std [mm] of drho_x, dL_x and drho_x - dL_x per sigma [mm] (eq. 12 with eq. 14, eq. 11 Jacobian)."""
    J6 = analytic_jacobian(geometry)
    D = np.hstack([np.eye(3), -np.eye(3)])
    curves = {}
    for name in ("drho_x", "dL_x"):
        k = SIX_PARAMETERS.index(name)
        curves[name] = np.array([math.sqrt(least_squares_covariance(J6, s)[k, k]) for s in sigmas_mm])
    curves["drho_x - dL_x"] = np.array([math.sqrt((D @ least_squares_covariance(J6, s) @ D.T)[0, 0]) for s in sigmas_mm])
    return curves


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """The std curves as a log-log plot and in ``report.json``."""
    curves = std_curves(context.geometry)
    figure = "std_vs_sigma.png"
    plots.std_vs_sigma(SIGMAS_MM, curves, context.folder / figure)
    data = {"std_vs_sigma": {"sigma_mm": SIGMAS_MM.tolist(), **{k: v.tolist() for k, v in curves.items()}}}
    text = md.image(figure, "Standard deviation of the estimates (linear in sigma), eq. (12) with eq. (14)")
    where = report_geometry(context, ": eq. (11), which depends only on its bar length L and actuator limits")
    return Section("Precision of the estimates versus gauge noise", text, data, (figure,), geometry=where)
