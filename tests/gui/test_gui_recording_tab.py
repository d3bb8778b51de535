"""The recording tab: live views, stats, a synthetic recording that opens as a session."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from PySide6.QtWidgets import QMessageBox

from handle_app.core.capture.synthetic import SyntheticLoop
from handle_app.core.session import Session
from handle_app.core.synth.motions import Motion
from handle_app.gui.live.live_cameras import SyntheticSpec
from handle_app.gui.recording.recording_tab import RecordingTab, next_session_name
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import ErrorSink, WorkerPool


@pytest.fixture
def tab(qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[RecordingTab]:
    shown: list[str] = []
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda _p, _t, text, *a: shown.append(text)))
    model = SessionModel()
    pool = WorkerPool(ErrorSink())
    tab = RecordingTab(
        model,
        pool,
        loop_provider=lambda _spec: SyntheticLoop.solid(4),
        spec=SyntheticSpec(Motion.TIP_TO_TIP, 4, fps=60.0),
    )
    tab.dialogs = shown  # type: ignore[attr-defined]
    tab.folder_edit.setText(str(tmp_path))
    tab.name_edit.setText("take-1")
    qtbot.addWidget(tab)
    tab.show()
    qtbot.waitUntil(lambda: tab.live, timeout=15000)
    yield tab
    tab.shutdown()
    pool.wait()


def test_live_views_and_stats_follow_the_cameras(qtbot, tab: RecordingTab) -> None:
    assert all(view.image_array is not None for view in tab.views.values())
    qtbot.waitUntil(lambda: tab.stats_panel.cells[(1, "frames")].text() not in ("–", "0"), timeout=5000)
    assert float(tab.stats_panel.cells[(2, "fps")].text()) > 0


def test_recording_yields_a_valid_session_and_the_next_name(qtbot, tab: RecordingTab, tmp_path: Path) -> None:
    reports: list[object] = []
    tab.session_recorded.connect(reports.append)
    tab.toggle_recording()
    qtbot.waitUntil(lambda: tab.recording, timeout=10000)
    qtbot.waitUntil(
        lambda: (
            tab.stats_panel.cells[(3, "written")].text().isdigit()
            and int(tab.stats_panel.cells[(3, "written")].text()) >= 10
        ),
        timeout=10000,
    )
    tab.toggle_recording()
    qtbot.waitUntil(lambda: bool(reports), timeout=15000)
    session = Session.open(tmp_path / "take-1")
    assert session.description.name == "take-1"
    assert all(len(session.frames[c].frames) >= 10 for c in (1, 2, 3))
    assert tab.name_edit.text() == "take-2"
    opened: list[object] = []
    tab.open_requested.connect(opened.append)
    tab.open_button.click()
    assert opened == [tmp_path / "take-1"]
    assert not tab.dialogs  # type: ignore[attr-defined]


def test_camera_control_slider_sets_every_camera(tab: RecordingTab) -> None:
    tab.controls.slider("gain").setValue(42)
    assert all(s.controls()["gain"].value == 42 for s in tab.cameras.sources.values())
    # automatic modes are off once the cameras open
    assert all(s.controls()["gain_automatic"].value == 0 for s in tab.cameras.sources.values())


def test_missing_calibration_is_reported_and_nothing_recorded(
    qtbot, tab: RecordingTab, tmp_path: Path
) -> None:
    tab.calibration_edit.setText(str(tmp_path / "nowhere"))
    tab.start_recording()
    qtbot.waitUntil(lambda: bool(tab.dialogs), timeout=10000)  # type: ignore[attr-defined]
    assert "no such calibration folder" in tab.dialogs[0]  # type: ignore[attr-defined]
    assert not tab.recording and not (tmp_path / "take-1").exists()


def test_next_session_name(tmp_path: Path) -> None:
    assert next_session_name(tmp_path, "a") == "a"
    (tmp_path / "a").mkdir()
    (tmp_path / "a-2").mkdir()
    assert next_session_name(tmp_path, "a") == "a-3"
