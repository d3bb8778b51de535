"""Which sessions a batch covers: the folders named, and every session below them."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from handle_app.core.errors import BatchError
from handle_app.core.session.output import OUTPUT_FOLDER
from handle_app.core.session.root import FILE_NAME as ROOT_FILE

SKIPPED_FOLDERS = frozenset({OUTPUT_FOLDER, ".git", "__pycache__", ".venv", "node_modules"})
"""Folders never searched for sessions (a session's results, tool folders)."""


def is_session_folder(path: Path) -> bool:
    """``path`` is a folder holding a ``root.xml``."""
    return path.is_dir() and (path / ROOT_FILE).is_file()


def find_sessions(paths: Iterable[str | Path]) -> list[Path]:
    """The sessions of ``paths``, each once, in the order named (sorted below a folder).

    A path that is a session is taken as it is; any other folder is searched for
    sessions (a session's own subfolders are not searched further; hidden folders,
    such as a run's staging folders, and symbolic links to folders are not followed).

    Raises:
        BatchError: a path does not exist, or names neither a session nor a folder.
    """
    found: list[Path] = []
    seen: set[Path] = set()

    def add(session: Path) -> None:
        key = session.resolve()
        if key not in seen:
            seen.add(key)
            found.append(session)

    for raw in paths:
        path = Path(raw)
        if not path.exists():
            raise BatchError(f"{path}: no such file or folder; name session folders or folders of sessions")
        if not path.is_dir():
            raise BatchError(f"{path}: is a file; name session folders or folders of sessions")
        if is_session_folder(path):
            add(path)
            continue
        for folder, subfolders, _files in os.walk(path, followlinks=False):
            here = Path(folder)
            if here != path and is_session_folder(here):
                add(here)
                subfolders.clear()
                continue
            subfolders[:] = sorted(
                d for d in subfolders if not d.startswith(".") and d not in SKIPPED_FOLDERS
            )
    return found
