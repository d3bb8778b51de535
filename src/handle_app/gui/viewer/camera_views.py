"""The frame set's images: three cameras and two rectified pairs, with the output drawn over them.

Centroids and labels are the frame's output markers projected into each image with
the calibration (:mod:`handle_app.core.stereo.projection`); in a rectified pair the
epipolar line of a marker is the row through it, drawn across both images.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QFont, QImage, QPainter, QPaintEvent, QPen
from PySide6.QtWidgets import QGridLayout, QSizePolicy, QTabWidget, QWidget

from handle_app.core.stereo.rectification import Side
from handle_app.gui.colors import finger_rgb, short_label
from handle_app.gui.session_model import CameraImage, SessionModel
from handle_app.gui.viewer.frame_info import FrameInfo

MARKER_RADIUS_PX = 7.0
EPIPOLAR_COLOR = QColor(255, 255, 255, 70)


@dataclass
class ImageOverlay:
    """What is drawn over one image, in that image's pixels.

    Attributes:
        points: (N, 2) marker centres (NaN rows are not drawn). labels, colors: (N,).
        rows: image rows of epipolar lines (rectified images).
    """

    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    labels: list[str] = field(default_factory=list)
    colors: list[tuple[float, float, float]] = field(default_factory=list)
    rows: list[float] = field(default_factory=list)


def _qimage(bgr: np.ndarray) -> QImage:
    bgr = np.ascontiguousarray(bgr)
    height, width = bgr.shape[:2]
    image = QImage(bgr.data, width, height, int(bgr.strides[0]), QImage.Format.Format_BGR888)
    return image.copy()  # own the pixels: the array may go


class ImageView(QWidget):
    """One image scaled to fit, with an :class:`ImageOverlay` and a title."""

    def __init__(self, title: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = title
        self._image: QImage | None = None
        self._image_size = (640, 480)
        self._message = ""
        self.overlay = ImageOverlay()
        self.setMinimumSize(160, 120)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)

    def set_content(self, image: np.ndarray | None, overlay: ImageOverlay, message: str = "") -> None:
        """Show (H, W, 3) BGR ``image`` (None: ``message`` instead) with ``overlay``."""
        self._image = _qimage(image) if image is not None else None
        if image is not None:
            self._image_size = (image.shape[1], image.shape[0])
        self.overlay = overlay
        self._message = message
        self.update()

    @property
    def message(self) -> str:
        """What is shown instead of (or over) the image."""
        return self._message

    def _target(self) -> QRectF:
        width, height = self._image_size
        scale = min(self.width() / width, (self.height() - 16) / height)
        w, h = width * scale, height * scale
        return QRectF((self.width() - w) / 2, 16 + (self.height() - 16 - h) / 2, w, h)

    def paintEvent(self, _event: QPaintEvent) -> None:
        painter = QPainter(self)
        painter.fillRect(self.rect(), QColor(24, 24, 24))
        painter.setPen(QColor(220, 220, 220))
        painter.drawText(QRectF(4, 0, self.width() - 8, 16), Qt.AlignmentFlag.AlignLeft, self.title)
        target = self._target()
        if self._image is not None:
            painter.drawImage(target, self._image)
        scale = target.width() / self._image_size[0]
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        painter.setPen(QPen(EPIPOLAR_COLOR, 1.0))
        for row in self.overlay.rows:
            y = target.top() + (row + 0.5) * scale
            if target.top() <= y <= target.bottom():
                painter.drawLine(QPointF(target.left(), y), QPointF(target.right(), y))
        font = QFont(painter.font())
        font.setPointSizeF(7.5)
        painter.setFont(font)
        for (u, v), label, rgb in zip(
            self.overlay.points, self.overlay.labels, self.overlay.colors, strict=True
        ):
            if not (np.isfinite(u) and np.isfinite(v)):
                continue
            centre = QPointF(target.left() + (u + 0.5) * scale, target.top() + (v + 0.5) * scale)
            if not target.contains(centre):
                continue
            color = QColor.fromRgbF(*rgb)
            painter.setPen(QPen(color, 1.5))
            painter.drawEllipse(centre, MARKER_RADIUS_PX * scale + 2, MARKER_RADIUS_PX * scale + 2)
            painter.drawText(centre + QPointF(6, -6), label)
        if self._message:
            painter.setPen(QColor(255, 200, 120))
            painter.drawText(target.adjusted(8, 8, -8, -8), Qt.TextFlag.TextWordWrap, self._message)
        painter.end()


class CameraViews(QTabWidget):
    """Tabs "Cameras" (1, 2, 3 and the frame set's summary) and "Rectified pairs" (1 and 2)."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.show_labels = True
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
        self.currentChanged.connect(lambda _i: self.refresh())
        model.session_changed.connect(self.refresh)
        model.frame_changed.connect(lambda _f: self.refresh())
        model.outputs_changed.connect(self.refresh)
        self.refresh()

    def _points(self) -> tuple[np.ndarray, list[str], list[tuple[float, float, float]], str]:
        state = self.model.output()
        if state.config is None:
            return np.zeros((0, 3)), [], [], state.problem or ""
        config = state.config
        points = [m.position for m in config.markers] + list(config.unassigned)
        labels = [short_label(m.finger, m.name) for m in config.markers] + ["?"] * len(config.unassigned)
        colors = [finger_rgb(m.finger) for m in config.markers] + [finger_rgb("")] * len(config.unassigned)
        return np.array(points, dtype=np.float64).reshape(-1, 3), labels, colors, ""

    def refresh(self) -> None:
        """Redraw the visible tab for the model's current frame set."""
        images = self.model.images()
        points, labels, colors, note = self._points()
        if not self.show_labels:
            labels = [""] * len(labels)
        if self.currentIndex() == 0:
            for camera, view in self.camera_views.items():
                self._show_camera(
                    view, image=images.get(camera), points=points, labels=labels, colors=colors, note=note
                )
        else:
            for (pair, side), view in self.pair_views.items():
                self._show_pair(
                    view,
                    pair=pair,
                    side=side,
                    images=images,
                    points=points,
                    labels=labels,
                    colors=colors,
                    note=note,
                )

    def _show_camera(
        self,
        view: ImageView,
        *,
        image: CameraImage | None,
        points: np.ndarray,
        labels: list[str],
        colors: list[tuple[float, float, float]],
        note: str,
    ) -> None:
        if image is None:
            view.set_content(None, ImageOverlay(), "no session")
            return
        projection = self.model.projections.get(image.camera)
        pixels = projection.project(points) if projection is not None else np.zeros((0, 2))
        view.set_content(image.image, ImageOverlay(pixels, labels, colors), image.problem or note)

    def _show_pair(
        self,
        view: ImageView,
        *,
        pair: int,
        side: Side,
        images: dict[int, CameraImage],
        points: np.ndarray,
        labels: list[str],
        colors: list[tuple[float, float, float]],
        note: str,
    ) -> None:
        rectified = self.model.rectified_pair(pair)
        if isinstance(rectified, str):
            view.set_content(None, ImageOverlay(), rectified)
            return
        image = images.get(rectified.camera(side))
        if image is None or image.image is None:
            view.set_content(None, ImageOverlay(), (image.problem or "") if image else "no session")
            return
        pixels = rectified.project(side, points)
        left = rectified.project(Side.LEFT, points)
        rows = [float(v) for v in left[:, 1] if np.isfinite(v)]
        view.set_content(
            rectified.rectify_image(side, image.image), ImageOverlay(pixels, labels, colors, rows), note
        )
