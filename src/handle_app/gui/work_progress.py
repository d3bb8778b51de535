"""A long step's progress where the user started it: a bar, the step, elapsed time, the time
left and Cancel.

:class:`WorkProgress` follows one :class:`~handle_app.gui.workers.Worker` at a time: the
worker's ``progress(done, total)`` fill the bar, its ``step`` names what runs, the time left
is the core's estimate (:class:`~handle_app.core.progress.EtaEstimator`); Cancel asks the
worker to stop at its next step boundary. It hides when the worker ends.
"""

from __future__ import annotations

import time

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QHBoxLayout, QLabel, QProgressBar, QPushButton, QWidget

from handle_app.core.progress import EtaEstimator, format_duration
from handle_app.gui.workers import Worker

TICK_MS = 500
"""How often the elapsed time is brought up to date while nothing is reported."""


class WorkProgress(QWidget):
    """Bar, ``step — 12 of 240 · 0:05 elapsed · about 0:34 left`` and a Cancel button."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bar = QProgressBar()
        self.bar.setMaximumWidth(260)
        self.bar.setTextVisible(False)
        self.label = QLabel()
        self.cancel_button = QPushButton("Cancel")
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.bar)
        layout.addWidget(self.label, 1)
        layout.addWidget(self.cancel_button)
        self.worker: Worker | None = None
        self.step = ""
        self.done, self.total = 0, 0
        self.left: float | None = None
        self._started = 0.0
        self._eta = EtaEstimator()
        self._timer = QTimer(self)
        self._timer.timeout.connect(self._show)
        self.cancel_button.clicked.connect(self.cancel)
        self.setVisible(False)

    def follow(self, worker: Worker) -> None:
        """Show ``worker``'s progress until it ends (instead of the worker followed so far)."""
        self.worker, self.step, self.done, self.total, self.left = worker, "", 0, 0, None
        self._eta = EtaEstimator()
        self._started = time.monotonic()
        self.bar.setRange(0, 0)  # busy until the first count
        self.cancel_button.setEnabled(True)
        # a worker followed before (and superseded) no longer reaches the widget
        worker.signals.progress.connect(lambda done, total: self._on_progress(worker, done, total))
        worker.signals.step.connect(lambda step: self._on_step(worker, step))
        worker.signals.finished.connect(lambda: self._on_finished(worker))
        self._timer.start(TICK_MS)
        self._show()
        self.setVisible(True)

    @property
    def text(self) -> str:
        """What the label says."""
        return self.label.text()

    def cancel(self) -> None:
        """Ask the worker to stop at its next step boundary."""
        if self.worker is not None:
            self.worker.cancel()
            self.cancel_button.setEnabled(False)
        self._show()

    def _on_progress(self, worker: Worker, done: int, total: int) -> None:
        if worker is not self.worker:
            return
        self.done, self.total = done, total
        self.left = self._eta.update(done, total)
        if total > 0:
            self.bar.setRange(0, total)
            self.bar.setValue(done)
        self._show()

    def _on_step(self, worker: Worker, step: str) -> None:
        if worker is not self.worker:
            return
        self.step = step
        self._show()

    def _on_finished(self, worker: Worker) -> None:
        if worker is not self.worker:
            return
        self._timer.stop()
        self.worker = None
        self.setVisible(False)

    def _show(self) -> None:
        parts = [f"{self.done} of {self.total}"] if self.total else []
        parts.append(f"{format_duration(time.monotonic() - self._started)} elapsed")
        if self.left is not None and self.done < self.total:
            parts.append(f"about {format_duration(self.left)} left")
        stopping = self.worker is not None and self.worker.context.stop_requested()
        state = "cancelling at the end of this step…" if stopping else self.step
        self.label.setText(" — ".join(p for p in (state, " · ".join(parts)) if p))
