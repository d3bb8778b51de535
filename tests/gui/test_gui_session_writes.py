"""What the GUI writes into an open session: saves ask first where they should, a
cancelled re-run keeps the old results and says so, stale results show as stale."""

from __future__ import annotations

import time
from pathlib import Path
from types import SimpleNamespace

import pytest
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QMessageBox

from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.core.session.stereo import write_stereo
from handle_app.gui import session_actions
from handle_app.gui.main_window import MainWindow
from handle_app.gui.session_guard import confirm_session_write
from helpers.samples import SAMPLES


@pytest.fixture
def window(qtbot, tmp_path: Path) -> MainWindow:
    window = MainWindow(settings=QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(window)
    return window


def test_saving_into_a_bundled_sample_asks_first(window: MainWindow, answer_dialogs) -> None:
    sample = Session.open(SAMPLES / "tip-to-tip")
    assert sample.is_bundled_sample
    shown = answer_dialogs(question=QMessageBox.StandardButton.Cancel)
    assert not confirm_session_write(window, sample, "the calibration")
    assert "sample session that comes with handle-app" in shown[0][1]
    answer_dialogs(question=QMessageBox.StandardButton.Save)
    assert confirm_session_write(window, sample, "the calibration")


def test_saving_into_an_unprocessed_session_asks_nothing(window: MainWindow, make_session) -> None:
    session = Session.open(make_session(frames=1).path)
    assert not session.is_bundled_sample
    assert session_actions.write_warning(session, "the thresholds") is None
    assert confirm_session_write(window, session, "the thresholds")  # no dialog: the autouse guard agrees


def test_saving_over_results_warns_they_go_stale(make_session) -> None:
    session = Session.open(make_session(frames=2).path)
    process_session(session, ProcessingOptions(workers=1))
    warning = session_actions.write_warning(session, "the thresholds")
    assert warning is not None and "2 results" in warning and "stale" in warning


def test_stale_results_show_as_stale(window: MainWindow, make_session) -> None:
    session = Session.open(make_session(frames=2).path)
    process_session(session, ProcessingOptions(workers=1))
    assert window.open_session(session.path)
    assert "stale" not in window.session_label.text()
    stereo = session.calibration.stereo[2]
    stereo.rms = 0.7
    write_stereo(session.path / "p2_stereo.xml", stereo)
    assert window.open_session(session.path)
    assert "processed (stale" in window.session_label.text()
    assert "p2_stereo.xml changed" in window.session_label.toolTip()


@pytest.mark.parametrize(
    ("kept_previous", "message"),
    [(True, "the earlier results were kept"), (False, "the frame sets done so far were kept")],
)
def test_a_cancelled_run_says_what_was_kept(
    kept_previous: bool, message: str, window: MainWindow, *, make_session, qtbot, monkeypatch, answer_dialogs
) -> None:
    session = Session.open(make_session(frames=2).path)
    process_session(session, ProcessingOptions(workers=1))
    before = {p.name: p.read_bytes() for p in session.output_folder.iterdir()}
    assert window.open_session(session.path)
    answer_dialogs(question=QMessageBox.StandardButton.Yes)  # "Replace them?"

    def cancelled(_session, *, overwrite, progress, stop_requested):
        assert overwrite
        time.sleep(0.05)
        return SimpleNamespace(cancelled=True, kept_previous=kept_previous, leftovers=[cleaned])

    cleaned = ".output-partial-x: left by a processing run that was killed; this run removed it"
    monkeypatch.setattr(session_actions, "process", cancelled)
    window.process_session()
    qtbot.waitUntil(lambda: message in window.statusBar().currentMessage(), timeout=10000)
    assert cleaned in window.statusBar().currentMessage()  # what the run cleaned up is told too
    assert {p.name: p.read_bytes() for p in session.output_folder.iterdir()} == before


def test_a_cancelled_rerun_through_the_gui_keeps_every_result(
    window: MainWindow, make_session, qtbot, answer_dialogs
) -> None:
    session = Session.open(make_session(frames=6).path)
    process_session(session, ProcessingOptions(workers=1))
    before = {p.name: p.read_bytes() for p in session.output_folder.iterdir()}
    assert window.open_session(session.path)
    answer_dialogs(question=QMessageBox.StandardButton.Yes)
    worker = window.process_session()
    assert worker is not None
    worker.cancel()  # before or while it runs: the run stops at its first check
    qtbot.waitUntil(lambda: "cancelled" in window.statusBar().currentMessage(), timeout=60000)
    assert "the earlier results were kept" in window.statusBar().currentMessage()
    assert {p.name: p.read_bytes() for p in session.output_folder.iterdir()} == before
