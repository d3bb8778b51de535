"""The recording module (thesis 5.2.5, figures 5.7 and 5.10).

Three live views at the cameras' rate, the camera control panel, start/stop of a
session (several sessions in one run: after a stop the name moves on), per-camera
fps and drop counters polled from the recorder, snapshots, and the last recorded
session opened in the viewer tab. The recorder does the work; start and stop run in
workers (starting waits for every camera's first frame, stopping writes what is queued).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from PySide6.QtCore import QTimer, Signal
from PySide6.QtWidgets import (
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.capture.calibration import DEFAULT_CALIBRATION, load_recording_calibration
from handle_app.core.capture.recorder import RecordingReport
from handle_app.core.errors import CaptureError
from handle_app.core.synth.motions import Motion
from handle_app.gui.live.live_cameras import CAMERAS, LoopProvider, SyntheticSpec, prerendered_loop
from handle_app.gui.live.live_tab import LiveTab
from handle_app.gui.live.live_view import LiveImageView
from handle_app.gui.recording.camera_controls import CameraControls
from handle_app.gui.recording.recording_stats import RecordingStats
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import Worker, WorkerPool

RECORDING_SPEC = SyntheticSpec(Motion.TIP_TO_TIP, 60, fps=60.0)
STATS_MS = 250
DEFAULT_FOLDER = Path.home() / "handle-app" / "recordings"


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
        self.folder_edit = QLineEdit(str(DEFAULT_FOLDER))
        self.name_edit = QLineEdit(next_session_name(DEFAULT_FOLDER, "recording-1"))
        self.description_edit = QLineEdit()
        self.calibration_edit = QLineEdit(str(DEFAULT_CALIBRATION))
        self.record_button = QPushButton("Start recording")
        self.snapshot_button = QPushButton("Snapshot")
        self.open_button = QPushButton("Open last recording in the viewer")
        self.report_label = QLabel("")
        self.report_label.setWordWrap(True)
        self.last_report: RecordingReport | None = None
        self._busy = False

        views = QHBoxLayout()
        for view in self.views.values():
            views.addWidget(view, 1)
        form_box = QGroupBox("Session")
        form = QFormLayout(form_box)
        form.addRow("Folder", self.folder_edit)
        form.addRow("Name", self.name_edit)
        form.addRow("Description", self.description_edit)
        form.addRow("Calibration", self.calibration_edit)
        buttons = QHBoxLayout()
        for button in (self.record_button, self.snapshot_button, self.open_button):
            buttons.addWidget(button)
        form.addRow(buttons)
        form.addRow(self.report_label)
        side = QVBoxLayout()
        side.addWidget(form_box)
        side.addWidget(self.stats_panel)
        bottom = QHBoxLayout()
        bottom.addLayout(side, 3)
        bottom.addWidget(self.controls, 2)
        layout = QVBoxLayout(self)
        layout.addWidget(self.selector)
        layout.addLayout(views, 3)
        layout.addLayout(bottom, 2)

        self.stats_timer = QTimer(self)
        self.stats_timer.setInterval(STATS_MS)
        self.stats_timer.timeout.connect(self.update_stats)
        self.cameras.opened.connect(self.stats_timer.start)
        self.cameras.opened.connect(self._update_buttons)
        self.cameras.closed.connect(self._on_closed)
        self.record_button.clicked.connect(self.toggle_recording)
        self.snapshot_button.clicked.connect(self.take_snapshot)
        self.open_button.clicked.connect(self._open_last)
        self._update_buttons()

    # live ------------------------------------------------------------------------------
    @property
    def live(self) -> bool:
        return all(v.painted > 0 for v in self.views.values())

    def refresh_views(self) -> None:
        for camera, view in self.views.items():
            image = self.cameras.image(camera)
            if image is None:
                if view.image_array is not None and not self.cameras.running:
                    view.set_image(None, message="cameras off")
                continue
            if image.bgr is not view.image_array:
                view.set_image(image.bgr)

    def update_stats(self) -> None:
        """Poll the recorder's counters."""
        recorder = self.cameras.recorder
        self.stats_panel.show_stats(recorder.stats() if recorder is not None else None)

    def keep_running(self) -> bool:
        return self.recording

    @property
    def recording(self) -> bool:
        """A session is being recorded."""
        return self.cameras.recorder is not None and self.cameras.recorder.recording

    def _on_closed(self) -> None:
        self.stats_timer.stop()
        self.stats_panel.show_stats(None)
        self._update_buttons()

    def _update_buttons(self) -> None:
        running = self.cameras.running
        self.record_button.setEnabled(running and not self._busy)
        self.record_button.setText("Stop recording" if self.recording else "Start recording")
        self.snapshot_button.setEnabled(running and not self._busy)
        self.open_button.setEnabled(self.last_report is not None)
        for edit in (self.folder_edit, self.name_edit, self.description_edit, self.calibration_edit):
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
            calibration = load_recording_calibration(calibration_folder)
            path.parent.mkdir(parents=True, exist_ok=True)
            return recorder.start_session(path, calibration, name=name, description=description)

        return self._work(f"Starting the recording of {path.name}", work, lambda _s: None)

    def stop_recording(self) -> Worker | None:
        """Stop the session; its report is shown and the next name proposed."""
        recorder = self.cameras.recorder
        if recorder is None or self._busy:
            return None
        return self._work("Stopping the recording", lambda _c: recorder.stop_session(), self._stopped)

    def _stopped(self, report: RecordingReport) -> None:
        self.last_report = report
        state = "" if report.ok else f" — {report.fault or 'frames were discarded'}"
        self.report_label.setText(
            f"{report.session.name}: {report.frame_sets} frame sets in {report.seconds:.1f} s, "
            f"{report.complete} complete{state}"
        )
        self.name_edit.setText(next_session_name(report.session.parent, report.session.name))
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

    def _open_last(self) -> None:
        if self.last_report is not None:
            self.open_requested.emit(self.last_report.session)
