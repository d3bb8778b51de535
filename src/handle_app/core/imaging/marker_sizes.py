"""How big one camera's markers can look: from its K, the marker diameters and its depth range.

A sphere of radius ``R`` at depth ``Z`` projects to a disc of radius about ``f R / Z``
pixels (``f`` the camera's focal length in pixels, the mean of K's ``fx`` and ``fy``).
Over the camera's depth range ``near``-``far`` (the rig's working volume,
:mod:`~handle_app.core.stereo.working_volume`) a marker of kind ``k`` shows an area of

    least = min_visible_share * pi (f R_k / far)^2     (far, partly hidden or shaded)
    most  = area_tolerance * pi (f R_k / near)^2       (near, blur and threshold spread)

pixels (``ImagingParameters.min_visible_share``, ``area_tolerance``). A region of the
wrist colour whose area only one kind's range holds is that kind; where both ranges
hold it (over a wide depth range they overlap: a near thumb marker looks as big as a
far wrist marker) the image cannot tell, the blob is :attr:`MarkerKind.UNDECIDED`,
and the stereo stage decides by its size at its triangulated depth
(:func:`kind_scores`).

Nothing here is a fact of one rig: every number comes from the session (the
calibration's K, hand_dimensions.xml's ``<markers>``) and the image stage's tolerances.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from handle_app.core.errors import ProcessingError
from handle_app.core.imaging.blobs import MarkerKind


@dataclass(frozen=True)
class MarkerSizes:
    """One camera's marker sizes.

    Attributes:
        focal_px: the camera's focal length, pixels (mean of ``fx`` and ``fy``).
        finger_radius_mm, wrist_radius_mm: the markers' sphere radii.
        depth_range_mm: (near, far) depth of the working volume along the camera's axis.
        min_visible_share: least share of a marker's far area that can be found.
        area_tolerance: largest area as a multiple of the marker's near area.
    """

    focal_px: float
    finger_radius_mm: float
    wrist_radius_mm: float
    depth_range_mm: tuple[float, float]
    min_visible_share: float = 1.0 / 3.0
    area_tolerance: float = 1.5

    def __post_init__(self) -> None:
        near, far = self.depth_range_mm
        if not (self.focal_px > 0 and 0 < near < far and 0 < self.finger_radius_mm < self.wrist_radius_mm):
            raise ProcessingError(
                f"marker sizes: focal {self.focal_px} px, depths {self.depth_range_mm} mm, marker radii "
                f"{self.finger_radius_mm}/{self.wrist_radius_mm} mm are not usable (hand_dimensions.xml "
                "<markers>: the wrist marker must be the larger; the calibration's K)"
            )

    @classmethod
    def of_camera(
        cls,
        K: np.ndarray,
        depth_range_mm: tuple[float, float],
        *,
        finger_diameter_mm: float,
        wrist_diameter_mm: float,
        min_visible_share: float = 1.0 / 3.0,
        area_tolerance: float = 1.5,
    ) -> MarkerSizes:
        """The sizes of a camera of (3, 3) ``K`` (module doc)."""
        focal = 0.5 * (float(K[0, 0]) + float(K[1, 1]))
        return cls(
            focal,
            finger_diameter_mm / 2.0,
            wrist_diameter_mm / 2.0,
            (float(depth_range_mm[0]), float(depth_range_mm[1])),
            min_visible_share,
            area_tolerance,
        )

    def radius_mm(self, kind: MarkerKind) -> float:
        """The sphere radius of ``kind`` (finger or wrist)."""
        return self.wrist_radius_mm if kind is MarkerKind.WRIST else self.finger_radius_mm

    def radius_px(self, kind: MarkerKind, depth_mm: float | np.ndarray) -> float | np.ndarray:
        """Image radius (px) of a ``kind`` marker at ``depth_mm`` (``f R / Z``)."""
        return self.focal_px * self.radius_mm(kind) / depth_mm

    def area_range(self, kind: MarkerKind) -> tuple[float, float]:
        """(least, most) area in pixels of a ``kind`` marker (module doc)."""
        return self._area_ranges[MarkerKind.WRIST if kind is MarkerKind.WRIST else MarkerKind.FINGER]

    @functools.cached_property
    def _area_ranges(self) -> dict[MarkerKind, tuple[float, float]]:
        """:meth:`area_range` of a finger and a wrist marker (the image stage asks for every region)."""
        near, far = self.depth_range_mm
        ranges = {}
        for kind in (MarkerKind.FINGER, MarkerKind.WRIST):
            r_far = self.focal_px * self.radius_mm(kind) / far
            r_near = self.focal_px * self.radius_mm(kind) / near
            least = self.min_visible_share * math.pi * r_far**2
            ranges[kind] = (least, self.area_tolerance * math.pi * r_near**2)
        return ranges

    def kinds_of_area(self, area: float, *, wrist_color: bool) -> list[MarkerKind]:
        """The kinds a region of ``area`` pixels can be (none: too small or too big)."""
        ranges = self._area_ranges
        kinds = (MarkerKind.FINGER, MarkerKind.WRIST) if wrist_color else (MarkerKind.FINGER,)
        return [k for k in kinds if ranges[k][0] <= area <= ranges[k][1]]


def kind_scores(
    radius_px: np.ndarray, depth_mm: np.ndarray, focal_px: np.ndarray, radii_mm: tuple[float, float]
) -> np.ndarray:
    """Where each blob's size lies between a finger and a wrist marker at its depth.

    Args:
        radius_px: (N,) equivalent radii ``sqrt(area / pi)`` of the blobs.
        depth_mm: (N,) depth of the triangulated point in each blob's camera.
        focal_px: (N,) the camera's focal length.
        radii_mm: (finger, wrist) sphere radii.

    Returns:
        (N,) ``log(r / r_finger) / log(r_wrist / r_finger)``: 0 for exactly a finger
        marker's size at that depth, 1 for a wrist marker's; above 0.5 is nearer the
        wrist's (on the log scale: the sizes differ by a ratio, not a difference).
    """
    finger, wrist = radii_mm
    expected = focal_px * finger / np.maximum(depth_mm, 1e-6)
    ratio = np.maximum(radius_px, 1e-6) / expected
    return np.log(ratio) / math.log(wrist / finger)
