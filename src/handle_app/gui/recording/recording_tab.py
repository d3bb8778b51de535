"""The recording module (thesis 5.2.5, figures 5.7 and 5.10).

Three live views at the cameras' rate, the camera control panel, start/stop of a
session (several sessions in one run: after a stop the name moves on), per-camera
fps and drop counters polled from the recorder, snapshots, and the last recorded
session opened in the viewer tab. The recorder does the work; start and stop run in
workers (starting waits for every camera's first frame, stopping writes what is queued).

While a session records the views repaint at 30 Hz, leaving the cores to the recording.
Beside the cameras, the hand reconstructed live from them (:class:`LiveHandPanel`,
beyond the thesis). The calibration a recording copies is the open session's (a
calibration just saved goes into the open session), else the bundled one, unless one was
chosen. ``indicator_changed`` carries the line the window's status bar shows while a
session records; :meth:`RecordingTab.confirm_stop` asks before anything ends a recording.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from PySide6.QtCore import QTimer, Signal
from PySide6.QtGui import QHideEvent, QShowEvent
from PySide6.QtWidgets import (
    QFileDialog,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QMessageBox,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.capture.calibration import DEFAULT_CALIBRATION, load_recording_calibration
from handle_app.core.capture.recorder import RecordingReport
from handle_app.core.errors import CaptureError, HandleError
from handle_app.core.pipeline.live_hand import LiveHand
from handle_app.core.session import CalibrationSet
from handle_app.core.synth.motions import Motion
from handle_app.gui.live.live_cameras import CAMERAS, LoopProvider, SyntheticSpec, prerendered_loop
from handle_app.gui.live.live_hand_panel import LiveHandPanel
from handle_app.gui.live.live_tab import REFRESH_MS, LiveTab
from handle_app.gui.live.live_view import LiveImageView
from handle_app.gui.recording.camera_controls import CameraControls
from handle_app.gui.recording.camera_mapping_panel import CameraMappingPanel, bind_camera_mapping
from handle_app.gui.recording.fault_list import FaultList
from handle_app.gui.recording.recording_stats import RecordingStats
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import Worker, WorkerPool

RECORDING_SPEC = SyntheticSpec(Motion.TIP_TO_TIP, 240, fps=60.0, preview_frames=8)
"""Four seconds of the seven grasps, round and round."""
STATS_MS = 250
RECORDING_REFRESH_MS = 33
"""The views' repaint interval while a session records (30 Hz)."""
DEFAULT_FOLDER = Path.home() / "handle-app" / "recordings"
CHOOSE_CALIBRATION = "choose a calibration folder (Browse… beside Calibration)"
WHERE_TO_CALIBRATE = "the Calibration and Thresholds tabs"


def load_calibration(folder: Path) -> CalibrationSet:
    """The calibration of ``folder`` for a recording, its errors worded for the application.

    Raises:
        HandleError: the folder is missing, incomplete or malformed.
    """
    return load_recording_calibration(folder, choose=CHOOSE_CALIBRATION, calibrate=WHERE_TO_CALIBRATE)


def next_session_name(folder: Path, name: str) -> str:
    """``name`` if ``folder/name`` is free, else ``name-2``, ``name-3`` … (a trailing -N moves on)."""
    base, number = name, 1
    if match := re.fullmatch(r"(.*)-(\d+)", name):
        base, number = match.group(1), int(match.group(2))
    candidate = name
    while (folder / candidate).exists():
        number += 1
        candidate = f"{base}-{number}"
    return candidate


class RecordingTab(LiveTab):
    """Records the three cameras into sessions."""

    open_requested = Signal(object)  # Path of a recorded session
    session_recorded = Signal(object)  # RecordingReport
    indicator_changed = Signal(str)  # the status bar's recording line, "" when none records

    def __init__(
        self,
        model: SessionModel,
        workers: WorkerPool,
        *,
        loop_provider: LoopProvider = prerendered_loop,
        spec: SyntheticSpec = RECORDING_SPEC,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(model, workers, spec, loop_provider=loop_provider, parent=parent)
        self.views = {c: LiveImageView(f"camera {c}") for c in CAMERAS}
        self.controls = CameraControls(self.cameras, self.errors)
        self.stats_panel = RecordingStats()
        self.fault_list = FaultList()
        self.mapping_panel = CameraMappingPanel()
        self.folder_edit = QLineEdit(str(DEFAULT_FOLDER))
        self.name_edit = QLineEdit(next_session_name(DEFAULT_FOLDER, "recording-1"))
        self.description_edit = QLineEdit()
        self.calibration_edit = QLineEdit(str(DEFAULT_CALIBRATION))
        self.calibration_chosen = False
        """The user typed or browsed a calibration: it no longer follows the open session."""
        self.folder_browse = QPushButton("Browse…")
        self.calibration_browse = QPushButton("Browse…")
        self.live_hand = LiveHandPanel()
        self.record_button = QPushButton("Start recording")
        self.snapshot_button = QPushButton("Snapshot")
        self.open_button = QPushButton("Open last recording in the viewer")
        self.report_label = QLabel("")
        self.report_label.setWordWrap(True)
        self.last_report: RecordingReport | None = None
        self._busy = False

        views = QGridLayout()  # the cameras' identities under their views; the live hand beside them
        for column, (camera, view) in enumerate(self.views.items()):
            views.addWidget(view, 0, column)
            views.addWidget(self.mapping_panel.columns[camera], 1, column)
            views.setColumnStretch(column, 1)
        views.addWidget(self.live_hand, 0, len(self.views), 2, 1)
        views.setColumnStretch(len(self.views), 1)
        views.setRowStretch(0, 1)
        form_box = QGroupBox("Session")
        form = QFormLayout(form_box)
        form.addRow("Folder", _with_button(self.folder_edit, self.folder_browse))
        form.addRow("Name", self.name_edit)
        form.addRow("Description", self.description_edit)
        form.addRow("Calibration", _with_button(self.calibration_edit, self.calibration_browse))
        buttons = QHBoxLayout()
        for button in (self.record_button, self.snapshot_button, self.open_button):
            buttons.addWidget(button)
        form.addRow(buttons)
        form.addRow(self.report_label)
        side = QVBoxLayout()
        side.addWidget(form_box)
        side.addWidget(self.stats_panel)
        side.addWidget(self.fault_list)
        bottom = QHBoxLayout()
        bottom.addLayout(side, 3)
        bottom.addWidget(self.controls, 2)
        layout = QVBoxLayout(self)
        layout.addWidget(self.selector)
        layout.addLayout(views, 3)
        layout.addWidget(self.mapping_panel)
        layout.addLayout(bottom, 2)

        self.stats_timer = QTimer(self)
        self.stats_timer.setInterval(STATS_MS)
        self.stats_timer.timeout.connect(self.update_stats)
        self.cameras.opened.connect(self.stats_timer.start)
        self.cameras.opened.connect(self._update_buttons)
        self.cameras.opened.connect(self.start_live_hand)
        self.cameras.closed.connect(self._on_closed)
        self.record_button.clicked.connect(self.toggle_recording)
        bind_camera_mapping(
            self.mapping_panel, self.cameras, lambda: Path(self.calibration_edit.text()).expanduser()
        )
        self.snapshot_button.clicked.connect(self.take_snapshot)
        self.open_button.clicked.connect(self._open_last)
        self.folder_browse.clicked.connect(self._browse_folder)
        self.calibration_browse.clicked.connect(self._browse_calibration)
        self.calibration_edit.textEdited.connect(self._calibration_typed)
        self.calibration_edit.editingFinished.connect(self.start_live_hand)
        self.live_hand.enabled.toggled.connect(lambda _on: self.start_live_hand())
        self.selector.confirm_change = lambda: self.confirm_stop("switch the cameras")
        model.session_changed.connect(self._follow_session)
        self._follow_session()
        self._update_buttons()

    # calibration -------------------------------------------------------------------------
    def default_calibration(self) -> Path:
        """The open session's calibration (where the Calibration tab saves), else the bundled one."""
        session = self.model.session
        return session.path if session is not None else DEFAULT_CALIBRATION

    def _follow_session(self) -> None:
        if not self.calibration_chosen and not self.recording:
            self.calibration_edit.setText(str(self.default_calibration()))
            self.start_live_hand()

    def _calibration_typed(self, _text: str) -> None:
        self.calibration_chosen = True

    def set_calibration(self, folder: Path) -> None:
        """Record with the calibration of ``folder`` from now on (and reconstruct the live hand with it)."""
        self.calibration_chosen = True
        self.calibration_edit.setText(str(folder))
        self.start_live_hand()

    def _browse_calibration(self) -> None:
        folder = QFileDialog.getExistingDirectory(
            self, "Calibration folder (calibration.xml, p1/p2_stereo.xml, …)", self.calibration_edit.text()
        )
        if folder:
            self.set_calibration(Path(folder))

    def _browse_folder(self) -> None:
        folder = QFileDialog.getExistingDirectory(
            self, "Folder of the recorded sessions", self.folder_edit.text()
        )
        if folder:
            self.folder_edit.setText(folder)
            self.name_edit.setText(
                next_session_name(Path(folder), self.name_edit.text().strip() or "recording-1")
            )

    # live hand ---------------------------------------------------------------------------
    def start_live_hand(self) -> None:
        """(Re)start the live hand on the running cameras with the calibration field's calibration."""
        recorder = self.cameras.recorder
        if recorder is None or not self.live_hand.enabled.isChecked():
            self.live_hand.stop()
            return
        try:
            calibration = load_calibration(Path(self.calibration_edit.text()).expanduser())
        except HandleError as error:
            self.live_hand.stop(f"no live hand: {error}")
            return
        self.live_hand.start(LiveHand.for_recorder(calibration, recorder))

    # live ------------------------------------------------------------------------------
    @property
    def live(self) -> bool:
        """The cameras' images are painted, and the live hand's first result where it runs."""
        hand = self.live_hand
        hand_ready = not hand.running or hand.results_shown > 0 or "stopped" in hand.status.text()
        return all(v.painted > 0 for v in self.views.values()) and hand_ready

    def refresh_views(self) -> None:
        for camera, view in self.views.items():
            image = self.cameras.image(camera)
            if image is None:
                if view.image_array is not None and not self.cameras.running:
                    view.set_image(None, message="cameras off")
                continue
            if image.bgr is not view.image_array:
                view.set_image(image.bgr)
        self.live_hand.refresh()

    def update_stats(self) -> None:
        """Poll the recorder's counters."""
        recorder = self.cameras.recorder
        stats = recorder.stats() if recorder is not None else None
        self.stats_panel.show_stats(stats)
        self.fault_list.show_faults(stats.faults if stats is not None else ())
        if stats is not None and stats.recording and stats.fault and not self._busy:
            self.stop_recording()  # a camera given up or the disk failed: the session ends cleanly
        self.indicator_changed.emit(self.indicator_text())

    def indicator_text(self) -> str:
        """``● REC 0:12 take-1 · 720 frame sets`` while a session records, else ``""``."""
        recorder = self.cameras.recorder
        if recorder is None or not recorder.recording:
            return ""
        stats = recorder.stats()
        minutes, seconds = divmod(int(stats.seconds), 60)
        name = Path(stats.session).name if stats.session else ""
        lost = sum(c.dropped + c.discarded for c in stats.cameras.values())
        trouble = f" · {lost} frames lost" if lost else ""
        return f"● REC {minutes}:{seconds:02d} {name} · {stats.frame_sets} frame sets{trouble}"

    def confirm_stop(self, action: str) -> bool:
        """True if nothing records, or the user agreed to stop the recording to ``action`` (it is
        then stopped and its report shown)."""
        recorder = self.cameras.recorder
        if recorder is None or not recorder.recording:
            return True
        answer = QMessageBox.question(
            self,
            "A session is being recorded",
            f"{self.indicator_text()[2:]}\n\nStop the recording (what was recorded is kept) and {action}?",
        )
        if answer != QMessageBox.StandardButton.Yes:
            return False
        try:
            self._stopped(recorder.stop_session())
        except HandleError as error:
            self.errors.report(error, title="Stopping the recording")
        self._update_buttons()
        self.indicator_changed.emit("")
        return True

    def keep_running(self) -> bool:
        return self.recording

    @property
    def recording(self) -> bool:
        """A session is being recorded."""
        return self.cameras.recorder is not None and self.cameras.recorder.recording

    def _on_closed(self) -> None:
        self.live_hand.stop()
        self.stats_timer.stop()
        self.stats_panel.show_stats(None)
        self._update_buttons()

    def _update_buttons(self) -> None:
        # while a session records, the views repaint at half the cameras' rate: the painting
        # shares the process (and its two cores) with the recording's encoders
        self.timer.setInterval(RECORDING_REFRESH_MS if self.recording else REFRESH_MS)
        running = self.cameras.running
        self.record_button.setEnabled(running and not self._busy)
        self.record_button.setText("Stop recording" if self.recording else "Start recording")
        self.snapshot_button.setEnabled(running and not self._busy)
        self.open_button.setEnabled(self.last_report is not None)
        for edit in (
            self.folder_edit,
            self.name_edit,
            self.description_edit,
            self.calibration_edit,
            self.folder_browse,
            self.calibration_browse,
        ):
            edit.setEnabled(not self.recording)

    # sessions ----------------------------------------------------------------------------
    def session_path(self) -> Path:
        """Where the next session is recorded."""
        return Path(self.folder_edit.text()).expanduser() / self.name_edit.text().strip()

    def toggle_recording(self) -> Worker | None:
        """Start a session, or stop the one being recorded."""
        return self.stop_recording() if self.recording else self.start_recording()

    def start_recording(self) -> Worker | None:
        """Start recording into :meth:`session_path` (in a worker)."""
        recorder = self.cameras.recorder
        if recorder is None or self._busy:
            return None
        path = self.session_path()
        name = self.name_edit.text().strip()
        description = self.description_edit.text()
        calibration_folder = Path(self.calibration_edit.text()).expanduser()

        def work(_context: Any) -> Any:
            if not name:
                raise CaptureError("give the session a name")
            calibration = load_calibration(calibration_folder)
            path.parent.mkdir(parents=True, exist_ok=True)
            return recorder.start_session(path, calibration, name=name, description=description)

        return self._work(f"Starting the recording of {path.name}", work, lambda _s: self.update_stats())

    def stop_recording(self) -> Worker | None:
        """Stop the session; its report is shown and the next name proposed."""
        recorder = self.cameras.recorder
        if recorder is None or self._busy:
            return None
        return self._work("Stopping the recording", lambda _c: recorder.stop_session(), self._stopped)

    def _stopped(self, report: RecordingReport) -> None:
        self.last_report = report
        problem = report.fault or (
            f"{len(report.faults)} camera fault(s)" if report.faults else "frames were discarded"
        )
        state = "" if report.ok else f" — {problem}"
        self.report_label.setText(
            f"{report.session.name}: {report.frame_sets} frame sets in {report.seconds:.1f} s, "
            f"{report.complete} complete{state}"
        )
        self.name_edit.setText(next_session_name(report.session.parent, report.session.name))
        self.indicator_changed.emit("")
        self.session_recorded.emit(report)

    def take_snapshot(self) -> Worker | None:
        """Write the newest complete frame set as JPEGs into ``FOLDER/snapshots``."""
        recorder = self.cameras.recorder
        if recorder is None:
            return None
        folder = Path(self.folder_edit.text()).expanduser() / "snapshots"
        return self._work(
            "Taking a snapshot",
            lambda _c: recorder.snapshot(folder),
            lambda snap: self.report_label.setText(f"snapshot {snap.slot} written to {folder}"),
        )

    def _work(self, title: str, function: Any, on_success: Any) -> Worker:
        self._busy = True
        self._update_buttons()

        def finished() -> None:
            self._busy = False
            self._update_buttons()

        return self.workers.start(Worker(function, title=title), on_success=on_success, on_finished=finished)

    def showEvent(self, event: QShowEvent) -> None:
        super().showEvent(event)
        if self.cameras.running and not self.live_hand.running:
            self.start_live_hand()  # the cameras ran on (a recording) while the tab was hidden

    def hideEvent(self, event: QHideEvent) -> None:
        super().hideEvent(event)
        self.live_hand.stop()  # nobody sees it: its core goes back to the others

    def shutdown(self) -> None:
        self.live_hand.stop()
        super().shutdown()

    def _open_last(self) -> None:
        if self.last_report is not None:
            self.open_requested.emit(self.last_report.session)


def _with_button(edit: QLineEdit, button: QPushButton) -> QWidget:
    """``edit`` with ``button`` beside it, as one form field."""
    row = QWidget()
    layout = QHBoxLayout(row)
    layout.setContentsMargins(0, 0, 0, 0)
    layout.addWidget(edit, 1)
    layout.addWidget(button)
    return row
