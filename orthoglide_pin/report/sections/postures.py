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


def _solutions(context: ReportContext, closure: str) -> list:
    """The seven postures solved by the report's closure (elastic: the unloaded equilibrium)."""
    if closure == "rigid":
        return context.machine.postures()
    from ...machine.elastic_closure import closure_solver
    from ...machine.postures import POSTURES, solve_postures

    return solve_postures(context.geometry, POSTURES, closure_solver(context.machine, closure))


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Actuator values, TCP of both models and closure evidence for each posture."""
    pss = context.machine.pss
    rows, records = [], []
    closure = settings.closure
    for sol in _solutions(context, closure):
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
    how = (
        "the elastostatic closure (the unloaded minimum-energy equilibrium: where the rigid loops cannot close, they close by "
        "deforming the springs)"
        if closure == "elastic"
        else "the rigid closure (least squares where the loops cannot close)"
    )
    text = md.join(
        f"Actuator values commanded by the nominal geometry (what the control software sends); loops solved with this geometry by {how}.",
        md.table(HEADER, rows),
    )
    where = report_geometry(context, ", commanded with its nominal geometry's inverse kinematics")
    data = {"postures": records, "postures_closure": closure}
    return Section("The seven postures: full model and PSS model", text, data, geometry=where)
