"""The camera-source selector: synthetic / V4L2 devices found / replay of the open session."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QProgressBar, QPushButton, QWidget

from handle_app.gui.live.live_cameras import LiveCameras, SourceChoice, available_sources
from handle_app.gui.session_model import SessionModel


class SourceSelector(QWidget):
    """A combo of the sources available, a start/stop button and the cameras' status line.

    Binds to a :class:`LiveCameras`: choosing a source (re)opens it; the status line
    and the button follow the model's signals. ``confirm_change`` is asked before the
    running cameras are switched or stopped (the recording tab asks while it records).
    """

    def __init__(
        self, cameras: LiveCameras, session_model: SessionModel, parent: QWidget | None = None
    ) -> None:
        super().__init__(parent)
        self.cameras = cameras
        self.session_model = session_model
        self.combo = QComboBox()
        self.combo.setMinimumWidth(280)
        self.toggle = QPushButton("Start cameras")
        self.status = QLabel(cameras.status)
        self.status.setWordWrap(True)
        self.progress = QProgressBar()
        self.progress.setMaximumWidth(200)
        self.progress.setVisible(False)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setToolTip("stop preparing the cameras (a preview that plays goes on)")
        self.cancel_button.setVisible(False)
        self.probed = False
        """V4L2 cameras were looked for (when the tab was first shown: it takes a moment)."""
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(QLabel("Cameras:"))
        layout.addWidget(self.combo)
        layout.addWidget(self.toggle)
        layout.addWidget(self.status, 1)
        layout.addWidget(self.progress)
        layout.addWidget(self.cancel_button)
        self.choices: list[SourceChoice] = []
        self.confirm_change: Callable[[], bool] = lambda: True
        self.refresh()
        self.combo.activated.connect(self._chosen)
        self.toggle.clicked.connect(self._toggle)
        cameras.status_changed.connect(self.status.setText)
        cameras.progress_changed.connect(self._show_progress)
        self.cancel_button.clicked.connect(cameras.cancel)
        cameras.opened.connect(self._update_button)
        cameras.closed.connect(self._update_button)
        session_model.session_changed.connect(self.refresh)

    def refresh(self, *, probe: bool | None = None) -> None:
        """List the sources available now (keeping the current choice where it still is); V4L2
        cameras are looked for with ``probe``, or when they were once."""
        current = self.cameras.choice
        self.probed = self.probed or bool(probe)
        self.choices = available_sources(
            self.cameras.spec, self.session_model.session, probe_v4l2=self.probed
        )
        self.combo.blockSignals(True)
        self.combo.clear()
        for choice in self.choices:
            self.combo.addItem(choice.label)
        if current in self.choices:
            self.combo.setCurrentIndex(self.choices.index(current))
        self.combo.blockSignals(False)

    @property
    def selected(self) -> SourceChoice:
        """The choice the combo shows."""
        return self.choices[max(self.combo.currentIndex(), 0)]

    def _chosen(self, _index: int) -> None:
        if self.selected != self.cameras.choice or not self.cameras.running:
            if self.cameras.running and not self.confirm_change():
                self._show_current()
                return
            self.cameras.open(self.selected)

    def _show_current(self) -> None:
        if self.cameras.choice in self.choices:
            self.combo.setCurrentIndex(self.choices.index(self.cameras.choice))

    def _toggle(self) -> None:
        if self.cameras.running:
            if self.confirm_change():
                self.cameras.close()
        else:
            self.cameras.open(self.selected)

    def _show_progress(self, done: int, total: int) -> None:
        busy = total >= 0
        self.progress.setVisible(busy)
        self.cancel_button.setVisible(busy)
        if busy:
            self.progress.setRange(0, total)  # 0, 0: busy without a count
            self.progress.setValue(done)

    def _update_button(self) -> None:
        self.toggle.setText("Stop cameras" if self.cameras.running else "Start cameras")
