"""Getting results out of handle-app: C3D, TRC, BVH, the Shadow hand, CSV, the thesis's XML.

:func:`export_session` writes one format (:class:`ExportFormat`) with optional gap
filling and low-pass filtering (:class:`ExportOptions`); :func:`export_csv` and
:func:`export_configurations` are the two exports the GUI's Session menu offers.
"""

from __future__ import annotations

from pathlib import Path

from handle_app.core.export.configurations import export_configurations
from handle_app.core.export.session_export import (
    DEFAULT_FILE_NAMES,
    ExportFormat,
    ExportOptions,
    ExportReport,
    default_export_path,
    export_session,
)
from handle_app.core.session import Session


def export_csv(session: Session, path: Path, options: ExportOptions = ExportOptions()) -> ExportReport:  # noqa: B008
    """The joint-angle CSV of ``session`` (:mod:`handle_app.core.export.csv_export`) at ``path``."""
    return export_session(session, ExportFormat.CSV, path, options)


__all__ = [
    "DEFAULT_FILE_NAMES",
    "ExportFormat",
    "ExportOptions",
    "ExportReport",
    "default_export_path",
    "export_configurations",
    "export_csv",
    "export_session",
]
