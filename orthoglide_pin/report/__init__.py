"""``orthoglide report``: the whole study of one geometry as Markdown, HTML, JSON and plots."""

from .report import QUICK, ReportSettings, write_report

__all__ = ["QUICK", "ReportSettings", "write_report"]
