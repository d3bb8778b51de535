"""The sample-data generator writes the documented layouts."""

from __future__ import annotations

from pathlib import Path

import cv2

from handle_app.core.session.calibration_set import CalibrationSet
from handle_app.core.synth.glove import GLOVE_COLORS
from handle_app.core.synth.samples import write_color_plates, write_thesis_rig


def test_color_plate_folders(tmp_path: Path) -> None:
    write_color_plates(tmp_path, workers=2)
    expected = {f"{c.name}_{c.finger.value}" for c in GLOVE_COLORS.values()}
    assert {p.name for p in tmp_path.iterdir()} == expected
    for folder in tmp_path.iterdir():
        assert sorted(p.name for p in folder.iterdir()) == [f"{i}.jpg" for i in range(5)]
        image = cv2.imread(str(folder / "0.jpg"))
        assert image is not None and image.shape == (480, 640, 3)
        centre = image[215:265, 295:345].reshape(-1, 3)
        assert centre.min(axis=0).max() > 60  # the plate, not the black background, covers the ROI


def test_thesis_rig_is_a_complete_calibration_set(tmp_path: Path) -> None:
    write_thesis_rig(tmp_path)
    calibration = CalibrationSet.load(tmp_path)
    assert calibration.hand_dimensions.missing() == []
    assert calibration.stereo[1].K_right.tolist() == calibration.stereo[2].K_left.tolist()
