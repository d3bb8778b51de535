"""OpenGL rendering into an offscreen framebuffer, read back as a ``QImage`` for a plain widget.

A ``QOpenGLWidget`` makes Qt composite its whole top-level window through OpenGL on
every repaint of any widget in it: with a software renderer (llvmpipe, as on
machines without a GPU) that costs about 25 ms per repaint, even when only a label
changed. Rendering offscreen and painting the image keeps the window a plain raster
window; the readback of a 768x500 picture costs about a millisecond.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QSize
from PySide6.QtGui import QImage, QOffscreenSurface, QOpenGLContext, QSurfaceFormat
from PySide6.QtOpenGL import QOpenGLFramebufferObject, QOpenGLFramebufferObjectFormat


class OffscreenGL:
    """One OpenGL context, its offscreen surface and a framebuffer object of the picture's size.

    ``error`` says why there is no OpenGL here (None when it works); made on the GUI
    thread.
    """

    def __init__(self) -> None:
        self.error: str | None = None
        self._fbo: QOpenGLFramebufferObject | None = None
        surface_format = QSurfaceFormat()
        surface_format.setDepthBufferSize(24)
        surface_format.setRenderableType(QSurfaceFormat.RenderableType.OpenGL)
        surface_format.setProfile(QSurfaceFormat.OpenGLContextProfile.CompatibilityProfile)
        self.context = QOpenGLContext()
        self.context.setFormat(surface_format)
        self.surface = QOffscreenSurface()
        if not self.context.create():
            self.error = "OpenGL cannot draw here: no OpenGL context could be created"
            return
        self.surface.setFormat(self.context.format())
        self.surface.create()
        if not self.surface.isValid():
            self.error = "OpenGL cannot draw here: no offscreen surface could be created"

    def render(self, size: QSize, draw: Callable[[], QImage | None]) -> QImage | None:
        """Run ``draw()`` (GL calls) into a ``size`` framebuffer (device pixels); the picture, or None.

        The picture is what ``draw()`` returns (read back its own way), else the
        framebuffer's (``toImage``: read and mirrored). None (and :attr:`error` set)
        when the context cannot be made current.
        """
        return self._in_framebuffer(size, draw, read=True)

    def draw_ahead(self, size: QSize, draw: Callable[[], object]) -> bool:
        """Run ``draw()`` into the ``size`` framebuffer and let the driver work on it while the
        caller goes on (a software renderer rasterises on threads of its own); :meth:`read`
        later waits for it and reads it back. False without OpenGL."""
        return self._in_framebuffer(size, draw, read=False) is not None

    def read(self, size: QSize, read: Callable[[], QImage]) -> QImage | None:
        """``read()`` (a read-back) of what :meth:`draw_ahead` drew into the ``size`` framebuffer."""
        if self._fbo is None or self._fbo.size() != size:
            return None
        return self._in_framebuffer(size, read, read=True)

    def _in_framebuffer(self, size: QSize, work: Callable[[], object], *, read: bool) -> QImage | None:
        if self.error is not None:
            return None
        if not self.context.makeCurrent(self.surface):
            self.error = "OpenGL cannot draw here: the context cannot be made current"
            return None
        try:
            if self._fbo is None or self._fbo.size() != size:
                fbo_format = QOpenGLFramebufferObjectFormat()
                fbo_format.setAttachment(QOpenGLFramebufferObject.Attachment.Depth)
                self._fbo = QOpenGLFramebufferObject(size, fbo_format)
            if not self._fbo.bind():
                self.error = "OpenGL cannot draw here: the offscreen framebuffer is not usable"
                return None
            result = work()
            if not read:
                self.context.functions().glFlush()  # the driver starts now, not at the read-back
                self._fbo.release()
                return QImage()
            image = result if isinstance(result, QImage) else self._fbo.toImage()
            self._fbo.release()
            return image
        finally:
            self.context.doneCurrent()

    def run(self, work: Callable[[], None]) -> bool:
        """Run ``work()`` (GL calls, say uploads) with the context current; False without OpenGL."""
        if self.error is not None or not self.context.makeCurrent(self.surface):
            return False
        try:
            work()
        finally:
            self.context.doneCurrent()
        return True

    def release(self) -> None:
        """Free the framebuffer (with the context current) and the surface."""
        if self._fbo is not None and self.error is None and self.context.makeCurrent(self.surface):
            self._fbo = None
            self.context.doneCurrent()
        self._fbo = None
        self.surface.destroy()
