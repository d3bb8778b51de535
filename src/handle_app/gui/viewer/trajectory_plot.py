"""A plot of values over a session's time, built on pyqtgraph: the current frame set marked.

Time in seconds from the session's first frame set on the x axis (with ticks), the
wheel zooms and a drag pans (the panel links the plots' time axes), a crosshair
follows the mouse with a read-out of the time and value, and a click makes the
nearest frame set current. Curves break where a value is NaN (an unprocessed or
degraded frame set); samples a curve marks as filled (``Curve.filled``, e.g. by gap
filling) are drawn dashed. Long sessions are drawn downsampled to the view's width.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRect, QRectF, QSize, Qt, Signal
from PySide6.QtGui import QColor, QPainter, QPen
from PySide6.QtWidgets import QGraphicsItem, QGraphicsSceneMouseEvent, QVBoxLayout, QWidget

BACKGROUND = "#fafafa"
CURRENT_COLOR = QColor(220, 40, 40)
CROSSHAIR_COLOR = QColor(120, 120, 120)
LINE_WIDTH = 1.6
LONG_SERIES = 5000
"""Series longer than this are drawn with 1-px lines: Qt's raster engine draws wider
antialiased lines some 50x slower (2.5 s for a 108,000-sample session's plot)."""

pg.setConfigOptions(antialias=True, foreground="#404040", background=BACKGROUND)


@dataclass(frozen=True, eq=False)
class Curve:
    """One series: (F,) ``values`` over the plot's frame sets, NaN where missing.

    ``filled``: (F,) bool, True where a value was filled in rather than measured
    (drawn dashed), or None where every value is measured.
    """

    label: str
    values: np.ndarray
    color: tuple[float, float, float]
    filled: np.ndarray | None = None


def split_filled(values: np.ndarray, filled: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """(measured, filled) copies of (F,) ``values``, NaN elsewhere; each filled run keeps the
    measured samples either side, so its dashes join the solid line."""
    if filled is None or not np.any(filled):
        return values, None
    filled = np.asarray(filled, dtype=bool)
    measured = np.where(filled, np.nan, values)
    reach = filled.copy()
    reach[:-1] |= filled[1:]
    reach[1:] |= filled[:-1]
    return measured, np.where(reach, values, np.nan)


class _PlotView(pg.PlotWidget):
    """A plot widget that draws the current-frame line over the scene itself.

    Not a scene item: moving an item makes each plot's scene process its dirty items
    in a queued call of its own, and each of those was a repaint and flush of the
    window after the one that painted the frame change; the line is a foreground
    that a frame change repaints with the rest of the window, in the same paint.
    ``on_painted`` is called after each paint of the line.
    """

    def __init__(self, on_painted: Callable[[], None]) -> None:
        super().__init__()
        self.marker: float | None = None
        """The current frame set's time (x, seconds), or None for no line."""
        self._on_painted = on_painted
        self._pen = QPen(CURRENT_COLOR, 1.5)
        self._pen.setCosmetic(True)

    def set_marker(self, seconds: float | None) -> None:
        """Draw the line at ``seconds`` (None: no line); repaints its old and new columns."""
        if seconds == self.marker:
            return
        for column in (self._column(self.marker), self._column(seconds)):
            if column is not None:
                self.viewport().update(QRect(math.floor(column) - 2, 0, 5, self.viewport().height()))
        self.marker = seconds

    def _column(self, seconds: float | None) -> float | None:
        if seconds is None:
            return None
        view = self.getPlotItem().vb
        return self.mapFromScene(view.mapViewToScene(QPointF(seconds, 0.0))).x() + 0.0

    def drawForeground(self, painter: QPainter, rect: QRectF) -> None:
        super().drawForeground(painter, rect)
        if self.marker is not None:
            view = self.getPlotItem().vb
            area = view.sceneBoundingRect()  # the plot's area in scene coordinates
            x = view.mapViewToScene(QPointF(self.marker, 0.0)).x()
            if area.left() <= x <= area.right():
                painter.setPen(self._pen)
                painter.drawLine(QPointF(x, area.top()), QPointF(x, area.bottom()))
        self._on_painted()


class TrajectoryPlot(QWidget):
    """Curves over the session's time; ``frame_clicked(int)`` when the user clicks a frame set.

    ``painted_current`` is the frame set the current-frame line showed when last painted.
    """

    frame_clicked = Signal(int)

    def __init__(self, title: str, unit: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = title
        self.unit = unit
        self.frames = np.zeros(0, dtype=np.int64)
        self.times = np.zeros(0)
        self.curves: list[Curve] = []
        self.note = ""
        self.current: int | None = None
        self.painted_current: int | None = None
        self.widget = _PlotView(self._marker_painted)
        self.widget.setMinimumHeight(90)
        self.item = self.widget.getPlotItem()
        self.item.setTitle(title, size="9pt", justify="left")
        self.item.setLabel("left", unit)
        self.item.setLabel("bottom", "time", units="s")
        self.item.getAxis("bottom").enableAutoSIPrefix(False)  # seconds, never ms or ks
        self.item.showGrid(x=True, y=True, alpha=0.15)
        self.item.setDownsampling(auto=True, mode="peak")
        self.item.setClipToView(True)
        self.item.setMenuEnabled(False)
        self.legend = self.item.addLegend(offset=(6, 2), labelTextSize="8pt", colCount=4)
        # the axes (with their grid over the whole plot) and the legend kept as pictures too:
        # a frame change repaints the strips the current-frame line leaves and enters, and
        # replaying the axes' ticks and labels there cost more than the rest of the plot's paint
        for part in (self.item.getAxis("left"), self.item.getAxis("bottom"), self.legend):
            part.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        self.crosshair_x = pg.InfiniteLine(angle=90, movable=False, pen=pg.mkPen(CROSSHAIR_COLOR, width=1))
        self.crosshair_y = pg.InfiniteLine(angle=0, movable=False, pen=pg.mkPen(CROSSHAIR_COLOR, width=1))
        self.readout = pg.TextItem(color="#303030", anchor=(0, 1))
        self.message = pg.TextItem(color="#787878", anchor=(0.5, 0.5))
        for item in (self.crosshair_x, self.crosshair_y):
            self.item.addItem(item, ignoreBounds=True)
        self.item.addItem(self.readout, ignoreBounds=True)
        self.item.addItem(self.message, ignoreBounds=True)
        self.set_crosshair(None)
        self._items: list[pg.PlotDataItem] = []
        self._span: tuple[float, float] | None = None
        self.widget.scene().sigMouseMoved.connect(self._on_mouse_moved)
        self.widget.scene().sigMouseClicked.connect(self._on_mouse_clicked)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.widget)

    def sizeHint(self) -> QSize:
        """Small: the images and the 3D view come first (pyqtgraph's own hint is 600 x 480)."""
        return QSize(400, 140)

    # data --------------------------------------------------------------------------
    def set_data(
        self, frames: np.ndarray, curves: list[Curve], *, times: np.ndarray | None = None, note: str = ""
    ) -> None:
        """Plot ``curves`` over (F,) ``frames`` at (F,) ``times`` (seconds; default: the frame
        numbers); ``note`` is shown where there is nothing to plot."""
        self.frames = np.asarray(frames, dtype=np.int64)
        self.times = np.asarray(times if times is not None else self.frames, dtype=np.float64)
        self.curves = curves
        self.note = note
        for item in self._items:
            self.item.removeItem(item)
        self.legend.clear()
        self._items = []
        span = (
            (float(self.times[0]), float(max(self.times[-1], self.times[0] + 1e-3)))
            if len(self.times)
            else None
        )
        if span is not None and span != self._span:  # a new session: all of it (a refill keeps the zoom)
            self.item.setXRange(*span, padding=0.01)  # before the curves: they downsample to it
        self._span = span
        plotted = False
        width = LINE_WIDTH if len(self.times) <= LONG_SERIES else 1.0
        for curve in curves:
            measured, filled = split_filled(np.asarray(curve.values, dtype=np.float64), curve.filled)
            color = QColor.fromRgbF(*curve.color)
            solid = pg.PlotDataItem(
                self.times,
                measured,
                pen=pg.mkPen(color, width=width),
                connect="finite",
                name=curve.label,
            )
            self._add(solid)
            if filled is not None:
                dashed = pg.mkPen(color, width=width, style=Qt.PenStyle.DashLine)
                self._add(pg.PlotDataItem(self.times, filled, pen=dashed, connect="finite"))
            plotted = plotted or bool(np.isfinite(curve.values).any())
        self.message.setText("" if plotted else (note or "no data"))
        self.item.enableAutoRange(axis="y")
        self._place_message()
        self.set_current(self.current)

    def _add(self, item: pg.PlotDataItem) -> None:
        # kept as a picture: moving the current-frame line over a curve repaints no path
        item.curve.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        self.item.addItem(item)
        item.viewRangeChanged()  # downsampled to the view now that it has one
        self._items.append(item)

    def _place_message(self) -> None:
        (x0, x1), (y0, y1) = self.item.viewRange()
        self.message.setPos((x0 + x1) / 2, (y0 + y1) / 2)

    def time_of(self, frame: int) -> float | None:
        """The time of frame set ``frame`` on the x axis, or None if the plot has no such set."""
        row = int(np.searchsorted(self.frames, frame))
        if row < len(self.frames) and int(self.frames[row]) == frame:
            return float(self.times[row])
        return None

    def frame_at_time(self, seconds: float) -> int | None:
        """The frame set nearest to time ``seconds``."""
        if len(self.frames) == 0:
            return None
        return int(self.frames[int(np.argmin(np.abs(self.times - seconds)))])

    def set_current(self, frame: int | None) -> None:
        """Mark frame set ``frame``."""
        self.current = frame
        seconds = self.time_of(frame) if frame is not None else None
        self.widget.set_marker(seconds)
        if seconds is None:
            self.painted_current = frame  # nothing to mark: nothing to wait for

    def _marker_painted(self) -> None:
        if self.widget.marker is not None:
            self.painted_current = self.current

    # mouse --------------------------------------------------------------------------
    def set_crosshair(self, point: QPointF | None) -> None:
        """Put the crosshair on data point ``point`` (x seconds, y value), or hide it."""
        for item in (self.crosshair_x, self.crosshair_y, self.readout):
            item.setVisible(point is not None)
        if point is None:
            return
        self.crosshair_x.setValue(point.x())
        self.crosshair_y.setValue(point.y())
        frame = self.frame_at_time(point.x())
        suffix = f" · frame set {frame}" if frame is not None else ""
        self.readout.setText(f"{point.x():.3f} s, {point.y():.1f} {self.unit}{suffix}")
        self.readout.setPos(point)

    def _on_mouse_moved(self, position: QPointF) -> None:
        view = self.item.vb
        if not self.item.sceneBoundingRect().contains(position) or len(self.frames) == 0:
            self.set_crosshair(None)
            return
        self.set_crosshair(view.mapSceneToView(position))

    def _on_mouse_clicked(self, event: QGraphicsSceneMouseEvent) -> None:
        if event.button() != Qt.MouseButton.LeftButton:
            return
        point = self.item.vb.mapSceneToView(event.scenePos())
        frame = self.frame_at_time(point.x())
        if frame is not None:
            self.frame_clicked.emit(frame)

    def click_time(self, seconds: float) -> None:
        """What a click at time ``seconds`` does (for keyboard-free tests and scripts)."""
        frame = self.frame_at_time(seconds)
        if frame is not None:
            self.frame_clicked.emit(frame)

    def scene_position_of(self, seconds: float, value: float) -> QPointF:
        """Scene coordinates of data point (``seconds``, ``value``)."""
        return self.item.vb.mapViewToScene(QPointF(seconds, value))

    def pen_styles(self) -> list[Qt.PenStyle]:
        """The line style of each drawn series, in order (solid, dashed for filled samples)."""
        return [QPen(item.opts["pen"]).style() for item in self._items]
