"""Report section: identification from the paper's measured data (experiments 1, 2 and 3)."""

from __future__ import annotations

import numpy as np

from ...machine.gauges import READINGS
from ...machine.geometry import SIX_PARAMETERS, Geometry
from ...machine.machine import Machine
from ...study.identification import identify_linear, identify_nonlinear
from ...study.paper_data import DIFFERENCES, difference_matrix, experiment_differences, experiment_readings
from ...study.sensitivity import analytic_jacobian, resolve_parameters
from .. import markdown as md
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

HEADER = ("data", "set", "method", "estimates [mm] (in set order)", "rms before [mm]", "rms after [mm]")


def _mm(x) -> list[float]:
    return [float(v) * 1e3 for v in np.atleast_1d(x)]


def _record(result, labels) -> dict:
    return {
        "parameters_mm": {n: v * 1e3 for n, v in result.parameters.items()},
        "residual_rms_mm_before": result.rms_before * 1e3,
        "residual_rms_mm_after": result.rms_after * 1e3,
        "residuals_mm": dict(zip(labels, _mm(result.residuals_after))),
    }


def fits(geometry: Geometry, machine: Machine | None = None) -> dict:
    """Fits keyed ``"experiment:set:method"``: experiments 2 and 3 linear (eq. 11 pseudoinverse)
    and nonlinear (full model) for the sets all, rho, L; experiment 1 linear with {rho}.

    ``machine``: moved (in place) through the nonlinear fits' geometries; default: one built here.
    """
    nominal = geometry.nominal()
    machine = machine or Machine(nominal)
    J = analytic_jacobian(nominal)
    out = {}
    for e in (2, 3):
        y = experiment_readings(e) * 1e-3
        for spec in ("all", "rho", "L"):
            columns = [SIX_PARAMETERS.index(n) for n in resolve_parameters(spec)]
            out[f"{e}:{spec}:linear"] = identify_linear(y, J[:, columns], spec)
            out[f"{e}:{spec}:nonlinear"] = identify_nonlinear(y, spec, start=nominal, tolerance=1e-12, machine=machine)
    y1 = experiment_differences(1) * 1e-3
    out["1:rho:linear"] = identify_linear(y1, J[:, :3], "rho", combine=difference_matrix())
    return out


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """The estimates and residual rms of every fit, in a table and in ``report.json``."""
    rows, records = [], {}
    for key, result in fits(context.geometry, context.scratch_machine).items():
        e, spec, method = key.split(":")
        rows.append(
            [
                f"exp. {e}",
                "{" + spec + "}",
                method,
                " ".join(f"{v * 1e3:+.2f}" for v in result.parameters.values()),
                result.rms_before * 1e3,
                result.rms_after * 1e3,
            ]
        )
        records[key] = _record(result, DIFFERENCES if e == "1" else READINGS)
    text = md.join(
        "Experiments 2 and 3: the twelve readings of Table 2; experiment 1: the six differences of Table 1 (they cannot "
        "identify all six: drho + dL of all legs is invisible in them), fitted with {drho}. Linear: pseudoinverse of "
        "eq. (11); nonlinear: least-squares fit of the full model.",
        md.table(HEADER, rows),
    )
    where = report_geometry(context, ": the paper's measured readings fitted from its nominal geometry (its L and actuator limits)")
    return Section("Identification from the paper's measured data", text, {"paper_identification": records}, geometry=where)
