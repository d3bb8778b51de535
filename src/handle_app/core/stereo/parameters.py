"""The stereo stage's tunable parameters."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from handle_app.core.errors import ProcessingError
from handle_app.core.stereo.assignment import AssignmentOptions

MIN_ROW_TOLERANCE_PX = 2.0
"""The smallest default row tolerance (px): centroid noise plus calibration error."""
ROW_TOLERANCE_PER_RMS = 10.0
"""The default row tolerance is this many times the pair's stereo RMS, if larger."""


class PairScheme(StrEnum):
    """Which camera pairs reconstruct (:mod:`~handle_app.core.stereo.reconstruct`)."""

    ALL_CAMERAS = "all-cameras"  # pairs (1, 2), (2, 3) and (1, 3); three-view points
    THESIS_PAIRS = "thesis-pairs"  # pairs (1, 2) and (2, 3), merged by thresholds (thesis 3.6)


@dataclass(frozen=True)
class StereoParameters:
    """How the stereo stage matches and merges (thesis 3.6, 5.2.6).

    Attributes:
        row_tolerance_px: largest row difference (rectified px) of a correspondence;
            None derives it per pair: ``max(2 px, 10 x the pair's stereo RMS)``.
        depth_range_mm: (near, far) rectified depth of the working volume, stated;
            candidate correspondences whose disparity puts them outside are refused.
            None derives each pair's from the rig
            (:mod:`~handle_app.core.stereo.working_volume`).
        scheme: which pairs reconstruct.
        three_view_tolerance_px: a three-camera point whose reprojection RMS exceeds
            this is not one marker; its best pair's point is kept instead.
        third_view_tolerance_px: a candidate 3D point that projects within this
            distance of a same-colour blob in the third camera is confirmed by it.
        third_view_margin_px: the third camera is only asked when the projection
            lies this far inside its image.
        min_visible_share: the least share of one marker's disc at a point's depth
            that a camera's blob must show to be a view of that marker (the image
            stage's least share of a marker, now at the depth the stereo stage knows:
            :mod:`~handle_app.core.stereo.partial_views`).
        assignment: costs of the assignment (``handle_app.core.stereo.assignment``).
        merge_thresholds_mm: per-axis (x, y, z) merge thresholds; None takes the
            rig's (calibration.xml's ``merge_thresholds``).
    """

    row_tolerance_px: float | None = None
    depth_range_mm: tuple[float, float] | None = None
    scheme: PairScheme = PairScheme.ALL_CAMERAS
    three_view_tolerance_px: float = 4.0
    third_view_tolerance_px: float = 8.0
    third_view_margin_px: float = 2.0
    min_visible_share: float = 1.0 / 3.0
    assignment: AssignmentOptions = field(default_factory=AssignmentOptions)
    merge_thresholds_mm: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.row_tolerance_px is not None and not self.row_tolerance_px > 0:
            raise ProcessingError(f"the row tolerance must be positive pixels, is {self.row_tolerance_px}")
        if self.depth_range_mm is not None and not 0 < self.depth_range_mm[0] < self.depth_range_mm[1]:
            raise ProcessingError(f"the depth range must be 0 < near < far mm, is {self.depth_range_mm}")
        if not self.three_view_tolerance_px > 0:
            raise ProcessingError(
                f"the three-view tolerance must be positive pixels, is {self.three_view_tolerance_px}"
            )
        if not self.third_view_tolerance_px > 0:
            raise ProcessingError(
                f"the third-view tolerance must be positive pixels, is {self.third_view_tolerance_px}"
            )
        if not 0.0 <= self.min_visible_share <= 1.0:
            raise ProcessingError(
                f"the least visible share of a marker must lie in 0-1, is {self.min_visible_share}"
            )
        if self.merge_thresholds_mm is not None and any(not t > 0 for t in self.merge_thresholds_mm):
            raise ProcessingError(f"merge thresholds {self.merge_thresholds_mm} must be positive millimetres")

    def row_tolerance(self, rms: float | None) -> float:
        """The row tolerance (px) for a pair of stereo RMS ``rms`` (px, where known)."""
        if self.row_tolerance_px is not None:
            return self.row_tolerance_px
        return max(MIN_ROW_TOLERANCE_PX, ROW_TOLERANCE_PER_RMS * (rms or 0.0))
