"""Long work off the GUI thread, and the one place errors are shown.

A :class:`Worker` runs a plain-Python function (a core call) on the global
``QThreadPool``; the function gets a :class:`WorkContext` to report progress and
ask whether the user cancelled (the core's ``progress`` / ``stop_requested``
callbacks). Results and errors come back to the GUI thread as signals. Every
worker's error goes to the window's :class:`ErrorSink` (napari's
``_qt/qthreading.py`` idea): a :class:`HandleError` is shown as a dialog with its
message; anything else is a bug, shown as an internal error with its type.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, QRunnable, QThreadPool, Signal
from PySide6.QtWidgets import QMessageBox, QWidget

from handle_app.core.errors import CancelledError, HandleError
from handle_app.core.progress import Steps


class ErrorSink(QObject):
    """Shows errors as dialogs over ``parent``; ``error_shown(title, message)`` for observers."""

    error_shown = Signal(str, str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._parent = parent

    def report(self, error: BaseException, *, title: str = "handle-app") -> None:
        """Show ``error``: its message for a :class:`HandleError`, type and message otherwise."""
        if isinstance(error, HandleError):
            message = "\n\n".join(
                [str(error), *getattr(error, "__notes__", ())]
            )  # notes: done before it stopped
        else:
            traceback.print_exception(error)
            message = (
                f"internal error: {type(error).__name__}: {error}\n\n"
                "This is a bug in handle-app; please report it with the traceback printed on the terminal."
            )
        self.error_shown.emit(title, message)
        QMessageBox.critical(self._parent, title, message)


class WorkContext:
    """What a worker's function gets: progress reporting and the cancel flag."""

    def __init__(self, signals: WorkerSignals) -> None:
        self._signals = signals
        self._stop = threading.Event()

    def progress(self, done: int, total: int) -> None:
        """Report ``done`` of ``total`` steps (thread-safe: a queued signal)."""
        self._signals.progress.emit(int(done), int(total))

    def steps(self, job: str) -> Steps:
        """The core's step counter for ``job`` ("the calibration"), reporting here: its counts
        as :meth:`progress`, each step's name as the ``step`` signal, stopping where asked."""
        return Steps(
            job, progress=self.progress, stop_requested=self.stop_requested, step=self._signals.step.emit
        )

    def stop_requested(self) -> bool:
        """The user asked to cancel."""
        return self._stop.is_set()

    def request_stop(self) -> None:
        """Ask the function to stop at its next check."""
        self._stop.set()


class WorkerSignals(QObject):
    """A worker's signals (a ``QRunnable`` is no ``QObject``)."""

    progress = Signal(int, int)
    step = Signal(str)
    """The step that begins (from the core's :class:`~handle_app.core.progress.Steps`)."""
    cancelled = Signal()
    """The function stopped where the user asked (:class:`CancelledError`): no error, no result."""
    succeeded = Signal(object)
    failed = Signal(object)
    finished = Signal()


class Worker(QRunnable):
    """Runs ``function(context)`` on a pool thread; ``signals`` relay what happens."""

    def __init__(self, function: Callable[[WorkContext], Any], *, title: str) -> None:
        super().__init__()
        self.setAutoDelete(False)
        self.title = title
        self.signals = WorkerSignals()
        self.context = WorkContext(self.signals)
        self._function = function

    def run(self) -> None:
        """Qt calls this on the pool thread."""
        try:
            result = self._function(self.context)
        except CancelledError as error:
            if self.context.stop_requested():
                self.signals.cancelled.emit()
            else:  # nobody asked: a bug, shown as such
                self.signals.failed.emit(error)
        except BaseException as error:
            self.signals.failed.emit(error)
        else:
            self.signals.succeeded.emit(result)
        finally:
            self.signals.finished.emit()

    def cancel(self) -> None:
        """Ask the function to stop (it checks ``context.stop_requested()``)."""
        self.context.request_stop()


class WorkerPool(QObject):
    """Starts workers and sends every failure to one :class:`ErrorSink`."""

    def __init__(self, sink: ErrorSink, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.sink = sink
        self._running: set[Worker] = set()

    @property
    def running(self) -> int:
        """Workers not finished yet."""
        return len(self._running)

    def start(
        self,
        worker: Worker,
        *,
        on_success: Callable[[Any], None] | None = None,
        on_progress: Callable[[int, int], None] | None = None,
        on_finished: Callable[[], None] | None = None,
        on_step: Callable[[str], None] | None = None,
        on_cancelled: Callable[[], None] | None = None,
    ) -> Worker:
        """Run ``worker``; its error goes to the sink, titled with the worker's title (a cancel
        the user asked for is no error: ``on_cancelled``)."""
        self._running.add(worker)
        if on_success is not None:
            worker.signals.succeeded.connect(on_success)
        if on_progress is not None:
            worker.signals.progress.connect(on_progress)
        if on_step is not None:
            worker.signals.step.connect(on_step)
        if on_cancelled is not None:
            worker.signals.cancelled.connect(on_cancelled)
        worker.signals.failed.connect(lambda error: self.sink.report(error, title=worker.title))
        worker.signals.finished.connect(lambda: self._running.discard(worker))
        if on_finished is not None:
            worker.signals.finished.connect(on_finished)
        QThreadPool.globalInstance().start(worker)
        return worker

    def wait(self, msecs: int = 30000) -> bool:
        """Wait for every worker (at exit)."""
        for worker in list(self._running):
            worker.cancel()
        return bool(QThreadPool.globalInstance().waitForDone(msecs))
