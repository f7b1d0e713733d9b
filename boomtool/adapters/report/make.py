"""A report's bytes: the format a file name implies, the rendering (HTML, PDF) and the
report's date (reproducible with SOURCE_DATE_EPOCH). The application builds the data
(:mod:`boomtool.app.report`)."""

from __future__ import annotations

import os
from datetime import datetime, timezone
from pathlib import Path

from boomtool.adapters.report.model import FORMATS, ReportData, ReportFormat
from boomtool.core.errors import ReportError

SUFFIXES: dict[str, ReportFormat] = {".html": "html", ".htm": "html", ".pdf": "pdf"}


def format_for_path(path: str | Path) -> ReportFormat | None:
    """The report format an output file's extension implies, or None for an unknown one."""
    return SUFFIXES.get(Path(path).suffix.lower())


def render(data: ReportData, fmt: ReportFormat) -> bytes:
    """The report in ``fmt`` as bytes."""
    if fmt == "html":
        from boomtool.adapters.report.html import render_html

        return render_html(data).encode("utf-8")
    if fmt == "pdf":
        from boomtool.adapters.report.pdf import render_pdf

        return render_pdf(data)
    raise ReportError(f"unknown report format {fmt!r}; use {' or '.join(FORMATS)}")


def report_date(now: datetime | None = None) -> datetime:
    """``now``, else ``SOURCE_DATE_EPOCH`` (reproducible builds) if set, else the current time."""
    if now is not None:
        return now
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    if epoch:
        try:
            return datetime.fromtimestamp(int(epoch), tz=timezone.utc)
        except (ValueError, OverflowError, OSError):
            raise ReportError(f"SOURCE_DATE_EPOCH={epoch!r} is not a Unix time in seconds"
                              ) from None
    return datetime.now(timezone.utc)
