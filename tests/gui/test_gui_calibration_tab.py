"""The calibration tab: board drawn on the live views, captures in the rig layout, calibrate, save."""

from __future__ import annotations

import os
import shutil
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtWidgets import QMessageBox

from handle_app.core.calibration.checkerboard import BoardSpec
from handle_app.core.calibration.rig import RigCalibrationResult
from handle_app.core.calibration.stereo_pair import PairCalibrationResult
from handle_app.core.capture.synthetic import SyntheticLoop
from handle_app.core.session import CalibrationSet, Session
from handle_app.core.session.calibration_index import StereoPairReference
from handle_app.core.session.lock import session_lock
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.sensor import bgr_to_yuyv
from handle_app.gui.calibration.calibration_tab import CalibrationTab
from handle_app.gui.live.live_cameras import SyntheticSpec
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import ErrorSink, WorkerPool
from helpers.dialogs import answer_questions
from helpers.screenshots import shoot


def _read(path: str) -> np.ndarray:
    image = cv2.imread(path)
    assert image is not None, path
    return np.asarray(image)


ROOT = Path(__file__).resolve().parents[2]
BOARD_VIEWS = ROOT / "calibration_data" / "checkerboard"


def board_loop(n: int = 3, *, blank_camera: int | None = None) -> SyntheticLoop:
    """Pair-1 checkerboard views of the committed images as a loop (camera 3 copies camera 2);
    ``blank_camera`` sees a grey wall instead."""
    names = sorted(p.name for p in (BOARD_VIEWS / "pair_1" / "cam_1").glob("*.jpg"))[:n]
    frames = []
    for name in names:
        one = bgr_to_yuyv(_read(str(BOARD_VIEWS / "pair_1" / "cam_1" / name)))
        two = bgr_to_yuyv(_read(str(BOARD_VIEWS / "pair_1" / "cam_2" / name)))
        cameras = [one, two, two]
        if blank_camera is not None:
            cameras[blank_camera - 1] = bgr_to_yuyv(np.full((480, 640, 3), 120, np.uint8))
        frames.append(np.stack(cameras))
    return SyntheticLoop(np.stack(frames), "board")


def _tab_on(session: Session) -> tuple[CalibrationTab, WorkerPool]:
    """A calibration tab on ``session`` with the board loop as its cameras, and its workers."""
    model = SessionModel()
    model.set_session(session)
    pool = WorkerPool(ErrorSink())
    tab = CalibrationTab(
        model,
        pool,
        loop_provider=lambda _s, _c: board_loop(),
        spec=SyntheticSpec(Motion.CHECKERBOARD, 3, 4.0),
    )
    return tab, pool


@pytest.fixture
def setup(qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    shown: list[str] = []
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda _p, _t, text, *a: shown.append(text)))
    session = Session.create(tmp_path / "s", CalibrationSet.load(ROOT / "calibration_data" / "thesis_rig"))
    tab, pool = _tab_on(session)
    tab.folder_edit.setText(str(tmp_path / "views"))
    tab.mode.setCurrentIndex(0)  # pair 1
    qtbot.addWidget(tab)
    tab.show()
    qtbot.waitUntil(lambda: tab.live, timeout=15000)
    yield tab, session, shown
    tab.shutdown()
    pool.wait()


def test_board_is_drawn_on_the_live_view(qtbot, setup) -> None:
    tab, _session, _shown = setup
    qtbot.waitUntil(lambda: tab._detected.get(1) is not None and tab._detected[1][2].found, timeout=5000)
    assert not tab.views[3].isVisible()  # pair 1 shows cameras 1 and 2


def test_too_few_views_fail_with_a_dialog_and_nothing_written(qtbot, setup, tmp_path: Path) -> None:
    tab, session, shown = setup
    before = (session.path / "p1_stereo.xml").read_bytes()
    for k in range(3):
        tab.capture()
        qtbot.waitUntil(lambda k=k: f"pair 1: {k + 1} views" in tab.counts_label.text(), timeout=5000)
        qtbot.wait(300)
    assert sorted(p.name for p in (tmp_path / "views" / "pair_1" / "cam_2").iterdir()) == [
        "000000.jpg",
        "000001.jpg",
        "000002.jpg",
    ]
    tab.calibrate()
    qtbot.waitUntil(lambda: bool(shown), timeout=20000)
    assert "views" in shown[0]
    assert tab.result is None and not tab.save_button.isEnabled()
    qtbot.waitUntil(lambda: "nothing was written" in tab.report.toPlainText(), timeout=5000)
    assert (session.path / "p1_stereo.xml").read_bytes() == before


def test_committed_views_calibrate_and_save(qtbot, setup, tmp_path: Path) -> None:
    tab, session, shown = setup
    shutil.copytree(BOARD_VIEWS, tmp_path / "board")
    tab.folder_edit.setText(str(tmp_path / "board"))
    tab.update_counts()
    tab.calibrate()
    qtbot.waitUntil(lambda: tab.result is not None, timeout=60000)
    assert tab.result is not None and tab.result.ok, tab.report.toPlainText()
    assert "PASSED" in tab.report.toPlainText() and "RMS" in tab.report.toPlainText().upper()
    assert tab.save_button.isEnabled()
    before = (session.path / "p1_stereo.xml").read_bytes()
    assert tab.save()
    assert (session.path / "p1_stereo.xml").read_bytes() != before
    assert Session.open(session.path).calibration.stereo[1].T.shape[0] == 3
    assert not shown


def test_each_capture_says_which_cameras_found_the_board(qtbot, setup) -> None:
    tab, _session, shown = setup
    tab.capture_button.click()
    qtbot.waitUntil(lambda: tab.strip.numbers == [0], timeout=10000)
    assert "view 0" in tab.capture_label.text()
    assert "camera 1 ✓" in tab.capture_label.text() and "camera 2 ✓" in tab.capture_label.text()
    assert "board: 1✓ 2✓" in tab.strip.list.item(0).text()
    assert not tab.strip.list.item(0).icon().isNull()  # its thumbnail
    assert "camera 1" in tab.coverage[1].title and "covered" in tab.coverage[1].title
    assert not shown


def test_a_camera_without_the_board_is_named_at_capture(
    qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda *_a: None))
    pool = WorkerPool(ErrorSink())
    tab = CalibrationTab(
        SessionModel(),
        pool,
        loop_provider=lambda _s, _c: board_loop(blank_camera=2),
        spec=SyntheticSpec(Motion.CHECKERBOARD, 3, 4.0),
    )
    qtbot.addWidget(tab)
    try:
        assert "handle-app-calibration-views" in tab.folder_edit.text()  # no session: this run's folder
        tab.mode.setCurrentIndex(0)
        tab.show()
        qtbot.waitUntil(lambda: tab.live, timeout=15000)
        tab.capture_button.click()
        qtbot.waitUntil(lambda: tab.strip.numbers == [0], timeout=10000)
        assert "camera 1 ✓" in tab.capture_label.text() and "camera 2 ✗" in tab.capture_label.text()
        assert "will be dropped" in tab.capture_label.text()
        assert "2✗" in tab.strip.list.item(0).text()
        assert "no board seen yet" in tab.coverage[2].message
    finally:
        tab.shutdown()
        pool.wait()


def test_views_follow_the_session_and_can_be_deleted_and_cleared(
    qtbot, setup, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    tab, session, _shown = setup
    tab.folder_chosen = False
    tab.model.open(session.path)  # the views of the session being calibrated
    assert tab.folder == session.path / "calibration_views"
    for k in range(3):
        tab.capture_button.click()
        qtbot.waitUntil(lambda k=k: len(tab.strip.numbers) == k + 1, timeout=10000)
    assert len(list((session.path / "calibration_views" / "pair_1" / "cam_1").glob("*.jpg"))) == 3
    assert not [i for i in Session.open(session.path).check() if "calibration_views" in str(i)]
    tab.strip.select(1)
    answer_questions(monkeypatch, QMessageBox.StandardButton.No)
    tab.strip.delete_button.click()
    assert tab.strip.numbers == [0, 1, 2]
    asked = answer_questions(monkeypatch, QMessageBox.StandardButton.Yes)
    tab.strip.delete_button.click()
    qtbot.waitUntil(lambda: tab.strip.numbers == [0, 2], timeout=10000)
    assert "view 1" in asked[0] and "pair 1: 2 views" in tab.counts_label.text()
    tab.strip.clear_button.click()
    qtbot.waitUntil(lambda: tab.strip.numbers == [], timeout=10000)
    assert "pair 1: 0 views" in tab.counts_label.text()


@pytest.mark.screenshot
def test_the_report_puts_findings_first_and_saving_asks_and_confirms(
    qtbot, setup, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    tab, session, shown = setup
    assert tab.report.placeholderText() and not tab.report.toPlainText()  # no empty white box
    shutil.copytree(BOARD_VIEWS, tmp_path / "board")
    tab.set_folder(tmp_path / "board")
    qtbot.waitUntil(lambda: len(tab.strip.numbers) > 10, timeout=60000)
    looked = tab.views_progress  # the look at the views showed its progress as it ran
    assert looked.step == f"looking for the board in {len(tab.strip.numbers)} captured views"
    assert looked.done == looked.total == len(tab.strip.numbers) and not looked.isVisible()
    tab.calibrate_button.click()
    qtbot.waitUntil(lambda: tab.result is not None, timeout=60000)
    assert tab.work_progress.step == "pair 1: checks" and tab.work_progress.done == tab.work_progress.total
    assert not tab.work_progress.isVisible()
    assert tab.findings_label.text().startswith("<b style='color:#2a2'>PASSED")
    rows = [tab.strip.list.item(i).text() for i in range(tab.strip.list.count())]
    pair_1 = [r for info, r in zip(tab.captured, rows, strict=True) if 1 in info.view.pairs]
    assert len(pair_1) > 10 and all("RMS" in r or "dropped" in r for r in pair_1)
    assert "covered" in tab.coverage[1].title and tab.coverage[1].image_array is not None
    before = (session.path / "p1_stereo.xml").read_bytes()
    asked = answer_questions(monkeypatch, QMessageBox.StandardButton.No)
    tab.save_button.click()
    assert len(asked) == 1 and "p1_stereo.xml" in asked[0]
    assert (session.path / "p1_stereo.xml").read_bytes() == before
    answer_questions(monkeypatch, QMessageBox.StandardButton.Yes)
    tab.save_button.click()
    assert (session.path / "p1_stereo.xml").read_bytes() != before
    assert "saved p1_stereo.xml" in tab.capture_label.text()
    assert not shown
    tab.strip.select(tab.strip.numbers[3])
    shoot(tab, "calibration")


def test_a_calibration_shows_its_steps_and_time_left_and_cancels_writing_nothing(
    qtbot, setup, tmp_path: Path
) -> None:
    tab, session, shown = setup
    shutil.copytree(BOARD_VIEWS, tmp_path / "board")
    tab.set_folder(tmp_path / "board")
    before = (session.path / "p1_stereo.xml").read_bytes()
    tab.calibrate_button.click()
    assert tab.calibrate_button.text() == "Cancel calibration" and tab.work_progress.isVisible()
    qtbot.waitUntil(lambda: "left" in tab.work_progress.text, timeout=30000)
    text = tab.work_progress.text
    assert text.startswith("finding the board in pair_1/cam_") and "elapsed" in text and " of " in text
    tab.work_progress.cancel_button.click()  # stops at the end of the step
    assert "cancelling" in tab.work_progress.text
    qtbot.waitUntil(lambda: tab.calibrating is None, timeout=60000)
    assert "cancelled" in tab.report.toPlainText() and tab.result is None
    assert tab.calibrate_button.text() == "Calibrate" and not tab.save_button.isEnabled() and not shown
    assert not tab.work_progress.isVisible()
    assert (session.path / "p1_stereo.xml").read_bytes() == before


def test_the_calibrate_button_cancels_a_calibration_that_runs(qtbot, setup, tmp_path: Path) -> None:
    tab, _session, shown = setup
    shutil.copytree(BOARD_VIEWS, tmp_path / "board")
    tab.set_folder(tmp_path / "board")
    tab.calibrate_button.click()
    qtbot.waitUntil(lambda: tab.work_progress.step != "", timeout=30000)
    tab.calibrate_button.click()  # cancels
    qtbot.waitUntil(lambda: tab.calibrating is None, timeout=60000)
    assert "cancelled" in tab.report.toPlainText() and tab.result is None and not shown


@pytest.fixture
def renamed_pairs_tab(qtbot, tmp_path: Path):
    """A tab on a session whose calibration.xml names ``left_pair.xml`` and
    ``right_pair.xml`` instead of p1/p2_stereo.xml."""
    calibration = CalibrationSet.load(ROOT / "calibration_data" / "thesis_rig")
    calibration.index.stereo_pairs = [
        StereoPairReference(1, 1, 2, "left_pair.xml"),
        StereoPairReference(2, 2, 3, "right_pair.xml"),
    ]
    tab, pool = _tab_on(Session.create(tmp_path / "s", calibration))
    qtbot.addWidget(tab)
    yield tab, tab.model
    tab.shutdown()
    pool.wait()


def _moved(session: Session, pair: int, dx: float) -> PairCalibrationResult:
    """A passing result: the session's pair ``pair`` moved ``dx`` mm along x."""
    stereo = session.calibration.stereo[pair]
    moved = replace(stereo, T=stereo.T + np.array([dx, 0.0, 0.0]))
    return PairCalibrationResult(
        f"pair {pair}", BoardSpec.parse("9x6", 25.0), stereo.image_size, calibration=moved
    )


def test_a_pair_is_saved_into_the_file_the_session_names(renamed_pairs_tab) -> None:
    tab, model = renamed_pairs_tab
    session = model.session
    before = {p: session.calibration.stereo[p].T.copy() for p in (1, 2)}
    tab.result, tab.result_pairs = _moved(session, 1, 5.0), (1,)
    assert tab.save()
    assert not (session.path / "p1_stereo.xml").exists()
    reopened = Session.open(session.path).calibration.stereo
    np.testing.assert_allclose(reopened[1].T, before[1] + [5.0, 0.0, 0.0])
    np.testing.assert_allclose(reopened[2].T, before[2])
    assert "saved left_pair.xml" in tab.capture_label.text()


def test_a_rig_is_saved_into_the_files_the_session_names(renamed_pairs_tab) -> None:
    tab, model = renamed_pairs_tab
    session = model.session
    pairs = {p: _moved(session, p, 3.0 * p) for p in (1, 2)}
    before = {p: session.calibration.stereo[p].T.copy() for p in (1, 2)}
    result = RigCalibrationResult(
        pairs=pairs, final={p: r.calibration for p, r in pairs.items() if r.calibration}
    )
    assert result.ok
    tab.result = result
    assert tab.save()
    assert not (session.path / "p1_stereo.xml").exists() and not (session.path / "p2_stereo.xml").exists()
    reopened = Session.open(session.path).calibration.stereo
    for p in (1, 2):
        np.testing.assert_allclose(reopened[p].T, before[p] + [3.0 * p, 0.0, 0.0])
    assert "saved left_pair.xml and right_pair.xml" in tab.capture_label.text()


def test_a_save_while_the_session_is_processed_says_so_and_writes_nothing(
    renamed_pairs_tab, monkeypatch: pytest.MonkeyPatch
) -> None:
    tab, model = renamed_pairs_tab
    session = model.session
    shown: list[tuple[str, str]] = []
    monkeypatch.setattr(
        QMessageBox, "critical", staticmethod(lambda _p, title, text, *a: shown.append((title, text)))
    )
    before = (session.path / "left_pair.xml").read_bytes()
    tab.result, tab.result_pairs = _moved(session, 1, 5.0), (1,)
    with session_lock(session.path, doing="processed"):  # a `process` of the session runs
        assert not tab.save()
    assert len(shown) == 1 and shown[0][0] == "Cannot save the calibration"
    assert f"being processed by pid {os.getpid()} on host " in shown[0][1]
    assert "try again when it ends" in shown[0][1]
    assert (session.path / "left_pair.xml").read_bytes() == before
    assert tab.save()  # it ended
    assert (session.path / "left_pair.xml").read_bytes() != before
