"""Getting results out of handle-app: C3D, TRC, BVH, the Shadow hand, CSV, the thesis's XML.

:func:`export_session` writes one format (:class:`ExportFormat`) with optional gap
filling and low-pass filtering (:class:`ExportOptions`); :func:`export_csv` and
:func:`export_configurations` are the two exports the GUI's Session menu offers.

The names are imported when first used, so that the export's reading workers, which
import :mod:`handle_app.core.export.results` only, do not load scipy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from handle_app.core.export.configurations import export_configurations
    from handle_app.core.export.session_export import (
        DEFAULT_FILE_NAMES,
        ExportFormat,
        ExportOptions,
        ExportReport,
        default_export_path,
        export_csv,
        export_session,
    )

_HOMES = {
    "export_configurations": "handle_app.core.export.configurations",
    **{
        name: "handle_app.core.export.session_export"
        for name in (
            "DEFAULT_FILE_NAMES",
            "ExportFormat",
            "ExportOptions",
            "ExportReport",
            "default_export_path",
            "export_csv",
            "export_session",
        )
    },
}


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_HOMES[name]), name)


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
