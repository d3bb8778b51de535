"""The core calls the GUI's long actions run in workers: processing and export.

Plain Python (no Qt): each function takes the core's callbacks. Where the core
function is not in this build yet, a :class:`HandleError` says so (the error sink
shows it), so the button never pretends to work.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from enum import StrEnum
from pathlib import Path
from typing import Any

from handle_app.core.errors import HandleError
from handle_app.core.session import Session
from handle_app.core.session.output_folder import is_result_name

RUNNER_MODULE = "handle_app.core.pipeline.runner"
EXPORT_MODULE = "handle_app.core.export"


class ExportKind(StrEnum):
    """What to export."""

    CSV = "csv"  # joint angles per frame set
    XML = "xml"  # the per-frame output/NNNNNN.xml files


EXPORT_FUNCTIONS = {ExportKind.CSV: "export_csv", ExportKind.XML: "export_configurations"}


def _core_function(module_name: str, function_name: str, what: str) -> Callable[..., Any]:
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise HandleError(f"{what} is not in this build yet ({module_name}: {exc})") from None
    function = getattr(module, function_name, None)
    if function is None:
        raise HandleError(f"{what} is not in this build yet ({module_name} has no {function_name}())")
    return function


def write_warning(session: Session, what: str) -> str | None:
    """Why saving ``what`` (say, "the calibration") into ``session`` deserves a question
    first, or None where it does not: a bundled sample, or results it would make stale."""
    reasons = []
    if session.is_bundled_sample:
        reasons.append(
            f"{session.description.name} is a sample session that comes with handle-app; saving "
            "changes it for the demo and the tests."
        )
    output = session.output_folder
    processed = sum(is_result_name(p.name) for p in output.iterdir()) if output.is_dir() else 0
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
    progress: Callable[[int, int], None],
    stop_requested: Callable[[], bool],
) -> Any:
    """Process every frame set of ``session`` with the core pipeline; return its summary.

    Raises:
        HandleError: the pipeline is not in this build, or the core's error.
    """
    run = _core_function(RUNNER_MODULE, "process_session", "the processing pipeline")
    options_type = _core_function(RUNNER_MODULE, "ProcessingOptions", "the processing pipeline")
    return run(session, options_type(overwrite=overwrite), progress=progress, stop_requested=stop_requested)


def export(
    session: Session,
    destination: Path,
    kind: ExportKind,
    *,
    progress: Callable[[int, int], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> Any:
    """Export ``session``'s results to ``destination`` with the core's export function (it
    reports its progress and, asked to stop, leaves no file of it behind).

    Raises:
        HandleError: the export is not in this build, or the core's error.
        CancelledError: the export was asked to stop.
    """
    function = _core_function(EXPORT_MODULE, EXPORT_FUNCTIONS[kind], f"{kind.value.upper()} export")
    return function(session, destination, progress=progress, stop_requested=stop_requested)


def export_session(
    session: Session,
    fmt: Any,
    destination: Path,
    options: Any,
    *,
    progress: Callable[[int, int], None],
    stop_requested: Callable[[], bool],
) -> Any:
    """Export ``session`` as ``fmt`` (:class:`handle_app.core.export.ExportFormat`) with
    ``options`` to ``destination``; the core's :class:`ExportReport`.

    Raises:
        HandleError: the export is not in this build, or the core's error.
        CancelledError: ``stop_requested()`` said so before anything was written.
    """
    function = _core_function(EXPORT_MODULE, "export_session", f"{str(fmt).upper()} export")
    return function(session, fmt, destination, options, progress=progress, stop_requested=stop_requested)
