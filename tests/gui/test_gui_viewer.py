"""The viewer tab's widgets bind to the session model (change one, check the other)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtGui import QImage

from handle_app.core.session import Session
from handle_app.gui.viewer.viewer_tab import ViewerTab
from helpers.truth_outputs import DEGRADED_FRAME, UNPROCESSED_FRAME, processed_sample_copy
from helpers.viewer import shown_viewer_tab


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return processed_sample_copy(tmp_path_factory.mktemp("viewer"))


@pytest.fixture
def tab(qtbot, processed: Path) -> ViewerTab:
    tab = shown_viewer_tab(qtbot, processed)
    return tab


def _gl_image(tab: ViewerTab, qtbot) -> QImage:
    tab.gl_view.update()
    qtbot.wait(20)
    image = tab.gl_view.grabFramebuffer()
    if tab.gl_view.gl_error or image.isNull():
        pytest.skip(f"no usable OpenGL context here: {tab.gl_view.gl_error or 'no picture'}")
    return image


def _pixels(image: QImage) -> np.ndarray:
    image = image.convertToFormat(QImage.Format.Format_RGB888)
    data = np.frombuffer(image.constBits(), np.uint8, image.sizeInBytes())
    return data.reshape(image.height(), image.bytesPerLine())[:, : image.width() * 3].copy()


def test_slider_follows_the_model_and_drives_it(tab: ViewerTab) -> None:
    model = tab.model
    model.set_frame(25)
    assert tab.slider.slider.value() == 25
    assert "frame set 25" in tab.slider.label.text()
    tab.slider.slider.setValue(40)
    assert model.current_frame == 40
    for plot in tab.trajectories.plots.values():
        assert plot.current == 40


def test_keyboard_scrubbing(tab: ViewerTab, qtbot) -> None:
    model = tab.model
    model.set_frame(5)
    qtbot.keyClick(tab, Qt.Key.Key_Right)
    assert model.current_frame == 6
    qtbot.keyClick(tab, Qt.Key.Key_Left)
    qtbot.keyClick(tab, Qt.Key.Key_Left)
    assert model.current_frame == 4
    qtbot.keyClick(tab, Qt.Key.Key_PageDown)
    assert model.current_frame == 14
    qtbot.keyClick(tab, Qt.Key.Key_PageUp)
    assert model.current_frame == 4
    qtbot.keyClick(tab, Qt.Key.Key_End)
    assert model.current_frame == 59
    qtbot.keyClick(tab, Qt.Key.Key_Right)  # stays at the end
    assert model.current_frame == 59
    qtbot.keyClick(tab, Qt.Key.Key_Home)
    assert model.current_frame == 0
    qtbot.keyClick(tab.gl_view, Qt.Key.Key_Right)  # keys the 3D view does not use reach the tab
    assert model.current_frame == 1


def test_space_plays_in_real_time(tab: ViewerTab, qtbot) -> None:
    model = tab.model
    model.set_frame(50)
    tab.slider.set_speed(0.5)
    started = time.monotonic()
    qtbot.keyClick(tab, Qt.Key.Key_Space)
    assert tab.slider.playing
    qtbot.waitUntil(lambda: model.current_frame == 59, timeout=5000)
    # never ahead of the recording's own time: 9 frame intervals at half speed
    assert time.monotonic() - started >= 2 * float(model.times[59] - model.times[50]) - 0.02
    qtbot.waitUntil(lambda: not tab.slider.playing, timeout=2000)  # stops at the end
    qtbot.keyClick(tab, Qt.Key.Key_Space)
    assert tab.slider.playing and model.current_frame == 0  # restarts from the beginning
    qtbot.keyClick(tab, Qt.Key.Key_Space)
    assert not tab.slider.playing


def test_loop_plays_on_from_the_start(tab: ViewerTab, qtbot) -> None:
    model = tab.model
    model.set_frame(55)
    tab.slider.set_speed(2.0)
    tab.slider.loop_box.setChecked(True)
    seen: list[int] = []
    model.frame_changed.connect(seen.append)
    try:
        tab.slider.toggle_play()
        qtbot.waitUntil(lambda: any(f < 20 for f in seen), timeout=5000)  # from 55: only by wrapping
        assert tab.slider.playing
    finally:
        tab.slider.toggle_play()
        tab.slider.loop_box.setChecked(False)
        tab.slider.set_speed(1.0)
        model.frame_changed.disconnect(seen.append)
    assert not tab.slider.playing


def test_unprocessed_frame_is_shown_as_such(tab: ViewerTab) -> None:
    tab.model.set_frame(UNPROCESSED_FRAME)
    assert f"frame set {UNPROCESSED_FRAME} is not processed" in tab.frame_status.text()
    assert tab.gl_view.scene.spheres == ()
    assert f"frame set {UNPROCESSED_FRAME} is not processed" in tab.camera_views.camera_views[2].message
    assert tab.process_button.isEnabled()
    tab.model.set_frame(UNPROCESSED_FRAME + 1)
    assert "complete hand model" in tab.frame_status.text()
    assert len(tab.gl_view.scene.spheres) == 21 and len(tab.gl_view.scene.cylinders) == 20


def test_degraded_finger_is_drawn_as_far_as_reconstructed(tab: ViewerTab) -> None:
    tab.model.set_frame(DEGRADED_FRAME)
    assert "degraded" in tab.frame_status.text()
    assert len(tab.gl_view.scene.spheres) == 19
    assert "degraded" in tab.gl_view.message
    # the message is a label over the GL picture (QPainter text after raw GL never showed)
    assert "degraded" in tab.gl_view.message_label.text()
    assert tab.gl_view.message_label.parent() is tab.gl_view


def test_camera_overlay_is_the_projected_output(tab: ViewerTab) -> None:
    model = tab.model
    model.set_frame(3)
    session = model.session
    assert isinstance(session, Session)
    config = session.read_output(3)
    assert config is not None
    view = tab.camera_views.camera_views[1]
    expected = model.projections[1].project(np.array([m.position for m in config.markers]))
    np.testing.assert_allclose(view.overlay.points[: len(expected)], expected)
    assert "I.pip" in view.overlay.labels
    tab.camera_views.setCurrentIndex(1)  # rectified pairs: rows are the epipolar lines
    pair_view = tab.camera_views.pair_views[(1, next(iter(tab.camera_views.pair_views))[1])]
    assert len(pair_view.overlay.rows) == len(config.markers)


def test_trajectory_click_jumps_to_the_frame(tab: ViewerTab, qtbot) -> None:
    plot = tab.trajectories.plots["distance"]
    assert (
        np.count_nonzero(np.isfinite(plot.curves[0].values)) == 58
    )  # 12 unprocessed, 30 lacks the index tip
    seconds = float(tab.model.times[45])
    scene = plot.scene_position_of(seconds, float(np.nanmean(plot.curves[0].values)))
    point = plot.widget.mapFromScene(scene)
    qtbot.mouseClick(plot.widget.viewport(), Qt.MouseButton.LeftButton, pos=point)
    assert tab.model.current_frame == 45
    assert plot.frame_at_time(0.0) == 0
    assert plot.item.getAxis("bottom").labelUnits == "s"  # time in seconds, not frame numbers


def test_gl_view_changes_with_the_frame_and_keeps_the_view(tab: ViewerTab, qtbot) -> None:
    tab.model.set_frame(0)
    first = _pixels(_gl_image(tab, qtbot))
    assert first.std() > 5  # something is drawn
    tab.gl_view.camera.orbit(30.0, 10.0)
    camera = (tab.gl_view.camera.azimuth, tab.gl_view.camera.elevation, tab.gl_view.camera.target.copy())
    tab.model.set_frame(59)
    last = _pixels(_gl_image(tab, qtbot))
    assert np.abs(first.astype(int) - last.astype(int)).max() > 50
    assert (tab.gl_view.camera.azimuth, tab.gl_view.camera.elevation) == camera[:2]
    np.testing.assert_array_equal(tab.gl_view.camera.target, camera[2])


def test_marker_cloud_toggle(tab: ViewerTab, qtbot) -> None:
    tab.model.set_frame(10)
    without = _pixels(_gl_image(tab, qtbot))
    tab.markers_box.setChecked(True)
    assert tab.gl_view.show_markers and len(tab.gl_view.scene.marker_spheres) == 23
    with_markers = _pixels(_gl_image(tab, qtbot))
    assert np.any(without != with_markers)


def test_mouse_orbit_and_zoom(tab: ViewerTab, qtbot) -> None:
    view = tab.gl_view
    before = (view.camera.azimuth, view.camera.distance)
    qtbot.mousePress(view, Qt.MouseButton.LeftButton, pos=QPoint(100, 100))
    qtbot.mouseMove(view, QPoint(160, 100))
    qtbot.mouseRelease(view, Qt.MouseButton.LeftButton, pos=QPoint(160, 100))
    assert view.camera.azimuth != before[0]
    view.camera.zoom(0.5)
    assert view.camera.distance == pytest.approx(before[1] * 0.5)
