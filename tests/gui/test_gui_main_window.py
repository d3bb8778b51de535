"""The main window: four tabs, opening sessions, bad sessions, the status bar, workers, --screenshot."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PySide6.QtCore import QSettings
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QMessageBox

from handle_app.core.errors import HandleError, ProcessingError
from handle_app.core.pipeline.results_index import INDEX_FILE
from handle_app.gui import session_actions
from handle_app.gui.live.live_tab import LiveTab
from handle_app.gui.main_window import MainWindow
from handle_app.gui.placeholders import TabName
from handle_app.gui.workers import WorkContext, Worker
from helpers.samples import copy_sample
from helpers.truth_outputs import SAMPLE_SESSION, processed_sample_copy


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return processed_sample_copy(tmp_path_factory.mktemp("window"))


@pytest.fixture
def dialogs(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, str]]:
    """Every critical dialog's (title, text), instead of showing it."""
    shown: list[tuple[str, str]] = []
    monkeypatch.setattr(
        QMessageBox, "critical", staticmethod(lambda _parent, title, text, *a: shown.append((title, text)))
    )
    return shown


@pytest.fixture
def window(qtbot, tmp_path: Path) -> MainWindow:
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings)
    qtbot.addWidget(window)
    return window


def test_four_tabs_and_placeholders(window: MainWindow) -> None:
    assert window.tabs.count() == 4
    assert [window.tabs.tabText(i) for i in range(4)][:3] == ["Calibration", "Thresholds", "Recording"]
    for name in (TabName.CALIBRATION, TabName.THRESHOLDS, TabName.RECORDING):
        assert isinstance(window.page(name), LiveTab)
    window.show_tab(TabName.VIEWER)
    assert window.current_tab() is TabName.VIEWER and window.page(TabName.VIEWER) is window.viewer


def test_a_start_builds_the_shown_tab_and_the_views_after_the_window_shows(
    window: MainWindow, processed: Path, qtbot
) -> None:
    """As ``build_window`` starts: the viewer made before the window shows, its 3D view and
    plots once it shows; the live tabs only when first shown."""
    assert window.open_session(processed)
    window.show_tab(TabName.VIEWER)
    assert not window.viewer.views_built and not window.viewer.shows(window.model.frames[0])
    assert window.live_tabs == []
    window.show()
    qtbot.waitUntil(lambda: window.viewer.views_built, timeout=30000)
    qtbot.waitUntil(lambda: window.viewer.shows(window.model.frames[0]), timeout=10000)
    assert window.viewer.trajectories.plots and window.live_tabs == []
    window.show_tab(TabName.THRESHOLDS)
    assert window.live_tabs == [window.thresholds] and window.thresholds.isVisible()


def test_open_session_updates_status_and_recent(window: MainWindow, processed: Path, dialogs) -> None:
    assert window.open_session(processed)
    text = window.session_label.text()
    assert "processed" in text and "60 frame sets" in text and "59 of 60 processed" in text
    assert window.recent_sessions() == [str(processed.resolve())]
    assert window.recent_menu.actions()[0].text() == str(processed.resolve())
    assert not dialogs


def test_broken_session_shows_the_file_and_keeps_the_open_one(
    window: MainWindow, processed: Path, tmp_path: Path, dialogs
) -> None:
    assert window.open_session(processed)
    broken = tmp_path / "broken"
    copy_sample(SAMPLE_SESSION, broken)
    (broken / "p2_stereo.xml").write_text("<opencv_storage><K_left>")
    assert not window.open_session(broken)
    assert len(dialogs) == 1 and "p2_stereo.xml" in dialogs[0][1]
    assert window.model.session is not None and window.model.session.path == processed
    assert not window.open_session(tmp_path)  # not a session folder at all
    assert "root.xml" in dialogs[1][1]
    assert window.recent_sessions() == [str(processed.resolve())]


def test_session_problems_are_in_the_status_bar(window: MainWindow, tmp_path: Path, dialogs) -> None:
    damaged = tmp_path / "damaged"
    copy_sample(SAMPLE_SESSION, damaged)
    (damaged / "cam_3" / "000004.jpg").unlink()
    assert window.open_session(damaged)
    assert "not processed" in window.session_label.text()
    assert "1 problem" in window.session_label.text()
    assert "cam_3/000004.jpg" in window.session_label.toolTip()


def test_create_session_from_a_calibration(window: MainWindow, tmp_path: Path, dialogs) -> None:
    assert window.create_session(tmp_path / "new", SAMPLE_SESSION)
    assert window.model.session is not None and window.model.frames == []
    assert not window.create_session(tmp_path / "new", SAMPLE_SESSION)  # exists: nothing overwritten
    assert "already exists" in dialogs[0][1]


def test_worker_errors_reach_the_one_sink(window: MainWindow, qtbot, dialogs) -> None:
    progress: list[tuple[int, int]] = []

    def work(context: WorkContext) -> None:
        context.progress(1, 2)
        raise ProcessingError("frame set 3: the wrist fixture is not visible")

    worker = Worker(work, title="Test work")
    with qtbot.waitSignal(worker.signals.finished, timeout=5000):
        window.workers.start(worker, on_progress=lambda d, t: progress.append((d, t)))
    qtbot.waitUntil(lambda: bool(dialogs), timeout=2000)
    assert dialogs == [("Test work", "frame set 3: the wrist fixture is not visible")]
    assert progress == [(1, 2)]


def test_worker_can_be_cancelled(window: MainWindow, qtbot, dialogs) -> None:
    results: list[object] = []

    def work(context: WorkContext) -> str:
        while not context.stop_requested():
            context.progress(0, 1)
            time.sleep(0.01)
        return "stopped"

    worker = Worker(work, title="Long work")
    window.workers.start(worker, on_success=results.append)
    worker.cancel()
    qtbot.waitUntil(lambda: results == ["stopped"], timeout=5000)
    assert not dialogs


def test_process_button_runs_the_core_in_a_worker(
    window: MainWindow, qtbot, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, dialogs
) -> None:
    session_path = tmp_path / "to_process"
    copy_sample(SAMPLE_SESSION, session_path)
    assert window.open_session(session_path)
    calls: list[bool] = []

    def fake_process(session, *, overwrite, progress, stop_requested):
        calls.append(overwrite)
        progress(60, 60)
        raise HandleError(f"{session.path.name}: stand-in pipeline failure")

    monkeypatch.setattr(session_actions, "process", fake_process)
    window.viewer.process_button.click()
    qtbot.waitUntil(lambda: bool(dialogs), timeout=5000)
    assert calls == [False]
    assert dialogs[0][1] == "to_process: stand-in pipeline failure"
    qtbot.waitUntil(lambda: window._current_worker is None, timeout=2000)
    assert window.viewer.process_button.isEnabled()


def test_screenshot_command_writes_a_png(tmp_path: Path, processed: Path) -> None:
    if not os.environ.get("DISPLAY"):
        pytest.skip("no X display (pytest-xvfb provides one)")
    target = tmp_path / "window.png"
    script = Path(sys.executable).parent / "handle-app"
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb", "HOME": str(tmp_path)}
    result = subprocess.run(
        [str(script), "gui", "--session", str(processed), "--frame", "20", "--screenshot", str(target)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    image = QImage(str(target))
    assert image.width() >= 800 and image.height() >= 600


def test_gui_command_with_a_bad_session_is_one_line(tmp_path: Path) -> None:
    if not os.environ.get("DISPLAY"):
        pytest.skip("no X display (pytest-xvfb provides one)")
    script = Path(sys.executable).parent / "handle-app"
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb", "HOME": str(tmp_path)}
    result = subprocess.run(
        [str(script), "gui", "--session", str(tmp_path), "--screenshot", str(tmp_path / "x.png")],
        capture_output=True,
        text=True,
        env=env,
        check=False,
        timeout=120,
    )
    assert result.returncode == 2
    assert "root.xml" in result.stderr.strip().splitlines()[-1]


def test_the_status_bar_says_while_the_results_are_read(
    window: MainWindow, qtbot, processed: Path, tmp_path: Path
) -> None:
    copy = tmp_path / "no-index"
    shutil.copytree(processed, copy)
    (copy / "output" / INDEX_FILE).unlink()  # every result file must be read again
    assert window.open_session(copy)
    assert "reading the results" in window.session_label.text()
    qtbot.waitUntil(lambda: window.model.results_reading is None, timeout=60000)
    assert "reading the results" not in window.session_label.text()
    assert "59 of 60 processed" in window.session_label.text()
