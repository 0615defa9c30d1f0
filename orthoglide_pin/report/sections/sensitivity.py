"""Report section: the exact reading Jacobian and the identifiability of parameter sets."""

from __future__ import annotations

import numpy as np

from ...machine.gauges import READINGS
from ...machine.geometry import ERROR_PARAMETERS, PARAMETERS, SIX_PARAMETERS, parameter_unit
from ...study.covariance import least_squares_covariance
from ...study.identifiability import analyse, describe_direction, scale_to_boundary_units
from ...study.sensitivity import analytic_jacobian, reading_sensitivity, resolve_parameters
from .. import markdown as md
from .. import plots
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

#: The parameter sets compared: label -> a set name of ``resolve_parameters`` or the names.
PARAMETER_SETS = {
    "all (six)": "all",
    "rho": "rho",
    "L": "L",
    "six + actuator tilts": SIX_PARAMETERS + tuple(n for n in ERROR_PARAMETERS if n.startswith("axis_tilt")),
    "extended (30)": "extended",
}


def identifiability(J_all_b: np.ndarray, names_all: tuple[str, ...], sigma_mm: float) -> tuple[list[list], dict, dict]:
    """Rank, conditioning and estimate std of every set of :data:`PARAMETER_SETS`.

    Args:
        J_all_b: 12 x len(names_all) reading Jacobian [mm per mm or per deg].
        names_all: Its columns.
        sigma_mm: Gauge noise std [mm].

    Returns:
        Table rows, the JSON records per set, the singular values per set.
    """
    rows, records, singular_values = [], {}, {}
    for label, spec in PARAMETER_SETS.items():
        names = resolve_parameters(spec)
        info = analyse(J_all_b[:, [names_all.index(n) for n in names]], names)
        singular_values[label] = info.singular_values
        std = np.sqrt(np.diag(least_squares_covariance(info.jacobian, sigma_mm))) if info.identifiable else None
        records[label] = {
            "parameters": list(names),
            "rank": info.rank,
            "singular_values": info.singular_values.tolist(),
            "condition_number": info.condition_number if info.identifiable else None,
            "base_parameters": list(info.base_parameters),
            "unidentifiable_directions": [describe_direction(v, names) for v in info.unidentifiable_directions],
            "observability": info.observability,
            "std": None if std is None else dict(zip(names, std.tolist())),
        }
        rows.append(
            [
                label,
                len(names),
                info.rank,
                info.condition_number if info.identifiable else float("inf"),
                float(info.singular_values[-1]),
                "-" if std is None else f"{std.max():.3g}",
            ]
        )
    return rows, records, singular_values


def _sensitivity(context: ReportContext, closure: str):
    """The reading sensitivity of the report's machine for the closure (``elastic`` or ``rigid``)."""
    if closure == "elastic":
        from ...study.elastic_sensitivity import elastic_reading_sensitivity

        return elastic_reading_sensitivity(context.machine)
    return reading_sensitivity(context.machine)


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Jacobian heat map, eq. (11) check, identifiability table and singular values."""
    geometry, sigma_mm = context.geometry, context.sigma_mm
    names_all = tuple(PARAMETERS)
    closure = settings.closure
    J_all = _sensitivity(context, closure).jacobian(names_all)
    J_all_b = scale_to_boundary_units(J_all, names_all)
    units = [parameter_unit(n) for n in names_all]
    plots.sensitivity_heatmap(J_all_b, READINGS, names_all, units, context.folder / "sensitivity.png")
    eq11_difference = float(np.max(np.abs(J_all[:, :6] - analytic_jacobian(geometry))))
    rows, records, singular_values = identifiability(J_all_b, names_all, sigma_mm)
    plots.singular_values(singular_values, context.folder / "singular_values.png")
    header = (
        "parameter set",
        "parameters",
        "rank",
        "condition number (mm/mm, mm/deg)",
        "smallest singular value",
        f"largest std for sigma {sigma_mm:g} mm [mm or deg]",
    )
    how = (
        "elastostatic closure: implicit function theorem through the KKT conditions of the minimum-energy equilibrium"
        if closure == "elastic"
        else "rigid closure: implicit function theorem through the loop closures, virtual joints for the parameters"
    )
    blocks = [
        f"Exact reading Jacobian of the full model ({how}). For the six parameters it differs from eq. (11) by "
        f"{eq11_difference:.2g} (eq. 11 is the linearisation at the nominal geometry).",
        md.image("sensitivity.png", "Sensitivity of the twelve readings to every geometric parameter [mm per mm or per deg]"),
        md.table(header, rows),
        md.image("singular_values.png", "Singular values of the reading Jacobian per parameter set"),
    ]
    six_std = records["all (six)"]["std"]
    if six_std:
        blocks.append(
            f"Six parameters, std of each estimate for sigma = {sigma_mm:g} mm: "
            + ", ".join(f"{k} {v:.3g} mm" for k, v in six_std.items())
            + ". The poorly observed directions are the sums drho_i + dL_i; the differences drho_i - dL_i are well determined."
        )
    data = {
        "sensitivity": {
            "closure": closure,
            "readings": list(READINGS),
            "parameters": list(names_all),
            "units": units,
            "jacobian_mm_per_unit": J_all_b.tolist(),
            "max_difference_six_vs_eq11": eq11_difference,
        },
        "identifiability": records,
    }
    figures = ("sensitivity.png", "singular_values.png")
    return Section("Sensitivity and identifiability", md.join(*blocks), data, figures, geometry=report_geometry(context))
