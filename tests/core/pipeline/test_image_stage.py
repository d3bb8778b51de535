"""The image stage of one frame set: a failure inside OpenCV on one camera's image is
that camera's problem, named, and the other cameras are still used."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.imaging.blobs import CameraDetections
from handle_app.core.imaging.decode import read_image
from handle_app.core.imaging.segmentation import DEFAULT_PARAMETERS
from handle_app.core.pipeline.image_stage import FrameStage
from handle_app.core.session import Session

SAMPLE = Path(__file__).resolve().parents[3] / "sessions_sample" / "tip-to-tip"


def test_an_opencv_error_on_one_camera_becomes_that_cameras_problem(monkeypatch: pytest.MonkeyPatch) -> None:
    session = Session.open(SAMPLE)
    frame_set = next(iter(session.frame_sets()))
    images = {
        c: read_image(session.image_path(c, r), label=f"cam {c}") for c, r in frame_set.frames.items() if r
    }
    stage = FrameStage.create(session.calibration, DEFAULT_PARAMETERS)
    detect = stage.detect

    def failing_on_camera_2(image: np.ndarray, camera: int) -> CameraDetections:
        if camera == 2:
            raise cv2.error("OpenCV(4.x) convexityDefects: The convex hull indices are not monotonous")
        return detect(image, camera)

    monkeypatch.setattr(stage, "detect", failing_on_camera_2)
    result = stage.run_images(frame_set.index, images)
    assert [(p.stage, p.camera) for p in result.problems] == [("image", 2)]
    assert f"frame set {frame_set.index}, camera 2" in result.problems[0].message
    assert result.markers_per_camera[2] == 0
    assert result.markers_per_camera[1] > 0 and result.markers_per_camera[3] > 0
