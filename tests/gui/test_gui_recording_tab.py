"""The recording tab: live views, stats, a synthetic recording that opens as a session."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QSettings
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

from handle_app.core.capture.calibration import DEFAULT_CALIBRATION
from handle_app.core.capture.synthetic import SyntheticLoop
from handle_app.core.hand.hand_figure import hand_figure
from handle_app.core.imaging.decode import read_image
from handle_app.core.session import Session
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.sensor import bgr_to_yuyv
from handle_app.gui.colors import Palette
from handle_app.gui.live.live_cameras import SyntheticSpec
from handle_app.gui.main_window import MainWindow
from handle_app.gui.placeholders import TabName
from handle_app.gui.recording.recording_tab import RecordingTab, next_session_name
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import ErrorSink, WorkerPool
from helpers.dialogs import answer_questions
from helpers.screenshots import shoot

SAMPLE = Path(__file__).resolve().parents[2] / "sessions_sample" / "tip-to-tip"


def sample_loop(frame_sets: int = 6) -> SyntheticLoop:
    """The sample session's first frame sets as a synthetic loop (what its cameras sent)."""
    session = Session.open(SAMPLE)
    sets = [
        np.stack(
            [bgr_to_yuyv(read_image(session.image_path(c, r), label="x")) for c, r in fs.frames.items() if r]
        )
        for fs in list(session.frame_sets())[:frame_sets]
    ]
    return SyntheticLoop(np.stack(sets), "sample")


def make_tab(
    qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path, loop: SyntheticLoop, model: SessionModel
) -> RecordingTab:
    shown: list[str] = []
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda _p, _t, text, *a: shown.append(text)))
    pool = WorkerPool(ErrorSink())
    tab = RecordingTab(
        model,
        pool,
        loop_provider=lambda _spec, _context: loop,
        spec=SyntheticSpec(Motion.TIP_TO_TIP, 4, fps=60.0),
    )
    tab.dialogs = shown  # type: ignore[attr-defined]
    tab.folder_edit.setText(str(tmp_path))
    tab.name_edit.setText("take-1")
    qtbot.addWidget(tab)
    tab.show()
    qtbot.waitUntil(lambda: tab.live, timeout=15000)
    return tab


@pytest.fixture
def tab(qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[RecordingTab]:
    tab = make_tab(qtbot, monkeypatch, tmp_path, SyntheticLoop.solid(4), SessionModel())
    tab.live_hand.enabled.setChecked(False)  # solid grey frames: nothing to reconstruct
    yield tab
    tab.shutdown()
    tab.workers.wait()


def test_live_views_and_stats_follow_the_cameras(qtbot, tab: RecordingTab) -> None:
    assert all(view.image_array is not None for view in tab.views.values())
    qtbot.waitUntil(lambda: tab.stats_panel.cells[(1, "frames")].text() not in ("–", "0"), timeout=5000)
    assert float(tab.stats_panel.cells[(2, "fps")].text()) > 0


def test_each_camera_identity_sits_under_its_view_and_the_live_hand_beside_them(
    qtbot, tab: RecordingTab
) -> None:
    tab.resize(1500, 950)
    qtbot.waitUntil(lambda: tab.views[3].width() > 200, timeout=5000)

    def span(widget: QWidget) -> tuple[int, int]:
        left = widget.mapTo(tab, QPoint(0, 0)).x()
        return left, left + widget.width()

    for camera, view in tab.views.items():
        column = tab.mapping_panel.columns[camera]
        assert span(column) == span(view)  # same left and right edge
        assert column.mapTo(tab, QPoint(0, 0)).y() >= view.mapTo(tab, QPoint(0, 0)).y() + view.height()
    assert span(tab.live_hand)[0] > span(tab.views[3])[1]  # the 4th column holds only the live hand
    widths = [tab.views[c].width() for c in tab.views] + [tab.live_hand.width()]
    assert max(widths) - min(widths) <= 0.05 * max(widths)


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
    assert "Browse" in tab.dialogs[0] and "--calibration" not in tab.dialogs[0]  # type: ignore[attr-defined]
    assert not tab.recording and not (tmp_path / "take-1").exists()


def test_the_calibration_follows_the_open_session_unless_one_was_chosen(
    tab: RecordingTab, tmp_path: Path
) -> None:
    assert tab.calibration_edit.text() == str(DEFAULT_CALIBRATION)
    tab.model.open(SAMPLE)
    assert tab.calibration_edit.text() == str(SAMPLE)
    tab.set_calibration(tmp_path)
    tab.model.set_session(None)
    assert tab.calibration_edit.text() == str(tmp_path)


def test_browse_buttons_fill_the_folder_and_the_calibration(
    tab: RecordingTab, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "take-1").mkdir()
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", staticmethod(lambda *_a, **_k: str(tmp_path)))
    tab.folder_browse.click()
    assert tab.folder_edit.text() == str(tmp_path) and tab.name_edit.text() == "take-2"
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", staticmethod(lambda *_a, **_k: str(SAMPLE)))
    tab.calibration_browse.click()
    assert tab.calibration_edit.text() == str(SAMPLE) and tab.calibration_chosen
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", staticmethod(lambda *_a, **_k: ""))
    tab.calibration_browse.click()  # cancelled: nothing changes
    assert tab.calibration_edit.text() == str(SAMPLE)


def test_the_indicator_shows_a_recording_and_stopping_it_is_asked_first(
    qtbot, tab: RecordingTab, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    lines: list[str] = []
    tab.indicator_changed.connect(lines.append)
    assert tab.confirm_stop("quit")  # nothing records: nothing asked
    tab.record_button.click()
    qtbot.waitUntil(lambda: tab.recording and any(line.startswith("● REC") for line in lines), timeout=10000)
    assert "take-1" in tab.indicator_text()
    asked = answer_questions(monkeypatch, QMessageBox.StandardButton.No)
    tab.selector.toggle.click()  # stopping the cameras mid-recording
    assert not tab.confirm_stop("quit")
    assert len(asked) == 2 and tab.recording and tab.cameras.running
    reports: list[object] = []
    tab.session_recorded.connect(reports.append)
    answer_questions(monkeypatch, QMessageBox.StandardButton.Yes)
    assert tab.confirm_stop("quit")
    assert not tab.recording and len(reports) == 1 and lines[-1] == ""
    assert Session.open(tmp_path / "take-1").description.name == "take-1"
    assert not tab.dialogs


@pytest.mark.screenshot
def test_the_live_hand_is_drawn_from_the_live_frames(
    qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    model = SessionModel()
    model.open(SAMPLE)  # the live hand reconstructs with the open session's calibration
    tab = make_tab(qtbot, monkeypatch, tmp_path, sample_loop(), model)
    try:
        qtbot.waitUntil(lambda: tab.live_hand.results_shown >= 5, timeout=60000)
        shown = tab.live_hand.shown
        assert shown is not None and shown.configuration.model_complete
        assert len(tab.live_hand.view.scene.spheres) > 20  # the joints of a whole hand
        figure = hand_figure(shown.configuration, model.session.calibration.hand_dimensions)
        joints = list(zip(figure.joint_fingers, figure.joint_names, strict=True))
        drawn = [s.color for s in tab.live_hand.view.scene.spheres]
        viewer, fallback = Palette.of_session(model.session), Palette.of_session(None)
        assert drawn == [viewer.joint(f, n) for f, n in joints]  # each joint as the viewer colours it
        assert drawn != [fallback.joint(f, n) for f, n in joints]
        qtbot.waitUntil(lambda: "fps" in tab.live_hand.status.text(), timeout=5000)
        tab.record_button.click()
        qtbot.waitUntil(lambda: tab.recording, timeout=10000)
        before = tab.live_hand.results_shown
        # at least one hand while recording (on a busy machine it holds back for the encoders)
        qtbot.waitUntil(lambda: tab.live_hand.results_shown > before, timeout=60000)
        tab.update_stats()
        shoot(tab, "recording")
        tab.hide()  # another tab in front: the recording goes on, the live hand rests
        assert tab.recording and not tab.live_hand.running
        tab.show()
        assert tab.live_hand.running
        tab.record_button.click()
        qtbot.waitUntil(lambda: tab.last_report is not None, timeout=15000)
        assert tab.last_report is not None and tab.last_report.ok
        assert all(c.dropped == 0 and c.discarded == 0 for c in tab.last_report.cameras.values())
        tab.live_hand.enabled.setChecked(False)
        assert not tab.live_hand.running and "off" in tab.live_hand.status.text()
    finally:
        tab.shutdown()
        tab.workers.wait()
    assert not tab.dialogs


def test_next_session_name(tmp_path: Path) -> None:
    assert next_session_name(tmp_path, "a") == "a"
    (tmp_path / "a").mkdir()
    (tmp_path / "a-2").mkdir()
    assert next_session_name(tmp_path, "a") == "a-3"


def test_quitting_mid_recording_asks_and_the_status_bar_shows_the_recording(
    qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda *_a: None))
    window = MainWindow(settings=QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(window)
    recording = window.recording
    recording.cameras.loop_provider = lambda _spec, _context: SyntheticLoop.solid(4)
    recording.cameras.spec = SyntheticSpec(Motion.TIP_TO_TIP, 4, fps=60.0)
    recording.live_hand.enabled.setChecked(False)
    recording.folder_edit.setText(str(tmp_path))
    recording.name_edit.setText("take-1")
    window.show()
    window.show_tab(TabName.RECORDING)
    qtbot.waitUntil(lambda: recording.cameras.running, timeout=15000)
    recording.record_button.click()
    qtbot.waitUntil(
        lambda: window.recording_indicator.isVisible() and "REC" in window.recording_indicator.text(),
        timeout=10000,
    )
    asked = answer_questions(monkeypatch, QMessageBox.StandardButton.No)
    window.close()
    assert window.isVisible() and recording.recording and len(asked) == 1 and "quit" in asked[0]
    answer_questions(monkeypatch, QMessageBox.StandardButton.Yes)
    window.close()
    assert not window.isVisible() and not recording.recording
    assert Session.open(tmp_path / "take-1").description.name == "take-1"
    assert not window.recording_indicator.isVisible()
