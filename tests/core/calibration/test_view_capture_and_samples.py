"""Captured views in the rig layout; thresholds from in-memory samples equal the folder method's."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.calibration.thresholds import ThresholdOptions, calibrate_color, calibrate_color_samples
from handle_app.core.calibration.view_capture import pair_view_counts, store_pair_views
from handle_app.core.errors import CalibrationError
from handle_app.core.hand.anatomy import Finger

PLATES = Path(__file__).resolve().parents[3] / "calibration_data" / "color_plates" / "blue_index"


def test_in_memory_samples_match_the_folder_method() -> None:
    paths = sorted(PLATES.glob("*.jpg"))
    from_files = calibrate_color("blue", Finger.INDEX, paths, wrist=False, options=ThresholdOptions())
    from_images = calibrate_color_samples(
        "blue", Finger.INDEX, [np.asarray(cv2.imread(str(p))) for p in paths]
    )
    assert from_images.ranges() == from_files.ranges()


def test_bad_samples_are_refused() -> None:
    with pytest.raises(CalibrationError, match="no samples"):
        calibrate_color_samples("blue", Finger.INDEX, [])
    with pytest.raises(CalibrationError, match="sample 1"):
        calibrate_color_samples(
            "blue", Finger.INDEX, [np.asarray(cv2.imread(str(sorted(PLATES.glob("*.jpg"))[0])))[..., 0]]
        )


def test_views_are_stored_together_and_never_overwritten(tmp_path: Path) -> None:
    images = {}
    for camera in (1, 2, 3):
        images[camera] = tmp_path / f"c{camera}.jpg"
        images[camera].write_bytes(bytes([camera]))
    assert store_pair_views(tmp_path / "v", images, (1, 2)) == 0
    assert store_pair_views(tmp_path / "v", images, (2,)) == 1
    assert pair_view_counts(tmp_path / "v") == {1: 1, 2: 2}
    assert (tmp_path / "v" / "pair_2" / "cam_2" / "000001.jpg").read_bytes() == bytes([2])
    assert not (tmp_path / "v" / "pair_1" / "cam_1" / "000001.jpg").exists()
    with pytest.raises(CalibrationError, match="camera 3"):
        store_pair_views(tmp_path / "v", {1: images[1], 2: images[2]}, (2,))
    with pytest.raises(CalibrationError, match="pairs are 1 and 2"):
        store_pair_views(tmp_path / "v", images, (3,))
