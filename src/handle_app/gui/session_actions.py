"""The core calls the GUI's long actions run in workers: processing and export.

Plain Python (no Qt): each function takes the core's callbacks and calls the core
function directly. The processing and export modules are imported when they run (the
pipeline's stages, scipy and ezc3d: the GUI does not need them at start-up).
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

from handle_app.core.progress import ProgressCallback, StopRequested
from handle_app.core.session import Session
from handle_app.core.session.output_folder import result_count

if TYPE_CHECKING:
    from handle_app.core.export import ExportFormat, ExportOptions, ExportReport
    from handle_app.core.pipeline.runner import ProcessingSummary


class ExportKind(StrEnum):
    """What to export."""

    CSV = "csv"  # joint angles per frame set
    XML = "xml"  # the per-frame output/NNNNNN.xml files


def write_warning(session: Session, what: str) -> str | None:
    """Why saving ``what`` (say, "the calibration") into ``session`` deserves a question
    first, or None where it does not: a bundled sample, or results it would make stale."""
    reasons = []
    if session.is_bundled_sample:
        reasons.append(
            f"{session.description.name} is a sample session that comes with handle-app; saving "
            "changes it for the demo and the tests."
        )
    processed = result_count(session.output_folder)
    if processed:
        reasons.append(
            f"Its {processed} results were made with the current files; they will show as stale "
            "until the session is processed again."
        )
    if not reasons:
        return None
    return "\n\n".join([*reasons, f"Save {what} into {session.description.name}?"])


def process(
    session: Session,
    *,
    overwrite: bool,
    progress: ProgressCallback,
    stop_requested: StopRequested,
) -> ProcessingSummary:
    """Process every frame set of ``session`` with the core pipeline; return its summary.

    Raises:
        HandleError: the core's error.
    """
    from handle_app.core.pipeline.runner import ProcessingOptions, process_session  # noqa: PLC0415 (not at start-up)

    return process_session(
        session, ProcessingOptions(overwrite=overwrite), progress=progress, stop_requested=stop_requested
    )


def export(
    session: Session,
    destination: Path,
    kind: ExportKind,
    *,
    progress: ProgressCallback | None = None,
    stop_requested: StopRequested | None = None,
) -> ExportReport | int:
    """Export ``session``'s results to ``destination`` with the core's export function (it
    reports its progress and, asked to stop, leaves no file of it behind): the CSV's
    :class:`ExportReport`, or how many configuration files were copied.

    Raises:
        HandleError: the core's error.
        CancelledError: the export was asked to stop.
    """
    from handle_app.core.export import export_configurations, export_csv  # noqa: PLC0415 (scipy: not at start-up)

    if kind is ExportKind.CSV:
        return export_csv(session, destination, progress=progress, stop_requested=stop_requested)
    return export_configurations(session, destination, progress=progress, stop_requested=stop_requested)


def export_session(
    session: Session,
    fmt: ExportFormat,
    destination: Path,
    options: ExportOptions,
    *,
    progress: ProgressCallback,
    stop_requested: StopRequested,
) -> ExportReport:
    """Export ``session`` as ``fmt`` with ``options`` to ``destination``; the core's report.

    Raises:
        HandleError: the core's error.
        CancelledError: ``stop_requested()`` said so before anything was written.
    """
    from handle_app.core.export import export_session as export_format  # noqa: PLC0415 (scipy, ezc3d: not at start-up)

    return export_format(session, fmt, destination, options, progress=progress, stop_requested=stop_requested)
