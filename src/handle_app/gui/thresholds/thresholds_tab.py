"""The threshold calibration module (thesis 5.2.4, figure 5.9).

The live view of one camera with the 50 x 50 centre region drawn; five samples of
each colour's plate taken from it give the colour's ranges (the core's method);
the ranges are then adjusted with sliders while the segmented live image (the
core's ``color_mask``) follows; overlaps between colours are warned about; the
result is saved as the session's ``color_thresholds.xml``.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from PySide6.QtCore import QRect
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QPushButton,
    QScrollArea,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.calibration.thresholds import ROI_SIZE, SAMPLES_PER_COLOR
from handle_app.core.capture.calibration import DEFAULT_CALIBRATION
from handle_app.core.errors import HandleError
from handle_app.core.imaging.thresholding import color_mask
from handle_app.core.session import CalibrationSet, ColorThresholds
from handle_app.core.synth.motions import Motion
from handle_app.gui.live.live_cameras import CAMERAS, LoopProvider, SyntheticSpec, prerendered_loop
from handle_app.gui.live.live_tab import LiveTab
from handle_app.gui.live.live_view import LiveImageView
from handle_app.gui.session_model import SessionModel
from handle_app.gui.thresholds.range_editor import RangeEditor
from handle_app.gui.thresholds.threshold_model import ThresholdModel
from handle_app.gui.workers import WorkerPool

THRESHOLDS_SPEC = SyntheticSpec(Motion.COLOR_PLATES, 25, fps=1.0, preview_frames=5)
"""Each plate orientation is held for a second, long enough to take its sample."""


def initial_thresholds(model: SessionModel) -> ColorThresholds:
    """The open session's thresholds, else the bundled calibration's."""
    if model.session is not None:
        return model.session.calibration.color_thresholds
    return CalibrationSet.load(DEFAULT_CALIBRATION).color_thresholds


class ThresholdsTab(LiveTab):
    """Calibrates and adjusts the colour thresholds against a live camera."""

    def __init__(
        self,
        model: SessionModel,
        workers: WorkerPool,
        *,
        loop_provider: LoopProvider = prerendered_loop,
        spec: SyntheticSpec = THRESHOLDS_SPEC,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(model, workers, spec, loop_provider=loop_provider, parent=parent)
        self.thresholds = ThresholdModel(initial_thresholds(model), self)
        self.camera_combo = QComboBox()
        self.camera_combo.addItems([f"camera {c}" for c in CAMERAS])
        self.camera_combo.setCurrentIndex(1)
        self.live_view = LiveImageView("live")
        self.mask_view = LiveImageView("segmented")
        self.colors = QListWidget()
        self.colors.setMaximumWidth(180)
        self.sample_button = QPushButton()
        self.clear_button = QPushButton("Clear samples")
        self.editor = RangeEditor(self.thresholds)
        self.warnings = QLabel()
        self.warnings.setWordWrap(True)
        self.save_button = QPushButton("Save to the session")
        self.save_as_button = QPushButton("Save as…")
        self._masked_for: tuple[int, int] | None = None

        top = QHBoxLayout()
        top.addWidget(self.selector, 1)
        top.addWidget(self.camera_combo)
        views = QHBoxLayout()
        views.addWidget(self.live_view, 1)
        views.addWidget(self.mask_view, 1)
        left = QVBoxLayout()
        left.addWidget(QLabel("Colours"))
        left.addWidget(self.colors, 1)
        left.addWidget(self.sample_button)
        left.addWidget(self.clear_button)
        left.addWidget(self.save_button)
        left.addWidget(self.save_as_button)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(self.editor)
        bottom = QHBoxLayout()
        bottom.addLayout(left)
        bottom.addWidget(scroll, 1)
        layout = QVBoxLayout(self)
        layout.addLayout(top)
        layout.addLayout(views, 3)
        layout.addWidget(self.warnings)
        layout.addLayout(bottom, 2)

        self.colors.currentTextChanged.connect(self._select)
        self.sample_button.clicked.connect(self.take_sample)
        self.clear_button.clicked.connect(self.thresholds.clear_samples)
        self.save_button.clicked.connect(lambda: self.save())  # noqa: PLW0108 (clicked passes a bool)
        self.save_as_button.clicked.connect(self._save_as)
        self.thresholds.thresholds_changed.connect(self._on_thresholds)
        self.thresholds.samples_changed.connect(self._update_sample_button)
        self.thresholds.current_changed.connect(self._on_current)
        model.session_changed.connect(lambda: self.thresholds.set_thresholds(initial_thresholds(model)))
        model.session_changed.connect(self._update_save)
        self._fill_colors()
        self._on_thresholds()
        self._update_sample_button()
        self._update_save()

    @property
    def camera(self) -> int:
        """The camera shown."""
        return CAMERAS[self.camera_combo.currentIndex()]

    @property
    def live(self) -> bool:
        return self.live_view.painted > 0 and self.mask_view.painted > 0

    def _select(self, name: str) -> None:
        if name:
            self.thresholds.select(name)

    def _fill_colors(self) -> None:
        self.colors.blockSignals(True)
        self.colors.clear()
        names = [c.name for c in self.thresholds.thresholds.colors]
        self.colors.addItems(names)
        if self.thresholds.current in names:
            self.colors.setCurrentRow(names.index(self.thresholds.current))
        self.colors.blockSignals(False)

    def _on_current(self, _name: str) -> None:
        self._fill_colors()
        self._masked_for = None
        self.refresh_views()

    def _on_thresholds(self) -> None:
        overlaps = self.thresholds.overlaps()
        self.warnings.setText(
            "<span style='color:#c60'>Overlapping ranges: "
            + ", ".join(f"{a} and {b}" for a, b in overlaps)
            + " — pixels of these colours can be taken for either.</span>"
            if overlaps
            else "No ranges overlap."
        )
        self._masked_for = None
        self.refresh_views()

    def _update_sample_button(self) -> None:
        taken = len(self.thresholds.samples)
        self.sample_button.setText(f"Take sample of {self.thresholds.current} ({taken}/{SAMPLES_PER_COLOR})")

    def _update_save(self) -> None:
        self.save_button.setEnabled(self.model.session is not None)

    def refresh_views(self) -> None:
        image = self.cameras.image(self.camera)
        if image is None:
            message = self.cameras.status
            self.live_view.set_image(None, message=message)
            self.mask_view.set_image(None, message=message)
            return
        key = (id(image.bgr), id(self.thresholds.color) if self.thresholds.current else 0)
        if key == self._masked_for:
            return
        height, width = image.bgr.shape[:2]
        self.live_view.box = QRect((width - ROI_SIZE) // 2, (height - ROI_SIZE) // 2, ROI_SIZE, ROI_SIZE)
        self.live_view.set_image(image.bgr)
        if self.thresholds.current:
            hsv = cv2.cvtColor(image.bgr, cv2.COLOR_BGR2HSV)
            mask = color_mask(hsv, self.thresholds.color)
            # display: the image where the mask is set, black elsewhere
            self.mask_view.set_image(np.where(mask[..., None] > 0, image.bgr, 0).astype(np.uint8))
        self._masked_for = key

    def take_sample(self) -> None:
        """Take the centre region of the live image as a sample of the selected colour."""
        image = self.cameras.image(self.camera)
        if image is None:
            self.errors.report(HandleError("no live image to take a sample from; start the cameras"))
            return
        try:
            self.thresholds.add_sample(image.bgr)
        except HandleError as error:
            self.errors.report(error, title=f"Sample of {self.thresholds.current}")

    def save(self, path: Path | None = None) -> bool:
        """Write the thresholds to ``path`` (default: the open session's file)."""
        if path is None:
            session = self.model.session
            if session is None:
                return False
            path = session.path / session.calibration.index.color_thresholds_file
        try:
            self.thresholds.save(path)
        except HandleError as error:
            self.errors.report(error, title="Cannot save the thresholds")
            return False
        if self.model.session is not None and path.parent.resolve() == self.model.session.path.resolve():
            self.model.open(self.model.session.path)
        return True

    def _save_as(self) -> None:
        target, _ = QFileDialog.getSaveFileName(
            self, "Save thresholds", "color_thresholds.xml", "XML (*.xml)"
        )
        if target:
            self.save(Path(target))
