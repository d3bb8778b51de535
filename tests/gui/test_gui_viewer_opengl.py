"""PyOpenGL without per-call error checking: what the driver reports is still raised, once per picture."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer import hand_gl_view
from handle_app.gui.viewer.offscreen_gl import OffscreenGL
from handle_app.gui.viewer.opengl import GL, GLError, raise_gl_error
from helpers.truth_outputs import processed_sample_copy

NOT_A_CAPABILITY = 0x7FFF
GL_INVALID_ENUM = 0x0500


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return processed_sample_copy(tmp_path_factory.mktemp("viewer-opengl"))


def _context(qtbot) -> OffscreenGL:
    """An offscreen context (``qtbot``: made once a QApplication exists), or the test is skipped."""
    del qtbot
    gl = OffscreenGL()
    if gl.error is not None:
        pytest.skip(gl.error)
    return gl


def test_an_error_of_an_unchecked_call_is_raised_by_the_next_check(qtbot) -> None:
    gl = _context(qtbot)
    raised: list[str] = []

    def work() -> None:
        raise_gl_error("starting")  # nothing pending
        GL.glEnable(NOT_A_CAPABILITY)  # unchecked: returns as if nothing happened
        with pytest.raises(GLError) as error:
            raise_gl_error("enabling a capability that does not exist")
        raised.append(str(error.value))
        raise_gl_error("checking again")  # the error was read: nothing is left

    assert gl.run(work)
    assert raised == [f"OpenGL error 0x{GL_INVALID_ENUM:04x} while enabling a capability that does not exist"]


def test_a_driver_error_while_drawing_is_the_views_message(
    qtbot, processed: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    model = SessionModel()
    model.open(processed)
    model.set_frame(5)
    view = hand_gl_view.HandGLView(model)
    qtbot.addWidget(view)
    view.resize(320, 240)
    view.show()
    qtbot.waitExposed(view)
    if view.grabFramebuffer().isNull():
        pytest.skip(f"no usable OpenGL context here: {view.gl_error}")
    draw_palm = hand_gl_view.HandGLView._draw_palm

    def failing_palm(self: hand_gl_view.HandGLView) -> None:
        draw_palm(self)
        GL.glEnable(NOT_A_CAPABILITY)

    monkeypatch.setattr(hand_gl_view.HandGLView, "_draw_palm", failing_palm)
    model.set_frame(6)
    assert view.grabFramebuffer().isNull()
    assert view.gl_error == (
        f"OpenGL cannot draw here: OpenGL error 0x{GL_INVALID_ENUM:04x} while drawing frame set 6"
    )
    assert view.message_label.text() == view.gl_error
