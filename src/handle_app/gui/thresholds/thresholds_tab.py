"""The threshold calibration module (thesis 5.2.4, figure 5.9).

The live view of one camera with the 50 x 50 centre region drawn; five samples of
each colour's plate taken from it give the colour's ranges (the core's method);
the ranges are then adjusted with sliders while the segmented live image (the
core's ``color_mask``) follows; overlaps between colours are warned about; the
result is saved as the session's ``color_thresholds.xml``.

Beyond the thesis: a sample is checked before it is taken (a region that another
colour's ranges hold, or whose hue is far from the colour's other samples, is taken only
when the user says so); every change can be undone, redone or reverted to the saved file;
the segmented view shows the selected colour or all colours at once, each in its swatch,
overlaps white; the list shows each colour's swatch and its samples taken.
"""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path

from PySide6.QtCore import QRect, Qt
from PySide6.QtGui import QColor, QIcon, QKeySequence, QPixmap, QShortcut
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QMessageBox,
    QPushButton,
    QScrollArea,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.calibration.thresholds import ROI_SIZE, SAMPLES_PER_COLOR
from handle_app.core.capture.calibration import DEFAULT_CALIBRATION
from handle_app.core.errors import HandleError
from handle_app.core.session import CalibrationSet, ColorThresholds
from handle_app.core.synth.motions import Motion
from handle_app.gui.live.live_cameras import CAMERAS, LoopProvider, SyntheticSpec, prerendered_loop
from handle_app.gui.live.live_tab import LiveTab
from handle_app.gui.live.live_view import LiveImageView
from handle_app.gui.session_guard import confirm_session_write, session_writing
from handle_app.gui.session_model import SessionModel
from handle_app.gui.thresholds.range_editor import RangeEditor
from handle_app.gui.thresholds.threshold_model import ThresholdModel
from handle_app.gui.workers import WorkerPool

THRESHOLDS_SPEC = SyntheticSpec(Motion.COLOR_PLATES, 25, fps=1.0, preview_frames=5)
"""Each plate orientation is held for a second, long enough to take its sample."""
VIEW_MODES = ("selected colour", "all colours")
SWATCH_PX = 14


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
        self.view_mode = QComboBox()
        self.view_mode.addItems(VIEW_MODES)
        self.view_mode.setToolTip(
            "segment the selected colour, or every colour in its swatch (overlaps white)"
        )
        self.colors = QListWidget()
        self.colors.setMaximumWidth(200)
        self.undo_button = QPushButton("Undo")
        self.redo_button = QPushButton("Redo")
        self.revert_button = QPushButton("Revert to saved")
        self.sample_note = QLabel()
        self.sample_note.setWordWrap(True)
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
        top.addWidget(self.view_mode)
        views = QHBoxLayout()
        views.addWidget(self.live_view, 1)
        views.addWidget(self.mask_view, 1)
        left = QVBoxLayout()
        left.addWidget(QLabel("Colours"))
        left.addWidget(self.colors, 1)
        left.addWidget(self.sample_button)
        left.addWidget(self.sample_note)
        left.addWidget(self.clear_button)
        history = QHBoxLayout()
        for button in (self.undo_button, self.redo_button):
            history.addWidget(button)
        left.addLayout(history)
        left.addWidget(self.revert_button)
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

        self.colors.currentItemChanged.connect(
            lambda item, _old: self._select(
                str(item.data(Qt.ItemDataRole.UserRole)) if item is not None else ""
            )
        )
        self.sample_button.clicked.connect(self.take_sample)
        self.clear_button.clicked.connect(self.thresholds.clear_samples)
        self.save_button.clicked.connect(lambda: self.save())  # noqa: PLW0108 (clicked passes a bool)
        self.save_as_button.clicked.connect(self._save_as)
        self.undo_button.clicked.connect(self.thresholds.undo)
        self.redo_button.clicked.connect(self.thresholds.redo)
        self.revert_button.clicked.connect(self.thresholds.revert)
        for key, slot in (
            (QKeySequence.StandardKey.Undo, self.thresholds.undo),
            (QKeySequence.StandardKey.Redo, self.thresholds.redo),
        ):
            QShortcut(QKeySequence(key), self).activated.connect(slot)
        self.view_mode.currentIndexChanged.connect(lambda _i: self._on_thresholds())
        self.thresholds.thresholds_changed.connect(self._on_thresholds)
        self.thresholds.samples_changed.connect(self._update_sample_button)
        self.thresholds.samples_changed.connect(self._fill_colors)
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

    @property
    def all_colors(self) -> bool:
        """The segmented view shows every colour."""
        return self.view_mode.currentIndex() == 1

    def _fill_colors(self) -> None:
        """One row per colour: its swatch, its name, its samples taken (✓ at five)."""
        self.colors.blockSignals(True)
        self.colors.clear()
        names = [c.name for c in self.thresholds.thresholds.colors]
        swatches = self.thresholds.swatches()
        for name in names:
            taken = self.thresholds.sample_count(name)
            mark = " ✓" if taken >= SAMPLES_PER_COLOR else ""
            item = QListWidgetItem(f"{name}   {taken}/{SAMPLES_PER_COLOR}{mark}")
            item.setData(Qt.ItemDataRole.UserRole, name)
            pixmap = QPixmap(SWATCH_PX, SWATCH_PX)
            b, g, r = swatches[name]
            pixmap.fill(QColor(r, g, b))
            item.setIcon(QIcon(pixmap))
            self.colors.addItem(item)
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
        history = self.thresholds.history
        self.undo_button.setEnabled(history.can_undo)
        self.redo_button.setEnabled(history.can_redo)
        self._fill_colors()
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
        if self.all_colors:
            self.mask_view.title = "all colours (overlaps white)"
            self.mask_view.set_image(self.thresholds.segmented(image.bgr))
        elif self.thresholds.current:
            self.mask_view.title = f"segmented: {self.thresholds.current}"
            self.mask_view.set_image(self.thresholds.selected_segmented(image.bgr))
        self._masked_for = key

    def take_sample(self) -> None:
        """Take the centre region of the live image as a sample of the selected colour."""
        image = self.cameras.image(self.camera)
        if image is None:
            self.errors.report(HandleError("no live image to take a sample from; start the cameras"))
            return
        name = self.thresholds.current
        try:
            check = self.thresholds.check_sample(image.bgr)
            if not check.ok:
                answer = QMessageBox.question(
                    self,
                    f"Sample of {name}?",
                    f"This does not look like a sample of {name}: {check.message}.\n\nTake it anyway?",
                    QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
                    QMessageBox.StandardButton.No,
                )
                if answer != QMessageBox.StandardButton.Yes:
                    self.sample_note.setText(f"<span style='color:#c60'>not taken: {check.message}</span>")
                    return
            self.sample_note.setText(
                f"hue {check.hue:.0f}" + (f" (taken anyway: {check.message})" if not check.ok else "")
            )
            self.thresholds.add_sample(image.bgr)
        except HandleError as error:
            self.errors.report(error, title=f"Sample of {name}")

    def save(self, path: Path | None = None) -> bool:
        """Write the thresholds to ``path`` (default: the open session's file)."""
        into = None  # the session saved into, whose writer lock the save holds
        if path is None:
            into = self.model.session
            if into is None:
                return False
            path = into.path / into.calibration.index.color_thresholds_file
            if not confirm_session_write(self, into, "the thresholds"):
                return False
        try:
            with session_writing(into, "the thresholds") if into is not None else nullcontext():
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
