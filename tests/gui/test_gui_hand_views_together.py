"""Two 3D hand views in one application: the recording tab's live hand, then the viewer's.

The palm is translucent; its picture must stay opaque, or painting it over the window
(as a screenshot or the window does) turns the palm's pixels blue and cyan.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPointF
from PySide6.QtGui import QColor, QImage, QPainter

from handle_app.gui.colors import Palette
from handle_app.gui.live.live_hand_panel import LiveHandPanel
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.hand_gl_view import BACKGROUND, PALM_RGBA, HandGLView
from helpers.truth_outputs import processed_sample_copy


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return processed_sample_copy(tmp_path_factory.mktemp("views"))


def _rgba(image: QImage) -> np.ndarray:
    """(h, w, 4) uint8 r g b a of ``image``."""
    image = image.convertToFormat(QImage.Format.Format_RGBA8888)
    rows = np.frombuffer(image.constBits(), np.uint8).reshape(image.height(), image.bytesPerLine())
    return rows[:, : 4 * image.width()].reshape(image.height(), image.width(), 4).copy()


def _painted_over_white(picture: QImage) -> np.ndarray:
    """(h, w, 3) ``picture`` painted as the view paints it, over an opaque white window."""
    target = QImage(picture.size(), QImage.Format.Format_ARGB32_Premultiplied)
    target.fill(QColor(255, 255, 255))
    painter = QPainter(target)
    painter.drawImage(QPointF(0, 0), picture)
    painter.end()
    return _rgba(target)[..., :3]


def _palm_pixels(view: HandGLView) -> list[tuple[int, int]]:
    """(column, row) of the centre of each of the palm's fan triangles in ``view``'s picture."""
    palm = view.scene.palm  # (P, 3) a fan from its first point
    width, height = view.width(), view.height()
    ref2clip = view.camera.projection(width / height) @ view.camera.ref2view()
    pixels = []
    for k in range(1, len(palm) - 1):
        centre = np.append((palm[0] + palm[k] + palm[k + 1]) / 3.0, 1.0)
        clip = ref2clip @ centre
        x, y = clip[:2] / clip[3]
        pixels.append((round((x + 1) / 2 * width), round((1 - y) / 2 * height)))
    return pixels


def test_the_viewers_palm_keeps_its_colour_after_the_live_hand_rendered(qtbot, processed: Path) -> None:
    model = SessionModel()
    model.open(processed)
    assert model.session is not None
    dims = model.session.calibration.hand_dimensions
    panel = LiveHandPanel()  # the recording tab's live hand, drawing a few hands first
    qtbot.addWidget(panel)
    panel.view.joint_palette = Palette.of_thresholds(model.session.calibration.color_thresholds)
    panel.resize(320, 300)
    panel.show()
    qtbot.waitExposed(panel)
    for frame in (0, 10, 20):
        panel.view.show_configuration(model.output(frame).config, dims, frame=frame)
        assert not panel.view.grabFramebuffer().isNull()
    model.set_frame(20)
    view = HandGLView(model)
    qtbot.addWidget(view)
    view.resize(400, 300)
    view.show()
    qtbot.waitExposed(view)
    picture = view.grabFramebuffer()
    if view.gl_error or picture.isNull():
        pytest.skip(f"no usable OpenGL context here: {view.gl_error or 'no picture'}")
    rgba = _rgba(picture)
    assert (rgba[..., 3] == 255).all()  # opaque, the translucent palm too
    painted = _painted_over_white(picture)
    np.testing.assert_array_equal(painted, rgba[..., :3])  # painted as rendered
    pixels = _palm_pixels(view)
    assert len(pixels) == 4
    palm, alpha = np.array(PALM_RGBA[:3]), PALM_RGBA[3]
    over_background = 255 * (alpha * palm + (1 - alpha) * np.array(BACKGROUND[:3]))  # (3,) r g b
    colours = [painted[y, x].astype(float) for x, y in pixels]
    for (x, y), (r, g, b) in zip(pixels, colours, strict=True):  # over a bone or the background: warm
        assert r > b + 10, f"palm pixel ({x}, {y}) is ({r:.0f}, {g:.0f}, {b:.0f}), not the palm's warm colour"
    assert min(np.abs(c - over_background).max() for c in colours) <= 3  # one between the bones
