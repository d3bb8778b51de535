"""Scrubbing the viewer: what is painted always belongs to the current frame set."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PySide6.QtGui import QImage

from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer import hand_gl_view, trajectory_plot
from handle_app.gui.viewer.camera_views import ImageOverlay, ImageView
from handle_app.gui.viewer.frame_images import DisplayImage, ImageRequest, ImageSet
from handle_app.gui.viewer.viewer_tab import ViewerTab
from helpers.truth_outputs import processed_sample_copy
from helpers.viewer import shown_viewer_tab


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return processed_sample_copy(tmp_path_factory.mktemp("viewer-scrub"))


@pytest.fixture
def tab(qtbot, processed: Path) -> Iterator[ViewerTab]:
    tab = shown_viewer_tab(qtbot, processed)
    yield tab
    tab.camera_views.loader.shutdown()


def _shown(tab: ViewerTab, frame: int) -> bool:
    return all(view.painted == (frame, True) for view in tab.camera_views.views())


def _wait_shown(tab: ViewerTab, qtbot, frame: int) -> None:
    qtbot.waitUntil(lambda: _shown(tab, frame), timeout=10000)


def _pixels(image: QImage) -> np.ndarray:
    image = image.convertToFormat(QImage.Format.Format_RGB888)
    data = np.frombuffer(image.constBits(), np.uint8, image.sizeInBytes())
    return data.reshape(image.height(), image.bytesPerLine())[:, : image.width() * 3].copy()


def _prepared(tab: ViewerTab, frame: int) -> dict:
    """The images of ``frame`` as the loader prepares them (the oracle for what is shown)."""
    from handle_app.gui.viewer.frame_images import DisplayGeometry, prepare_frame_images

    model = tab.model
    request = ImageRequest(frame, tab.camera_views.image_set, tab.camera_views.reduction())
    session, frame_set = model.session, model.frame_set(frame)
    assert session is not None and frame_set is not None
    images = prepare_frame_images(
        request, session=session, frame_set=frame_set, geometry=DisplayGeometry.of_model(model)
    )
    assert images is not None
    return images.images


@pytest.mark.parametrize("page", [0, 1])
def test_shown_images_belong_to_the_current_frame(tab: ViewerTab, qtbot, page: int) -> None:
    tab.camera_views.setCurrentIndex(page)
    for frame in (5, 6, 40):
        tab.model.set_frame(frame)
        _wait_shown(tab, qtbot, frame)
        expected = _prepared(tab, frame)
        for key, view in zip(tab.camera_views.image_set.keys, tab.camera_views.views(), strict=True):
            assert view.image_frame == frame
            shown, oracle = view.image, expected[key].image
            assert shown is not None and oracle is not None
            assert shown == oracle  # pixel for pixel
    assert tab.camera_views.views()[0].image != _prepared(tab, 5)[tab.camera_views.image_set.keys[0]].image


def test_fast_scrubbing_never_shows_another_frames_picture(tab: ViewerTab, qtbot) -> None:
    tab.camera_views.loader.cache.clear()
    model = tab.model
    for frame in [*range(10, 30), 55, 3, 44, 45]:  # faster than the images can come
        model.set_frame(frame)
        qtbot.wait(1)
        for view in tab.camera_views.views():
            assert view.frame == frame
            assert view.image is None or view.image_frame == frame
    _wait_shown(tab, qtbot, 45)
    assert all(view.image_frame == 45 and not view.loading for view in tab.camera_views.views())


def test_a_view_refuses_another_frames_picture(qtbot) -> None:
    view = ImageView("camera 1")
    qtbot.addWidget(view)
    with pytest.raises(ValueError, match="frame set 3 cannot show frame set 4"):
        view.set_content(
            DisplayImage(QImage(8, 6, QImage.Format.Format_RGB32)), ImageOverlay(), frame=4, image_frame=3
        )


def test_picture_changes_with_the_frame(tab: ViewerTab, qtbot) -> None:
    view = tab.camera_views.camera_views[2]
    tab.model.set_frame(0)
    _wait_shown(tab, qtbot, 0)
    first = _pixels(view.grab().toImage())
    tab.model.set_frame(59)
    _wait_shown(tab, qtbot, 59)
    last = _pixels(view.grab().toImage())
    assert np.abs(first.astype(int) - last.astype(int)).max() > 50


def test_small_views_decode_at_half_size_and_large_ones_at_full(tab: ViewerTab, qtbot) -> None:
    views = tab.camera_views
    tab.resize(1200, 800)
    qtbot.waitUntil(lambda: views.reduction() == 2, timeout=5000)
    tab.model.set_frame(17)
    _wait_shown(tab, qtbot, 17)
    small = views.camera_views[1]
    assert small.image is not None and (small.image.width(), small.image.height()) == (320, 240)
    overlay_small = small.overlay.points.copy()
    tab.resize(2400, 1700)
    qtbot.waitUntil(lambda: views.reduction() == 1, timeout=5000)
    qtbot.waitUntil(
        lambda: small.image is not None and small.image.width() == 640 and small.painted == (17, True),
        timeout=10000,
    )
    np.testing.assert_allclose(small.overlay.points, overlay_small)  # overlays stay in recorded pixels
    assert views._request == ImageRequest(17, ImageSet.CAMERAS, 1)


def test_image_problems_reach_the_frame_summary(tab: ViewerTab, qtbot, processed: Path) -> None:
    missing = processed / "cam_1" / "000033.jpg"
    data = missing.read_bytes()
    missing.unlink()
    try:
        tab.camera_views.loader.cache.clear()
        tab.model.set_frame(33)
        _wait_shown(tab, qtbot, 33)
        assert "cam_1/000033.jpg: image file is missing" in tab.camera_views.frame_info.text()
        assert "image file is missing" in tab.camera_views.camera_views[1].message
        tab.model.set_frame(34)
        _wait_shown(tab, qtbot, 34)
        assert "missing" not in tab.camera_views.frame_info.text()
    finally:
        missing.write_bytes(data)


def test_trajectory_background_is_drawn_once_for_many_frames(
    tab: ViewerTab, qtbot, monkeypatch: pytest.MonkeyPatch
) -> None:
    plot = tab.trajectories.plots["distance"]
    tab.model.set_frame(10)
    qtbot.waitUntil(lambda: plot.painted_current == 10, timeout=5000)
    at_10 = _pixels(plot.grab().toImage())
    items = list(plot._items)
    drawn: list[int] = []
    real = trajectory_plot.TrajectoryPlot.set_data

    def counted(self: trajectory_plot.TrajectoryPlot, *args: Any, **kwargs: Any) -> None:
        drawn.append(1)
        real(self, *args, **kwargs)

    monkeypatch.setattr(trajectory_plot.TrajectoryPlot, "set_data", counted)
    for frame in range(11, 20):
        tab.model.set_frame(frame)
        qtbot.waitUntil(lambda frame=frame: plot.painted_current == frame, timeout=5000)
    assert drawn == [] and plot._items == items  # the curves stay: only the marker moves
    at_19 = _pixels(plot.grab().toImage())
    columns = (at_10 != at_19).reshape(at_10.shape[0], -1, 3).any(axis=(0, 2))  # (W,)
    changed = np.flatnonzero(columns)
    assert 0 < len(changed) <= 12  # the marker's old and new columns


def test_3d_view_renders_only_when_something_changed(tab: ViewerTab, qtbot) -> None:
    gl_view = tab.gl_view
    tab.model.set_frame(2)
    qtbot.waitUntil(lambda: gl_view.painted_frame == 2, timeout=5000)
    if gl_view.gl_error:
        pytest.skip(gl_view.gl_error)
    renders = gl_view.renders
    gl_view.update()  # a repaint without a change reuses the picture
    qtbot.wait(30)
    assert gl_view.renders == renders
    tab.model.set_frame(3)
    qtbot.waitUntil(lambda: gl_view.painted_frame == 3, timeout=5000)
    assert gl_view.renders == renders + 1


def test_3d_view_without_opengl_says_so(qtbot, processed: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    class NoOpenGL:
        error = "OpenGL cannot draw here: no OpenGL context could be created"

    monkeypatch.setattr(hand_gl_view, "OffscreenGL", NoOpenGL)
    model = SessionModel()
    model.open(processed)
    view = hand_gl_view.HandGLView(model)
    qtbot.addWidget(view)
    view.resize(400, 300)
    view.show()
    qtbot.waitExposed(view)
    assert view.grabFramebuffer().isNull()
    assert "no OpenGL context" in view.message_label.text()
    assert not view.grab().isNull()  # the widget still paints (its background)
