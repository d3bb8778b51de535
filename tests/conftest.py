"""Shared fixtures: a small valid session built from the thesis's values."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.session import FrameRecord, Session, frame_file_name
from helpers.sessions import thesis_calibration

SessionFactory = Callable[..., Session]


@pytest.fixture
def make_session(tmp_path: Path) -> SessionFactory:
    """Build a valid session of ``frames`` frame sets with tiny real JPEG images."""

    def build(name: str = "session", frames: int = 3) -> Session:
        session = Session.create(tmp_path / name, thesis_calibration(), description="test session")
        image = np.zeros((480, 640, 3), np.uint8)
        ok, jpeg = cv2.imencode(".jpg", image)
        assert ok
        for camera_id, camera_frames in session.frames.items():
            for index in range(frames):
                file = frame_file_name(index)
                (session.camera_folder(camera_id) / file).write_bytes(jpeg.tobytes())
                camera_frames.frames.append(
                    FrameRecord(index, file, 1765620000.0 + (index + 1) / 60.0, sequence=index)
                )
        session.save()
        return session

    return build
