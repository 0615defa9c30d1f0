"""Report section: the seven calibration postures, full model against the PSS model."""

from __future__ import annotations

import numpy as np

from .. import markdown as md
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

HEADER = (
    "posture",
    "rho_x [mm]",
    "rho_y [mm]",
    "rho_z [mm]",
    "tcp_x [mm]",
    "tcp_y [mm]",
    "tcp_z [mm]",
    "full-PSS distance [mm]",
    "closure residual [mm]",
    "iterations",
)


def _mm(x) -> list[float]:
    return [float(v) * 1e3 for v in np.atleast_1d(x)]


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Actuator values, TCP of both models and closure evidence for each posture."""
    pss = context.machine.pss
    rows, records = [], []
    for sol in context.machine.postures():
        p_pss = pss.direct_kinematics(sol.rho)
        diff = float(np.linalg.norm(sol.tcp - p_pss)) * 1e3
        # positions to 1e-6 mm in the table (the JSON keeps every digit)
        tcp_rounded = [round(v, 6) + 0.0 for v in _mm(sol.tcp)]
        rows.append([sol.name, *_mm(sol.rho), *tcp_rounded, diff, sol.closure.residual_m * 1e3, sol.closure.iterations])
        records.append(
            {
                "name": sol.name,
                "rho_mm": _mm(sol.rho),
                "tcp_mm": _mm(sol.tcp),
                "tcp_pss_mm": _mm(p_pss),
                "tcp_difference_mm": diff,
                "closure_residual_mm": sol.closure.residual_m * 1e3,
                "exact_closure": sol.closure.exact,
                "iterations": sol.closure.iterations,
            }
        )
    text = md.join(
        "Actuator values commanded by the nominal geometry (what the control software sends); loops solved with this geometry.",
        md.table(HEADER, rows),
    )
    where = report_geometry(context, ", commanded with its nominal geometry's inverse kinematics")
    return Section("The seven postures: full model and PSS model", text, {"postures": records}, geometry=where)
