"""The hand live from the cameras, in the viewer's 3D view (beyond the thesis: it managed ~10 fps
offline).

Wraps a core :class:`~handle_app.core.pipeline.live_hand.LiveHand` (the pipeline in worker
processes on the newest frame sets, latest-wins) and shows its newest result in a
:class:`~handle_app.gui.viewer.hand_gl_view.HandGLView`. The view gets a session model of its
own that never opens a session, so only this panel feeds it. Each result is drawn as it
arrives (the live hand's ``on_result`` wakes the GUI thread; at most one wake-up is pending):
tied to the tab's repaint timer (30 Hz while recording) the hand could never be drawn at the
30 fps or more it is reconstructed at. ``refresh`` is called on the tab's timer; it draws a
result not drawn yet and updates the rate line a few times a second.
"""

from __future__ import annotations

import threading
import time

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QCheckBox, QLabel, QVBoxLayout, QWidget

from handle_app.core.pipeline.live_hand import LiveHand, LiveHandResult
from handle_app.core.session import CalibrationSet
from handle_app.gui.colors import Palette
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.hand_gl_view import HandGLView

STATS_INTERVAL_S = 0.5


class LiveHandPanel(QWidget):
    """A 3D view of the live hand, an on/off box and a line of its rate and latency."""

    _arrived = Signal()
    """A result came (emitted on the live hand's feeder thread, delivered on the GUI thread)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._wake_pending = threading.Event()
        self._arrived.connect(self._on_arrived, Qt.ConnectionType.QueuedConnection)
        self.view = HandGLView(SessionModel(self))
        self.view.setMinimumSize(300, 240)
        self.enabled = QCheckBox("Reconstruct the hand live")
        self.enabled.setChecked(True)
        self.enabled.setToolTip(
            "The newest frame set through the whole pipeline, in worker processes at a lower "
            "priority than the recording: it never costs the recording a frame"
        )
        self.status = QLabel("live hand off")
        self.status.setWordWrap(True)
        self.status.setFixedHeight(3 * self.status.fontMetrics().lineSpacing() + 4)  # the 3D view never jumps
        self.live: LiveHand | None = None
        self.calibration: CalibrationSet | None = None
        self.shown: LiveHandResult | None = None
        self.results_shown = 0
        self._stats_at = 0.0
        self._held = 0
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.enabled)
        layout.addWidget(self.status)  # its own line: a long status wraps instead of being cut
        layout.addWidget(self.view, 1)

    @property
    def running(self) -> bool:
        """The live hand's worker is started."""
        return self.live is not None

    def start(self, live: LiveHand) -> None:
        """Start ``live`` and show its hands (a running one is stopped first)."""
        self.stop()
        if not self.enabled.isChecked():
            return
        self.calibration = live.calibration
        # each joint in the colour it has everywhere: its finger's marker hue in the recording's thresholds
        self.view.joint_palette = Palette.of_thresholds(live.calibration.color_thresholds)
        self.live = live
        live.on_result = self._wake
        self.live.start()
        self.status.setText("live hand: starting…")

    def stop(self, message: str = "live hand off") -> None:
        """Stop the workers; the view keeps nothing."""
        live, self.live = self.live, None
        if live is not None:
            live.stop()
        self.shown = None
        self.view.show_configuration(None, None, frame=None, message=message)
        self.status.setText(message)

    def _wake(self, _result: LiveHandResult) -> None:
        """On the feeder thread: have the GUI thread draw the newest result (one wake-up at a time)."""
        if not self._wake_pending.is_set():
            self._wake_pending.set()
            self._arrived.emit()

    def _on_arrived(self) -> None:
        self._wake_pending.clear()
        self.show_latest()

    def show_latest(self) -> LiveHandResult | None:
        """Draw the newest result if it is not drawn yet; the newest result (None before the first)."""
        live = self.live
        if live is None or self.calibration is None:
            return None
        latest = live.latest()
        if latest is not None and latest is not self.shown:
            self.shown = latest
            self.results_shown += 1
            self.view.show_configuration(
                latest.configuration, self.calibration.hand_dimensions, frame=latest.slot
            )
        return latest

    def refresh(self) -> None:
        """Draw the newest result (once) and, now and then, the rate line."""
        live = self.live
        if live is None:
            return
        latest = self.show_latest()
        now = time.monotonic()
        if now - self._stats_at < STATS_INTERVAL_S:
            return
        self._stats_at = now
        stats = live.stats()
        if stats.error:
            self.status.setText(f"live hand stopped: {stats.error}")
        elif not stats.running:
            self.status.setText("live hand: starting…")
        else:
            complete = "complete" if latest is not None and latest.configuration.model_complete else "partial"
            holding = stats.held > self._held
            self.status.setText(
                f"live hand: {stats.rate:.0f} fps, {stats.latency * 1e3:.0f} ms behind, {complete}"
                + (f" · {stats.skipped} older frame sets skipped" if stats.skipped else "")
                + (" · holding back: the recording needs the cores" if holding else "")
            )
        self._held = stats.held
