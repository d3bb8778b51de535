"""README screenshots from the GUI tests' own runs: with ``HANDLE_APP_SCREENSHOTS=DIR`` set, a test
(marked ``screenshot``) calls :func:`shoot` at the end of its workflow and the tab is saved as
``DIR/NAME.png`` at the window's size (1500 x 950); without it nothing is written.
``scripts/screenshots`` (``make screenshots``) runs those tests into ``docs/screenshots``.

The pictures are kept small for the repository: 256 colours by median cut, without
dithering (a user interface is flat colour; Qt's own conversion to 8 bits maps onto a fixed
colour cube and turns grey grid lines magenta).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image
from PySide6.QtGui import QImage, QPixmap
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
    save_compact(widget.grab(), path)
    return path


def save_compact(picture: QPixmap | QImage, path: Path) -> None:
    """Write ``picture`` as a small PNG at ``path``: 256 colours chosen by median cut (Pillow), no
    dithering, the strongest compression."""
    image = picture.toImage() if isinstance(picture, QPixmap) else picture
    rgb = image.convertToFormat(QImage.Format.Format_RGB888)
    rows = np.frombuffer(rgb.constBits(), np.uint8).reshape(rgb.height(), rgb.bytesPerLine())
    pixels = rows[:, : 3 * rgb.width()].reshape(rgb.height(), rgb.width(), 3)  # (h, w, 3) RGB
    indexed = Image.fromarray(pixels).quantize(256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        indexed.save(path, "PNG", optimize=True)
    except OSError as error:
        raise OSError(f"{path}: the screenshot could not be written: {error}") from error
