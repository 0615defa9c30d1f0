"""Report section: the postures in 3D, a self-contained meshcat page."""

from __future__ import annotations

from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

PAGE = "postures.html"


def section(context: ReportContext, settings: ReportSettings) -> Section | None:
    """Write ``postures.html`` (animated postures); ``None`` unless ``settings.viewer``."""
    if not settings.viewer:
        return None
    from ...viewer import MeshcatServer, build_scene, static_page  # meshcat: only when the page is written

    with MeshcatServer(process=context.meshcat_process) as server:  # started by the report, or here
        build_scene(server.vis, context.geometry, animate=True, machine=context.machine)
        (context.folder / PAGE).write_text(static_page(server.vis), encoding="utf-8")
    text = f"[{PAGE}]({PAGE}): the mechanism animated through Zero -> XMax -> XMin -> Zero -> YMax -> ... (meshcat, no server needed)."
    return Section("The postures in 3D", text, {}, (PAGE,), geometry=report_geometry(context))
