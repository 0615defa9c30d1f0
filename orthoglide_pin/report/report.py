"""``orthoglide report``: the whole study of one geometry, as Markdown, HTML, JSON and PNGs.

The report is the list :data:`SECTIONS`; each section is a module of
:mod:`orthoglide_pin.report.sections` (its docstring describes the interface). The report
numbers and times the sections, writes ``report.md``, renders the same Markdown to
``report.html`` (markdown-it-py) and gathers every section's numbers in ``report.json``.

The report is built in a temporary folder beside the target and renamed into place at
the end (:func:`orthoglide_pin.files.new_folder`): an interrupted run leaves no half
report, and an older report (one this package wrote) is replaced only once the new one
is complete.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from ..files import new_folder
from ..machine.geometry import Geometry
from ..study.covariance import check_sigma_mm
from . import markdown as md
from .section import ReportContext, Section
from .sections import (
    calibration_accuracy,
    experiment_design,
    geometry,
    monte_carlo,
    paper_figures,
    paper_identification,
    postures,
    precision,
    sensitivity,
    stiffness,
    validation,
    viewer,
)
from .settings import QUICK, ReportSettings

__all__ = ["QUICK", "SECTIONS", "ReportSettings", "build_sections", "write_report"]

#: The report, in order: one ``section(context, settings) -> Section | None`` per entry.
SECTIONS = (
    geometry.section,
    postures.section,
    validation.section,
    sensitivity.section,
    precision.section,
    paper_identification.section,
    monte_carlo.section,
    paper_figures.section,
    calibration_accuracy.section,
    stiffness.section,
    experiment_design.section,
    viewer.section,
)

TITLE = "Orthoglide calibration study"
#: ``report.json`` keys the report itself writes (no section may use them).
RESERVED_KEYS = ("units", "sigma_mm", "sections")


def write_report(
    out: str | Path,
    geometry: Geometry,
    sigma_mm: float = 0.01,
    force: bool = False,
    settings: ReportSettings = ReportSettings(),
    geometry_source: str = "built-in prototype",
    stream=None,
) -> Path:
    """Write the report folder ``out``; refuse an existing one unless ``force``.

    The folder is reserved at the start and filled in a private folder renamed into
    place at the end (:func:`orthoglide_pin.files.new_folder`): an interrupted run leaves
    nothing, and ``force`` replaces only a folder this package wrote.

    Raises:
        OrthoglideError: existing folder without ``force``, a folder this package did not
            write (with ``force``), unwritable parent, bad sigma.
    """
    check_sigma_mm(sigma_mm)
    with new_folder(out, force=force, kind="report") as folder:
        _build(folder, geometry, sigma_mm, settings, geometry_source, stream)
    return Path(out)


def section_name(function) -> str:
    """A section's name: its module's (``postures`` for ``sections.postures.section``)."""
    return function.__module__.rsplit(".", 1)[-1]


def build_sections(context: ReportContext, settings: ReportSettings, sections=SECTIONS, stream=None) -> list[tuple[str, Section]]:
    """Run the sections in order, timing each; progress lines on ``stream`` (stderr).

    Returns:
        ``(name, section)`` for every section the settings include, ``seconds`` filled in.
    """
    stream = stream if stream is not None else sys.stderr
    done = []
    for k, function in enumerate(sections, start=1):
        name = section_name(function)
        start, cpu_start = time.perf_counter(), time.process_time()
        try:
            print(f"[{k}/{len(sections) + 1}] {name} ...", file=stream, end="", flush=True)
            result = function(context, settings)
        except BaseException:
            print(" stopped", file=stream, flush=True)  # the error message gets a line of its own
            raise
        seconds, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu_start
        print(f" {seconds:.1f} s" if result is not None else " left out by the settings", file=stream, flush=True)
        if result is not None:
            done.append((name, result._replace(seconds=seconds, cpu_seconds=cpu_seconds)))
    return done


def report_data(context: ReportContext, done: list[tuple[str, Section]]) -> dict:
    """``report.json``: units, sigma, every section's entries and the section timings.

    Raises:
        ValueError: two sections (or a section and the report) write the same key.
    """
    data: dict = {"units": "mm (lengths), deg (angles), mrad (platform orientation)", "sigma_mm": context.sigma_mm}
    for name, section in done:
        clash = sorted(set(section.data) & (set(data) | set(RESERVED_KEYS)))
        if clash:
            raise ValueError(f"report section {name} writes report.json keys already taken: {', '.join(clash)}")
        data.update(section.data)
    data["sections"] = [
        {
            "name": name,
            "title": s.title,
            "geometry": s.geometry,
            "seconds": s.seconds,
            "cpu_seconds": s.cpu_seconds,
            "figures": list(s.figures),
        }
        for name, s in done
    ]
    return data


def report_markdown(context: ReportContext, done: list[tuple[str, Section]]) -> str:
    """``report.md``: the title, the introduction and the numbered sections."""
    intro = (
        f"Geometry: {md.text(context.geometry_source)}. Full closed-chain model in Pinocchio against the simplified PSS model of "
        "Pashkevich, Chablat, Wenger and Gomolitsky (leg-observation calibration). Gauge noise sigma = "
        f"{context.sigma_mm:g} mm. Every number is in `report.json`."
    )
    parts = [f"# {TITLE}", intro]
    for k, (_, section) in enumerate(done, start=1):
        parts.append(f"## {k}. {section.title}")
        if section.geometry:
            parts.append(md.text(f"Geometry of this section: {section.geometry}."))
        parts.append(section.markdown)
    return md.join(*parts)


def _build(folder: Path, geometry: Geometry, sigma_mm: float, settings: ReportSettings, source: str, stream) -> None:
    begin, cpu_begin = time.perf_counter(), time.process_time()
    with _early_meshcat_server(settings) as server:
        context = ReportContext(geometry=geometry, sigma_mm=sigma_mm, folder=folder, geometry_source=source, meshcat_process=server)
        done = build_sections(context, settings, stream=stream)
    start = time.perf_counter()
    text = report_markdown(context, done)
    (folder / "report.json").write_text(
        json.dumps(report_data(context, done), indent=1, allow_nan=False, default=_json_default), encoding="utf-8"
    )
    (folder / "report.md").write_text(text, encoding="utf-8")
    (folder / "report.html").write_text(md.to_html(text, TITLE), encoding="utf-8")
    print(
        f"[{len(SECTIONS) + 1}/{len(SECTIONS) + 1}] report.md, report.html, report.json ... {time.perf_counter() - start:.1f} s; "
        f"report total {time.perf_counter() - begin:.1f} s ({time.process_time() - cpu_begin:.1f} s CPU in this process)",
        file=stream if stream is not None else sys.stderr,
        flush=True,
    )


@contextlib.contextmanager
def _early_meshcat_server(settings: ReportSettings):
    """The viewer section's meshcat server, started now: it boots (about 0.7 s of waiting)
    while the other sections compute, and is stopped at the end whatever happens."""
    if not settings.viewer:
        yield None
        return
    from ..viewer import start_server_process, stop_server_process

    process = start_server_process()
    try:
        yield process
    finally:
        stop_server_process(process)


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
