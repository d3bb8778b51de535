"""The calibration tab: board drawn on the live views, captures in the rig layout, calibrate, save."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtWidgets import QMessageBox

from handle_app.core.capture.synthetic import SyntheticLoop
from handle_app.core.session import CalibrationSet, Session
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.sensor import bgr_to_yuyv
from handle_app.gui.calibration.calibration_tab import CalibrationTab
from handle_app.gui.live.live_cameras import SyntheticSpec
from handle_app.gui.session_model import SessionModel
from handle_app.gui.workers import ErrorSink, WorkerPool


def _read(path: str) -> np.ndarray:
    image = cv2.imread(path)
    assert image is not None, path
    return np.asarray(image)


ROOT = Path(__file__).resolve().parents[2]
BOARD_VIEWS = ROOT / "calibration_data" / "checkerboard"


def board_loop(n: int = 3) -> SyntheticLoop:
    """Pair-1 checkerboard views of the committed images as a loop (camera 3 copies camera 2)."""
    names = sorted(p.name for p in (BOARD_VIEWS / "pair_1" / "cam_1").glob("*.jpg"))[:n]
    frames = []
    for name in names:
        one = bgr_to_yuyv(_read(str(BOARD_VIEWS / "pair_1" / "cam_1" / name)))
        two = bgr_to_yuyv(_read(str(BOARD_VIEWS / "pair_1" / "cam_2" / name)))
        frames.append(np.stack([one, two, two]))
    return SyntheticLoop(np.stack(frames), "board")


@pytest.fixture
def setup(qtbot, monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    shown: list[str] = []
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda _p, _t, text, *a: shown.append(text)))
    session = Session.create(tmp_path / "s", CalibrationSet.load(ROOT / "calibration_data" / "thesis_rig"))
    model = SessionModel()
    model.set_session(session)
    pool = WorkerPool(ErrorSink())
    tab = CalibrationTab(
        model,
        pool,
        loop_provider=lambda _s, _c: board_loop(),
        spec=SyntheticSpec(Motion.CHECKERBOARD, 3, 4.0),
    )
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
    assert "nothing was written" in tab.report.toPlainText()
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
