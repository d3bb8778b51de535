"""Checks on the paths that session files name (relative, inside the session)."""

from __future__ import annotations

from pathlib import PurePosixPath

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
