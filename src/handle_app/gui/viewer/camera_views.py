"""The frame set's images: three cameras and two rectified pairs, with the output drawn over them.

Centroids and labels are the frame's output markers projected into each image with
the calibration (:mod:`handle_app.core.stereo.projection`); in a rectified pair the
epipolar line of a marker is the row through it, drawn across both images.

The images are prepared off the GUI thread (:mod:`~handle_app.gui.viewer.frame_images`):
on a frame change the overlay of the new frame set is drawn at once; its picture
comes from the cache or, a few milliseconds later, from a worker. A view never
shows another frame set's picture: while it waits it shows none ("loading"), or
the same frame set's picture at another size.

Each view zooms with the wheel (about the cursor) and pans by dragging; a double
click enlarges it over the others of its tab (and back). Marker labels are off, on,
or shown for the marker under the cursor only (:class:`LabelMode`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from PySide6.QtCore import QLineF, QPointF, QRectF, Qt, Signal
from PySide6.QtGui import (
    QColor,
    QFont,
    QImage,
    QMouseEvent,
    QPainter,
    QPaintEvent,
    QPen,
    QPixmap,
    QResizeEvent,
    QStaticText,
    QWheelEvent,
)
from PySide6.QtWidgets import QGridLayout, QSizePolicy, QTabWidget, QWidget

from handle_app.core.stereo.rectification import Side
from handle_app.gui.colors import Palette, short_label
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.frame_images import (
    DEFAULT_EXTENT,
    DisplayImage,
    FrameImageLoader,
    FrameImages,
    ImageKey,
    ImageRequest,
    ImageSet,
)
from handle_app.gui.viewer.frame_info import FrameInfo

MARKER_RADIUS_PX = 7.0
EPIPOLAR_COLOR = QColor(255, 255, 255, 70)
LABEL_BACKGROUND = QColor(0, 0, 0, 190)
TITLE_HEIGHT = 16
LABEL_POINT_SIZE = 7.5
REDUCED_DECODE = 2
"""Images shown at half their recorded size or smaller are decoded at half size."""
ZOOM_PER_WHEEL_STEP = 1.25
MAX_ZOOM = 16.0
HOVER_RADIUS_PX = 14.0
"""How near the cursor a marker's centre must be for its label to show on hover."""


class LabelMode(Enum):
    """Which marker labels are drawn over the images."""

    OFF = "off"
    ON = "on"
    HOVER = "on hover"


@dataclass
class ImageOverlay:
    """What is drawn over one image, in the recorded image's pixels (whatever the picture's size).

    Attributes:
        points: (N, 2) marker centres (NaN rows are not drawn). labels, colors: (N,).
        rows: image rows of epipolar lines (rectified images).
    """

    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    labels: list[str] = field(default_factory=list)
    colors: list[tuple[float, float, float]] = field(default_factory=list)
    rows: list[float] = field(default_factory=list)


class _LabelTexts:
    """Laid-out label texts, made once per text (a frame set's labels repeat every frame)."""

    def __init__(self) -> None:
        self._texts: dict[str, QStaticText] = {}

    def get(self, text: str) -> QStaticText:
        static = self._texts.get(text)
        if static is None:
            static = QStaticText(text)
            static.setPerformanceHint(QStaticText.PerformanceHint.AggressiveCaching)
            self._texts[text] = static
        return static


_LABELS = _LabelTexts()
_PENS: dict[tuple[float, float, float], QPen] = {}


_FONTS: dict[str, QFont] = {}


def _label_font(base: QFont) -> QFont:
    """``base`` at the labels' size (made once per base font)."""
    key = base.key()
    font = _FONTS.get(key)
    if font is None:
        font = _FONTS[key] = QFont(base)
        font.setPointSizeF(LABEL_POINT_SIZE)
    return font


_RINGS: dict[tuple[tuple[float, float, float], int, float], tuple[QPixmap, float]] = {}
RING_STEPS_PER_PX = 4
"""Ring radii are drawn to a quarter pixel (zooming asks for many sizes)."""
MAX_RINGS = 4096


def _ring(rgb: tuple[float, float, float], radius: float, ratio: float) -> tuple[QPixmap, float]:
    """A marker's circle of ``radius`` (widget px) in ``rgb`` as a picture, and half its side:
    antialiased circles cost far more to draw than pictures to copy."""
    steps = round(radius * RING_STEPS_PER_PX)
    key = (rgb, steps, ratio)
    ring = _RINGS.get(key)
    if ring is None:
        if len(_RINGS) >= MAX_RINGS:
            _RINGS.clear()
        radius = steps / RING_STEPS_PER_PX
        half = radius + 2.0  # the pen's width and antialiasing
        side = math.ceil(2.0 * half * ratio)
        pixmap = QPixmap(side, side)
        pixmap.setDevicePixelRatio(ratio)
        pixmap.fill(Qt.GlobalColor.transparent)
        painter = QPainter(pixmap)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        painter.setPen(_pen(rgb))
        centre = side / ratio / 2.0
        painter.drawEllipse(QPointF(centre, centre), radius, radius)
        painter.end()
        ring = _RINGS[key] = (pixmap, centre)
    return ring


def _pen(rgb: tuple[float, float, float]) -> QPen:
    pen = _PENS.get(rgb)
    if pen is None:
        pen = _PENS[rgb] = QPen(QColor.fromRgbF(*rgb), 1.5)
    return pen


class ImageView(QWidget):
    """One image scaled to fit, with an :class:`ImageOverlay` and a title.

    ``frame`` is the frame set the content belongs to; ``painted`` is what the last
    paint showed: (frame set, complete), complete when nothing was loading (the
    frame set's picture, or the problem why there is none).
    """

    resized = Signal()
    """The image's size on screen changed (the widget was resized or zoomed)."""
    enlarge_toggled = Signal()

    def __init__(self, title: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = title
        self._image: QImage | None = None
        self._extent = DEFAULT_EXTENT
        self._message = ""
        self.frame: int | None = None
        self.image_frame: int | None = None
        self.loading = False
        self.painted: tuple[int | None, bool] | None = None
        self.overlay = ImageOverlay()
        self.label_mode = LabelMode.HOVER
        self.zoom = 1.0
        self.pan = QPointF(0.0, 0.0)
        """Widget pixels the zoomed image is moved by."""
        self.hovered: int | None = None
        """The overlay point under the cursor (its label shows in :attr:`LabelMode.HOVER`)."""
        self._drag: QPointF | None = None
        self._centres = np.zeros((0, 2))
        self.setMouseTracking(True)
        self.setMinimumSize(160, 120)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)

    def set_content(
        self,
        image: DisplayImage | None,
        overlay: ImageOverlay,
        message: str = "",
        *,
        frame: int | None = None,
        image_frame: int | None = None,
        loading: bool = False,
    ) -> None:
        """Show frame set ``frame``'s ``overlay`` over ``image`` (of frame set ``image_frame``).

        ``image`` None or without a picture: ``message`` (and the image's problem)
        instead; ``loading``: the picture is on its way.
        """
        if image_frame is not None and frame is not None and image_frame != frame:
            raise ValueError(f"the picture of frame set {image_frame} cannot show frame set {frame}")
        self._image = image.image if image is not None else None
        self.image_frame = image_frame if self._image is not None else None
        if image is not None:
            self._extent = image.extent
        problem = image.problem if image is not None else None
        self.overlay = overlay
        self._message = "\n".join(text for text in (problem, message) if text)
        self.frame = frame
        self.loading = loading
        self.update()

    @property
    def message(self) -> str:
        """What is shown instead of (or over) the image."""
        return self._message

    @property
    def image(self) -> QImage | None:
        """The picture shown (its size may be a reduction of the recorded image's)."""
        return self._image

    def fit_rect(self) -> QRectF:
        """Where the whole image is drawn unzoomed, in widget coordinates."""
        width, height = self._extent
        scale = min(self.width() / width, max(self.height() - TITLE_HEIGHT, 1) / height)
        w, h = width * scale, height * scale
        return QRectF((self.width() - w) / 2, TITLE_HEIGHT + (self.height() - TITLE_HEIGHT - h) / 2, w, h)

    def target_rect(self) -> QRectF:
        """Where the recorded image's extent is drawn (zoomed and panned), in widget coordinates."""
        fit = self.fit_rect()
        w, h = fit.width() * self.zoom, fit.height() * self.zoom
        centre = fit.center() + self.pan
        return QRectF(centre.x() - w / 2, centre.y() - h / 2, w, h)

    def set_zoom(self, zoom: float, anchor: QPointF | None = None) -> None:
        """Zoom to ``zoom`` (1: the whole image), keeping widget point ``anchor`` where it is."""
        zoom = float(np.clip(zoom, 1.0, MAX_ZOOM))
        if zoom == 1.0:
            self.pan = QPointF(0.0, 0.0)
        elif anchor is not None:
            centre = self.fit_rect().center() + self.pan
            self.pan += (anchor - centre) * (1.0 - zoom / self.zoom)
        self.zoom = zoom
        self._clamp_pan()
        self.update()
        self.resized.emit()

    def reset_zoom(self) -> None:
        """Show the whole image."""
        self.set_zoom(1.0)

    def _clamp_pan(self) -> None:
        fit = self.fit_rect()
        limit_x = fit.width() * (self.zoom - 1.0) / 2
        limit_y = fit.height() * (self.zoom - 1.0) / 2
        self.pan = QPointF(
            float(np.clip(self.pan.x(), -limit_x, limit_x)), float(np.clip(self.pan.y(), -limit_y, limit_y))
        )

    def set_label_mode(self, mode: LabelMode) -> None:
        """Draw marker labels off, on, or for the marker under the cursor."""
        self.label_mode = mode
        self.update()

    # mouse -------------------------------------------------------------------------
    def wheelEvent(self, event: QWheelEvent) -> None:
        steps = event.angleDelta().y() / 120.0
        self.set_zoom(self.zoom * ZOOM_PER_WHEEL_STEP**steps, event.position())
        event.accept()

    def mousePressEvent(self, event: QMouseEvent) -> None:
        if event.button() == Qt.MouseButton.LeftButton:
            self._drag = event.position()

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        position = event.position()
        if self._drag is not None and self.zoom > 1.0:
            self.pan += position - self._drag
            self._clamp_pan()
            self._drag = position
            self.update()
        hovered = self._point_near(position)
        if hovered != self.hovered:
            self.hovered = hovered
            if self.label_mode is LabelMode.HOVER:
                self.update()

    def mouseReleaseEvent(self, _event: QMouseEvent) -> None:
        self._drag = None

    def mouseDoubleClickEvent(self, _event: QMouseEvent) -> None:
        self.enlarge_toggled.emit()

    def leaveEvent(self, _event: object) -> None:
        if self.hovered is not None:
            self.hovered = None
            self.update()

    def _point_near(self, position: QPointF) -> int | None:
        centres = self._centres
        if len(centres) == 0:
            return None
        with np.errstate(invalid="ignore"):
            distance = np.hypot(centres[:, 0] - position.x(), centres[:, 1] - position.y())
        distance = np.where(np.isfinite(distance), distance, np.inf)
        nearest = int(np.argmin(distance))
        return nearest if distance[nearest] <= HOVER_RADIUS_PX else None

    def shows_reduced(self, reduction: int) -> bool:
        """The picture is drawn at ``1 / reduction`` of its recorded size or smaller."""
        target = self.target_rect()
        ratio = self.devicePixelRatioF()
        width, height = self._extent
        return target.width() * ratio <= width / reduction and target.height() * ratio <= height / reduction

    def resizeEvent(self, event: QResizeEvent) -> None:
        super().resizeEvent(event)
        self.resized.emit()

    def paintEvent(self, _event: QPaintEvent) -> None:
        painter = QPainter(self)
        painter.fillRect(self.rect(), QColor(24, 24, 24))
        painter.setPen(QColor(220, 220, 220))
        painter.drawStaticText(QPointF(4, 0), _LABELS.get(self.title))  # laid out once, not per paint
        if self.loading:
            painter.setPen(QColor(150, 150, 150))
            painter.drawText(
                QRectF(4, 0, self.width() - 8, TITLE_HEIGHT), Qt.AlignmentFlag.AlignRight, "loading…"
            )
        target = self.target_rect()
        painter.setClipRect(QRectF(0, TITLE_HEIGHT, self.width(), self.height() - TITLE_HEIGHT))
        if self._image is not None:
            painter.drawImage(target, self._image)
        self._paint_overlay(painter, target)
        painter.setClipping(False)
        if self._message:
            painter.setPen(QColor(255, 200, 120))
            painter.drawText(self.fit_rect().adjusted(8, 8, -8, -8), Qt.TextFlag.TextWordWrap, self._message)
        if self.zoom > 1.0:
            painter.setPen(QColor(150, 150, 150))
            painter.drawText(
                QRectF(4, 0, self.width() - 80, TITLE_HEIGHT),
                Qt.AlignmentFlag.AlignRight,
                f"{self.zoom:.1f}x",
            )
        painter.end()
        self.painted = (self.frame, not self.loading)

    def _paint_overlay(self, painter: QPainter, target: QRectF) -> None:
        scale = target.width() / self._extent[0]
        overlay = self.overlay
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        if overlay.rows:
            painter.setRenderHint(QPainter.RenderHint.Antialiasing, False)  # rows: crisp and cheaper
            painter.setPen(QPen(EPIPOLAR_COLOR, 1.0))
            ys = target.top() + (np.asarray(overlay.rows) + 0.5) * scale
            left, right = target.left(), target.right()
            painter.drawLines(
                [
                    QLineF(left, y, right, y)
                    for y in ys[(ys >= target.top()) & (ys <= target.bottom())].tolist()
                ]
            )
            painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        if len(overlay.points) == 0:
            self._centres = np.zeros((0, 2))
            return
        centres = np.column_stack(
            [
                target.left() + (overlay.points[:, 0] + 0.5) * scale,
                target.top() + (overlay.points[:, 1] + 0.5) * scale,
            ]
        )  # (N, 2) widget coordinates
        self._centres = centres
        with np.errstate(invalid="ignore"):
            shown = (
                np.isfinite(centres).all(axis=1)
                & (centres[:, 0] >= target.left())
                & (centres[:, 0] <= target.right())
                & (centres[:, 1] >= target.top())
                & (centres[:, 1] <= target.bottom())
            )
        radius = MARKER_RADIUS_PX * scale + 2
        drawn = np.flatnonzero(shown)
        colors, points = overlay.colors, centres.tolist()
        ratio = self.devicePixelRatioF()
        for k in drawn.tolist():  # each circle a picture drawn once per colour and size
            ring, half = _ring(colors[k], radius, ratio)
            x, y = points[k]
            painter.drawPixmap(QPointF(x - half, y - half), ring)
        if self.label_mode is LabelMode.ON:
            labelled = drawn
        elif self.label_mode is LabelMode.HOVER and self.hovered is not None and shown[self.hovered]:
            labelled = np.array([self.hovered])
        else:
            return
        painter.setFont(_label_font(painter.font()))
        ascent = painter.fontMetrics().ascent()
        for index in labelled:  # over every circle, so none hides a label
            label = overlay.labels[index]
            if not label:
                continue
            corner = QPointF(float(centres[index, 0]) + 6, float(centres[index, 1]) - 6 - ascent)
            if self.label_mode is LabelMode.HOVER:
                text = _LABELS.get(label)
                box = QRectF(corner, text.size()).adjusted(-2, -1, 2, 1)
                painter.fillRect(box, LABEL_BACKGROUND)
            painter.setPen(_pen(overlay.colors[index]))
            painter.drawStaticText(corner, _LABELS.get(label))


class CameraViews(QTabWidget):
    """Tabs "Cameras" (1, 2, 3 and the frame set's summary) and "Rectified pairs" (1 and 2)."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.label_mode = LabelMode.HOVER
        self.joint_palette = Palette.of_session(model.session)
        self.enlarged: ImageView | None = None
        self.loader = FrameImageLoader(model, self)
        self.camera_views = {c: ImageView(f"camera {c}") for c in (1, 2, 3)}
        self.pair_views = {
            (pair, side): ImageView(f"pair {pair} {side.name.lower()} (camera {cams[side]}), rectified")
            for pair, cams in ((1, (1, 2)), (2, (2, 3)))
            for side in Side
        }
        cameras = QWidget()
        grid = QGridLayout(cameras)
        grid.setContentsMargins(2, 2, 2, 2)
        grid.addWidget(self.camera_views[1], 0, 0)
        grid.addWidget(self.camera_views[2], 0, 1)
        grid.addWidget(self.camera_views[3], 1, 0)
        self.frame_info = FrameInfo(model)
        grid.addWidget(self.frame_info, 1, 1)
        pairs = QWidget()
        pair_grid = QGridLayout(pairs)
        pair_grid.setContentsMargins(2, 2, 2, 2)
        for (pair, side), view in self.pair_views.items():
            pair_grid.addWidget(view, pair - 1, int(side))
        self.addTab(cameras, "Cameras")
        self.addTab(pairs, "Rectified pairs")
        self._overlays: dict[ImageKey, ImageOverlay] = {}
        self._note = ""
        self._request: ImageRequest | None = None
        self.loader.ready.connect(self._on_ready)
        for view in self.views(ImageSet.CAMERAS) + self.views(ImageSet.PAIRS):
            view.resized.connect(self._on_view_resized)
            view.enlarge_toggled.connect(lambda view=view: self.toggle_enlarged(view))
        self.currentChanged.connect(lambda _i: self.refresh())
        model.session_changed.connect(self._on_session)
        model.frame_changed.connect(lambda _f: self.refresh())
        model.outputs_changed.connect(self.refresh)
        self.refresh()

    def _on_session(self) -> None:
        self.joint_palette = Palette.of_session(self.model.session)
        for view in self.views(ImageSet.CAMERAS) + self.views(ImageSet.PAIRS):
            view.reset_zoom()
        self.refresh()

    def set_label_mode(self, mode: LabelMode) -> None:
        """Marker labels off, on, or on hover, in every view."""
        self.label_mode = mode
        for view in self.views(ImageSet.CAMERAS) + self.views(ImageSet.PAIRS):
            view.set_label_mode(mode)

    def toggle_enlarged(self, view: ImageView) -> None:
        """Show ``view`` alone in its tab, or all of them again."""
        enlarge = self.enlarged is not view
        self.enlarged = view if enlarge else None
        siblings = (
            self.camera_views.values() if view in self.camera_views.values() else self.pair_views.values()
        )
        for other in siblings:
            other.setVisible(not enlarge or other is view)
        if view in self.camera_views.values():
            self.frame_info.setVisible(not enlarge)
        view.reset_zoom()

    @property
    def image_set(self) -> ImageSet:
        """The images of the visible tab."""
        return ImageSet.CAMERAS if self.currentIndex() == 0 else ImageSet.PAIRS

    def views(self, image_set: ImageSet | None = None) -> list[ImageView]:
        """The image views of ``image_set`` (default: the visible tab's), in display order."""
        image_set = self.image_set if image_set is None else image_set
        return [self._view(key) for key in image_set.keys]

    def _view(self, key: ImageKey) -> ImageView:
        return self.camera_views[key] if isinstance(key, int) else self.pair_views[key]

    def reduction(self) -> int:
        """1, or :data:`REDUCED_DECODE` when every visible view draws its image that small."""
        views = self.views()
        return REDUCED_DECODE if all(view.shows_reduced(REDUCED_DECODE) for view in views) else 1

    def _on_view_resized(self) -> None:
        request = self._request
        if (
            request is not None
            and request.image_set is self.image_set
            and request.reduction != self.reduction()
        ):
            self.refresh()

    # the output's markers, projected --------------------------------------------
    def _points(self) -> tuple[np.ndarray, list[str], list[tuple[float, float, float]], str]:
        state = self.model.output()
        if state.config is None:
            return np.zeros((0, 3)), [], [], state.problem or ""
        config = state.config
        points = [m.position for m in config.markers] + list(config.unassigned)
        labels = [short_label(m.finger, m.name) for m in config.markers] + ["?"] * len(config.unassigned)
        palette = self.joint_palette
        colors = [palette.joint(m.finger, m.name) for m in config.markers]
        colors += [palette.finger("")] * len(config.unassigned)
        return np.array(points, dtype=np.float64).reshape(-1, 3), labels, colors, ""

    def _make_overlays(self, image_set: ImageSet) -> tuple[dict[ImageKey, ImageOverlay], str]:
        points, labels, colors, note = self._points()
        overlays: dict[ImageKey, ImageOverlay] = {}
        if image_set is ImageSet.CAMERAS:
            for camera in ImageSet.CAMERAS.keys:
                assert isinstance(camera, int)
                projection = self.model.projections.get(camera)
                pixels = projection.project(points) if projection is not None else np.zeros((0, 2))
                overlays[camera] = ImageOverlay(pixels, labels, colors) if len(pixels) else ImageOverlay()
            return overlays, note
        for pair in (1, 2):
            rectified = self.model.rectified_pair(pair)
            if isinstance(rectified, str):
                continue
            left = rectified.project(Side.LEFT, points)
            rows = [float(v) for v in left[:, 1] if np.isfinite(v)]
            for side in Side:
                pixels = left if side is Side.LEFT else rectified.project(side, points)
                overlays[(pair, side)] = (
                    ImageOverlay(pixels, labels, colors, rows) if len(pixels) else ImageOverlay()
                )
        return overlays, note

    # showing -----------------------------------------------------------------------
    def refresh(self) -> None:
        """Show the visible tab for the model's current frame set (its picture now or soon)."""
        frame = self.model.current_frame
        image_set = self.image_set
        if self.model.session is None or frame is None:
            self._request = None
            for view in self.views(image_set):
                view.set_content(None, ImageOverlay(), "no session")
            self.frame_info.set_image_problems(None, [])
            return
        self._overlays, self._note = self._make_overlays(image_set)
        self._request = ImageRequest(frame, image_set, self.reduction())
        images = self.loader.request(self._request)
        if images is not None:
            self._show(images, loading=False)
            return
        placeholder = self.loader.cached_any(frame, image_set)  # the same frame set at another size
        self._show(placeholder, loading=True)

    def _on_ready(self, images: FrameImages) -> None:
        if images.request == self._request:
            self._show(images, loading=False)

    def _show(self, images: FrameImages | None, *, loading: bool) -> None:
        request = self._request
        assert request is not None
        for key in request.image_set.keys:
            image = images.images.get(key) if images is not None else None
            rectified = self.model.rectified_pair(key[0]) if isinstance(key, tuple) else None
            message = rectified if isinstance(rectified, str) and image is None else self._note
            self._view(key).set_content(
                image,
                self._overlays.get(key, ImageOverlay()),
                message,
                frame=request.frame,
                image_frame=images.frame if images is not None else None,
                loading=loading,
            )
        if images is not None and not loading:
            self.frame_info.set_image_problems(request.frame, images.problems)
