"""Builders of valid session pieces from the thesis's values, for the tests."""

from __future__ import annotations

import cv2
import numpy as np

from handle_app.core.hand.anatomy import Finger
from handle_app.core.session import (
    CalibrationSet,
    ColorThresholds,
    HandDimensions,
    HsvBound,
    HsvRange,
    MarkerColor,
    StereoCalibration,
)

THESIS_PAIRS = {
    # table 6.5/6.6 and 6.7/6.8: fx fy cx cy k1 k2 p1 p2 per camera, om (rad), T (mm)
    1: (
        (539.59297, 544.48877, 289.59646, 259.95388, -0.10789, 0.15179, -0.00109, -0.00116),
        (542.30998, 547.22378, 317.74818, 237.10474, -0.10705, 0.12898, -0.00267, -0.00130),
        (0.02876, 0.49873, 0.00954),
        (-321.18156, -3.65293, 80.17039),
    ),
    2: (
        (542.04782, 547.44179, 314.79313, 237.90660, -0.11092, 0.15687, -0.00248, -0.00181),
        (543.95326, 547.90733, 329.75157, 229.84456, -0.11636, 0.16046, -0.00015, -0.00474),
        (0.02233, 0.50637, -0.00035),
        (-320.54696, -1.92223, 85.59715),
    ),
}


def _camera(values: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    fx, fy, cx, cy, k1, k2, p1, p2 = values
    return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]), np.array([k1, k2, p1, p2, 0.0])


def thesis_stereo(pair: int) -> StereoCalibration:
    """Stereo pair ``pair`` with the thesis's calibration values (tables 6.5-6.8)."""
    left, right, om, T = THESIS_PAIRS[pair]
    K_left, D_left = _camera(left)
    K_right, D_right = _camera(right)
    R, _ = cv2.Rodrigues(np.array(om, dtype=np.float64))
    return StereoCalibration((640, 480), K_left, D_left, K_right, D_right, R, np.array(T), rms=0.12)


def glove_thresholds() -> ColorThresholds:
    """Thresholds for five glove colours, the thesis's blue and red among them."""

    def pair(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> HsvRange:
        return HsvRange(HsvBound(*lo), HsvBound(*hi))

    return ColorThresholds(
        colors=[
            MarkerColor("yellow", Finger.THUMB, [pair((22, 120, 80), (34, 256, 256))], wrist=True),
            MarkerColor("blue", Finger.INDEX, [pair((107, 200, 50), (118, 256, 256))]),
            MarkerColor(
                "red",
                Finger.MIDDLE,
                [pair((173, 118, 85), (180, 256, 256)), pair((0, 118, 85), (8, 256, 256))],
            ),
            MarkerColor("green", Finger.RING, [pair((55, 120, 60), (80, 256, 256))]),
            MarkerColor("orange", Finger.LITTLE, [pair((8, 150, 90), (20, 256, 256))]),
        ]
    )


def thesis_calibration() -> CalibrationSet:
    """The thesis rig, the thesis subject's hand, five glove colours."""
    return CalibrationSet(
        hand_dimensions=HandDimensions.thesis(),
        color_thresholds=glove_thresholds(),
        stereo={1: thesis_stereo(1), 2: thesis_stereo(2)},
    )
