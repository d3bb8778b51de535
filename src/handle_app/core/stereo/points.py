"""What the stereo stage reconstructs: marker points in the reference camera frame.

These types are the stereo stage's output and the hand stage's input.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handle_app.core.imaging.blobs import MarkerKind


@dataclass(frozen=True, eq=False)
class MarkerPoint:
    """One reconstructed marker.

    Attributes:
        position: (3,) mm in the reference (camera 2) frame.
        color: the marker colour's name.
        kind: finger or wrist marker.
        pairs: the stereo pairs (1, 2) that reconstructed it; two when merged.
        reprojection_error: RMS pixel distance of its projections to the matched
            blob centroids, over the cameras that saw it.
        blobs: camera -> index of the matched blob in that camera's
            ``CameraDetections.blobs[color]`` list.
    """

    position: np.ndarray
    color: str
    kind: MarkerKind
    pairs: frozenset[int]
    reprojection_error: float = 0.0
    blobs: dict[int, int] = field(default_factory=dict)


@dataclass(eq=False)
class StereoResult:
    """The stereo stage's result for one frame set.

    Attributes:
        points: merged marker points (a point seen by one pair only is kept).
        per_pair: pair id -> that pair's points before merging (for evaluation,
            thesis tables 6.9-6.11).
        ambiguous: pair id -> correspondences left out because two explanations
            of the images fitted equally well (the markers concerned are missing
            from that pair rather than possibly wrong).
    """

    points: list[MarkerPoint] = field(default_factory=list)
    per_pair: dict[int, list[MarkerPoint]] = field(default_factory=dict)
    ambiguous: dict[int, int] = field(default_factory=dict)
