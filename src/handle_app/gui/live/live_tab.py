"""What the three live tabs share: their cameras start when the tab is shown, stop when hidden.

A live tab repaints on a ~60 Hz timer while it is shown and its cameras run
(:meth:`LiveTab.refresh_views`, implemented by each tab). Hidden, it stops its
cameras (a V4L2 camera can be open in one tab only) unless :meth:`keep_running`
says not to (the recording tab while it records).
"""

from __future__ import annotations

from PySide6.QtCore import QTimer
from PySide6.QtGui import QHideEvent, QShowEvent
from PySide6.QtWidgets import QWidget

from handle_app.gui.live.live_cameras import LiveCameras, LoopProvider, SyntheticSpec, prerendered_loop
from handle_app.gui.live.source_selector import SourceSelector
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import ErrorSink, WorkerPool

REFRESH_MS = 16


class LiveTab(QWidget):
    """Base of the calibration, thresholds and recording tabs."""

    def __init__(
        self,
        model: SessionModel,
        workers: WorkerPool,
        spec: SyntheticSpec,
        *,
        loop_provider: LoopProvider = prerendered_loop,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.model = model
        self.workers = workers
        self.errors: ErrorSink = workers.sink
        self.cameras = LiveCameras(workers, spec, loop_provider=loop_provider, parent=self)
        self.selector = SourceSelector(self.cameras, model)
        self.timer = QTimer(self)
        self.timer.setInterval(REFRESH_MS)
        self.timer.timeout.connect(self.refresh_views)
        self.cameras.opened.connect(self.timer.start)
        self.cameras.closed.connect(self.timer.stop)
        self.cameras.closed.connect(self.refresh_views)

    @property
    def live(self) -> bool:
        """Live images have been painted (the screenshot waits for this)."""
        return False

    def refresh_views(self) -> None:
        """Paint the newest frames (each tab)."""

    def keep_running(self) -> bool:
        """Keep the cameras on while the tab is hidden."""
        return False

    def showEvent(self, event: QShowEvent) -> None:
        super().showEvent(event)
        if not self.selector.probed:
            self.selector.refresh(probe=True)
        if not self.cameras.running and not self.cameras.opening:
            self.cameras.open(self.selector.selected)

    def hideEvent(self, event: QHideEvent) -> None:
        super().hideEvent(event)
        if not self.keep_running():
            self.cameras.close()

    def shutdown(self) -> None:
        """Stop the cameras (at exit)."""
        self.timer.stop()
        self.cameras.close()
