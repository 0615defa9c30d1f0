"""The section interface of the report: what a section receives and what it returns.

See :mod:`orthoglide_pin.report.sections` for how to write one.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

from ..machine.geometry import Geometry
from ..machine.machine import Machine


class Section(NamedTuple):
    """One section of the report, as a section function returns it.

    Attributes:
        title: Heading without its number (the report numbers the sections in order).
        markdown: Body in Markdown (CommonMark plus pipe tables), without the heading;
            build it with :mod:`orthoglide_pin.report.markdown`.
        data: Entries of ``report.json`` (top-level keys, unique across sections; JSON-able,
            numpy values allowed); every key or value names its unit (``..._mm``, ``"unit"``).
        figures: File names of the figures the section wrote into ``context.folder``.
        seconds: Wall-clock time of the section [s]; filled in by the report, which times
            every section (a section leaves the default).
        geometry: Which geometry the section's numbers are computed for, one sentence
            (e.g. "the report's geometry (machine.yaml)", "the paper's prototype, whatever
            the report's geometry"); the report prints it under the heading and writes it
            into ``report.json``. Build it with :func:`report_geometry` where it is the
            report's geometry.
        cpu_seconds: CPU time of the report's process during the section [s] (filled in
            likewise; on a loaded machine it says more about the work than ``seconds``).
    """

    title: str
    markdown: str
    data: dict[str, Any]
    figures: tuple[str, ...] = ()
    seconds: float = 0.0
    geometry: str = ""
    cpu_seconds: float = 0.0


@dataclass(frozen=True)
class ReportContext:
    """What the sections of one report share (built once by the report, read by every section).

    Attributes:
        geometry: The geometry studied (SI inside).
        sigma_mm: Gauge noise standard deviation [mm], already checked.
        folder: Folder the report is being written into; sections write their figures here.
        geometry_source: Where the geometry came from, for the text (file name or
            ``"built-in prototype"``).

    What several sections need and is expensive to build (the machine object, with its
    Pinocchio model) belongs here, built once, rather than rebuilt in each section.
    """

    geometry: Geometry
    sigma_mm: float
    folder: Path
    geometry_source: str = "built-in prototype"
    meshcat_process: Any = None  # a meshcat server started early for the viewer section, or None

    @cached_property
    def machine(self) -> Machine:
        """The machine of :attr:`geometry`, built on first use; sections must not move it."""
        return Machine(self.geometry)

    @cached_property
    def scratch_machine(self) -> Machine:
        """A second machine, built on first use, that sections move to the other geometries
        they study (``set_geometry``, in place): one Pinocchio model for all of them."""
        return Machine(self.geometry)


def report_geometry(context: ReportContext, detail: str = "") -> str:
    """``"the report's geometry (<source>)"`` plus an optional detail, for :attr:`Section.geometry`."""
    return f"the report's geometry ({context.geometry_source}){detail}"
