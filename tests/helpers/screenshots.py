"""README screenshots from the GUI tests' own runs: with ``HANDLE_APP_SCREENSHOTS=DIR`` set, a test
calls :func:`shoot` at the end of its workflow and the tab is saved as ``DIR/NAME.png`` at the
window's size (1500 x 950); without it nothing is written."""

from __future__ import annotations

import os
from pathlib import Path

from PySide6.QtWidgets import QApplication, QWidget

WINDOW_SIZE = (1500, 950)


def shoot(widget: QWidget, name: str) -> Path | None:
    """Save ``widget`` resized to the window's size as ``$HANDLE_APP_SCREENSHOTS/name.png``."""
    folder = os.environ.get("HANDLE_APP_SCREENSHOTS")
    if not folder:
        return None
    widget.resize(*WINDOW_SIZE)
    for _ in range(5):
        QApplication.processEvents()
    path = Path(folder) / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    if not widget.grab().save(str(path), "PNG"):
        raise OSError(f"{path}: the screenshot could not be written")
    return path
