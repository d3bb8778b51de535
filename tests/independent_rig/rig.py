"""The cameras of the independent rig: the thesis's three cameras (tables 6.5-6.8) or the same
geometry with 1280x960 sensors (focal length and principal point doubled).

Frames: camera 2 is the reference; ``cam2ref`` of camera 2 is the identity. Pair 1 is
(camera 1, camera 2), pair 2 is (camera 2, camera 3), ``X_right = R X_left + T`` (mm).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

Array = npt.NDArray[Any]


class Sensor(Enum):
    """The image size of all three cameras."""

    VGA = "640x480"
    SXGA = "1280x960"


@dataclass(frozen=True)
class Camera:
    """One camera: intrinsics, distortion ``k1 k2 p1 p2 k3`` and its pose in the reference frame.

    ``ref2cam_rotation`` (3x3) and ``ref2cam_translation`` (3,) map reference-camera points into this camera:
    ``X_cam = R X_ref + t``.
    """

    number: int
    width: int
    height: int
    K: Array
    D: Array
    ref2cam_rotation: Array
    ref2cam_translation: Array

    def project(self, points_cam: Array) -> Array:
        """Pixel positions (N, 2) of points (N, 3) in this camera's frame, with distortion."""
        pts = np.asarray(points_cam, dtype=np.float64).reshape(-1, 1, 3)
        uv, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), self.K, self.D)
        return uv.reshape(-1, 2)

    def to_cam(self, points_ref: Array) -> Array:
        """Reference-frame points (N, 3) in this camera's frame (N, 3)."""
        return np.asarray(points_ref) @ self.ref2cam_rotation.T + self.ref2cam_translation


@dataclass(frozen=True)
class Rig:
    """Three cameras and the two stereo pairs' transforms."""

    cameras: tuple[Camera, Camera, Camera]
    pair1_rotation: Array
    pair1_translation: Array
    pair2_rotation: Array
    pair2_translation: Array


# Tables 6.5-6.8: fx, fy, cx, cy and k1 k2 p1 p2 per camera (camera 2 from pair 1's right camera).
_THESIS_INTRINSICS = {
    1: ((539.59297, 544.48877, 289.59646, 259.95388), (-0.10789, 0.15179, -0.00109, -0.00116)),
    2: ((542.30998, 547.22378, 317.74818, 237.10474), (-0.10705, 0.12898, -0.00267, -0.00130)),
    3: ((543.95326, 547.90733, 329.75157, 229.84456), (-0.11636, 0.16046, -0.00015, -0.00474)),
}
# Tables 6.6 and 6.8: rotation vectors (the tables' unit reads as radians: ~29 deg of vergence)
_PAIR1_RVEC = (0.02876, 0.49873, 0.00954)
_PAIR1_T = (-321.18156, -3.65293, 80.17039)
_PAIR2_RVEC = (0.02233, 0.50637, -0.00035)
_PAIR2_T = (-320.54696, -1.92223, 85.59715)


def thesis_rig(sensor: Sensor = Sensor.VGA) -> Rig:
    """The thesis's rig at the given sensor size (1280x960 doubles f and the principal point)."""
    scale = 1.0 if sensor is Sensor.VGA else 2.0
    width, height = (640, 480) if sensor is Sensor.VGA else (1280, 960)
    R1, _ = cv2.Rodrigues(np.array(_PAIR1_RVEC))
    R2, _ = cv2.Rodrigues(np.array(_PAIR2_RVEC))
    T1 = np.array(_PAIR1_T)
    T2 = np.array(_PAIR2_T)
    # pair 1: X_2 = R1 X_1 + T1, so ref2cam1 = inverse; pair 2: X_3 = R2 X_2 + T2
    poses = {1: (R1.T, -R1.T @ T1), 2: (np.eye(3), np.zeros(3)), 3: (R2, T2)}
    cams = []
    for number in (1, 2, 3):
        (fx, fy, cx, cy), dist = _THESIS_INTRINSICS[number]
        K = np.array([[fx * scale, 0.0, cx * scale], [0.0, fy * scale, cy * scale], [0.0, 0.0, 1.0]])
        D = np.array([*dist, 0.0])
        R, t = poses[number]
        cams.append(Camera(number, width, height, K, D, R, t))
    return Rig((cams[0], cams[1], cams[2]), R1, T1, R2, T2)
