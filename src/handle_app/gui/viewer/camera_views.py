"""The frame set's images: three cameras and two rectified pairs, with the output drawn over them.

Centroids and labels are the frame's output markers projected into each image with
the calibration (:mod:`handle_app.core.stereo.projection`); in a rectified pair the
epipolar line of a marker is the row through it, drawn across both images.

The images are prepared off the GUI thread (:mod:`~handle_app.gui.viewer.frame_images`):
on a frame change the overlay of the new frame set is drawn at once; its picture
comes from the cache or, a few milliseconds later, from a worker. A view never
shows another frame set's picture: while it waits it shows none ("loading"), or
the same frame set's picture at another size.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from PySide6.QtCore import QLineF, QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QColor, QFont, QImage, QPainter, QPaintEvent, QPen, QResizeEvent, QStaticText
from PySide6.QtWidgets import QGridLayout, QSizePolicy, QTabWidget, QWidget

from handle_app.core.stereo.rectification import Side
from handle_app.gui.colors import short_label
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
from handle_app.gui.viewer.hand_gl_view import finger_rgb

MARKER_RADIUS_PX = 7.0
EPIPOLAR_COLOR = QColor(255, 255, 255, 70)
TITLE_HEIGHT = 16
LABEL_POINT_SIZE = 7.5
REDUCED_DECODE = 2
"""Images shown at half their recorded size or smaller are decoded at half size."""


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

    def target_rect(self) -> QRectF:
        """Where the recorded image's extent is drawn, in widget coordinates."""
        width, height = self._extent
        scale = min(self.width() / width, (self.height() - TITLE_HEIGHT) / height)
        w, h = width * scale, height * scale
        return QRectF((self.width() - w) / 2, TITLE_HEIGHT + (self.height() - TITLE_HEIGHT - h) / 2, w, h)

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
        painter.drawText(QRectF(4, 0, self.width() - 8, TITLE_HEIGHT), Qt.AlignmentFlag.AlignLeft, self.title)
        if self.loading:
            painter.setPen(QColor(150, 150, 150))
            painter.drawText(
                QRectF(4, 0, self.width() - 8, TITLE_HEIGHT), Qt.AlignmentFlag.AlignRight, "loading…"
            )
        target = self.target_rect()
        if self._image is not None:
            painter.drawImage(target, self._image)
        self._paint_overlay(painter, target)
        if self._message:
            painter.setPen(QColor(255, 200, 120))
            painter.drawText(target.adjusted(8, 8, -8, -8), Qt.TextFlag.TextWordWrap, self._message)
        painter.end()
        self.painted = (self.frame, not self.loading)

    def _paint_overlay(self, painter: QPainter, target: QRectF) -> None:
        scale = target.width() / self._extent[0]
        overlay = self.overlay
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        if overlay.rows:
            painter.setPen(QPen(EPIPOLAR_COLOR, 1.0))
            ys = target.top() + (np.asarray(overlay.rows) + 0.5) * scale
            left, right = target.left(), target.right()
            painter.drawLines(
                [QLineF(left, y, right, y) for y in ys[(ys >= target.top()) & (ys <= target.bottom())]]
            )
        if len(overlay.points) == 0:
            return
        centres = np.column_stack(
            [
                target.left() + (overlay.points[:, 0] + 0.5) * scale,
                target.top() + (overlay.points[:, 1] + 0.5) * scale,
            ]
        )  # (N, 2) widget coordinates
        with np.errstate(invalid="ignore"):
            shown = (
                np.isfinite(centres).all(axis=1)
                & (centres[:, 0] >= target.left())
                & (centres[:, 0] <= target.right())
                & (centres[:, 1] >= target.top())
                & (centres[:, 1] <= target.bottom())
            )
        font = QFont(painter.font())
        font.setPointSizeF(LABEL_POINT_SIZE)
        painter.setFont(font)
        radius = MARKER_RADIUS_PX * scale + 2
        ascent = painter.fontMetrics().ascent()
        for index in np.flatnonzero(shown):
            x, y = float(centres[index, 0]), float(centres[index, 1])
            painter.setPen(_pen(overlay.colors[index]))
            painter.drawEllipse(QPointF(x, y), radius, radius)
            label = overlay.labels[index]
            if label:
                painter.drawStaticText(QPointF(x + 6, y - 6 - ascent), _LABELS.get(label))


class CameraViews(QTabWidget):
    """Tabs "Cameras" (1, 2, 3 and the frame set's summary) and "Rectified pairs" (1 and 2)."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.show_labels = True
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
        self.currentChanged.connect(lambda _i: self.refresh())
        model.session_changed.connect(self.refresh)
        model.frame_changed.connect(lambda _f: self.refresh())
        model.outputs_changed.connect(self.refresh)
        self.refresh()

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
        colors = [finger_rgb(m.finger) for m in config.markers] + [finger_rgb("")] * len(config.unassigned)
        return np.array(points, dtype=np.float64).reshape(-1, 3), labels, colors, ""

    def _make_overlays(self, image_set: ImageSet) -> tuple[dict[ImageKey, ImageOverlay], str]:
        points, labels, colors, note = self._points()
        if not self.show_labels:
            labels = [""] * len(labels)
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
