"""A small plot of values over a session's frame sets, the current frame marked, click to jump.

Drawn with QPainter (no plotting library) once into a cached pixmap; a frame
change paints the pixmap and the current-frame marker only. Curves break where a
value is NaN (an unprocessed or degraded frame set). Used for the thesis's figures 6.9-6.13:
flexion of the thumb's and index finger's joints and the fingertip centre distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import (
    QColor,
    QMouseEvent,
    QPainter,
    QPainterPath,
    QPaintEvent,
    QPen,
    QPixmap,
    QResizeEvent,
)
from PySide6.QtWidgets import QSizePolicy, QWidget

MARGIN_LEFT, MARGIN_RIGHT, MARGIN_TOP, MARGIN_BOTTOM = 46, 8, 18, 16


@dataclass(frozen=True, eq=False)
class Curve:
    """One series: (F,) values over the plot's frames, NaN where missing."""

    label: str
    values: np.ndarray
    color: tuple[float, float, float]


class TrajectoryPlot(QWidget):
    """Curves over frame sets; ``frame_clicked(int)`` when the user clicks a frame set."""

    frame_clicked = Signal(int)

    def __init__(self, title: str, unit: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = title
        self.unit = unit
        self.frames = np.zeros(0, dtype=np.int64)
        self.curves: list[Curve] = []
        self.note = ""
        self.current: int | None = None
        self.painted_current: int | None = None
        """The frame set the last paint marked."""
        self._background: QPixmap | None = None
        self.setMinimumHeight(90)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setCursor(Qt.CursorShape.PointingHandCursor)

    def set_data(self, frames: np.ndarray, curves: list[Curve], *, note: str = "") -> None:
        """Plot ``curves`` over (F,) ``frames``; ``note`` is shown where there is nothing to plot."""
        self.frames = np.asarray(frames, dtype=np.int64)
        self.curves = curves
        self.note = note
        self._background = None
        self.update()

    def set_current(self, frame: int | None) -> None:
        """Mark frame set ``frame``."""
        self.current = frame
        self.update()

    def resizeEvent(self, event: QResizeEvent) -> None:
        super().resizeEvent(event)
        self._background = None

    # geometry -------------------------------------------------------------------
    def _plot_rect(self) -> QRectF:
        return QRectF(
            MARGIN_LEFT,
            MARGIN_TOP,
            max(1.0, self.width() - MARGIN_LEFT - MARGIN_RIGHT),
            max(1.0, self.height() - MARGIN_TOP - MARGIN_BOTTOM),
        )

    def _frame_range(self) -> tuple[float, float]:
        if len(self.frames) == 0:
            return 0.0, 1.0
        first, last = float(self.frames[0]), float(self.frames[-1])
        return first, max(last, first + 1.0)

    def _value_range(self) -> tuple[float, float] | None:
        finite = [c.values[np.isfinite(c.values)] for c in self.curves]
        values = np.concatenate(finite) if finite else np.zeros(0)
        if len(values) == 0:
            return None
        low, high = float(values.min()), float(values.max())
        pad = max(1.0, 0.08 * (high - low))
        return low - pad, high + pad

    def frame_at(self, x: float) -> int | None:
        """The frame set nearest to widget x-coordinate ``x``."""
        if len(self.frames) == 0:
            return None
        rect = self._plot_rect()
        first, last = self._frame_range()
        frame = first + (x - rect.left()) / rect.width() * (last - first)
        return int(self.frames[int(np.argmin(np.abs(self.frames - frame)))])

    def mousePressEvent(self, event: QMouseEvent) -> None:
        frame = self.frame_at(event.position().x())
        if frame is not None:
            self.frame_clicked.emit(frame)

    # drawing ---------------------------------------------------------------------
    def paintEvent(self, _event: QPaintEvent) -> None:
        ratio = self.devicePixelRatioF()
        background = self._background
        if background is None or background.devicePixelRatio() != ratio:
            background = self._background = self._draw_background(ratio)
        painter = QPainter(self)
        painter.drawPixmap(0, 0, background)
        if self.current is not None and len(self.frames):
            rect = self._plot_rect()
            first, last = self._frame_range()
            x = rect.left() + (float(self.current) - first) / (last - first) * rect.width()
            painter.setRenderHint(QPainter.RenderHint.Antialiasing)
            painter.setPen(QPen(QColor(220, 40, 40), 1.5))
            painter.drawLine(QPointF(x, rect.top()), QPointF(x, rect.bottom()))
        painter.end()
        self.painted_current = self.current

    def _draw_background(self, ratio: float) -> QPixmap:
        """Everything but the current-frame marker, at device pixel ratio ``ratio``."""
        pixmap = QPixmap(max(1, round(self.width() * ratio)), max(1, round(self.height() * ratio)))
        pixmap.setDevicePixelRatio(ratio)
        painter = QPainter(pixmap)
        painter.setFont(self.font())
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        painter.fillRect(self.rect(), QColor(250, 250, 250))
        rect = self._plot_rect()
        painter.setPen(QColor(40, 40, 40))
        painter.drawText(
            QRectF(MARGIN_LEFT, 0, rect.width(), MARGIN_TOP), Qt.AlignmentFlag.AlignLeft, self.title
        )
        painter.setPen(QPen(QColor(160, 160, 160), 1.0))
        painter.drawRect(rect)
        first, last = self._frame_range()
        value_range = self._value_range()

        def x_of(frame: float) -> float:
            return rect.left() + (frame - first) / (last - first) * rect.width()

        if value_range is None:
            painter.setPen(QColor(120, 120, 120))
            painter.drawText(
                rect, Qt.AlignmentFlag.AlignCenter | Qt.TextFlag.TextWordWrap, self.note or "no data"
            )
        else:
            low, high = value_range

            def y_of(value: float) -> float:
                return rect.bottom() - (value - low) / (high - low) * rect.height()

            painter.setPen(QColor(90, 90, 90))
            for value in np.linspace(low, high, 3):
                y = y_of(float(value))
                painter.drawText(
                    QRectF(0, y - 8, MARGIN_LEFT - 4, 16), Qt.AlignmentFlag.AlignRight, f"{value:.0f}"
                )
            painter.drawText(
                QRectF(2, rect.bottom(), MARGIN_LEFT, MARGIN_BOTTOM), Qt.AlignmentFlag.AlignLeft, self.unit
            )
            legend_x = rect.left() + 6
            for curve in self.curves:
                path = QPainterPath()
                pen_down = False
                for frame, value in zip(self.frames, curve.values, strict=True):
                    if not np.isfinite(value):
                        pen_down = False
                        continue
                    point = QPointF(x_of(float(frame)), y_of(float(value)))
                    if pen_down:
                        path.lineTo(point)
                    else:
                        path.moveTo(point)
                        pen_down = True
                color = QColor.fromRgbF(*curve.color)
                painter.setPen(QPen(color, 1.6))
                painter.drawPath(path)
                painter.drawText(QPointF(legend_x, rect.top() + 12), curve.label)
                legend_x += painter.fontMetrics().horizontalAdvance(curve.label) + 14
        painter.setPen(QColor(90, 90, 90))
        painter.drawText(
            QRectF(rect.left(), rect.bottom(), rect.width(), MARGIN_BOTTOM),
            Qt.AlignmentFlag.AlignRight,
            f"frame set {int(first)}-{int(last)}",
        )
        painter.end()
        return pixmap
