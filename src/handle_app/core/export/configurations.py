"""Copy a session's per-frame-set outputs (the thesis's XML) to another folder."""

from __future__ import annotations

from pathlib import Path

from handle_app.core.errors import ProcessingError
from handle_app.core.session import Session
from handle_app.core.session.xmlio import write_bytes_atomic


def export_configurations(session: Session, folder: Path) -> int:
    """Copy ``session``'s per-frame-set outputs (``output/NNNNNN.xml``) into ``folder``; how many.

    Each file is written atomically under its own name; nothing in ``folder`` is
    overwritten (the check runs before anything is copied).

    Raises:
        ProcessingError: the session has no output files, ``folder`` already holds a
            file of the same name, or a file cannot be read or written.
    """
    sources = sorted(session.output_folder.glob("*.xml")) if session.output_folder.is_dir() else []
    if not sources:
        raise ProcessingError(
            f"{session.path.name}: no output/ results to export; run `handle-app process` first"
        )
    folder = Path(folder)
    if folder.resolve() == session.output_folder.resolve():
        raise ProcessingError(f"{folder}: is the session's own output folder; choose another folder")
    clashes = [p.name for p in sources if (folder / p.name).exists()]
    if clashes:
        raise ProcessingError(
            f"{folder}: holds {clashes[0]} already ({len(clashes)} of the {len(sources)} files); "
            "choose an empty folder (nothing was copied)"
        )
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for source in sources:
            write_bytes_atomic(folder / source.name, source.read_bytes())
    except OSError as error:
        reason = error.strerror or error
        raise ProcessingError(f"{folder}: cannot export the configurations: {reason}") from error
    return len(sources)
