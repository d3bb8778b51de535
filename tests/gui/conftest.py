"""Qt tests run on the xcb platform (pytest-xvfb provides the X server): the GL view needs GLX."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
