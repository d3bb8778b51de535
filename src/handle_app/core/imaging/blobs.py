"""What the image stage finds in one camera image: marker blobs per colour.

These types are the image stage's output and the stereo stage's input.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np


class MarkerKind(StrEnum):
    """Which kind of marker a blob is, told apart by size (thesis 5.2.6)."""

    FINGER = "finger"  # the glove's small markers
    WRIST = "wrist"  # the wrist fixture's larger markers (the wrist colour only)
    UNDECIDED = "undecided"  # a blob of the wrist colour the image alone cannot tell (its
    # size fits both kinds somewhere in the depth range); the stereo stage decides by its
    # size at its triangulated depth, so a reconstructed point is never undecided


@dataclass(frozen=True, eq=False)
class Blob:
    """One segmented region that passed the marker checks.

    Attributes:
        centroid: (2,) pixel coordinates (x, y) of the region's centroid, distorted
            image (as recorded), pixel centres at integer coordinates.
        area: region area in pixels (zeroth moment).
        eccentricity: thesis eq. 2.16 (1 for a circle).
        color: the colour's name in color_thresholds.xml.
        kind: finger or wrist marker, or undecided (:mod:`~handle_app.core.imaging.marker_sizes`).
    """

    centroid: np.ndarray
    area: float
    eccentricity: float
    color: str
    kind: MarkerKind = MarkerKind.FINGER


@dataclass(frozen=True)
class RejectedRegion:
    """A region that was not taken for a marker, and why (for the viewer and reports)."""

    centroid: tuple[float, float]
    area: float
    eccentricity: float
    color: str
    reason: str


@dataclass(eq=False)
class CameraDetections:
    """Everything the image stage found in one camera's image.

    Attributes:
        camera: 1, 2 or 3.
        blobs: colour name -> accepted blobs (finger and wrist markers).
        rejected: regions refused (too small, too big, too eccentric).
    """

    camera: int
    blobs: dict[str, list[Blob]] = field(default_factory=dict)
    rejected: list[RejectedRegion] = field(default_factory=list)

    def all_blobs(self) -> list[Blob]:
        """Every accepted blob, colour by colour."""
        return [b for blobs in self.blobs.values() for b in blobs]

    def count(self) -> int:
        """Number of accepted blobs."""
        return sum(len(b) for b in self.blobs.values())
