"""The stereo stage: blobs of the three cameras to marker points in the reference frame.

:func:`reconstruct` runs, for every pair whose two cameras have detections, the
correspondence search and triangulation of :mod:`handle_app.core.stereo.correspondence`
(rectified centroids, Hartley-Sturm correction, ``cv2.triangulatePoints``, thesis
3.4-3.6), then merges the two pairs' points (:mod:`handle_app.core.stereo.merge`).
A frame set without camera 1 or 3 is reconstructed by the pair that has both of its
cameras; without camera 2 (in both pairs) it yields no points.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from handle_app.core.errors import ProcessingError
from handle_app.core.imaging.blobs import CameraDetections, MarkerKind
from handle_app.core.session.calibration_index import PAIR_CAMERAS
from handle_app.core.stereo.correspondence import match_pair, reprojection_rms
from handle_app.core.stereo.merge import merge_points
from handle_app.core.stereo.parameters import StereoParameters
from handle_app.core.stereo.points import StereoResult
from handle_app.core.stereo.rig import CAMERAS, StereoRig


def check_detections(detections: Mapping[int, CameraDetections], rig: StereoRig) -> None:
    """Refuse detections the rig cannot use, naming the camera and blob.

    Raises:
        ProcessingError: an unknown camera, a camera number that disagrees with its
            key, a blob filed under another colour, a centroid that is not two
            finite numbers, or one outside the image size the calibration belongs
            to (the calibration does not fit the images).
    """
    for camera, found in detections.items():
        if camera not in CAMERAS:
            raise ProcessingError(f"detections for camera {camera}: there are cameras 1, 2 and 3 only")
        if found.camera != camera:
            raise ProcessingError(f"detections filed as camera {camera} say they are camera {found.camera}")
        width, height = rig.view(camera).image_size
        if _blobs_plausible(found, width, height):
            continue
        # something is wrong: find the first offending blob to name it
        for color, blobs in found.blobs.items():
            for index, blob in enumerate(blobs):
                where = f"camera {camera}, {color} blob {index}"
                if blob.color != color:
                    raise ProcessingError(f"{where} says it is {blob.color}; it is filed under {color}")
                if not isinstance(blob.kind, MarkerKind):
                    raise ProcessingError(f"{where}: kind {blob.kind!r} is not a marker kind")
                centroid = np.asarray(blob.centroid, dtype=np.float64)
                if centroid.shape != (2,) or not np.all(np.isfinite(centroid)):
                    raise ProcessingError(
                        f"{where}: centroid {blob.centroid!r} is not two finite pixel coordinates"
                    )
                u, v = centroid
                if not (-0.5 <= u <= width - 0.5 and -0.5 <= v <= height - 0.5):
                    raise ProcessingError(
                        f"{where}: centroid ({u:.1f}, {v:.1f}) lies outside the {width}x{height} images the "
                        "stereo calibration belongs to; the calibration does not fit these images"
                    )


def _blobs_plausible(found: CameraDetections, width: int, height: int) -> bool:
    """Whether every blob passes :func:`check_detections`'s checks, tested for all blobs
    at once (one array of centroids instead of numpy calls per blob)."""
    blobs = [(color, blob) for color, listed in found.blobs.items() for blob in listed]
    if not blobs:
        return True
    if any(blob.color != color or not isinstance(blob.kind, MarkerKind) for color, blob in blobs):
        return False
    try:
        centroids = np.array([blob.centroid for _, blob in blobs], dtype=np.float64)
    except (TypeError, ValueError):
        return False
    if centroids.shape != (len(blobs), 2) or not np.all(np.isfinite(centroids)):
        return False
    u, v = centroids[:, 0], centroids[:, 1]
    return bool(np.all((u >= -0.5) & (u <= width - 0.5) & (v >= -0.5) & (v <= height - 0.5)))


def reconstruct(
    detections: Mapping[int, CameraDetections],
    rig: StereoRig,
    *,
    parameters: StereoParameters | None = None,
) -> StereoResult:
    """Reconstruct one frame set's markers (module docstring).

    Args:
        detections: camera (1, 2, 3) -> what the image stage found; a missing
            camera (an incomplete frame set) leaves out the pairs it belongs to.
        rig: the rectified rig (:meth:`StereoRig.from_calibration`).
        parameters: tolerances, costs and merge thresholds.

    Returns:
        The merged points (merged, then pair 1's and pair 2's unmerged ones) and each
        pair's own points in ``per_pair`` (every pair that could run, possibly
        empty); no blobs give an empty result.

    Raises:
        ProcessingError: the detections are unusable (:func:`check_detections`).
    """
    parameters = parameters or StereoParameters()
    check_detections(detections, rig)
    result = StereoResult()
    for pair_id, (left, right) in PAIR_CAMERAS.items():
        if left not in detections or right not in detections:
            continue
        third = detections.get(rig.third_camera(pair_id))
        matches = match_pair(rig, pair_id, detections[left], detections[right], third, parameters=parameters)
        result.per_pair[pair_id] = matches.points
        result.ambiguous[pair_id] = matches.ambiguous
    thresholds = parameters.merge_thresholds_mm or rig.merge_thresholds
    merged = merge_points(result.per_pair.get(1, []), result.per_pair.get(2, []), thresholds=thresholds)
    both = [n for n, point in enumerate(merged) if len(point.pairs) > 1]
    observations = [
        {
            camera: np.asarray(detections[camera].blobs[merged[n].color][index].centroid, dtype=np.float64)
            for camera, index in merged[n].blobs.items()
        }
        for n in both
    ]
    positions = np.array([merged[n].position for n in both]).reshape(-1, 3)
    for n, error in zip(both, reprojection_rms(rig, positions, observations), strict=True):
        merged[n] = dataclasses.replace(merged[n], reprojection_error=float(error))
    result.points = merged
    return result
