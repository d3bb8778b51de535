"""The Session menu's Export… dialog and the viewer's gap filling, driven through the widgets."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PySide6.QtCore import QSettings, Qt
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QFileDialog, QMenu, QMessageBox

from handle_app.core.export import ExportFormat, ExportOptions, default_export_path, session_export
from handle_app.core.export.trajectory_gaps import DISTANCE_KEY, fill_trajectory_gaps
from handle_app.core.hand.anatomy import Finger
from handle_app.core.session import Session
from handle_app.gui.main_window import MainWindow
from handle_app.gui.viewer.export_dialog import ExportDialog, gui_wording
from helpers.truth_outputs import DEGRADED_FRAME, UNPROCESSED_FRAME, processed_sample_copy
from helpers.viewer import shown_viewer_tab


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return processed_sample_copy(tmp_path_factory.mktemp("export-gui"))


@pytest.fixture
def window(qtbot, tmp_path: Path) -> MainWindow:
    window = MainWindow(settings=QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(window)
    return window


def _shown_messages(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, str]]:
    """Every information/warning box from now on is answered at once; (kind, text) collected."""
    shown: list[tuple[str, str]] = []
    for kind in ("information", "warning"):

        def box(_parent: object, _title: str, text: str, *_args: object, kind: str = kind) -> object:
            shown.append((kind, text))
            return QMessageBox.StandardButton.Ok

        monkeypatch.setattr(QMessageBox, kind, staticmethod(box))
    return shown


def test_fill_gaps_box_fills_the_plots_from_the_core(qtbot, processed: Path) -> None:
    tab = shown_viewer_tab(qtbot, processed)
    model = tab.model
    row = int(np.searchsorted(model.trajectories.frames, UNPROCESSED_FRAME))
    degraded = int(np.searchsorted(model.trajectories.frames, DEGRADED_FRAME))
    read = model.trajectories
    distance = read.fingertip_distance(Finger.THUMB, Finger.INDEX)
    assert np.isnan(distance[[row, degraded]]).all() and not read.filled
    assert Qt.PenStyle.DashLine not in tab.trajectories.plots["distance"].pen_styles()

    tab.fill_gaps_box.setValue(1)
    shown = model.trajectories
    assert read is not None
    expected = fill_trajectory_gaps(read, 1)
    np.testing.assert_array_equal(shown.joint_centres, expected.joint_centres)
    filled = shown.fingertip_distance(Finger.THUMB, Finger.INDEX)
    assert np.isfinite(filled[[row, degraded]]).all()
    assert np.flatnonzero(shown.filled[DISTANCE_KEY]).tolist() == [row, degraded]
    np.testing.assert_array_equal(filled[~shown.filled[DISTANCE_KEY]], distance[~shown.filled[DISTANCE_KEY]])
    assert Qt.PenStyle.DashLine in tab.trajectories.plots["distance"].pen_styles()

    tab.fill_gaps_box.setValue(0)
    assert model.trajectories is read
    assert Qt.PenStyle.DashLine not in tab.trajectories.plots["distance"].pen_styles()


def test_dialog_defaults_follow_the_format_and_browse(qtbot, processed: Path, monkeypatch) -> None:
    session = Session.open(processed)
    dialog = ExportDialog(session, fill_gaps=3)
    qtbot.addWidget(dialog)
    assert Path(dialog.path_edit.text()) == default_export_path(session, ExportFormat.C3D)
    dialog.format_box.setCurrentIndex(dialog.format_box.findData(ExportFormat.BVH))
    assert Path(dialog.path_edit.text()) == session.path / "export" / "hand.bvh"
    chosen = processed.parent / "elsewhere.bvh"
    monkeypatch.setattr(QFileDialog, "getSaveFileName", staticmethod(lambda *_a, **_k: (str(chosen), "")))
    qtbot.mouseClick(dialog.browse_button, Qt.MouseButton.LeftButton)
    dialog.format_box.setCurrentIndex(dialog.format_box.findData(ExportFormat.TRC))
    assert Path(dialog.path_edit.text()) == chosen  # a chosen path is kept
    dialog.lowpass_box.setValue(6.0)
    request = dialog.request()
    assert request.fmt is ExportFormat.TRC and request.path == chosen
    assert request.options == ExportOptions(fill_gaps=3, lowpass_hz=6.0)
    dialog.lowpass_box.setValue(0.0)
    assert dialog.request().options.lowpass_hz is None
    monkeypatch.setattr(ExportDialog, "exec", lambda _self: QDialog.DialogCode.Rejected)
    assert dialog.ask() is None


def _open_export_dialog(window: MainWindow) -> ExportDialog:
    """Session ▸ Export…, as a user chooses it; the dialog it opened."""
    action = next(a for a in window.menuBar().actions() if a.text() == "&Session")
    menu = action.menu()
    assert isinstance(menu, QMenu)
    export = next(a for a in menu.actions() if a.text() == "&Export…")
    export.trigger()
    dialog = window.export_dialog
    assert dialog is not None and dialog.isVisible()
    return dialog


def test_session_menu_export_runs_and_says_what_is_missing(
    window: MainWindow, qtbot, processed: Path, monkeypatch
) -> None:
    assert window.open_session(processed)
    window.viewer.fill_gaps_box.setValue(2)  # the dialog starts with the viewer's gap filling
    shown = _shown_messages(monkeypatch)
    dialog = _open_export_dialog(window)
    assert dialog.fill_gaps_box.value() == 2
    dialog.format_box.setCurrentIndex(dialog.format_box.findData(ExportFormat.TRC))
    dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    assert dialog.running is not None and dialog.work_progress.isVisible()
    assert not dialog.format_box.isEnabled()  # nothing to change while it runs
    qtbot.waitUntil(lambda: window._current_worker is None and bool(shown), timeout=60000)
    assert not dialog.isVisible() and window.export_dialog is None  # the report replaces the dialog
    target = processed / "export" / "markers.trc"
    assert target.is_file() and (processed / "export" / "markers.trc.filled.csv").is_file()
    kind, text = shown[-1]
    assert kind == "warning"  # frame set 12 is not processed
    assert str(target) in text and "Missing:" in text and f"{UNPROCESSED_FRAME}" in text
    assert "Session ▸ Process session" in text and "handle-app process" not in text
    assert window.messages[-1].endswith(f"exported TRC to {target}")


@pytest.fixture
def held_export(monkeypatch: pytest.MonkeyPatch) -> tuple[threading.Event, threading.Event]:
    """The export holds after reading the results until ``release`` is set (``read`` says it got
    there), so that a test's Cancel lands while it runs, not before or after."""
    read, release = threading.Event(), threading.Event()
    real = session_export.load_results

    def load_then_hold(*args: Any, **kwargs: Any) -> Any:
        results = real(*args, **kwargs)
        read.set()
        release.wait(60)
        return results

    monkeypatch.setattr(session_export, "load_results", load_then_hold)
    return read, release


def test_an_export_shows_its_progress_and_cancel_writes_nothing(
    window: MainWindow, qtbot, processed: Path, *, monkeypatch, held_export, tmp_path: Path
) -> None:
    read, release = held_export
    assert window.open_session(processed)
    shown = _shown_messages(monkeypatch)
    dialog = _open_export_dialog(window)
    target = tmp_path / "out" / "hand.bvh"
    target.parent.mkdir()
    target.write_text("an earlier export")
    dialog.format_box.setCurrentIndex(dialog.format_box.findData(ExportFormat.BVH))
    dialog.path_edit.setText(str(target))
    dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    qtbot.waitUntil(read.is_set, timeout=60000)
    qtbot.waitUntil(lambda: dialog.work_progress.total > 0, timeout=10000)
    assert dialog.work_progress.done == dialog.work_progress.total  # every frame set read
    assert "elapsed" in dialog.work_progress.text
    dialog.work_progress.cancel_button.click()
    assert "cancelling" in dialog.work_progress.text
    release.set()
    qtbot.waitUntil(lambda: dialog.running is None, timeout=60000)
    assert dialog.isVisible() and "cancelled; nothing was written" in dialog.status_label.text()
    assert dialog.format_box.isEnabled() and not shown  # no error, no report: the user may export again
    assert target.read_text() == "an earlier export" and sorted(target.parent.iterdir()) == [target]
    assert window.messages[-1].endswith("BVH export cancelled; nothing was written")
    dialog.reject()
    assert not dialog.isVisible()


def test_closing_the_dialog_cancels_the_export_that_runs(
    window: MainWindow, qtbot, processed: Path, *, monkeypatch, held_export, tmp_path: Path
) -> None:
    read, release = held_export
    assert window.open_session(processed)
    _shown_messages(monkeypatch)
    dialog = _open_export_dialog(window)
    dialog.path_edit.setText(str(tmp_path / "markers.c3d"))
    dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    qtbot.waitUntil(read.is_set, timeout=60000)
    dialog.buttons.button(QDialogButtonBox.StandardButton.Cancel).click()
    assert dialog.isVisible()  # until the export stopped
    release.set()
    qtbot.waitUntil(lambda: not dialog.isVisible(), timeout=60000)
    assert window._current_worker is None and not (tmp_path / "markers.c3d").exists()


def test_cancelled_dialog_exports_nothing(window: MainWindow, processed: Path) -> None:
    assert window.open_session(processed)
    dialog = _open_export_dialog(window)
    dialog.buttons.button(QDialogButtonBox.StandardButton.Cancel).click()
    assert not dialog.isVisible() and window._current_worker is None
    assert not (processed / "export" / "markers.c3d").exists()


def test_gui_wording_replaces_command_line_advice() -> None:
    text = "frame sets 12 are not processed: run `handle-app process` (their values are left empty)"
    assert gui_wording(text).endswith(
        "process the session (Session ▸ Process session) (their values are left empty)"
    )
