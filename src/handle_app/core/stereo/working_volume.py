"""The rig's working volume: where at least two cameras see a marker, from the calibration.

Nothing here is a fact of one rig: the volume is sampled from the calibrated cameras.
Rays through a grid of every camera's image are sampled over depth; a sample is in the
working volume when at least two cameras see it (in front of them and inside their
images) and it is near enough for each of them to show a finger marker at least
:data:`MIN_MARKER_RADIUS_PX` in radius (``f R / Z``: the far end of what segmentation
can find; the medians erase smaller specks; where the marker size is not known, the
far end is where the largest baseline's disparity falls to one pixel). Of the samples each camera sees, the
nearest and farthest depth in its own frame are its depth range (the image stage's
marker sizes), and of the samples both cameras of a pair see, the rectified depths
are the pair's (its disparity window), each widened by :data:`DEPTH_MARGIN`.

A session may instead state the depth window (``StereoParameters.depth_range_mm``):
then every camera and pair uses it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.errors import CalibrationError
from handle_app.core.stereo.rig import CAMERAS, StereoRig
from handle_app.core.transforms import invert_rigid, transform_points

MIN_MARKER_RADIUS_PX = 1.0
"""The smallest image radius (px) of a finger marker segmentation can still find."""
DEPTH_MARGIN = 0.1
"""The sampled depth ranges are widened by this share at both ends."""
GRID = (16, 12)
"""Rays per image (columns, rows) sampled."""
DEPTH_SAMPLES = 64
NEAREST_MM = 20.0
"""The nearest depth sampled."""


@dataclass(frozen=True)
class WorkingVolume:
    """Depth ranges of the working volume.

    Attributes:
        camera_depths: camera -> (near, far) mm along its optical axis.
        pair_depths: pair id -> (near, far) mm rectified depth (``rect_left`` z).
    """

    camera_depths: dict[int, tuple[float, float]]
    pair_depths: dict[int, tuple[float, float]]

    @classmethod
    def stated(cls, rig: StereoRig, depth_range_mm: tuple[float, float]) -> WorkingVolume:
        """Every camera and pair with the one depth range ``depth_range_mm`` (mm)."""
        near, far = (float(v) for v in depth_range_mm)
        return cls({c: (near, far) for c in CAMERAS}, {p: (near, far) for p in rig.pairs})

    @classmethod
    def of_rig(cls, rig: StereoRig, *, finger_marker_radius_mm: float | None) -> WorkingVolume:
        """Sample the volume of ``rig`` (module doc); ``finger_marker_radius_mm`` None: not known.

        Raises:
            CalibrationError: no two cameras see a common volume, or a pair's cameras
                share no view (the calibration cannot be this rig's).
        """
        views = {c: rig.view(c) for c in CAMERAS}
        if finger_marker_radius_mm is not None:
            reach, least_px = finger_marker_radius_mm, MIN_MARKER_RADIUS_PX
        else:  # a one-pixel disparity over the longest baseline
            reach, least_px = max(g.calibration.baseline for g in rig.pairs.values()), 1.0
        far = {c: float(views[c].K[0, 0]) * reach / least_px for c in CAMERAS}
        samples = []
        for camera, view in views.items():
            width, height = view.image_size
            us, vs = np.meshgrid(np.linspace(0, width - 1, GRID[0]), np.linspace(0, height - 1, GRID[1]))
            pixels = np.stack([us.ravel(), vs.ravel()], axis=1).reshape(-1, 1, 2)
            rays = cv2.undistortPoints(pixels, view.K, view.D).reshape(-1, 2)  # (M, 2) normalised
            depths = np.geomspace(NEAREST_MM, far[camera], DEPTH_SAMPLES)  # (S,)
            points_cam = np.concatenate(
                [np.column_stack([rays * z, np.full(len(rays), z)]) for z in depths]
            )  # (M S, 3)
            samples.append(transform_points(invert_rigid(view.ref2cam), points_cam))
        points = np.concatenate(samples)
        seen = {}
        depth = {}
        for camera, view in views.items():
            # in front and inside the field of view (the undistorted image border's bounds)
            points_cam = transform_points(view.ref2cam, points)
            z = points_cam[:, 2]
            safe = np.where(z > 1e-6, z, 1.0)
            x, y = points_cam[:, 0] / safe, points_cam[:, 1] / safe
            x_min, x_max, y_min, y_max = view.normalized_bounds
            inside = (x >= x_min) & (x <= x_max) & (y >= y_min) & (y <= y_max)
            seen[camera] = (z > 1e-6) & inside & (z <= far[camera])
            depth[camera] = z
        count = sum(seen.values())
        overlap = count >= 2
        if not np.any(overlap):
            raise CalibrationError("no two cameras of the rig see a common volume; check the calibration")
        camera_depths = {}
        for camera in CAMERAS:
            mine = overlap & seen[camera]
            if np.any(mine):
                camera_depths[camera] = _widened(depth[camera][mine])
        pair_depths = {}
        for pair_id, geometry in rig.pairs.items():
            both = seen[geometry.left_camera] & seen[geometry.right_camera]
            if not np.any(both):
                raise CalibrationError(
                    f"cameras {geometry.left_camera} and {geometry.right_camera} see no common volume; "
                    "check the calibration"
                )
            rect = transform_points(invert_rigid(geometry.rect_left2ref), points[both])
            pair_depths[pair_id] = _widened(rect[:, 2])
        return cls(camera_depths, pair_depths)


def _widened(depths: np.ndarray) -> tuple[float, float]:
    """(near, far) of the (N,) ``depths`` widened by :data:`DEPTH_MARGIN`."""
    near, far = float(depths.min()), float(depths.max())
    return (near * (1.0 - DEPTH_MARGIN), far * (1.0 + DEPTH_MARGIN))


@functools.lru_cache(maxsize=8)
def rig_volume(rig: StereoRig, finger_marker_radius_mm: float | None) -> WorkingVolume:
    """:meth:`WorkingVolume.of_rig`, computed once per rig and marker size."""
    return WorkingVolume.of_rig(rig, finger_marker_radius_mm=finger_marker_radius_mm)
