"""The thresholds tab: samples of a plate give its hue range; sliders edit the model; the mask follows."""

from __future__ import annotations

import colorsys
from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtWidgets import QMessageBox

from handle_app.core.capture.synthetic import SyntheticLoop
from handle_app.core.session import CalibrationSet, Session
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.sensor import bgr_to_yuyv
from handle_app.gui.live.live_cameras import SyntheticSpec
from handle_app.gui.session_model import SessionModel
from handle_app.gui.thresholds.threshold_model import Channel, Side
from handle_app.gui.thresholds.thresholds_tab import ThresholdsTab
from handle_app.gui.workers import ErrorSink, WorkerPool
from helpers.dialogs import answer_questions
from helpers.screenshots import shoot


def _read(path: str) -> np.ndarray:
    image = cv2.imread(path)
    assert image is not None, path
    return np.asarray(image)


ROOT = Path(__file__).resolve().parents[2]
PLATES = ROOT / "calibration_data" / "color_plates" / "blue_index"


def plate_loop() -> SyntheticLoop:
    """The five blue plate views (camera 2 images) as a loop of all three cameras."""
    images = [_read(str(p)) for p in sorted(PLATES.glob("*.jpg"))]
    frames = np.stack([np.stack([bgr_to_yuyv(img)] * 3) for img in images])
    return SyntheticLoop(frames, "plates")


def plate_hue() -> float:
    """Oracle: colorsys hue (OpenCV 0-180 scale) of the median centre pixel of the first view."""
    image = _read(str(sorted(PLATES.glob("*.jpg"))[0]))
    h, w = image.shape[:2]
    b, g, r = np.median(image[h // 2 - 10 : h // 2 + 10, w // 2 - 10 : w // 2 + 10].reshape(-1, 3), axis=0)
    return colorsys.rgb_to_hsv(r / 255, g / 255, b / 255)[0] * 180.0


@pytest.fixture
def tab(qtbot, monkeypatch: pytest.MonkeyPatch):
    shown: list[str] = []
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda _p, _t, text, *a: shown.append(text)))
    pool = WorkerPool(ErrorSink())
    tab = ThresholdsTab(
        SessionModel(),
        pool,
        loop_provider=lambda _s, _c: plate_loop(),
        spec=SyntheticSpec(Motion.COLOR_PLATES, 5, 10.0),
    )
    tab.dialogs = shown  # type: ignore[attr-defined]
    qtbot.addWidget(tab)
    tab.show()
    qtbot.waitUntil(lambda: tab.live, timeout=15000)
    yield tab
    tab.shutdown()
    pool.wait()


def test_five_samples_give_a_range_holding_the_plate_hue(qtbot, tab: ThresholdsTab) -> None:
    tab.thresholds.select("blue")
    before = list(tab.thresholds.color.ranges)
    for k in range(5):
        tab.take_sample()
        qtbot.wait(120)
        assert f"({k + 1}/5)" in tab.sample_button.text() or k == 4
    ranges = tab.thresholds.color.ranges
    assert ranges != before
    hue = plate_hue()
    assert any(r.lower.hue <= hue < r.upper.hue for r in ranges)
    assert not tab.dialogs  # type: ignore[attr-defined]


def test_hue_slider_edits_the_model_and_the_mask_follows(qtbot, tab: ThresholdsTab) -> None:
    tab.thresholds.select("blue")
    tab.refresh_views()
    assert np.count_nonzero(np.asarray(tab.mask_view.image_array)) > 0  # the blue plate is segmented
    slider = tab.editor.sliders[0][(Side.LOWER, Channel.HUE)]
    slider.setValue(179)
    assert tab.thresholds.color.ranges[0].lower.hue == 179
    tab.refresh_views()
    assert np.count_nonzero(np.asarray(tab.mask_view.image_array)) == 0
    # the model changed elsewhere: the slider follows
    tab.thresholds.set_bound(0, Side.LOWER, Channel.HUE, 90)
    assert slider.value() == 90


def test_add_remove_range_and_overlap_warning(tab: ThresholdsTab) -> None:
    tab.thresholds.select("red")
    count = len(tab.thresholds.color.ranges)
    tab.editor.add_button.click()
    assert len(tab.editor.sliders) == count + 1
    tab.thresholds.set_bound(count, Side.LOWER, Channel.HUE, 100)
    tab.thresholds.set_bound(count, Side.UPPER, Channel.HUE, 130)  # blue's hues
    assert "Overlapping" in tab.warnings.text() and "blue" in tab.warnings.text()
    tab.thresholds.remove_range(count)
    assert len(tab.editor.sliders) == count
    assert "No ranges overlap" in tab.warnings.text()


def test_sample_of_no_plate_is_reported(qtbot, tab: ThresholdsTab) -> None:
    tab.thresholds.select("green")
    black = np.zeros((480, 640, 3), np.uint8)
    for _ in range(4):
        tab.thresholds.add_sample(black)
    tab.cameras.image = lambda _c: type("I", (), {"bgr": black})()  # type: ignore[method-assign,assignment]
    tab.take_sample()
    assert tab.dialogs and "not a coloured plate" in tab.dialogs[0]  # type: ignore[attr-defined]


def test_save_writes_the_session_file(tmp_path: Path, qtbot, monkeypatch: pytest.MonkeyPatch) -> None:
    session = Session.create(tmp_path / "s", CalibrationSet.load(ROOT / "calibration_data" / "thesis_rig"))
    model = SessionModel()
    model.set_session(session)
    pool = WorkerPool(ErrorSink())
    tab = ThresholdsTab(model, pool, loop_provider=lambda _s, _c: plate_loop())
    qtbot.addWidget(tab)
    tab.thresholds.select("blue")
    tab.thresholds.set_bound(0, Side.LOWER, Channel.SATURATION, 77)
    assert tab.save()
    assert (
        Session.open(tmp_path / "s").calibration.color_thresholds.by_name("blue").ranges[0].lower.saturation
        == 77
    )
    tab.thresholds.remove_range(0)
    shown: list[str] = []
    monkeypatch.setattr(QMessageBox, "critical", staticmethod(lambda _p, _t, text, *a: shown.append(text)))
    before = (tmp_path / "s" / "color_thresholds.xml").read_bytes()
    assert not tab.save()
    assert shown and "nothing was written" in shown[0]
    assert (tmp_path / "s" / "color_thresholds.xml").read_bytes() == before


@pytest.mark.screenshot
def test_a_sample_of_the_wrong_plate_is_taken_only_when_the_user_says_so(
    qtbot, tab: ThresholdsTab, monkeypatch: pytest.MonkeyPatch
) -> None:
    tab.thresholds.select("yellow")  # the blue plate is in the box
    before = list(tab.thresholds.color.ranges)
    asked = answer_questions(monkeypatch, QMessageBox.StandardButton.No)
    tab.sample_button.click()
    assert len(asked) == 1 and "looks blue, not yellow" in asked[0]
    assert tab.thresholds.sample_count("yellow") == 0 and "not taken" in tab.sample_note.text()
    answer_questions(monkeypatch, QMessageBox.StandardButton.Yes)
    tab.sample_button.click()
    assert tab.thresholds.sample_count("yellow") == 1 and "taken anyway" in tab.sample_note.text()
    assert tab.thresholds.color.ranges == before
    rows = [tab.colors.item(i).text() for i in range(tab.colors.count())]
    assert any(r.startswith("yellow") and "1/5" in r for r in rows)
    tab.thresholds.select("blue")  # the right plate: nothing asked
    asked = answer_questions(monkeypatch, QMessageBox.StandardButton.No)
    for _ in range(5):
        tab.sample_button.click()
        qtbot.wait(50)
    assert not asked
    rows = [tab.colors.item(i).text() for i in range(tab.colors.count())]
    assert any(r.startswith("blue") and "5/5 ✓" in r for r in rows)
    assert not tab.dialogs  # type: ignore[attr-defined]
    tab.view_mode.setCurrentIndex(1)  # all colours
    tab.refresh_views()
    shoot(tab, "thresholds")


def test_undo_redo_and_revert_to_saved(tab: ThresholdsTab) -> None:
    tab.thresholds.select("blue")
    saved = tab.thresholds.color.ranges[0]
    assert not tab.undo_button.isEnabled()
    slider = tab.editor.sliders[0][(Side.LOWER, Channel.HUE)]
    for value in (100, 99, 98):  # one drag: one step
        slider.setValue(value)
    tab.editor.add_button.click()
    assert len(tab.thresholds.color.ranges) == 2 and tab.undo_button.isEnabled()
    tab.undo_button.click()
    assert len(tab.thresholds.color.ranges) == 1 and tab.thresholds.color.ranges[0].lower.hue == 98
    assert slider.value() == 98
    tab.undo_button.click()
    assert tab.thresholds.color.ranges[0] == saved and not tab.undo_button.isEnabled()
    tab.redo_button.click()
    assert tab.thresholds.color.ranges[0].lower.hue == 98
    tab.revert_button.click()
    assert tab.thresholds.color.ranges[0] == saved
    tab.undo_button.click()  # revert is a step too
    assert tab.thresholds.color.ranges[0].lower.hue == 98


def test_all_colours_view_paints_each_colour_in_its_swatch(tab: ThresholdsTab) -> None:
    tab.view_mode.setCurrentIndex(1)
    tab.refresh_views()
    painted = np.asarray(tab.mask_view.image_array)
    b, g, r = tab.thresholds.swatches()["blue"]
    assert np.count_nonzero(np.all(painted == (b, g, r), axis=-1)) > 500  # the blue plate
    assert "all colours" in tab.mask_view.title
    tab.thresholds.select("green")  # widen green over blue's hues: overlaps turn white
    tab.thresholds.set_bound(0, Side.UPPER, Channel.HUE, 130)
    tab.refresh_views()
    painted = np.asarray(tab.mask_view.image_array)
    assert np.count_nonzero(np.all(painted == 255, axis=-1)) > 500
    icons = [tab.colors.item(i).icon() for i in range(tab.colors.count())]
    assert all(not icon.isNull() for icon in icons)
