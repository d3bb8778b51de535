"""The image stage's settings (thesis 2.2.1, 2.4.3, 2.5.2, 5.2.6) and where the defaults come from.

Marker sizes in pixels. A sphere of radius R at depth Z projects to a disc of radius
about ``f R / Z`` pixels; the rig's cameras have f ~ 540-548 px (thesis tables
6.5-6.8; :data:`FOCAL_PX` = 545), the working volume is 400-850 mm deep (thesis 6.2.2).

==============  =======  ==============  ==============  ===========
marker          R (mm)   r at 400 mm     r at 850 mm     area (px)
==============  =======  ==============  ==============  ===========
finger (6 mm)   3.0      4.09 px         1.92 px         52.5 - 11.6
wrist (15 mm)   7.5      10.2 px         4.81 px         328 - 72.7
==============  =======  ==============  ==============  ===========

Segmentation loses part of a marker's dark edge (pixels mixed with the black background
fall below the value threshold) and partial occlusion takes more, so a finger marker
may be as small as a third of its far area (``min_finger_area`` 4 px); the largest a
finger marker gets is 1.5 times its near area (``max_finger_area`` 80 px, the margin
for f and threshold variation); a wrist marker is at most 1.5 times its near area
(``max_wrist_area`` 500 px). Regions outside these are rejected as too small / too big.

Wrist or thumb (thesis 5.2.6: "a simple comparison of extracted shape sizes"). Over the
whole 400-850 mm range the two kinds never overlap in size: the largest finger marker
(4.09 px at 400 mm) is smaller than the smallest wrist marker (4.81 px at 850 mm). A
blob of the wrist colour is a wrist marker when its equivalent radius
``sqrt(area / pi)`` is at least ``wrist_radius_px``, by default the geometric mean of
those two radii less the ~0.25 px the segmentation shaves off an edge (4.2 px), so the
ratio margin is ~1.1 on both sides at the range's ends and ~2.4 on both sides
in the middle of the range, where the hand usually is. ``WristSplit.LARGEST_GAP``
instead splits the colour's blobs of one image at the largest ratio between
consecutive equivalent radii when that ratio is at least ``min_gap_ratio`` (the kinds
differ 2.5 times in size at equal depth) and the split lies between
``gap_split_min_px`` and ``gap_split_max_px``; otherwise it falls back to the radius
threshold. It tolerates a wrong focal length or a hand outside the range, at the cost
of trusting one image's size distribution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from handle_app.core.errors import HandleError

FOCAL_PX = 545.0
"""Focal length of the rig's cameras in pixels (thesis tables 6.5-6.8: 539.6-547.9)."""
NEAR_MM = 400.0
FAR_MM = 850.0
FINGER_MARKER_RADIUS_MM = 3.0
WRIST_MARKER_RADIUS_MM = 7.5
EDGE_LOSS_PX = 0.25
"""About how much of a marker's radius segmentation loses at its dark edge (synthetic rig)."""


def projected_radius_px(radius_mm: float, depth_mm: float, *, focal_px: float = FOCAL_PX) -> float:
    """Image radius in pixels of a sphere of ``radius_mm`` at ``depth_mm`` (``f R / Z``)."""
    return focal_px * radius_mm / depth_mm


def default_wrist_radius_px() -> float:
    """Geometric mean of the largest finger and smallest wrist marker radius, less the edge loss."""
    finger_near = projected_radius_px(FINGER_MARKER_RADIUS_MM, NEAR_MM)
    wrist_far = projected_radius_px(WRIST_MARKER_RADIUS_MM, FAR_MM)
    return round(math.sqrt(finger_near * wrist_far) - EDGE_LOSS_PX, 2)


class ClosingElement(StrEnum):
    """Structuring element of the closing (thesis 2.4.3, figure 2.5)."""

    ELLIPSE_5 = "ellipse-5"  # the thesis's 5 x 5 disc
    CROSS_3 = "cross-3"  # the smaller 3 x 3 cross, fuses close markers less

    @property
    def radius(self) -> int:
        """How far (pixels, Chebyshev) one dilation or erosion with this element reaches."""
        return 2 if self is ClosingElement.ELLIPSE_5 else 1


class CentroidMethod(StrEnum):
    """How a blob's centre is computed from its region."""

    BINARY = "binary"  # m10 / m00 of the binary region (thesis eq. 2.14, 2.15), the fastest
    VALUE_WEIGHTED = "value-weighted"  # each region pixel weighted by its HSV value (brightness)
    COVERAGE_WEIGHTED = "coverage-weighted"  # region and a 1 px ring weighted by estimated coverage


class WristSplit(StrEnum):
    """How wrist-fixture markers are told from the thumb's (module doc)."""

    RADIUS_THRESHOLD = "radius-threshold"
    LARGEST_GAP = "largest-gap"


@dataclass(frozen=True, kw_only=True)
class ImagingParameters:
    """Settings of :func:`~handle_app.core.imaging.segmentation.detect_markers`.

    Attributes:
        median_passes: iterations of the median filter (thesis: 2).
        median_size: its aperture, odd (thesis: 3).
        closing: the closing's structuring element.
        closing_iterations: iterations of the closing (thesis: one; more fuses markers).
        max_eccentricity: thesis eq. 2.16 limit (thesis: 3).
        min_solidity: least share of a region's filled outer contour that its mask before
            the closing must cover (noise holes of a pixel or two stay well above it);
            below it the region is a ring, such as red pixels around an orange marker's
            perimeter (thesis 5.2.6), and is rejected as hollow.
        min_finger_area, max_finger_area: accepted area of a finger marker, pixels.
        max_wrist_area: largest accepted wrist marker, pixels (the smallest is the split).
        wrist_split: how the wrist colour's blobs are split into wrist and finger markers.
        wrist_radius_px: equivalent radius from which a wrist-colour blob is a wrist marker.
        min_gap_ratio, gap_split_min_px, gap_split_max_px: :attr:`WristSplit.LARGEST_GAP`.
        centroid: how centroids are computed (coverage-weighted: the most accurate on
            the synthetic rig, see :mod:`~handle_app.core.imaging.segmentation`).
    """

    median_passes: int = 2
    median_size: int = 3
    closing: ClosingElement = ClosingElement.ELLIPSE_5
    closing_iterations: int = 1
    max_eccentricity: float = 3.0
    min_solidity: float = 0.8
    min_finger_area: float = 4.0
    max_finger_area: float = 80.0
    max_wrist_area: float = 500.0
    wrist_split: WristSplit = WristSplit.RADIUS_THRESHOLD
    wrist_radius_px: float = default_wrist_radius_px()
    min_gap_ratio: float = 1.6
    gap_split_min_px: float = 2.5
    gap_split_max_px: float = 7.0
    centroid: CentroidMethod = CentroidMethod.COVERAGE_WEIGHTED

    def __post_init__(self) -> None:
        if self.median_passes < 0:
            raise HandleError(f"imaging: median passes must not be negative, is {self.median_passes}")
        if self.median_size < 3 or self.median_size % 2 == 0:
            raise HandleError(f"imaging: median size must be odd and at least 3, is {self.median_size}")
        if self.closing_iterations < 0:
            raise HandleError(
                f"imaging: closing iterations must not be negative, is {self.closing_iterations}"
            )
        if not self.max_eccentricity >= 1.0:
            raise HandleError(f"imaging: max eccentricity must be at least 1, is {self.max_eccentricity}")
        if not 0.0 <= self.min_solidity <= 1.0:
            raise HandleError(f"imaging: min solidity must be within 0-1, is {self.min_solidity}")
        if not 0 <= self.min_finger_area <= self.max_finger_area:
            raise HandleError(
                f"imaging: finger marker areas {self.min_finger_area}-{self.max_finger_area} px"
                " are not a range"
            )
        if not self.wrist_area_min <= self.max_wrist_area:
            raise HandleError(
                f"imaging: wrist radius {self.wrist_radius_px} px gives an area above max wrist area "
                f"{self.max_wrist_area} px"
            )

    @property
    def wrist_area_min(self) -> float:
        """Area of a blob of radius :attr:`wrist_radius_px`, pixels."""
        return math.pi * self.wrist_radius_px**2

    @property
    def influence_radius(self) -> int:
        """How far (pixels, Chebyshev) a raw pixel can affect the final masks.

        The medians reach ``passes * (size // 2)``, the closing ``2 * iterations * radius``.
        """
        median = self.median_passes * (self.median_size // 2)
        return median + 2 * self.closing_iterations * self.closing.radius
