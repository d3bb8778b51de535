"""PyOpenGL as the 3D views use it: no per-call error checking, one check per picture.

With checking on, every PyOpenGL call asks the driver for its errors (a ``glGetError``
round trip and Python error handling per call, a few dozen per picture); the views
call :func:`raise_gl_error` once per picture instead. The flag is read when the
first ``OpenGL.GL`` entry point loads, so every module imports ``GL`` from here.
"""

from __future__ import annotations

import OpenGL

OpenGL.ERROR_CHECKING = False
from OpenGL import GL  # noqa: E402
from OpenGL.error import Error as GLError  # noqa: E402

__all__ = ["GL", "GLError", "raise_gl_error"]


def raise_gl_error(doing: str) -> None:
    """Raise :class:`GLError` with what the driver reported since the last check, if anything."""
    code = GL.glGetError()
    if code != GL.GL_NO_ERROR:
        raise GLError(f"OpenGL error 0x{code:04x} while {doing}")
