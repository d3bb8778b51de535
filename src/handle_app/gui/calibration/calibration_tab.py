"""The calibration capture module (thesis 5.2.3, figure 5.8).

Live views of a stereo pair (or all three cameras) with the detected checkerboard
drawn over them; a capture stores one simultaneous frame set (the recorder's
snapshot) in the rig layout ``DIR/pair_N/cam_M/NNNNNN.jpg``; the calibration runs in
a worker and its report (RMS, per-view errors, dropped views, baseline) is shown;
only a passing result can be saved to the session (into the stereo files its calibration.xml names).

Each capture says which cameras found the board. The captured views are listed in a strip
(:class:`ViewStrip`: thumbnail, board marks, per-view RMS after calibrating; delete,
clear), and a coverage map per camera shows where in its image the board has been
(:mod:`~handle_app.core.calibration.captured_views`). Views belong to the session being
calibrated (``SESSION/calibration_views``; without a session, a folder of this run only).
The report starts with its problems and warnings, in colour; saving asks first and says
what it wrote.
"""

from __future__ import annotations

import html
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from PySide6.QtGui import QFont, QImage
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QMessageBox,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.calibration.captured_views import (
    CapturedView,
    ViewDetection,
    ViewError,
    camera_coverage,
    clear_views,
    coverage_image,
    delete_view,
    detect_view,
    findings,
    list_views,
    view_errors,
)
from handle_app.core.calibration.checkerboard import BoardSpec, detect_board
from handle_app.core.calibration.report import pair_report, rig_report
from handle_app.core.calibration.rig import (
    PAIR_CAMERAS,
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
from handle_app.core.errors import HandleError
from handle_app.core.imaging.decode import read_image
from handle_app.core.progress import Steps
from handle_app.core.severity import Severity
from handle_app.core.synth.motions import Motion
from handle_app.gui.calibration.view_strip import ViewStrip
from handle_app.gui.live.live_cameras import CAMERAS, LoopProvider, SyntheticSpec, prerendered_loop
from handle_app.gui.live.live_tab import LiveTab
from handle_app.gui.live.live_view import LiveImageView
from handle_app.gui.session_guard import confirm_session_write, session_writing
from handle_app.gui.session_model import SessionModel
from handle_app.gui.work_progress import WorkProgress
from handle_app.gui.workers import WorkContext, Worker, WorkerPool

CALIBRATION_SPEC = SyntheticSpec(Motion.CHECKERBOARD, 24, fps=2.0, preview_frames=4)
"""Each board pose is held for half a second, as a person holds the board still."""
DETECT_INTERVAL = 0.25
"""Seconds between board detections of one camera's live image."""
SESSION_VIEWS = "calibration_views"
"""The folder of a session's captured views."""
THUMB_REDUCTION = 4
COVERAGE_SIZE = (160, 120)
VIEW_MODES = {"pair 1 (cameras 1, 2)": (1,), "pair 2 (cameras 2, 3)": (2,), "all three cameras": (1, 2)}

CalibrationOutcome = PairCalibrationResult | RigCalibrationResult


@dataclass(frozen=True, eq=False)
class ViewInfo:
    """What the strip and the coverage maps show of one view: the board per camera, a thumbnail
    ((h, w, 3) BGR of its first camera)."""

    view: CapturedView
    detection: ViewDetection
    thumbnail: np.ndarray


def inspect_views(
    folder: Path, board: BoardSpec, known: dict[int, ViewInfo], steps: Steps | None = None
) -> list[ViewInfo]:
    """Every view of ``folder`` with its board detections and thumbnail (``known`` ones reused);
    ``steps`` counts one unit a view and may stop between views.

    Raises:
        CancelledError: ``steps`` was asked to stop.
    """
    out = []
    views = list_views(folder)
    counted = steps or Steps()
    counted.plan(len(views))
    counted.begin(f"looking for the board in {len(views)} captured views")
    for view in views:
        counted.stop_point()
        info = known.get(view.number)
        if info is None or info.view != view:
            first = view.files[min(view.files)]
            thumbnail = read_image(first, label=first.name, reduction=THUMB_REDUCTION)
            info = ViewInfo(view, detect_view(view.files, board), thumbnail)
        out.append(info)
        counted.advance()
    return out


def _qimage(bgr: np.ndarray) -> QImage:
    array = np.ascontiguousarray(bgr)
    height, width = array.shape[:2]
    return QImage(array.data, width, height, array.strides[0], QImage.Format.Format_BGR888).copy()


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
        self._run_folder = Path(tempfile.mkdtemp(prefix="handle-app-calibration-views-"))
        self.folder_chosen = False
        """The user chose the views folder: it no longer follows the open session."""
        self.folder_edit = QLineEdit(str(self.default_folder()))
        self.folder_browse = QPushButton("Browse…")
        self.capture_button = QPushButton("Capture view")
        self.calibrate_button = QPushButton("Calibrate")
        self.save_button = QPushButton("Save to the session")
        self.counts_label = QLabel()
        self.work_progress = WorkProgress()
        """The calibration's steps, elapsed time, time left and Cancel while it runs."""
        self.views_progress = WorkProgress()
        """The look at the captured views (board per camera, thumbnails) while it runs."""
        self._inspecting: Worker | None = None
        self.capture_label = QLabel("Hold the board still in front of the cameras and capture a view.")
        self.capture_label.setWordWrap(True)
        self.strip = ViewStrip()
        self.coverage = {c: LiveImageView(f"camera {c} coverage") for c in CAMERAS}
        for view in self.coverage.values():
            view.setMinimumSize(*COVERAGE_SIZE)
            view.setMaximumHeight(COVERAGE_SIZE[1] + 40)
        self.findings_label = QLabel()
        self.findings_label.setWordWrap(True)
        self.report = QPlainTextEdit()
        self.report.setReadOnly(True)
        self.report.setFont(QFont("monospace"))
        self.report.setPlaceholderText(
            "Capture views of the board (15-25, all over each camera's image, tilted), then Calibrate: "
            "the report comes here."
        )
        self.result: CalibrationOutcome | None = None
        self.calibrating: Worker | None = None
        """The calibration that runs (the Calibrate button then cancels it)."""
        self.result_pairs: tuple[int, ...] = ()
        self.captured: list[ViewInfo] = []
        self.errors_of_views: dict[int, dict[int, ViewError]] = {}
        self.saved_message = ""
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
        options.addWidget(self.folder_browse)
        buttons = QHBoxLayout()
        for button in (self.capture_button, self.counts_label, self.calibrate_button, self.save_button):
            buttons.addWidget(button)
        buttons.addWidget(self.capture_label, 1)
        coverage = QHBoxLayout()
        for view in self.coverage.values():
            coverage.addWidget(view)
        results = QVBoxLayout()
        results.addWidget(self.findings_label)
        results.addWidget(self.report, 1)
        bottom = QHBoxLayout()
        bottom.addLayout(results, 3)
        coverage_box = QVBoxLayout()
        coverage_box.addWidget(QLabel("Where the board has been (green: covered, brighter: more views)"))
        coverage_box.addLayout(coverage)
        coverage_box.addStretch(1)
        bottom.addLayout(coverage_box, 2)
        layout = QVBoxLayout(self)
        layout.addWidget(self.selector)
        layout.addLayout(views, 3)
        layout.addLayout(options)
        layout.addLayout(buttons)
        layout.addWidget(self.work_progress)
        layout.addWidget(self.views_progress)
        layout.addWidget(self.strip)
        layout.addLayout(bottom, 2)

        self.mode.currentIndexChanged.connect(lambda _i: self._show_cameras())
        self.folder_edit.textEdited.connect(self._folder_typed)
        self.folder_edit.editingFinished.connect(self.update_counts)
        self.folder_browse.clicked.connect(self._browse_folder)
        self.capture_button.clicked.connect(self.capture)
        self.calibrate_button.clicked.connect(self.calibrate)
        self.save_button.clicked.connect(lambda: self.save(confirm=True))
        self.strip.delete_requested.connect(self.delete_view)
        self.strip.clear_requested.connect(self.clear_views)
        model.session_changed.connect(self._follow_session)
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

    def default_folder(self) -> Path:
        """The open session's ``calibration_views``, else a folder of this run."""
        session = self.model.session
        return session.path / SESSION_VIEWS if session is not None else self._run_folder

    def set_folder(self, folder: Path) -> None:
        """Store and calibrate the views of ``folder`` from now on."""
        self.folder_chosen = True
        self.folder_edit.setText(str(folder))
        self.update_counts()

    def _folder_typed(self, _text: str) -> None:
        self.folder_chosen = True

    def _browse_folder(self) -> None:
        folder = QFileDialog.getExistingDirectory(
            self, "Folder of the captured views", self.folder_edit.text()
        )
        if folder:
            self.set_folder(Path(folder))

    def _follow_session(self) -> None:
        if not self.folder_chosen:
            self.folder_edit.setText(str(self.default_folder()))
        self.update_counts()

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

    def update_counts(self) -> Worker | None:
        """Show how many views each pair has in the folder, and (in a worker) the views' strip
        and coverage."""
        counts = pair_view_counts(self.folder)
        self.counts_label.setText(f"pair 1: {counts[1]} views · pair 2: {counts[2]} views")
        self._update_buttons()
        try:
            board = self.board()
        except HandleError:
            return None
        folder = self.folder
        known = {info.view.number: info for info in self.captured}

        def done(views: list[ViewInfo]) -> None:
            if folder == self.folder:
                self.captured = views
                self._show_views()

        if self._inspecting is not None:
            self._inspecting.cancel()  # superseded: this one looks at the folder as it is now
        worker = Worker(
            lambda context: inspect_views(folder, board, known, context.steps("the look at the views")),
            title="Looking at the captured views",
        )
        self._inspecting = worker

        def finished() -> None:
            if self._inspecting is worker:
                self._inspecting = None

        self.views_progress.follow(worker)
        return self.workers.start(worker, on_success=done, on_finished=finished)

    def _show_views(self) -> None:
        """The strip and the coverage maps from :attr:`views` (and the last calibration's errors)."""
        self.strip.show_views(
            [i.view for i in self.captured],
            {i.view.number: i.detection for i in self.captured},
            self.errors_of_views,
            {i.view.number: _qimage(i.thumbnail) for i in self.captured},
        )
        for camera, view in self.coverage.items():
            coverage = camera_coverage((i.detection for i in self.captured), camera)
            if coverage is None:
                view.set_image(None, message=f"camera {camera}: no board seen yet")
                continue
            view.title = f"camera {camera}: {coverage.share:.0%} covered, {coverage.views} views"
            view.set_image(coverage_image(coverage.grid, COVERAGE_SIZE))

    def _update_buttons(self) -> None:
        counts = pair_view_counts(self.folder)
        self.calibrate_button.setEnabled(self.calibrating is not None or any(counts[p] for p in self.pairs))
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
        try:
            board = self.board()
        except HandleError as error:
            self.errors.report(error, title="Capture")
            return None
        cameras = self.shown_cameras()

        def work(_context: Any) -> tuple[int, ViewDetection]:
            with tempfile.TemporaryDirectory(prefix="handle-capture-") as tmp:
                snapshot = recorder.snapshot(Path(tmp))
                number = store_pair_views(folder, snapshot.files, pairs)
                return number, detect_view({c: snapshot.files[c] for c in cameras}, board)

        def done(result: tuple[int, ViewDetection]) -> None:
            number, detection = result
            self.capture_label.setText(capture_text(number, detection))
            self.update_counts()
            self.strip.select(number)

        worker = Worker(work, title="Capturing a calibration view")
        return self.workers.start(worker, on_success=done)

    def delete_view(self, number: int) -> bool:
        """Delete captured view ``number`` (asks first)."""
        answer = QMessageBox.question(self, "Delete the view", f"Delete view {number} from {self.folder}?")
        if answer != QMessageBox.StandardButton.Yes:
            return False
        try:
            delete_view(self.folder, number)
        except HandleError as error:
            self.errors.report(error, title="Cannot delete the view")
            return False
        self.captured = [i for i in self.captured if i.view.number != number]
        self.update_counts()
        return True

    def clear_views(self) -> bool:
        """Delete every captured view of the folder (asks first)."""
        answer = QMessageBox.question(
            self, "Clear the views", f"Delete all {len(self.captured)} captured views in {self.folder}?"
        )
        if answer != QMessageBox.StandardButton.Yes:
            return False
        try:
            clear_views(self.folder)
        except HandleError as error:
            self.errors.report(error, title="Cannot clear the views")
            return False
        self.captured, self.errors_of_views = [], {}
        self.update_counts()
        return True

    def calibrate(self) -> Worker | None:
        """Calibrate the pairs shown from the folder's views (in a worker); show the report."""
        try:
            board = self.board()
        except HandleError as error:
            self.errors.report(error, title="Calibration")
            return None
        if self.calibrating is not None:  # the button cancels a calibration that runs
            self.calibrating.cancel()
            return None
        folder, pairs = self.folder, self.pairs
        self.result = None
        self._update_buttons()
        self.findings_label.setText("")
        views = sum(pair_view_counts(folder)[p] for p in pairs)
        self.report.setPlainText(f"calibrating {views} views… (Cancel stops it at the end of a step)")

        def work(context: WorkContext) -> CalibrationOutcome:
            steps = context.steps("the calibration")
            if pairs == (1, 2):
                return calibrate_rig(folder, board=board, steps=steps)
            (pair,) = pairs
            left, right = pair_folders(folder, pair)
            return calibrate_pair_folders(left, right, board=board, label=f"pair {pair}", steps=steps)

        def done(result: CalibrationOutcome) -> None:
            self.result, self.result_pairs = result, pairs
            text = rig_report(result) if isinstance(result, RigCalibrationResult) else pair_report(result)
            verdict = "PASSED — save it to the session" if result.ok else f"FAILED: {result.failure()}"
            self.report.setPlainText(f"{verdict}\n\n{text}")
            self.findings_label.setText(findings_html(result))
            self.errors_of_views = view_errors(result, pairs)
            self._show_views()
            self._update_buttons()

        def cancelled() -> None:
            self.report.setPlainText("calibration cancelled; nothing was kept or written")

        def finished() -> None:
            self.calibrating = None
            self.calibrate_button.setText("Calibrate")
            self._update_buttons()
            if self.result is None and not worker.context.stop_requested():
                self.report.setPlainText("calibration failed; nothing was written (see the message)")

        worker = Worker(work, title="Calibration")
        self.calibrating = worker
        self.calibrate_button.setText("Cancel calibration")
        self.calibrate_button.setEnabled(True)
        self.work_progress.follow(worker)
        return self.workers.start(worker, on_success=done, on_finished=finished, on_cancelled=cancelled)

    def save(self, *, confirm: bool = False) -> bool:
        """Write the passing result into the stereo files the open session's calibration.xml
        names and reload it (with ``confirm``, ask first); the tab then says what was written."""
        session, result = self.model.session, self.result
        if session is None or result is None or not confirm_session_write(self, session, "the calibration"):
            return False
        pairs = (1, 2) if isinstance(result, RigCalibrationResult) else self.result_pairs or self.pairs
        targets = {p: session.calibration.index.pair(p).file for p in pairs}  # what calibration.xml names
        files = list(targets.values())
        if confirm:
            answer = QMessageBox.question(
                self,
                "Save the calibration",
                f"Write {' and '.join(files)} into the session {session.description.name} ({session.path}), "
                "replacing its calibration of these pairs?",
            )
            if answer != QMessageBox.StandardButton.Yes:
                return False
        try:
            with session_writing(session, "the calibration"):
                if isinstance(result, RigCalibrationResult):
                    write_rig_calibration(session.path, result, files=targets)
                else:
                    write_pair_calibration(session.path / targets[pairs[0]], result)
            self.model.open(session.path)
        except HandleError as error:
            self.errors.report(error, title="Cannot save the calibration")
            return False
        self.saved_message = f"saved {' and '.join(files)} to {session.path} at {time.strftime('%H:%M:%S')}"
        self.capture_label.setText(f"<span style='color:#2a2'>✓ {html.escape(self.saved_message)}</span>")
        return True

    def shutdown(self) -> None:
        super().shutdown()
        if self._run_folder.is_dir() and not any(self._run_folder.iterdir()):
            self._run_folder.rmdir()  # an empty folder of this run is not kept


def capture_text(number: int, detection: ViewDetection) -> str:
    """``view 3: camera 1 ✓ · camera 2 ✗ (no board found)``, coloured (HTML)."""
    parts = []
    for camera, found in sorted(detection.found.items()):
        if found:
            parts.append(f"<span style='color:#2a2'>camera {camera} ✓</span>")
        else:
            reason = html.escape(detection.reasons.get(camera, ""))
            parts.append(f"<span style='color:#c22'>camera {camera} ✗ ({reason})</span>")
    missing = [c for c, f in detection.found.items() if not f]
    advice = " — this view will be dropped: capture again with the board in every view" if missing else ""
    return f"view {number}: " + " · ".join(parts) + advice


def findings_html(result: CalibrationOutcome) -> str:
    """The result's verdict, problems (red) and warnings (orange) as HTML, most serious first."""
    color = {Severity.ERROR: "#c22", Severity.WARNING: "#c60"}
    lines = [
        "<b style='color:#2a2'>PASSED</b>"
        if result.ok
        else f"<b style='color:#c22'>FAILED: {html.escape(result.failure())}</b>"
    ]
    for finding in findings(result):
        text = f"{finding.severity.value}: {html.escape(finding.text)}"
        lines.append(f"<span style='color:{color[finding.severity]}'>{text}</span>")
    return "<br>".join(lines)
