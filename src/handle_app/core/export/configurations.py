"""Copy a session's per-frame-set outputs (the thesis's XML) to another folder."""

from __future__ import annotations

from pathlib import Path

from handle_app.core.errors import CancelledError, OutputTargetError, ProcessingError
from handle_app.core.progress import ProgressCallback, StopRequested
from handle_app.core.session import Session
from handle_app.core.session.output import OUTPUT_FOLDER
from handle_app.core.session.output_folder import result_files
from handle_app.core.session.xmlio import MAX_XML_BYTES, read_regular_file, write_bytes_atomic


def export_configurations(
    session: Session,
    folder: Path,
    *,
    progress: ProgressCallback | None = None,
    stop_requested: StopRequested | None = None,
) -> int:
    """Copy ``session``'s per-frame-set outputs (``output/NNNNNN.xml``) into ``folder``; how many.

    Each file is written atomically under its own name; nothing in ``folder`` is
    overwritten (the check runs before anything is copied). ``progress(done, total)``
    follows the files copied; where ``stop_requested()`` says so between two files, the
    files copied so far are removed again (none was there before) and
    :class:`CancelledError` is raised.

    Raises:
        ProcessingError: the session has no output files, ``folder`` already holds a
            file of the same name, or a file cannot be read or written.
        CancelledError: ``stop_requested()`` said so (``folder`` holds none of the files).
        OutputTargetError: ``folder`` is the session's own (output/, a camera's
            folder, ...) or not a folder.
    """
    output = session.output_folder
    sources = result_files(output)
    if not sources:
        raise ProcessingError(
            f"{session.path.name}: no output/ results to export; run `handle-app process` first"
        )
    folder = Path(folder)
    if session.is_own_file(folder):
        raise OutputTargetError(
            f"{folder}: is the session's own folder or in it; choose another folder (nothing was copied)"
        )
    if folder.exists() and (folder.is_symlink() or not folder.is_dir()):
        raise OutputTargetError(f"{folder}: is not a folder; name a folder to copy the results into")
    clashes = [p.name for p in sources if (folder / p.name).exists()]
    if clashes:
        raise ProcessingError(
            f"{folder}: holds {clashes[0]} already ({len(clashes)} of the {len(sources)} files); "
            "choose an empty folder (nothing was copied)"
        )
    copied: list[Path] = []
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for done, source in enumerate(sources):
            if stop_requested is not None and stop_requested():
                for path in copied:
                    path.unlink(missing_ok=True)
                raise CancelledError(
                    f"the export to {folder} was cancelled; the {len(copied)} files copied were removed"
                )
            data = read_regular_file(source, f"{OUTPUT_FOLDER}/{source.name}", limit=MAX_XML_BYTES)
            write_bytes_atomic(folder / source.name, data)
            copied.append(folder / source.name)
            if progress is not None:
                progress(done + 1, len(sources))
    except OSError as error:
        reason = error.strerror or error
        raise ProcessingError(f"{folder}: cannot export the configurations: {reason}") from error
    return len(sources)
