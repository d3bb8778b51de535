"""The rod's sphere centres from a recorded session, through the image and stereo stages.

Every frame set's images are segmented and reconstructed by the pipeline's stages
(:class:`handle_app.core.pipeline.image_stage.FrameStage`: the session's colour
thresholds, calibration and marker sizes) with the thesis's two pairs. The
rod's two 15 mm spheres have the wrist fixture's colour and size, so they are the
points of the wrist colour and the wrist kind; a pair (or the merged result) counts
for a frame set only when it holds exactly two of them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from handle_app.core.calibration.rod import RodFrame
from handle_app.core.errors import ImageError
from handle_app.core.imaging.blobs import CameraDetections, MarkerKind
from handle_app.core.imaging.decode import read_image
from handle_app.core.imaging.parameters import ImagingParameters
from handle_app.core.pipeline.image_stage import FrameStage
from handle_app.core.session import Session
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.points import MarkerPoint

ProgressCallback = Callable[[int, int], None]


def _spheres(points: list[MarkerPoint], color: str) -> np.ndarray | None:
    """(2, 3) the two wrist-kind points of ``color``, or None unless there are exactly two."""
    found = [p.position for p in points if p.kind is MarkerKind.WRIST and p.color == color]
    return np.asarray(found, dtype=np.float64).reshape(2, 3) if len(found) == 2 else None


def rod_frames(
    session: Session, *, progress: ProgressCallback | None = None
) -> tuple[list[RodFrame], list[str]]:
    """Every frame set's sphere centres, and the problems met (unreadable images).

    Returns:
        One :class:`RodFrame` per frame set (pairs that did not find both spheres
        left out) and messages naming images that could not be read.
    """
    calibration = session.calibration
    color = calibration.color_thresholds.wrist_color.name
    # the thesis's two pairs and their merge (table 6.9); sizes and depths from the session
    stage = FrameStage.create(
        calibration, ImagingParameters(), stereo=StereoParameters(scheme=PairScheme.THESIS_PAIRS)
    )
    frames: list[RodFrame] = []
    problems: list[str] = []
    indices = session.frame_set_indices()
    for done, frame_set in enumerate(session.frame_sets(), start=1):
        detections: dict[int, CameraDetections] = {}
        for camera, record in frame_set.frames.items():
            if record is None:
                continue
            label = session.image_label(camera, record)
            try:
                image = read_image(session.image_path(camera, record), label=label)
            except ImageError as error:
                problems.append(str(error))
                continue
            detections[camera] = stage.detect(image, camera)
        result = stage.reconstruct(detections)
        pairs = {}
        for pair, points in result.per_pair.items():
            spheres = _spheres(points, color)
            if spheres is not None:
                pairs[pair] = spheres
        frames.append(RodFrame(frame_set.index, pairs, _spheres(result.points, color)))
        if progress is not None:
            progress(done, len(indices))
    return frames, problems
