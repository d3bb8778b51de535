"""The 3D view's camera: orbit about a target, zoom, pan (plain maths, no GL).

The scene is in the reference frame (camera 2's: X right, Y down, Z forward). At
azimuth and elevation 0 the view looks along +Z, as camera 2 sees the hand; "up"
on screen is -Y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

UP_REF = np.array([0.0, -1.0, 0.0])
MIN_DISTANCE_MM = 50.0
MAX_DISTANCE_MM = 5000.0
MAX_ELEVATION_DEG = 89.0


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """(4, 4) ref2view (OpenGL eye frame: looking along -z, y up)."""
    forward = target - eye
    forward = forward / np.linalg.norm(forward)
    side = np.cross(forward, up)
    side = side / np.linalg.norm(side)
    true_up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """(4, 4) OpenGL projection (``gluPerspective``)."""
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    return np.array(
        [
            [f / aspect, 0.0, 0.0, 0.0],
            [0.0, f, 0.0, 0.0],
            [0.0, 0.0, (far + near) / (near - far), 2.0 * far * near / (near - far)],
            [0.0, 0.0, -1.0, 0.0],
        ]
    )


@dataclass
class OrbitCamera:
    """Target (3,) mm, distance mm, azimuth and elevation in degrees, vertical field of view."""

    target: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 600.0]))
    distance: float = 600.0
    azimuth: float = 0.0
    elevation: float = 0.0
    fov_y: float = 40.0

    def eye(self) -> np.ndarray:
        """(3,) the eye's position in the reference frame."""
        az, el = math.radians(self.azimuth), math.radians(self.elevation)
        back = np.array([-math.sin(az) * math.cos(el), -math.sin(el), -math.cos(az) * math.cos(el)])
        return self.target + self.distance * back

    def ref2view(self) -> np.ndarray:
        """(4, 4) the view matrix."""
        return look_at(self.eye(), self.target, UP_REF)

    def projection(self, aspect: float) -> np.ndarray:
        """(4, 4) the projection matrix for a viewport of ``aspect`` = width / height."""
        near = max(1.0, self.distance * 0.05)
        return perspective(self.fov_y, max(aspect, 1e-3), near, self.distance * 10.0 + 1000.0)

    def orbit(self, d_azimuth: float, d_elevation: float) -> None:
        """Turn about the target by degrees."""
        self.azimuth = (self.azimuth + d_azimuth) % 360.0
        self.elevation = float(np.clip(self.elevation + d_elevation, -MAX_ELEVATION_DEG, MAX_ELEVATION_DEG))

    def zoom(self, factor: float) -> None:
        """Multiply the distance by ``factor``."""
        self.distance = float(np.clip(self.distance * factor, MIN_DISTANCE_MM, MAX_DISTANCE_MM))

    def pan(self, dx_px: float, dy_px: float, viewport_height_px: float) -> None:
        """Move the target with the mouse: pixels of the viewport to mm at the target."""
        mm_per_px = (
            2.0 * self.distance * math.tan(math.radians(self.fov_y) / 2.0) / max(viewport_height_px, 1.0)
        )
        view = self.ref2view()
        right, up = view[0, :3], view[1, :3]
        self.target = self.target - right * dx_px * mm_per_px + up * dy_px * mm_per_px
