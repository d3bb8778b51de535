"""The calibration capture module (thesis 5.2.3, figure 5.8).

Live views of a stereo pair (or all three cameras) with the detected checkerboard
drawn over them; a capture stores one simultaneous frame set (the recorder's
snapshot) in the rig layout ``DIR/pair_N/cam_M/NNNNNN.jpg``; the calibration runs in
a worker and its report (RMS, per-view errors, dropped views, baseline) is shown;
only a passing result can be saved to the session (p1/p2_stereo.xml).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import cv2
from PySide6.QtGui import QFont
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.calibration.checkerboard import BoardSpec, detect_board
from handle_app.core.calibration.report import pair_report, rig_report
from handle_app.core.calibration.rig import (
    PAIR_CAMERAS,
    STEREO_FILES,
    RigCalibrationResult,
    calibrate_rig,
    pair_folders,
    write_rig_calibration,
)
from handle_app.core.calibration.stereo_pair import (
    PairCalibrationResult,
    calibrate_pair_folders,
    write_pair_calibration,
)
from handle_app.core.calibration.view_capture import pair_view_counts, store_pair_views
from handle_app.core.errors import CalibrationError, HandleError
from handle_app.core.synth.motions import Motion
from handle_app.gui.live.live_cameras import CAMERAS, LoopProvider, SyntheticSpec, prerendered_loop
from handle_app.gui.live.live_tab import LiveTab
from handle_app.gui.live.live_view import LiveImageView
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import Worker, WorkerPool

CALIBRATION_SPEC = SyntheticSpec(Motion.CHECKERBOARD, 24, fps=2.0, preview_frames=4)
"""Each board pose is held for half a second, as a person holds the board still."""
DETECT_INTERVAL = 0.25
"""Seconds between board detections of one camera's live image."""
DEFAULT_FOLDER = Path.home() / "handle-app" / "calibration-views"
VIEW_MODES = {"pair 1 (cameras 1, 2)": (1,), "pair 2 (cameras 2, 3)": (2,), "all three cameras": (1, 2)}

CalibrationOutcome = PairCalibrationResult | RigCalibrationResult


class CalibrationTab(LiveTab):
    """Captures checkerboard views and calibrates the stereo pairs."""

    def __init__(
        self,
        model: SessionModel,
        workers: WorkerPool,
        *,
        loop_provider: LoopProvider = prerendered_loop,
        spec: SyntheticSpec = CALIBRATION_SPEC,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(model, workers, spec, loop_provider=loop_provider, parent=parent)
        self.views = {c: LiveImageView(f"camera {c}") for c in CAMERAS}
        self.mode = QComboBox()
        self.mode.addItems(list(VIEW_MODES))
        self.mode.setCurrentIndex(2)
        self.pattern_edit = QLineEdit("9x6")
        self.pattern_edit.setMaximumWidth(60)
        self.square_spin = QDoubleSpinBox()
        self.square_spin.setRange(1.0, 500.0)
        self.square_spin.setValue(25.0)
        self.square_spin.setSuffix(" mm")
        self.folder_edit = QLineEdit(str(DEFAULT_FOLDER))
        self.capture_button = QPushButton("Capture view")
        self.calibrate_button = QPushButton("Calibrate")
        self.save_button = QPushButton("Save to the session")
        self.counts_label = QLabel()
        self.report = QPlainTextEdit()
        self.report.setReadOnly(True)
        self.report.setFont(QFont("monospace"))
        self.result: CalibrationOutcome | None = None
        self._detected: dict[int, tuple[int, float, Any]] = {}

        views = QHBoxLayout()
        for view in self.views.values():
            views.addWidget(view, 1)
        options = QHBoxLayout()
        for widget in (
            QLabel("Show:"),
            self.mode,
            QLabel("Board (inner corners):"),
            self.pattern_edit,
            QLabel("square:"),
            self.square_spin,
            QLabel("Views folder:"),
        ):
            options.addWidget(widget)
        options.addWidget(self.folder_edit, 1)
        buttons = QHBoxLayout()
        for button in (self.capture_button, self.counts_label, self.calibrate_button, self.save_button):
            buttons.addWidget(button)
        buttons.addStretch(1)
        layout = QVBoxLayout(self)
        layout.addWidget(self.selector)
        layout.addLayout(views, 3)
        layout.addLayout(options)
        layout.addLayout(buttons)
        layout.addWidget(self.report, 2)

        self.mode.currentIndexChanged.connect(lambda _i: self._show_cameras())
        self.folder_edit.editingFinished.connect(self.update_counts)
        self.capture_button.clicked.connect(self.capture)
        self.calibrate_button.clicked.connect(self.calibrate)
        self.save_button.clicked.connect(lambda: self.save())  # noqa: PLW0108 (clicked passes a bool)
        model.session_changed.connect(self._update_buttons)
        self._show_cameras()
        self.update_counts()

    # options ---------------------------------------------------------------------------------
    @property
    def pairs(self) -> tuple[int, ...]:
        """The stereo pairs shown and captured."""
        return VIEW_MODES[self.mode.currentText()]

    @property
    def folder(self) -> Path:
        """Where captured views are stored (rig layout)."""
        return Path(self.folder_edit.text()).expanduser()

    def board(self) -> BoardSpec:
        """The board from the pattern and square fields.

        Raises:
            CalibrationError: the pattern is not COLUMNSxROWS.
        """
        return BoardSpec.parse(self.pattern_edit.text(), self.square_spin.value())

    def shown_cameras(self) -> list[int]:
        """Cameras of the pairs shown."""
        return sorted({c for p in self.pairs for c in PAIR_CAMERAS[p]})

    def _show_cameras(self) -> None:
        for camera, view in self.views.items():
            view.setVisible(camera in self.shown_cameras())

    @property
    def live(self) -> bool:
        return all(self.views[c].painted > 0 for c in self.shown_cameras())

    def update_counts(self) -> None:
        """Show how many views each pair has in the folder."""
        counts = pair_view_counts(self.folder)
        self.counts_label.setText(f"pair 1: {counts[1]} views · pair 2: {counts[2]} views")
        self._update_buttons()

    def _update_buttons(self) -> None:
        counts = pair_view_counts(self.folder)
        self.calibrate_button.setEnabled(any(counts[p] for p in self.pairs))
        self.save_button.setEnabled(
            self.result is not None and self.result.ok and self.model.session is not None
        )

    # live -------------------------------------------------------------------------------------
    def refresh_views(self) -> None:
        try:
            board = self.board()
        except HandleError:
            board = None
        now = time.monotonic()
        for camera in self.shown_cameras():
            view = self.views[camera]
            image = self.cameras.image(camera)
            if image is None:
                if not self.cameras.running:
                    view.set_image(None, message=self.cameras.status)
                continue
            seen = self._detected.get(camera)
            if seen is not None and seen[0] == image.sequence and view.image_array is not None:
                continue
            if board is not None and (seen is None or now - seen[1] >= DETECT_INTERVAL):
                gray = cv2.cvtColor(image.bgr, cv2.COLOR_BGR2GRAY)
                detection = detect_board(gray, board)
                self._detected[camera] = (image.sequence, now, detection)
            detection = self._detected.get(camera, (0, 0.0, None))[2]
            shown = image.bgr.copy()
            if board is not None and detection is not None and detection.found:
                # drawing is display: the detected corners over the displayed copy
                cv2.drawChessboardCorners(shown, board.pattern, detection.corners.reshape(-1, 1, 2), True)
            view.set_image(shown)

    # capture and calibration ------------------------------------------------------------------------
    def capture(self) -> Worker | None:
        """Store the latest simultaneous frame set for the pairs shown (in a worker)."""
        recorder = self.cameras.recorder
        if recorder is None:
            self.errors.report(HandleError("the cameras are off; start them to capture views"))
            return None
        folder, pairs = self.folder, self.pairs

        def work(_context: Any) -> int:
            with tempfile.TemporaryDirectory(prefix="handle-capture-") as tmp:
                snapshot = recorder.snapshot(Path(tmp))
                return store_pair_views(folder, snapshot.files, pairs)

        worker = Worker(work, title="Capturing a calibration view")
        return self.workers.start(worker, on_success=lambda _n: self.update_counts())

    def calibrate(self) -> Worker | None:
        """Calibrate the pairs shown from the folder's views (in a worker); show the report."""
        try:
            board = self.board()
        except HandleError as error:
            self.errors.report(error, title="Calibration")
            return None
        folder, pairs = self.folder, self.pairs
        self.result = None
        self._update_buttons()
        self.report.setPlainText("calibrating…")

        def work(_context: Any) -> CalibrationOutcome:
            if pairs == (1, 2):
                return calibrate_rig(folder, board=board)
            (pair,) = pairs
            return calibrate_pair_folders(*pair_folders(folder, pair), board=board, label=f"pair {pair}")

        def done(result: CalibrationOutcome) -> None:
            self.result = result
            text = rig_report(result) if isinstance(result, RigCalibrationResult) else pair_report(result)
            verdict = "PASSED — save it to the session" if result.ok else f"FAILED: {result.failure()}"
            self.report.setPlainText(f"{verdict}\n\n{text}")
            self._update_buttons()

        def finished() -> None:
            if self.result is None:
                self.report.setPlainText("calibration failed; nothing was written (see the message)")

        worker = Worker(work, title="Calibration")
        return self.workers.start(worker, on_success=done, on_finished=finished)

    def save(self) -> bool:
        """Write the passing result's p1/p2_stereo.xml into the open session and reload it."""
        session, result = self.model.session, self.result
        if session is None or result is None:
            return False
        try:
            if isinstance(result, RigCalibrationResult):
                write_rig_calibration(session.path, result)
            else:
                if not result.ok:
                    raise CalibrationError(result.failure())
                pair = self.pairs[0]
                write_pair_calibration(session.path / STEREO_FILES[pair], result)
            self.model.open(session.path)
        except HandleError as error:
            self.errors.report(error, title="Cannot save the calibration")
            return False
        return True
