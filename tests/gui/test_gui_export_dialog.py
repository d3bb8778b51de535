"""The Session menu's Export… dialog and the viewer's gap filling, driven through the widgets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QSettings, Qt
from PySide6.QtWidgets import QDialog, QFileDialog, QMenu, QMessageBox

from handle_app.core.export import ExportFormat, ExportOptions, default_export_path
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


def test_session_menu_export_runs_and_says_what_is_missing(
    window: MainWindow, qtbot, processed: Path, monkeypatch
) -> None:
    assert window.open_session(processed)
    window.viewer.fill_gaps_box.setValue(2)  # the dialog starts with the viewer's gap filling

    def answer(dialog: ExportDialog) -> QDialog.DialogCode:
        assert dialog.fill_gaps_box.value() == 2
        dialog.format_box.setCurrentIndex(dialog.format_box.findData(ExportFormat.TRC))
        return QDialog.DialogCode.Accepted

    monkeypatch.setattr(ExportDialog, "exec", answer)
    shown = _shown_messages(monkeypatch)
    action = next(a for a in window.menuBar().actions() if a.text() == "&Session")
    menu = action.menu()
    assert isinstance(menu, QMenu)
    export = next(a for a in menu.actions() if a.text() == "&Export…")
    export.trigger()
    qtbot.waitUntil(lambda: window._current_worker is None and bool(shown), timeout=60000)
    target = processed / "export" / "markers.trc"
    assert target.is_file() and (processed / "export" / "markers.trc.filled.csv").is_file()
    kind, text = shown[-1]
    assert kind == "warning"  # frame set 12 is not processed
    assert str(target) in text and "Missing:" in text and f"{UNPROCESSED_FRAME}" in text
    assert "Session ▸ Process session" in text and "handle-app process" not in text
    assert window.messages[-1].endswith(f"exported TRC to {target}")


def test_cancelled_dialog_exports_nothing(window: MainWindow, processed: Path, monkeypatch) -> None:
    assert window.open_session(processed)
    monkeypatch.setattr(ExportDialog, "exec", lambda _self: QDialog.DialogCode.Rejected)
    assert window.export_session() is None and window._current_worker is None


def test_gui_wording_replaces_command_line_advice() -> None:
    text = "frame sets 12 are not processed: run `handle-app process` (their values are left empty)"
    assert gui_wording(text).endswith(
        "process the session (Session ▸ Process session) (their values are left empty)"
    )
