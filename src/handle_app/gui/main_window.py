"""The main window: four modules as tabs sharing one :class:`SessionModel` (thesis figure 5.6).

File menu: open or create a session, recent sessions (``QSettings``). The status
bar shows the session's name, frame sets, how many are processed and the problems
``Session.check()`` found. Long work runs in workers with a progress bar and a
cancel button; every error reaches the user through one :class:`ErrorSink`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QDateTime, QSettings, QTimer
from PySide6.QtGui import QAction, QCloseEvent, QKeySequence, QShowEvent
from PySide6.QtWidgets import (
    QFileDialog,
    QLabel,
    QMainWindow,
    QMenu,
    QMessageBox,
    QProgressBar,
    QPushButton,
    QTabWidget,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.errors import HandleError
from handle_app.core.progress import EtaEstimator, format_duration
from handle_app.core.session import CalibrationSet, Session
from handle_app.gui import session_actions
from handle_app.gui.placeholders import TabName
from handle_app.gui.preload import ModulePreloader
from handle_app.gui.session_actions import ExportKind
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.viewer_tab import VIEW_PRELOAD, ViewerTab
from handle_app.gui.workers import ErrorSink, WorkContext, Worker, WorkerPool

if TYPE_CHECKING:
    from handle_app.core.export import ExportReport
    from handle_app.core.pipeline.runner import ProcessingSummary
    from handle_app.gui.calibration.calibration_tab import CalibrationTab
    from handle_app.gui.live.live_tab import LiveTab
    from handle_app.gui.recording.recording_tab import RecordingTab
    from handle_app.gui.thresholds.thresholds_tab import ThresholdsTab
    from handle_app.gui.viewer import export_dialog

MESSAGE_MS = 10_000
"""How long a status message stays (every one is also kept in the message log)."""
MAX_MESSAGES = 50
RECENT_KEY = "recent_sessions"
MAX_RECENT = 8
TAB_TITLES = {
    TabName.CALIBRATION: "Calibration",
    TabName.THRESHOLDS: "Thresholds",
    TabName.RECORDING: "Recording",
    TabName.VIEWER: "Processing && visualisation",
}
PLOTS_AFTER_MS = 150
"""The plots are made this long after the 3D view (time for it to paint first)."""
LIVE_TAB_PRELOAD = (
    "handle_app.core.pipeline.live_hand",
    "handle_app.core.calibration.captured_views",
    "handle_app.core.calibration.rig",
    "handle_app.core.calibration.report",
    "handle_app.core.calibration.threshold_editing",
    "handle_app.core.capture.camera_mapping",
    "handle_app.core.capture.replay",
    "handle_app.core.synth.motions",
)
"""The core modules the live tabs use (no Qt), imported in the background once the window
shows; each tab itself is made when it is first shown."""


class TabSlot(QWidget):
    """A tab's place in the tab bar; the tab itself (:attr:`page`) is put in when first needed."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.page: QWidget | None = None
        self._layout = QVBoxLayout(self)
        self._layout.setContentsMargins(0, 0, 0, 0)

    def put(self, page: QWidget) -> None:
        """Show ``page`` here."""
        self.page = page
        self._layout.addWidget(page)
        page.setVisible(True)


def default_settings() -> QSettings:
    """The user's handle-app settings."""
    return QSettings("handle-app", "handle-app")


class MainWindow(QMainWindow):
    """The application window."""

    def __init__(self, *, settings: QSettings | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.settings = settings if settings is not None else default_settings()
        self.model = SessionModel(self)
        self.errors = ErrorSink(self)
        self.workers = WorkerPool(self.errors, self)
        self.setWindowTitle("handle-app")
        self.resize(1500, 950)

        # each tab is made when first shown: a start imports and builds only the tab it shows
        self.tabs = QTabWidget()
        self.slots: dict[TabName, TabSlot] = {}
        for name in TabName:
            self.slots[name] = TabSlot()
            self.tabs.addTab(self.slots[name], TAB_TITLES[name])
        self.setCentralWidget(self.tabs)
        self._viewer: ViewerTab | None = None
        self._calibration: CalibrationTab | None = None
        self._thresholds: ThresholdsTab | None = None
        self._recording: RecordingTab | None = None
        self.preloader = ModulePreloader(self)
        self._preloading = False
        self.tabs.currentChanged.connect(lambda index: self.page(list(TabName)[index]))

        self.session_label = QLabel()
        self.progress = QProgressBar()
        self.progress.setMaximumWidth(260)
        self.progress.setFormat("%v / %m")
        self.cancel_button = QPushButton("Cancel")
        self.messages: list[str] = []
        """Every status message, oldest first (the log keeps the last :data:`MAX_MESSAGES`)."""
        self.log_button = QToolButton()
        self.log_button.setText("messages")
        self.log_button.setToolTip("the status messages so far")
        self.log_button.setPopupMode(QToolButton.ToolButtonPopupMode.InstantPopup)
        self.log_button.setMenu(QMenu(self.log_button))
        self.log_button.setEnabled(False)
        self._eta = EtaEstimator()
        self.statusBar().addWidget(self.session_label, 1)
        self.recording_indicator = QLabel()
        self.recording_indicator.setStyleSheet("color: #d22; font-weight: bold;")
        self.recording_indicator.setVisible(False)
        self.statusBar().addPermanentWidget(self.recording_indicator)
        self.statusBar().addPermanentWidget(self.progress)
        self.statusBar().addPermanentWidget(self.cancel_button)
        self.statusBar().addPermanentWidget(self.log_button)
        self.cancel_button.clicked.connect(self.cancel_work)
        self._busy = False
        self._set_busy(None)
        self._current_worker: Worker | None = None
        self.export_dialog: export_dialog.ExportDialog | None = None
        """The Export… dialog while it is open."""

        self._build_menus()
        self.model.session_changed.connect(self._on_session)
        self.model.outputs_changed.connect(self._update_status)
        self._on_session()

    # menus ---------------------------------------------------------------------------
    def _build_menus(self) -> None:
        file_menu = self.menuBar().addMenu("&File")
        self._add_action(file_menu, "&Open session…", self._ask_open, QKeySequence.StandardKey.Open)
        self._add_action(
            file_menu, "&New session from a calibration…", self._ask_create, QKeySequence.StandardKey.New
        )
        self.recent_menu = file_menu.addMenu("Open &recent")
        file_menu.addSeparator()
        self._add_action(file_menu, "&Quit", self.close, QKeySequence.StandardKey.Quit)
        session_menu = self.menuBar().addMenu("&Session")
        self._add_action(session_menu, "&Process session", self.process_session, "Ctrl+P")
        self._add_action(session_menu, "&Export…", self.export_session, "Ctrl+E")
        self._add_action(
            session_menu, "Export joint angles (&CSV)…", lambda: self.export_results(ExportKind.CSV)
        )
        self._add_action(
            session_menu, "Export configurations (&XML)…", lambda: self.export_results(ExportKind.XML)
        )
        self._add_action(session_menu, "&Check session", self._show_issues)
        self._update_recent_menu()

    def _add_action(self, menu: Any, text: str, slot: Any, shortcut: Any = None) -> QAction:
        action = QAction(text, self)
        if shortcut is not None:
            action.setShortcut(QKeySequence(shortcut))
        action.triggered.connect(lambda _checked=False: slot())
        menu.addAction(action)
        return action

    # sessions ------------------------------------------------------------------------
    def open_session(self, path: str | Path) -> bool:
        """Open the session at ``path``; on a bad session show why and keep the current one."""
        try:
            self.model.open(path)
        except HandleError as error:
            self.errors.report(error, title="Cannot open the session")
            return False
        self._remember(Path(path))
        return True

    def create_session(self, path: str | Path, calibration_folder: str | Path) -> bool:
        """Create an empty session at ``path`` with the calibration files of ``calibration_folder``."""
        try:
            calibration = CalibrationSet.load(Path(calibration_folder))
            session = Session.create(path, calibration)
        except HandleError as error:
            self.errors.report(error, title="Cannot create the session")
            return False
        self.model.set_session(session)
        self._remember(Path(path))
        return True

    def _ask_open(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Open a session folder")
        if folder:
            self.open_session(folder)

    def _ask_create(self) -> None:
        calibration = QFileDialog.getExistingDirectory(self, "Calibration folder (p1/p2_stereo.xml, …)")
        if not calibration:
            return
        target, _ = QFileDialog.getSaveFileName(self, "New session folder")
        if target:
            self.create_session(target, calibration)

    def recent_sessions(self) -> list[str]:
        """Recently opened session folders, newest first."""
        value = self.settings.value(RECENT_KEY, [])
        if isinstance(value, str):
            return [value]
        return [str(v) for v in value] if isinstance(value, list | tuple) else []

    def _remember(self, path: Path) -> None:
        entry = str(path.resolve())
        recent = [entry] + [p for p in self.recent_sessions() if p != entry]
        self.settings.setValue(RECENT_KEY, recent[:MAX_RECENT])
        self.settings.sync()
        self._update_recent_menu()

    def _update_recent_menu(self) -> None:
        self.recent_menu.clear()
        recent = self.recent_sessions()
        for path in recent:
            action = self.recent_menu.addAction(path)
            action.triggered.connect(lambda _checked=False, p=path: self.open_session(p))
        self.recent_menu.setEnabled(bool(recent))

    def show_tab(self, name: TabName) -> None:
        """Bring tab ``name`` to the front."""
        self.tabs.setCurrentWidget(self.slots[name])
        self.page(name)
        if name is TabName.VIEWER:
            self.viewer.setFocus()

    def current_tab(self) -> TabName:
        """The tab in front."""
        return list(TabName)[self.tabs.currentIndex()]

    # tabs, made when first needed ------------------------------------------------------------
    def page(self, name: TabName) -> QWidget:
        """Tab ``name`` (made now if it was not yet)."""
        slot = self.slots[name]
        if slot.page is None:
            slot.put(self._make_tab(name))
        assert slot.page is not None
        return slot.page

    def _make_tab(self, name: TabName) -> QWidget:
        # the live tabs' modules: imported here, on their first showing (or in the background)
        if name is TabName.VIEWER:
            # made before the window shows: its 3D view and plots once their modules are imported
            self._viewer = ViewerTab(self.model, views_later=not self.isVisible())
            self._viewer.process_requested.connect(self.process_session)
            self._viewer.export_requested.connect(self.export_results)
            self._enable_session_actions()
            return self._viewer
        if name is TabName.CALIBRATION:
            from handle_app.gui.calibration.calibration_tab import CalibrationTab  # noqa: PLC0415

            self._calibration = CalibrationTab(self.model, self.workers)
            return self._calibration
        if name is TabName.THRESHOLDS:
            from handle_app.gui.thresholds.thresholds_tab import ThresholdsTab  # noqa: PLC0415

            self._thresholds = ThresholdsTab(self.model, self.workers)
            return self._thresholds
        from handle_app.gui.recording.recording_tab import RecordingTab  # noqa: PLC0415

        self._recording = RecordingTab(self.model, self.workers)
        self._recording.open_requested.connect(self._open_recorded)
        self._recording.indicator_changed.connect(self._show_recording)
        return self._recording

    @property
    def viewer(self) -> ViewerTab:
        """The processing and visualisation tab."""
        self.page(TabName.VIEWER)
        assert self._viewer is not None
        return self._viewer

    @property
    def calibration(self) -> CalibrationTab:
        """The calibration tab."""
        self.page(TabName.CALIBRATION)
        assert self._calibration is not None
        return self._calibration

    @property
    def thresholds(self) -> ThresholdsTab:
        """The thresholds tab."""
        self.page(TabName.THRESHOLDS)
        assert self._thresholds is not None
        return self._thresholds

    @property
    def recording(self) -> RecordingTab:
        """The recording tab."""
        self.page(TabName.RECORDING)
        assert self._recording is not None
        return self._recording

    @property
    def pages(self) -> dict[TabName, QWidget]:
        """Every tab, each made now if it was not yet (:meth:`page` makes one)."""
        return {name: self.page(name) for name in TabName}

    @property
    def live_tabs(self) -> list[LiveTab]:
        """The live tabs made so far."""
        return [tab for tab in (self._calibration, self._thresholds, self._recording) if tab is not None]

    def showEvent(self, event: QShowEvent) -> None:
        super().showEvent(event)
        self.page(self.current_tab())
        if not self._preloading:  # once the window shows: the rest of it, its modules in the background
            self._preloading = True
            self.preloader.load(VIEW_PRELOAD, self._build_views)
            self.preloader.load(LIVE_TAB_PRELOAD, lambda: None)

    def _build_views(self) -> None:
        # the 3D view, then the plots once it has painted (pyqtgraph's import, made on the GUI
        # thread, holds the window for a few tenths of a second)
        if self._viewer is not None and self._viewer.build_next_view():
            QTimer.singleShot(PLOTS_AFTER_MS, self._build_views)

    # status ------------------------------------------------------------------------------
    def _on_session(self) -> None:
        session = self.model.session
        self.setWindowTitle(f"handle-app — {session.description.name}" if session else "handle-app")
        self._update_status()

    def _update_status(self) -> None:
        session = self.model.session
        if session is None:
            self.session_label.setText("no session open — File › Open session…")
            self.session_label.setToolTip("")
            return
        frames = len(self.model.frames)
        processed = self.model.processed_count
        state = "processed" if frames and processed == frames else f"{processed} of {frames} processed"
        if processed == 0:
            state = "not processed"
        elif self.model.stale_results is not None:
            state += " (stale: made with other calibration files)"
        issues = self.model.issues
        problems = f"{len(issues)} problem{'s' if len(issues) != 1 else ''}" if issues else "no problems"
        reading = self.model.results_reading
        if reading is not None:  # the results index fills in: the plots grow as it does
            done, total = reading
            left = self.model.results_reading_left
            state = "reading the results" + (f": {done} of {total}" if total else "…")
            state += f" · about {format_duration(left)} left" if left is not None else ""
        self.session_label.setText(f"{session.description.name} · {frames} frame sets · {state} · {problems}")
        self.session_label.setToolTip(
            str(session.path) + ("\n" + "\n".join(str(i) for i in issues) if issues else "")
        )

    def _show_issues(self) -> None:
        if self.model.session is None:
            return
        issues = self.model.issues
        text = "\n".join(f"{i.severity.value}: {i}" for i in issues) if issues else "No problems found."
        QMessageBox.information(self, "Session check", text)

    # work -----------------------------------------------------------------------------------
    def _set_busy(self, title: str | None) -> None:
        self.progress.setVisible(title is not None)
        self.cancel_button.setVisible(title is not None)
        if title is not None:
            self.progress.setRange(0, 0)
            self.statusBar().showMessage(title)
        self._busy = title is not None
        self._enable_session_actions()

    def _enable_session_actions(self) -> None:
        if self._viewer is None:
            return
        for button in (
            self._viewer.process_button,
            self._viewer.export_csv_button,
            self._viewer.export_xml_button,
        ):
            button.setEnabled(not self._busy and self.model.session is not None)

    def show_message(self, text: str) -> None:
        """Show ``text`` in the status bar for a while and keep it in the message log."""
        stamp = QDateTime.currentDateTime().toString("HH:mm:ss")
        self.messages = [*self.messages, f"{stamp}  {text}"][-MAX_MESSAGES:]
        menu = self.log_button.menu()
        menu.clear()
        for entry in reversed(self.messages):
            menu.addAction(entry).setEnabled(False)
        self.log_button.setEnabled(True)
        self.statusBar().showMessage(text, MESSAGE_MS)

    def _on_progress(self, done: int, total: int) -> None:
        self.progress.setRange(0, max(total, 1))
        self.progress.setValue(done)
        left = self._eta.update(done, total)
        self.progress.setFormat("%v / %m" + (f" · {format_duration(left)} left" if left is not None else ""))

    def _run(self, title: str, function: Any, on_success: Any, *, on_cancelled: Any = None) -> Worker | None:
        if self._current_worker is not None:
            self.errors.report(
                HandleError(f"{self._current_worker.title} is still running; wait or cancel it")
            )
            return None
        worker = Worker(function, title=title)
        self._current_worker = worker
        self._eta = EtaEstimator()
        self.progress.setFormat("%v / %m")
        self._set_busy(title)

        def finished() -> None:
            self._current_worker = None
            self._set_busy(None)
            if self.statusBar().currentMessage() == title:  # not the result a success showed
                self.statusBar().clearMessage()

        return self.workers.start(
            worker,
            on_success=on_success,
            on_progress=self._on_progress,
            on_finished=finished,
            on_cancelled=on_cancelled,
        )

    def cancel_work(self) -> None:
        """Ask the running worker to stop."""
        if self._current_worker is not None:
            self._current_worker.cancel()

    def process_session(self) -> Worker | None:
        """Process the open session in a worker (asks before replacing existing results)."""
        session = self.model.session
        if session is None:
            return None
        overwrite = False
        if self.model.processed_count:
            answer = QMessageBox.question(
                self, "Process session", "This session has results. Replace them with a new run?"
            )
            if answer != QMessageBox.StandardButton.Yes:
                return None
            overwrite = True

        def work(context: WorkContext) -> ProcessingSummary:
            return session_actions.process(
                session, overwrite=overwrite, progress=context.progress, stop_requested=context.stop_requested
            )

        def done(summary: ProcessingSummary) -> None:
            self.model.reload_outputs()
            if summary.kept_previous:
                message = "processing cancelled; the earlier results were kept"
            elif summary.cancelled:
                message = "processing cancelled; the frame sets done so far were kept"
            else:
                message = f"processed {session.description.name}"
            self.show_message("; ".join([message, *summary.leftovers]))

        return self._run(f"Processing {session.description.name}", work, done)

    def export_results(self, kind: ExportKind, destination: str | Path | None = None) -> Worker | None:
        """Export the session's results (asks where unless ``destination`` is given)."""
        session = self.model.session
        if session is None:
            return None
        if destination is None:
            if kind is ExportKind.CSV:
                destination, _ = QFileDialog.getSaveFileName(
                    self, "Export joint angles", str(session.path / "joint_angles.csv"), "CSV (*.csv)"
                )
            else:
                destination = QFileDialog.getExistingDirectory(self, "Export configurations to a folder")
            if not destination:
                return None
        target = Path(destination)

        def work(context: WorkContext) -> ExportReport | int:
            return session_actions.export(
                session, target, kind, progress=context.progress, stop_requested=context.stop_requested
            )

        return self._run(
            f"Exporting {kind.value.upper()}",
            work,
            lambda _r: self.show_message(f"exported to {target}"),
            on_cancelled=lambda: self.show_message(
                f"{kind.value.upper()} export cancelled; nothing was written"
            ),
        )

    def export_session(self, request: export_dialog.ExportRequest | None = None) -> Worker | None:
        """Export in a format the :class:`ExportDialog` asks for (it stays open with the
        export's progress and Cancel), or as ``request`` says without the dialog; a box then
        says what was written and what is missing."""
        session = self.model.session
        if session is None:
            return None
        from handle_app.gui.viewer.export_dialog import ExportDialog  # noqa: PLC0415 (scipy, ezc3d: not at start-up)

        if request is None:
            self.export_dialog = ExportDialog(
                session, self, fill_gaps=self.model.fill_gaps, start=self._start_export
            )
            self.export_dialog.open()
            return None
        return self._start_export(request)

    def _start_export(self, request: export_dialog.ExportRequest) -> Worker | None:
        session = self.model.session
        if session is None:
            return None
        from handle_app.gui.viewer.export_dialog import report_text  # noqa: PLC0415 (scipy, ezc3d: not at start-up)

        def work(context: WorkContext) -> ExportReport:
            return session_actions.export_session(
                session,
                request.fmt,
                request.path,
                request.options,
                progress=context.progress,
                stop_requested=context.stop_requested,
            )

        def done(report: ExportReport) -> None:
            if self.export_dialog is not None:
                self.export_dialog.accept()  # the export is done: the report replaces the dialog
                self.export_dialog = None
            self.show_message(f"exported {request.fmt.value.upper()} to {request.path}")
            box = QMessageBox.warning if report.finished_with_problems else QMessageBox.information
            box(self, "Export", report_text(report))

        def cancelled() -> None:
            self.show_message(f"{request.fmt.value.upper()} export cancelled; nothing was written")

        return self._run(f"Exporting {request.fmt.value.upper()}", work, done, on_cancelled=cancelled)

    def _open_recorded(self, path: Path) -> None:
        if self.open_session(path):
            self.show_tab(TabName.VIEWER)

    def _show_recording(self, text: str) -> None:
        self.recording_indicator.setText(text)
        self.recording_indicator.setVisible(bool(text))

    def closeEvent(self, event: QCloseEvent) -> None:
        if self._recording is not None and not self._recording.confirm_stop("quit"):
            event.ignore()
            return
        for tab in self.live_tabs:
            tab.shutdown()
        self.workers.wait()
        for tab in self.live_tabs:
            tab.shutdown()  # a source a worker opened meanwhile
        super().closeEvent(event)
