"""The Qt application: setup, the first session to show, ``main()``.

Without a session argument the window opens the most recent session that still
exists, else the bundled sample session (``sessions_sample/tip-to-tip``), so a
newcomer sees everything working on first start.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path

from PySide6.QtCore import QSettings, QTimer
from PySide6.QtWidgets import QApplication

import handle_app
from handle_app.core.errors import HandleError
from handle_app.core.memory import reuse_freed_memory
from handle_app.gui.main_window import MainWindow
from handle_app.gui.placeholders import TabName

SAMPLE_SESSION = Path(handle_app.__file__).resolve().parents[2] / "sessions_sample" / "tip-to-tip"
SCREENSHOT_DELAY_MS = 400
LIVE_WAIT_S = 120.0
"""A live tab's screenshot waits this long at most for its first frames (a first run renders
the synthetic loop)."""


def application(argv: Sequence[str] | None = None) -> QApplication:
    """The one ``QApplication`` (made if there is none yet).

    Making it also makes glibc reuse freed image-sized blocks
    (:func:`~handle_app.core.memory.reuse_freed_memory`): a viewer frame change allocates
    and frees a few MB of arrays and pictures (decoded and rectified images, the 3D view's
    vertex batches and picture), a recording its frames; from fresh pages each time, their
    page faults cost more than the work (a frame set's vertex batch: 1.3 ms, 0.4 ms reused).
    """
    app = QApplication.instance()
    if isinstance(app, QApplication):
        return app
    reuse_freed_memory()
    app = QApplication(list(argv) if argv is not None else [sys.argv[0]])
    app.setApplicationName("handle-app")
    app.setOrganizationName("handle-app")
    app.setApplicationVersion(handle_app.__version__)
    return app


def first_session(window: MainWindow) -> Path | None:
    """The most recent session that still exists, else the sample session, else None."""
    for path in window.recent_sessions():
        if (Path(path) / "root.xml").is_file():
            return Path(path)
    return SAMPLE_SESSION if (SAMPLE_SESSION / "root.xml").is_file() else None


def build_window(
    *,
    session: Path | None = None,
    tab: TabName = TabName.VIEWER,
    frame: int | None = None,
    settings: QSettings | None = None,
) -> MainWindow:
    """The main window with ``session`` (or the first session) open at ``frame`` on ``tab``.

    Raises:
        HandleError: ``session`` was given and cannot be opened.
    """
    window = MainWindow(settings=settings)
    if session is not None:
        window.model.open(session)
        window._remember(session)
    elif (path := first_session(window)) is not None:
        window.open_session(path)
    if frame is not None:
        if window.model.session is not None and frame not in window.model.frames:
            frames = window.model.frames
            span = f"frame sets {frames[0]}-{frames[-1]}" if frames else "no frame sets"
            raise HandleError(f"--frame {frame}: the session has {span}")
        window.model.set_frame(frame)
    window.show_tab(tab)
    return window


def save_screenshot(window: MainWindow, path: Path) -> None:
    """Render ``window`` (the 3D view included) into the PNG ``path``.

    Raises:
        HandleError: the file cannot be written.
    """
    image = window.grab()
    if not image.save(str(path), "PNG"):
        raise HandleError(f"{path}: cannot write the screenshot (is the folder there and writable?)")


def run(
    *,
    session: Path | None = None,
    tab: TabName = TabName.VIEWER,
    frame: int | None = None,
    screenshot: Path | None = None,
) -> int:
    """Open the window; with ``screenshot`` render it once loaded, save the PNG and return."""
    app = application()
    window = build_window(session=session, tab=tab, frame=frame)
    window.show()
    if screenshot is None:
        return int(app.exec())
    failure: list[HandleError] = []

    def shoot() -> None:
        try:
            save_screenshot(window, screenshot)
        except HandleError as error:
            failure.append(error)
        window.close()
        app.quit()

    page = window.page(tab)
    deadline = time.monotonic() + LIVE_WAIT_S

    def when_ready() -> None:
        # a live tab is shot once its first frames are painted, the viewer once its 3D view
        # and plots are made (after the window shows)
        ready = getattr(page, "live", True) and getattr(page, "views_built", True)
        if ready or time.monotonic() > deadline:
            QTimer.singleShot(SCREENSHOT_DELAY_MS, shoot)
        else:
            QTimer.singleShot(100, when_ready)

    QTimer.singleShot(SCREENSHOT_DELAY_MS, when_ready)
    app.exec()
    if failure:
        raise failure[0]
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m handle_app.gui.app``: the same as ``handle-app gui``."""
    from handle_app.cli.main import main as cli_main  # noqa: PLC0415

    return cli_main(["gui", *(argv if argv is not None else sys.argv[1:])])
