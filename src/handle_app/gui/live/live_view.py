"""One live camera image: a BGR array painted as a QImage, aspect-fit, with an optional box.

The widget keeps the array it was given (the QImage wraps it without a copy) and
paints on the next repaint; it computes nothing. ``painted`` counts the frames
painted (the screenshot waits for the first).
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QRect, QRectF, QSize, Qt
from PySide6.QtGui import QColor, QImage, QPainter, QPaintEvent, QPen
from PySide6.QtWidgets import QSizePolicy, QWidget


class LiveImageView(QWidget):
    """Shows an (H, W, 3) uint8 BGR or (H, W) uint8 image, a title, and a box in image pixels."""

    def __init__(self, title: str = "", parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = title
        self.message = "no image"
        self.box: QRect | None = None
        self.box_color = QColor(255, 255, 255)
        self.painted = 0
        self._array: np.ndarray | None = None
        self._image: QImage | None = None
        self.setMinimumSize(240, 180)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)

    def sizeHint(self) -> QSize:
        return QSize(480, 360)

    @property
    def image_array(self) -> np.ndarray | None:
        """The array shown, or None."""
        return self._array

    def set_image(self, image: np.ndarray | None, *, message: str = "no image") -> None:
        """Show ``image`` (BGR or grey, uint8), or ``message`` where it is None."""
        if image is None:
            self._array, self._image = None, None
            self.message = message
        else:
            array = np.ascontiguousarray(image)
            height, width = array.shape[:2]
            if array.ndim == 2:
                qimage = QImage(array.data, width, height, array.strides[0], QImage.Format.Format_Grayscale8)
            else:
                qimage = QImage(array.data, width, height, array.strides[0], QImage.Format.Format_BGR888)
            self._array, self._image = array, qimage
        self.update()

    def image_rect(self) -> QRectF:
        """Where the image is painted in widget coordinates (aspect-fit, centred)."""
        if self._image is None:
            return QRectF(self.rect())
        w, h = self._image.width(), self._image.height()
        scale = min(self.width() / w, self.height() / h)
        return QRectF((self.width() - w * scale) / 2, (self.height() - h * scale) / 2, w * scale, h * scale)

    def paintEvent(self, event: QPaintEvent) -> None:
        painter = QPainter(self)
        painter.fillRect(self.rect(), QColor(20, 20, 20))
        if self._image is not None:
            target = self.image_rect()
            painter.drawImage(target, self._image)
            if self.box is not None:
                scale = target.width() / self._image.width()
                box = QRectF(
                    target.left() + self.box.left() * scale,
                    target.top() + self.box.top() * scale,
                    self.box.width() * scale,
                    self.box.height() * scale,
                )
                painter.setPen(QPen(self.box_color, 2))
                painter.drawRect(box)
            self.painted += 1
        else:
            painter.setPen(QColor(170, 170, 170))
            painter.drawText(
                self.rect(), Qt.AlignmentFlag.AlignCenter | Qt.TextFlag.TextWordWrap, self.message
            )
        if self.title:
            painter.setPen(QColor(235, 235, 235))
            painter.drawText(QRectF(8, 4, self.width() - 16, 20), Qt.AlignmentFlag.AlignLeft, self.title)
        painter.end()
