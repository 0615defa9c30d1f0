"""Report section: the paper's measurement protocol against designed ones (``orthoglide design``).

Designs for the nominal machine of the report's geometry (feasibility and Jacobians are
those of the nominal machine, as ``orthoglide design`` computes them), the six parameters,
the ``params`` criterion for each number of readings of ``settings.design_readings`` and
the ``tcp`` criterion for the first; the TCP std map is the z = 0 slice of the workspace
(the six parameters' covariance pushed through eq. (5) of the nominal machine).
"""

from __future__ import annotations

import numpy as np

from ...machine.geometry import SIX_PARAMETERS
from ...machine.pss import PSSModel
from ...study.design import design_in, design_space
from ...study.feasibility import reachable_postures
from ...study.protocol import reference_protocol
from ...study.sensitivity import ReadingSensitivity, reading_sensitivity
from .. import markdown as md
from .. import plots
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings


def tcp_std_map(geometry, covariance_mm2: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """TCP std [mm] on an n x n grid of the z = 0 slice (NaN outside the actuator limits).

    The std at p is ``sqrt(trace(J V J^T))`` with ``J = [dp/d(drho), dp/dL]`` (eq. 5 of the
    nominal machine, mm per mm): all reachable grid points in one batched pass.

    Returns:
        The grid values [mm] (n,) and the map (n x n, rows along y, columns along x).
    """
    xs = np.linspace(geometry.rho_min, geometry.rho_max, n)
    nominal = PSSModel.from_geometry(geometry.nominal())
    x, y = np.meshgrid(xs, xs)
    points = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], axis=1)
    ok = reachable_postures(nominal, points)
    out = np.full(n * n, np.nan)
    if ok.any():
        p = points[ok]
        J = np.concatenate(nominal.jacobians(p, nominal.inverse_kinematics(p)), axis=2)  # mm per mm
        out[ok] = np.sqrt(np.einsum("wai,ij,waj->w", J, covariance_mm2, J))
    return xs * 1e3, out.reshape(n, n)


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Protocols compared: std per parameter, TCP std over the workspace, the readings chosen."""
    geometry, sigma = context.geometry.nominal(), context.sigma_mm
    # The report's machine when its geometry is nominal (its sensitivity shared with the sensitivity section).
    sensitivity = reading_sensitivity(context.machine) if context.geometry == geometry else ReadingSensitivity(geometry)
    names = SIX_PARAMETERS
    runs = [(n, "params") for n in settings.design_readings] + [(settings.design_readings[0], "tcp")]
    space = design_space(geometry, names, grid=settings.design_grid, sensitivity=sensitivity)  # shared by every design
    designs = {
        f"{criterion}, {n} readings": design_in(space, n, criterion, sigma_mm=sigma, restarts=settings.design_restarts)
        for n, criterion in runs
    }
    reference = next(iter(designs.values())).reference
    rows = [["the paper's (12 readings)", 6, max(reference.std.values()), reference.tcp_std_max_mm, reference.tcp_std_rms_mm]]
    stds = {"the paper's": [reference.std[p] for p in names]}
    for label, d in designs.items():
        a = d.assessment
        rows.append([label, len(d.protocol.gauges), max(a.std.values()), a.tcp_std_max_mm, a.tcp_std_rms_mm])
        stds[label] = [a.std[p] for p in names]
    plots.design_std_bars(names, stds, context.folder / "design_std.png")
    first = next(iter(designs.values()))
    maps = {}
    for label, protocol in (("the paper's protocol", reference_protocol(geometry)), (next(iter(designs)), first.protocol)):
        V = _protocol_covariance(sensitivity, protocol, names, sigma)
        xs_mm, maps[label] = tcp_std_map(geometry, V, settings.workspace_grid)
    plots.tcp_std_maps(xs_mm, xs_mm, maps, context.folder / "design_tcp_std.png")
    readings_rows = [
        [r.name, "xyz"[r.leg], r.fraction, "xyz"[r.direction], *[round(v * 1e3, 3) for v in r.tcp], round(along, 3), round(across, 3)]
        for r, along, across in zip(first.protocol.readings, first.along_mm, first.across_mm)
    ]
    limits_text = (
        "gauge range 5 mm (|nominal reading|), contact margin 3 mm (sideways slide of the bar under the tip), end clearance "
        "20 mm (contact point to the bar's joints), postures inside the actuator limits, all on the nominal machine"
    )
    blocks = [
        f"Measurement protocols that a dial gauge can carry out ({limits_text}), chosen by `orthoglide design` among "
        f"{first.candidates} feasible candidates (of {first.considered} tried), against the paper's protocol; sigma = {sigma:g} mm "
        "per raw reading, each gauge zeroed at Zero (its readings share that zero). Std by eq. (12) with that correlated noise; "
        "TCP std: the parameters' covariance pushed through the TCP Jacobian at fixed actuators, over a 5-value grid of the "
        "actuator box (max, rms).",
        md.table(("protocol", "gauges", "largest std of the six [mm]", "TCP std max [mm]", "TCP std rms [mm]"), rows),
        md.image("design_std.png", "Std of each of the six parameters per protocol [mm]"),
        md.image("design_tcp_std.png", "TCP std over the z = 0 slice of the workspace [mm]"),
        f"The readings of the `{next(iter(designs))}` protocol (TCP, nominal reading and sideways slide in mm):",
        md.table(
            ("reading", "leg", "fraction", "direction", "tcp_x", "tcp_y", "tcp_z", "nominal reading", "sideways slide"), readings_rows
        ),
    ]
    data = {
        "experiment_design": {
            "units": "mm",
            "sigma_mm": sigma,
            "constraints": {"gauge_range_mm": 5.0, "contact_margin_mm": 3.0, "end_clearance_mm": 20.0},
            "reference": reference.to_json(),
            "designs": {
                label: {**d.assessment.to_json(), "readings": d.protocol.to_mm(), "gauges": len(d.protocol.gauges)}
                for label, d in designs.items()
            },
            "tcp_std_map_mm": {
                "grid_mm": xs_mm.tolist(),
                "maps": {k: _json_map(v) for k, v in maps.items()},
                "blank": "null: out of reach",
            },
        }
    }
    return Section(
        "Experiment design: protocols a dial gauge can carry out",
        md.join(*blocks),
        data,
        ("design_std.png", "design_tcp_std.png"),
        geometry=report_geometry(context, ": its nominal machine (feasibility and Jacobians of orthoglide design)"),
    )


def _json_map(values: np.ndarray) -> list[list[float | None]]:
    return [[None if np.isnan(v) else float(v) for v in row] for row in values]


def _protocol_covariance(sensitivity, protocol, names, sigma_mm: float) -> np.ndarray:
    """Least-squares covariance [mm^2] of the six parameters from a protocol (eq. 12, shared zeros)."""
    from ...study.covariance import least_squares_covariance
    from ...study.identifiability import scale_to_boundary_units

    J = scale_to_boundary_units(sensitivity.jacobian(names, protocol.design), names)
    return least_squares_covariance(J, sigma_mm, protocol.design)


__all__ = ["section", "tcp_std_map"]
