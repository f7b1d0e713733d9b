"""Tuning reports for a boom, in HTML and PDF, with the paper's figures.

``assemble_report(inputs)`` lays out what the application computed
(:func:`boomtool.app.report.build_report` computes it, ``boomtool.app.report.write_report``
does all of it for a file); ``render_html`` and ``render_pdf`` lay it out.
"""

from boomtool.adapters.report.build import assemble_report
from boomtool.adapters.report.make import format_for_path, render
from boomtool.adapters.report.model import ReportData, ReportFormat, ReportOptions
from boomtool.core.errors import ReportError

__all__ = ["ReportData", "ReportError", "ReportFormat", "ReportOptions", "assemble_report",
           "format_for_path", "render"]
