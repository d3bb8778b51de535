"""Where one marker's centre lies in a region it shares with another marker's image.

Two markers of one colour whose images overlap are segmented as one region: the union
of their two discs, whose centroid lies between their centres (by their areas and the
lens both cover). Given where the other marker's centre is (from a view of it elsewhere)
and both discs' radii (each marker's sphere radius at its depth), the target marker's
centre is the point that makes the union's centroid the observed one:
:func:`target_centre` solves for it by fixed-point steps on the closed-form union
centroid (:func:`union_centroid`). The region's order in depth does not matter: the
nearer disc hides part of the farther, and what is seen is their union either way.
"""

from __future__ import annotations

import math

import numpy as np

STEPS = 12
"""Fixed-point steps of :func:`target_centre`: each removes most of the remaining error
(the union centroid moves with the target centre by its share of the area)."""


def lens(distance: float, radius_a: float, radius_b: float) -> tuple[float, float]:
    """Area (px^2) of the intersection of two discs ``distance`` apart, and its
    centroid's distance from disc a's centre towards disc b's (px)."""
    d, ra, rb = distance, radius_a, radius_b
    if d >= ra + rb:
        return 0.0, 0.0
    if d <= abs(ra - rb):  # one inside the other: the smaller disc
        return (math.pi * ra * ra, 0.0) if ra <= rb else (math.pi * rb * rb, d)
    chord = (d * d + ra * ra - rb * rb) / (2.0 * d)  # the common chord, from a's centre
    half_a = math.acos(max(-1.0, min(1.0, chord / ra)))
    half_b = math.acos(max(-1.0, min(1.0, (d - chord) / rb)))
    # the lens: disc a's segment beyond the chord and disc b's on a's side of it
    area_a = ra * ra * (half_a - math.sin(half_a) * math.cos(half_a))
    area_b = rb * rb * (half_b - math.sin(half_b) * math.cos(half_b))
    centre_a = 2.0 * ra**3 * math.sin(half_a) ** 3 / (3.0 * area_a) if area_a > 0 else chord
    centre_b = d - (2.0 * rb**3 * math.sin(half_b) ** 3 / (3.0 * area_b) if area_b > 0 else d - chord)
    area = area_a + area_b
    return area, (area_a * centre_a + area_b * centre_b) / area if area > 0 else chord


def union_centroid(
    centre_a: np.ndarray, radius_a: float, centre_b: np.ndarray, radius_b: float
) -> np.ndarray:
    """(2,) px, the centroid of the union of two discs (centres (2,) px, radii px)."""
    centre_a, centre_b = np.asarray(centre_a, dtype=np.float64), np.asarray(centre_b, dtype=np.float64)
    offset = centre_b - centre_a
    distance = float(np.hypot(*offset))
    area_a, area_b = math.pi * radius_a**2, math.pi * radius_b**2
    if distance == 0.0:
        return centre_a.copy()
    shared, along = lens(distance, radius_a, radius_b)
    union = area_a + area_b - shared
    shared_centre = centre_a + offset * (along / distance)
    return (area_a * centre_a + area_b * centre_b - shared * shared_centre) / union


def target_centre(
    observed: np.ndarray, target_radius: float, other_centre: np.ndarray, other_radius: float
) -> np.ndarray:
    """(2,) px: the centre of a disc of ``target_radius`` whose union with the disc of
    ``other_radius`` about ``other_centre`` (2,) px has its centroid at ``observed``
    (2,) px (the region's measured centroid)."""
    observed = np.asarray(observed, dtype=np.float64)
    other_centre = np.asarray(other_centre, dtype=np.float64)
    target_area, other_area = math.pi * target_radius**2, math.pi * other_radius**2
    # start: the centroid of two disjoint discs solved for the target's centre
    centre = observed + (observed - other_centre) * (other_area / target_area)
    for _ in range(STEPS):
        gap = observed - union_centroid(centre, target_radius, other_centre, other_radius)
        centre = centre + gap * ((target_area + other_area) / target_area)
    return centre
