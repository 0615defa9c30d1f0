"""``orthoglide report``: the whole study of one geometry as Markdown, HTML, JSON and plots.

The report is the list :data:`~orthoglide_pin.report.report.SECTIONS`; a section is a
module of :mod:`orthoglide_pin.report.sections` (see its docstring for the interface).
"""

from .report import QUICK, SECTIONS, ReportSettings, write_report
from .section import ReportContext, Section

__all__ = ["QUICK", "SECTIONS", "ReportContext", "ReportSettings", "Section", "write_report"]
