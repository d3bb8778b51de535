"""Stereo-stage inputs from known 3D points: the synthetic rig's exact projections as blobs."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.session import CalibrationSet
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.synth.rig import Rig, thesis_rig
from helpers.sessions import thesis_calibration


@dataclass(frozen=True)
class ScenePoint:
    """One sphere to film: its centre (mm, reference frame), colour, kind and cameras."""

    centre: np.ndarray
    color: str
    kind: MarkerKind = MarkerKind.FINGER
    cameras: tuple[int, ...] = (1, 2, 3)
    label: str = ""


def synth_stereo_rig(rig: Rig | None = None) -> StereoRig:
    """The stereo rig of the synthetic cameras (exactly the cameras that project)."""
    rig = rig or thesis_rig()
    calibration = thesis_calibration()
    calibration = CalibrationSet(
        hand_dimensions=calibration.hand_dimensions,
        color_thresholds=calibration.color_thresholds,
        stereo={1: rig.stereo_pair(1), 2: rig.stereo_pair(2)},
    )
    return StereoRig.from_calibration(calibration)


def film(
    points: Sequence[ScenePoint],
    *,
    rig: Rig | None = None,
    noise_px: float = 0.0,
    rng: np.random.Generator | None = None,
    cameras: Iterable[int] = (1, 2, 3),
) -> tuple[dict[int, CameraDetections], dict[tuple[int, str, int], int]]:
    """Project ``points`` into the cameras as blobs (Gaussian centroid noise).

    Returns:
        ``(detections, truth)``: camera -> detections (a camera of ``cameras`` without
        blobs still has its empty detections), and ``(camera, color, blob index) ->``
        the index of the point in ``points``. Points projecting outside an image are
        left out of that camera.
    """
    rig = rig or thesis_rig()
    rng = rng or np.random.default_rng(0)
    detections = {c: CameraDetections(c) for c in cameras}
    truth: dict[tuple[int, str, int], int] = {}
    width, height = rig.camera(1).image_size
    for n, point in enumerate(points):
        for camera in point.cameras:
            if camera not in detections:
                continue
            pixel = rig.camera(camera).project(point.centre.reshape(1, 3))[0]
            if noise_px > 0:
                pixel = pixel + rng.normal(0.0, noise_px, 2)
            if not (0 <= pixel[0] <= width - 1 and 0 <= pixel[1] <= height - 1):
                continue
            blobs = detections[camera].blobs.setdefault(point.color, [])
            truth[(camera, point.color, len(blobs))] = n
            area = 30.0 if point.kind is MarkerKind.FINGER else 150.0
            blobs.append(Blob(pixel, area, 1.0, point.color, point.kind))
    return detections, truth


def working_volume_points(
    n: int, rng: np.random.Generator, *, depth: tuple[float, float] = (400.0, 850.0)
) -> np.ndarray:
    """(n, 3) points spread over the working volume seen by all three cameras (mm)."""
    z = rng.uniform(*depth, n)
    x = rng.uniform(-0.2, 0.2, n) * z
    y = rng.uniform(-0.2, 0.2, n) * z
    return np.column_stack([x, y, z])
