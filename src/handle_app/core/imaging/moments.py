"""Shape analysis by moments (thesis 2.5.2): area, centroid and eccentricity of a region.

A region's pixels are taken as unit squares centred on integer coordinates (x right,
y down). The raw central moments of their centres, ``mu_pq`` (eq. 2.13), miss each
square's own spread, ``m00 / 12`` in ``mu20`` and ``mu02``; it is added back so a
small disc measures as round as the disc it samples (a 3 px disc otherwise looks
elongated by its pixel grid). Eccentricity is thesis eq. 2.16, the ratio of the
larger to the smaller eigenvalue of the second-moment matrix: 1 for a disc,
``(a / b)^2`` for an ellipse of semi-axes ``a >= b``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

PIXEL_SPREAD = 1.0 / 12.0
"""Second moment of a unit square about its centre, per axis."""


@dataclass(frozen=True)
class RegionMoments:
    """Moments of one region.

    Attributes:
        area: pixel count (``m00`` of the binary region).
        centroid: (x, y) pixels (eq. 2.14, 2.15; weighted where weights were given).
        mu20, mu02, mu11: central second moments of the binary region, with the pixel
            spread added (module doc), pixels^2 * pixels.
        eccentricity: thesis eq. 2.16 of them (inf for a degenerate, line-like region),
            computed on construction (the image stage asks for every region's; a
            ``functools.cached_property`` takes a lock on its first use, several times the
            cost).
    """

    area: float
    centroid: tuple[float, float]
    mu20: float
    mu02: float
    mu11: float
    eccentricity: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "eccentricity", eccentricity(self.mu20, self.mu02, self.mu11))

    @property
    def equivalent_radius(self) -> float:
        """Radius of the disc of the same area, pixels."""
        return math.sqrt(self.area / math.pi)


def eccentricity(mu20: float, mu02: float, mu11: float) -> float:
    """Thesis eq. 2.16: ``(mu20 + mu02 + s) / (mu20 + mu02 - s)``, ``s = sqrt((mu20 - mu02)^2 + 4 mu11^2)``.

    Returns inf where the denominator is not positive (all mass on a line or a point).
    """
    trace = mu20 + mu02
    root = math.sqrt((mu20 - mu02) ** 2 + 4.0 * mu11 * mu11)
    smaller = trace - root
    if not smaller > 1e-12 * max(trace, 1e-300):
        return math.inf
    return (trace + root) / smaller


def region_moments(
    mask: np.ndarray, *, origin: tuple[int, int] = (0, 0), weights: np.ndarray | None = None
) -> RegionMoments:
    """Moments of the nonzero pixels of ``mask`` (h, w) uint8.

    Args:
        mask: the region, nonzero inside; must not be empty.
        origin: (x, y) of ``mask[0, 0]`` in the image, added to the centroid.
        weights: optional (h, w) array: the centroid becomes the weights' centroid over
            the region; area and second moments stay the binary region's.
    """
    binary = cv2.moments(mask, binaryImage=True)
    m00 = binary["m00"]
    if m00 <= 0:
        raise ValueError("region_moments: the mask is empty")
    cx, cy = binary["m10"] / m00, binary["m01"] / m00
    if weights is not None:
        weighted = cv2.moments(np.where(mask > 0, weights, 0).astype(np.float32), binaryImage=False)
        if weighted["m00"] > 0:
            cx, cy = weighted["m10"] / weighted["m00"], weighted["m01"] / weighted["m00"]
    return RegionMoments(
        area=float(m00),
        centroid=(origin[0] + cx, origin[1] + cy),
        mu20=float(binary["mu20"] + PIXEL_SPREAD * m00),
        mu02=float(binary["mu02"] + PIXEL_SPREAD * m00),
        mu11=float(binary["mu11"]),
    )
