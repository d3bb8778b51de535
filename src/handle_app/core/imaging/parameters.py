"""The image stage's settings (thesis 2.2.1, 2.4.3, 2.5.2, 5.2.6).

These are the image processing's own tolerances; the sizes markers can have in one
camera's images come from the session (:mod:`~handle_app.core.imaging.marker_sizes`:
the camera's K, the marker diameters of hand_dimensions.xml and the rig's working
volume), never from a fixed focal length or depth range.

- ``min_area`` (4 px) is the noise floor: after two 3 x 3 medians a region of fewer
  pixels is noise or an unusable sliver, whatever the camera. Where the image's markers are
  so small that the medians wear them away and it is segmented without them
  (:data:`~handle_app.core.imaging.segmentation.SMALLEST_FILTERED_RADIUS`), the floor is
  ``min_area_unfiltered`` (3 px).
- A marker may show as little as ``min_visible_share`` (a third) of its area at the
  far end of the depth range (partly hidden, its dark edge below the value threshold)
  and as much as ``area_tolerance`` (1.5) times its area at the near end (blur and
  threshold spread).
- Two or three touching markers of one colour merge into one region; where a region
  is more than one disc (:mod:`~handle_app.core.imaging.disc_split`), it is split into
  the discs that explain it when each has a marker's size.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from handle_app.core.errors import HandleError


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
        min_area: the noise floor: smaller regions are rejected as too small, pixels.
        min_area_unfiltered: the noise floor without medians (``median_passes`` 0, as where
            markers so small that the medians wear them away are segmented without them,
            ``scale_filters``; a disc split off a merged region keeps ``min_area``): three pixels is the
            least region with an extent in both axes (one or two are a point or a segment,
            what noise and JPEG ringing leave); at 640x480 and 1000 mm a marker's core above
            the thresholds is often just that.
        min_visible_share, area_tolerance: the least share of a marker's far area that
            is still a marker, and the most as a multiple of its near area.
        split_merged: split regions of touching same-colour markers into their discs.
        max_merged: the most markers one region is split into.
        centroid: how centroids are computed (coverage-weighted: the most accurate on
            the synthetic rig, see :mod:`~handle_app.core.imaging.segmentation`).
        scale_filters: where the image's finger markers are smaller than the filters'
            reach, segment it again with the medians and the closing reduced to their
            radius (:func:`~handle_app.core.imaging.segmentation.detect_markers`).
    """

    median_passes: int = 2
    median_size: int = 3
    closing: ClosingElement = ClosingElement.ELLIPSE_5
    closing_iterations: int = 1
    max_eccentricity: float = 3.0
    min_solidity: float = 0.8
    min_area: float = 4.0
    min_area_unfiltered: float = 3.0
    min_visible_share: float = 1.0 / 3.0
    area_tolerance: float = 1.5
    split_merged: bool = True
    max_merged: int = 3
    centroid: CentroidMethod = CentroidMethod.COVERAGE_WEIGHTED
    scale_filters: bool = True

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
        if not self.min_area >= 0:
            raise HandleError(f"imaging: min area must not be negative, is {self.min_area}")
        if not 0 <= self.min_area_unfiltered <= self.min_area:
            raise HandleError(
                f"imaging: min area unfiltered must be within 0 and min area ({self.min_area}), "
                f"is {self.min_area_unfiltered}"
            )
        if not 0.0 < self.min_visible_share <= 1.0:
            raise HandleError(f"imaging: min visible share must be within 0-1, is {self.min_visible_share}")
        if not self.area_tolerance >= 1.0:
            raise HandleError(f"imaging: area tolerance must be at least 1, is {self.area_tolerance}")
        if not 1 <= self.max_merged <= 4:
            raise HandleError(f"imaging: max merged must be 1-4 markers, is {self.max_merged}")

    @property
    def influence_radius(self) -> int:
        """How far (pixels, Chebyshev) a raw pixel can affect the final masks.

        The medians reach ``passes * (size // 2)``, the closing ``2 * iterations * radius``.
        """
        median = self.median_passes * (self.median_size // 2)
        return median + 2 * self.closing_iterations * self.closing.radius
