"""Random three-camera rigs and marker scenes with exact ground truth (geometry tests).

Nothing here is our renderer's rig: image sizes 640x480 or 1280x960, focal lengths,
principal points, distortion, baselines, convergence and small tilts are drawn at
random; markers are spheres whose images are discs of the projected radius, so the
stereo stage is tested against the geometry alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.session import StereoCalibration
from handle_app.core.session.calibration_index import THESIS_MERGE_THRESHOLDS
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.transforms import invert_rigid

COLORS = ("red", "blue", "green", "orange", "yellow")
WRIST_COLOR = "yellow"
RADII_MM = (3.0, 7.5)  # finger, wrist


@dataclass(frozen=True)
class RandomCamera:
    """One camera: (3, 3) K, (5,) D, (4, 4) ref2cam, (width, height)."""

    K: np.ndarray
    D: np.ndarray
    ref2cam: np.ndarray
    image_size: tuple[int, int]

    def project(self, points_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 2) distorted pixels and (N,) depths of (N, 3) reference-frame points."""
        rvec, _ = cv2.Rodrigues(self.ref2cam[:3, :3])
        pixels, _ = cv2.projectPoints(points_ref.reshape(-1, 1, 3), rvec, self.ref2cam[:3, 3], self.K, self.D)
        depth = points_ref @ self.ref2cam[2, :3] + self.ref2cam[2, 3]
        return pixels.reshape(-1, 2), depth


def _rotation(yaw: float, pitch: float, roll: float) -> np.ndarray:
    rvec = np.array([pitch, yaw, roll], dtype=np.float64)
    matrix, _ = cv2.Rodrigues(rvec)
    return matrix


def random_rig(rng: np.random.Generator, image_size: tuple[int, int]) -> tuple[StereoRig, list[RandomCamera]]:
    """A random side-by-side rig converging at 500-800 mm; cameras 1, 2, 3 left to right."""
    width, height = image_size
    scale = width / 640.0
    baseline = rng.uniform(200.0, 400.0)
    converge = rng.uniform(500.0, 800.0)
    cameras = []
    for n, side in enumerate((-1.0, 0.0, 1.0)):
        f = rng.uniform(480.0, 700.0) * scale
        K = np.array(
            [
                [f, 0.0, width / 2.0 + rng.uniform(-10, 10) * scale],
                [0.0, f * rng.uniform(0.99, 1.01), height / 2.0 + rng.uniform(-10, 10) * scale],
                [0.0, 0.0, 1.0],
            ]
        )
        D = np.array([rng.uniform(-0.15, 0.05), rng.uniform(-0.05, 0.1), 0.0, 0.0, 0.0])
        centre = np.array([side * baseline, rng.uniform(-15, 15), rng.uniform(-20, 20)])
        if n == 1:
            R, centre = np.eye(3), np.zeros(3)  # camera 2 is the reference
        else:
            yaw = -side * math.atan2(baseline, converge)  # towards the middle
            R = _rotation(yaw + rng.normal(0, 0.02), rng.normal(0, 0.03), rng.normal(0, 0.02))
            R = R.T  # camera frame axes from the reference frame
        ref2cam = np.eye(4)
        ref2cam[:3, :3] = R
        ref2cam[:3, 3] = -R @ centre
        cameras.append(RandomCamera(K, D, ref2cam, image_size))

    def pair(left: RandomCamera, right: RandomCamera) -> StereoCalibration:
        left2right = right.ref2cam @ invert_rigid(left.ref2cam)
        return StereoCalibration(
            image_size, left.K, left.D, right.K, right.D, left2right[:3, :3], left2right[:3, 3], rms=0.1
        )

    rig = StereoRig.from_pairs(
        {1: pair(cameras[0], cameras[1]), 2: pair(cameras[1], cameras[2])},
        merge_thresholds=THESIS_MERGE_THRESHOLDS,
    )
    return rig, cameras


@dataclass(frozen=True)
class Marker:
    """One sphere of the scene."""

    centre: np.ndarray
    color: str
    kind: MarkerKind


def random_hand(rng: np.random.Generator, depth: float) -> list[Marker]:
    """A hand-sized scene at ``depth`` mm: four markers per finger colour along a finger,
    three wrist markers of the wrist colour behind the hand (the thumb shares their colour)."""
    markers = []
    centre = np.array([rng.uniform(-0.1, 0.1) * depth, rng.uniform(-0.08, 0.08) * depth, depth])
    for c, color in enumerate(COLORS):
        base = centre + np.array([-60.0 + 30.0 * c, 40.0, rng.uniform(-20, 20)])
        direction = np.array([rng.normal(0, 0.2), -1.0, rng.normal(0, 0.3)])
        direction /= np.linalg.norm(direction)
        for k in range(4):
            markers.append(
                Marker(base + direction * (22.0 * k) + rng.normal(0, 1.0, 3), color, MarkerKind.FINGER)
            )
    for k in range(3):
        offset = np.array([-25.0 + 25.0 * k, 110.0 + 10.0 * (k == 1), 15.0 * (k == 1)])
        markers.append(Marker(centre + offset, WRIST_COLOR, MarkerKind.WRIST))
    return markers


def film_markers(
    cameras: list[RandomCamera],
    markers: list[Marker],
    *,
    rng: np.random.Generator,
    noise_px: float = 0.1,
    hidden: float = 0.2,
) -> tuple[dict[int, CameraDetections], dict[tuple[int, str, int], int], list[set[int]]]:
    """Each camera's blobs of ``markers``: centroid noise, discs of the projected radius
    (area a little short of it, the edge loss), every wrist-colour blob undecided, and
    each marker hidden from one random camera with probability ``hidden``.

    Returns:
        ``(detections, truth, seen)``: camera -> detections; ``(camera, colour, blob
        index) -> marker index``; per marker, the cameras that see it.
    """
    detections = {n: CameraDetections(n, blobs={c: [] for c in COLORS}) for n in (1, 2, 3)}
    truth: dict[tuple[int, str, int], int] = {}
    seen: list[set[int]] = [set() for _ in markers]
    hide = [int(rng.integers(1, 4)) if rng.random() < hidden else 0 for _ in markers]
    for n, camera in enumerate(cameras, start=1):
        width, height = camera.image_size
        centres = np.array([m.centre for m in markers])
        pixels, depths = camera.project(centres)
        for i, (marker, exact, depth) in enumerate(zip(markers, pixels, depths, strict=True)):
            if hide[i] == n or depth <= 0:
                continue
            pixel = exact + rng.normal(0.0, noise_px, 2)
            if not (5 <= pixel[0] <= width - 6 and 5 <= pixel[1] <= height - 6):
                continue
            radius = camera.K[0, 0] * RADII_MM[marker.kind is MarkerKind.WRIST] / depth
            area = math.pi * (radius * rng.uniform(0.85, 1.0)) ** 2
            kind = MarkerKind.UNDECIDED if marker.color == WRIST_COLOR else MarkerKind.FINGER
            blobs = detections[n].blobs[marker.color]
            truth[(n, marker.color, len(blobs))] = i
            blobs.append(Blob(pixel, area, 1.0, marker.color, kind))
            seen[i].add(n)
    return detections, truth, seen
