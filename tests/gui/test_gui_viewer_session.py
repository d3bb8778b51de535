"""The viewer in the main window: exporting and processing leave messages that stay, with an ETA."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from PySide6.QtCore import QSettings

from handle_app.gui.main_window import MESSAGE_MS, MainWindow
from handle_app.gui.session_actions import ExportKind
from helpers.truth_outputs import SAMPLE_SESSION, processed_sample_copy


@pytest.fixture
def window(qtbot, tmp_path: Path) -> MainWindow:
    window = MainWindow(settings=QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(window)
    return window


def test_export_message_stays_and_is_logged(window: MainWindow, qtbot, tmp_path: Path) -> None:
    assert window.open_session(processed_sample_copy(tmp_path))
    target = tmp_path / "angles.csv"
    window.export_results(ExportKind.CSV, target)
    qtbot.waitUntil(lambda: window._current_worker is None, timeout=20000)
    assert target.is_file()
    assert window.statusBar().currentMessage() == f"exported to {target}"  # not cleared at the end
    assert window.messages[-1].endswith(f"exported to {target}") and window.log_button.isEnabled()
    assert MESSAGE_MS >= 8000
    actions = window.log_button.menu().actions()
    assert actions[0].text().endswith(f"exported to {target}")


def test_processing_shows_progress_with_time_left(window: MainWindow, qtbot, tmp_path: Path) -> None:
    path = tmp_path / "raw"
    shutil.copytree(SAMPLE_SESSION, path, ignore=shutil.ignore_patterns("output", ".output-*"))
    assert window.open_session(path)
    formats: list[str] = []
    window.progress.valueChanged.connect(lambda _v: formats.append(window.progress.format()))
    window.process_session()
    qtbot.waitUntil(lambda: window._current_worker is None, timeout=120000)
    assert any(" left" in text for text in formats)
    assert window.model.processed_count == 60
    assert window.messages[-1].endswith("processed tip-to-tip")
