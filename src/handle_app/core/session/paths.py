"""Checks on the paths that session files name (relative, inside the session)."""

from __future__ import annotations

import os
from pathlib import Path, PurePosixPath

from handle_app.core.errors import SessionFormatError
from handle_app.core.session.xmlio import Node


def check_relative_path(node: Node, value: str, what: str) -> str:
    """``value`` as a relative path inside the session, or a format error naming ``node``.

    Absolute paths and paths that climb out of the session (``..``) are refused: a
    session is a self-contained folder that can be moved and shared.
    """
    if not value:
        raise node.error(f"{what} is empty")
    path = PurePosixPath(value.replace("\\", "/"))
    if path.is_absolute() or ".." in path.parts:
        raise node.error(f"{what} '{value}' must be a path inside the session folder")
    return str(path)


def is_inside(folder: Path, path: Path) -> bool:
    """``path``, every link followed, lies in ``folder`` (itself resolved)."""
    real_folder = os.path.realpath(folder)
    real = os.path.realpath(path)
    return real == real_folder or real.startswith(real_folder.rstrip(os.sep) + os.sep)


def check_inside_session(session: Path, relative: str, *, named_by: str) -> Path:
    """``session / relative``, refused where a symbolic link takes it out of the session.

    Raises:
        SessionFormatError: the path, links followed, lies outside the session folder.
    """
    path = Path(session) / relative
    if not is_inside(session, path):
        raise SessionFormatError(
            relative,
            f"is a link to {os.path.realpath(path)}, outside the session folder (named by {named_by}); "
            "a session holds its own files: copy the file in instead of linking it",
        )
    return path
