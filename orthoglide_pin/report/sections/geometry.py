"""Report section: the geometry studied, as its YAML."""

from __future__ import annotations

from ...machine.geometry import PARAMETERS, dump_geometry, to_boundary
from .. import markdown as md
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """The geometry's YAML (mm, deg) and every parameter in ``report.json``."""
    geometry = context.geometry
    values = {name: to_boundary(name, geometry.parameter(name)) for name in PARAMETERS}
    values.update({"L_mm": geometry.L * 1e3, "d_mm": geometry.d * 1e3, "r_mm": geometry.r * 1e3})
    return Section("Geometry", md.code(dump_geometry(geometry)), {"geometry": values}, geometry=report_geometry(context))
