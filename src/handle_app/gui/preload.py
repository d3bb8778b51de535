"""Import modules on a thread of their own while the window already answers, then go on in the GUI.

The window's parts that are not seen at first (the 3D view and the plots, the tabs not
shown) are made after the window shows. What their modules import that knows no Qt
(PyOpenGL, the core's modules: most of their cost) is imported first on a daemon
thread: the GUI thread keeps its events going meanwhile (an import holds the
interpreter lock only between its steps). ``then`` runs on the GUI thread once they
are imported; an import that failed on the thread is simply repeated there, where its
error reaches the user as any other.

Only modules that import no Qt may be given: PySide6 makes its classes and enums when
first used, and not safely from two threads at once (an enum made on the preloading
thread while the GUI thread painted crashed the process in ``createPythonEnum``).
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable, Sequence

from PySide6.QtCore import QObject, Signal


class ModulePreloader(QObject):
    """Imports modules in the background, one batch after another, each followed by its step."""

    _imported = Signal(object)  # the step to run on the GUI thread

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._imported.connect(lambda then: then())
        self._lock = threading.Lock()
        self._pending: list[tuple[tuple[str, ...], Callable[[], None]]] = []
        self._thread: threading.Thread | None = None

    def load(self, modules: Sequence[str], then: Callable[[], None]) -> None:
        """Import ``modules`` on the preloading thread, then call ``then`` on the GUI thread
        (after the batches asked for before)."""
        with self._lock:
            self._pending.append((tuple(modules), then))
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="preload", daemon=True)
                self._thread.start()

    def _run(self) -> None:
        while True:
            with self._lock:
                if not self._pending:
                    self._thread = None
                    return
                modules, then = self._pending.pop(0)
            for name in modules:
                try:
                    importlib.import_module(name)
                except Exception:  # ``then`` imports it again on the GUI thread, which reports
                    continue
            try:
                self._imported.emit(then)
            except RuntimeError:  # the window is gone meanwhile
                return
