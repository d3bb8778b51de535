"""Touching markers of one colour: one region that is two or three discs, split into them.

Markers are spheres, so each shows as a disc; two or three wrist markers side by side
merge into one region in a camera that sees them edge-on. :func:`maybe_merged` tells
from a region's moments alone whether it could be more than one disc: a disc's second
moments about its centroid sum to ``A^2 / (2 pi)`` (``A`` its area); :func:`spread_ratio`
is the region's sum over that, 1 for a disc, 1.5 for two touching equal discs, 1.22
for three in a triangle. Discs that merged leave necks: the region's outline has a
concavity at least :data:`MIN_NECK_PX` deep (a whole marker hidden in part by
something else, a half moon, has none and is never split).

:func:`split_discs` then tries ``k = 2 .. max_discs`` discs: k-means on the region's
pixels gives each disc's pixels; a circle fitted (least squares, Kasa) to each part's
boundary pixels away from the necks, where the discs join, gives its centre and
radius. The ``k`` discs replace the region when their union covers it much better
than one disc does (intersection over union at least :data:`MIN_COVER` and
:data:`MIN_GAIN` above the single disc's) and every disc has a marker's size
(``radius_range``, from the camera's :class:`~handle_app.core.imaging.marker_sizes.MarkerSizes`).

Discs that overlap by much (a wrist marker half behind another, seen edge-on) defeat
k-means: its parts do not follow the discs. So the outline's arcs are fitted too
(:func:`_arc_discs`, unless k-means covers the region by :data:`CLEAN_COVER`), and the
split that covers the region best is taken: the circle
of a marker's size through the most outline pixels (circles through three outline
pixels a fixed share of the outline apart), then the same among the outline pixels
outside it, up to ``max_discs``. Each such disc must lie inside the region (a marker
in front shows whole; a partly hidden one shows its outline, and the union of the two
is the region), be borne by an arc of at least :data:`MIN_ARC_SHARE` of its
circumference, and the discs together must pass the same cover test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

SPREAD_TRIGGER = 1.12
"""A region whose :func:`spread_ratio` exceeds this may be several discs."""
FINE_SPREAD_TRIGGER = 1.04
"""The same for a region of at least :data:`FINE_SPREAD_AREA` pixels: two equal discs whose
centres lie 0.74 radii apart give 1.06, 0.7 radii apart with one 7 % smaller ~1.04."""
FINE_SPREAD_AREA = 300.0
"""From this area (a disc of ~10 px radius) one disc's spread stays within 1.01 of 1 (a
digital disc of 3 px radius reaches 1.06, so smaller regions keep :data:`SPREAD_TRIGGER`:
splitting every small finger marker would cost much and find nothing)."""
MIN_COVER = 0.8
"""The least intersection over union of the discs' union and the region."""
MIN_GAIN = 0.08
"""How much better than one disc the split must cover the region."""
NECK_RATIO = 0.75
"""Boundary pixels nearly as close to another part's centre as to their own (distance
ratio above this) lie on a neck and are left out of the circle fits."""
MIN_FIT_POINTS = 6
MIN_NECK_PX = 1.0
"""The least depth of a neck between two discs, pixels (the outline's pixel noise is less)."""
ARC_TOLERANCE_PX = 1.0
"""How far from a circle an outline pixel may lie to be on its arc."""
MIN_ARC_SHARE = 0.3
"""The least share of a fitted disc's circumference its arc of outline pixels must cover."""
MIN_INSIDE = 0.9
"""The least share of a fitted disc's area inside the region (a whole marker lies inside)."""
ARC_STEPS = (12, 8, 5)
"""Three outline pixels ``len / step`` apart along the outline span each circle tried."""
ARC_STARTS = 32
"""Starting pixels per step, evenly along the outline."""
CLEAN_COVER = 0.95
"""A k-means split covering the region this well is taken without fitting the arcs."""
KMEANS_PIXELS = 400
"""k-means runs on at most about this many of a region's pixels (evenly spread)."""
PAIR_AREA_TOLERANCE = 0.3
"""How far (a share) a region's area may be from the union of the two discs its moments
give (:func:`split_pair_by_moments`); a crescent or a sliver is far thinner than a disc."""


@dataclass(frozen=True)
class Disc:
    """One disc of a split region: centre (x, y) and radius, pixels, in the region's window."""

    x: float
    y: float
    radius: float


def spread_ratio(area: float, mu20: float, mu02: float) -> float:
    """``2 pi (mu20 + mu02) / area^2``: 1 for a disc (module doc)."""
    return 2.0 * math.pi * (mu20 + mu02) / (area * area) if area > 0 else 0.0


def maybe_merged(area: float, mu20: float, mu02: float, *, least_area: float) -> bool:
    """Whether a region of these moments could be two or more discs of at least
    ``least_area`` pixels each."""
    trigger = FINE_SPREAD_TRIGGER if area >= FINE_SPREAD_AREA else SPREAD_TRIGGER
    return area >= 2.0 * least_area and spread_ratio(area, mu20, mu02) > trigger


def _circle_fit(points: np.ndarray) -> tuple[float, float, float] | None:
    """Least-squares circle (x, y, r) through (N, 2) points (Kasa), None if degenerate."""
    if len(points) < MIN_FIT_POINTS:
        return None
    x, y = points[:, 0], points[:, 1]
    design = np.column_stack([x, y, np.ones(len(x))])
    solution, *_ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    cx, cy = solution[0] / 2.0, solution[1] / 2.0
    r2 = solution[2] + cx * cx + cy * cy
    if not r2 > 0:
        return None
    return float(cx), float(cy), math.sqrt(r2)


def _cover(region: np.ndarray, discs: list[Disc]) -> float:
    """Intersection over union of the (h, w) region and the union of ``discs``."""
    h, w = region.shape
    ys, xs = np.mgrid[0:h, 0:w]
    union = np.zeros((h, w), dtype=bool)
    for d in discs:
        union |= (xs - d.x) ** 2 + (ys - d.y) ** 2 <= d.radius * d.radius
    inside = region > 0
    both = int(np.count_nonzero(union & inside))
    either = int(np.count_nonzero(union | inside))
    return both / either if either else 0.0


def _circles_through(points: np.ndarray) -> np.ndarray:
    """(K, 3) circles (x, y, r) through the (K, 3, 2) point triples (nan where collinear)."""
    a, b, c = points[:, 0], points[:, 1], points[:, 2]
    sa, sb, sc = (a * a).sum(axis=1), (b * b).sum(axis=1), (c * c).sum(axis=1)
    d = 2.0 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]) + c[:, 0] * (a[:, 1] - b[:, 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
        y = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    return np.stack([x, y, np.hypot(a[:, 0] - x, a[:, 1] - y)], axis=1)


def _best_arc(outline: np.ndarray, radius_range: tuple[float, float]) -> tuple[Disc, np.ndarray] | None:
    """The circle of a marker's size through the most of the (M, 2) ``outline`` pixels (in
    outline order), refitted to them, and which pixels lie on it; None where none fits."""
    m = len(outline)
    triples = [
        (i, (i + m // step) % m, (i + 2 * (m // step)) % m)
        for step in ARC_STEPS
        if m // step >= 2
        for i in range(0, m, max(1, m // ARC_STARTS))
    ]
    if not triples:
        return None
    circles = _circles_through(outline[np.array(triples)])
    least, most = radius_range
    # outline pixels' centres lie half a pixel inside the edge
    sized = np.isfinite(circles).all(axis=1) & (circles[:, 2] + 0.5 >= least) & (circles[:, 2] + 0.5 <= most)
    circles = circles[sized]
    if not len(circles):
        return None
    distance = np.hypot(outline[None, :, 0] - circles[:, None, 0], outline[None, :, 1] - circles[:, None, 1])
    on_arc = np.abs(distance - circles[:, None, 2]) <= ARC_TOLERANCE_PX  # (K, M)
    best = on_arc[int(np.argmax(on_arc.sum(axis=1)))]
    fit = _circle_fit(outline[best])
    if fit is None:
        return None
    return Disc(fit[0], fit[1], fit[2] + 0.5), best


def _arc_discs(
    region: np.ndarray, outline: np.ndarray, radius_range: tuple[float, float], max_discs: int
) -> list[Disc] | None:
    """Two to ``max_discs`` discs fitted to the arcs of the region's ``outline`` (module
    doc), None where the outline is not such discs."""
    inside = region > 0
    h, w = region.shape
    ys, xs = np.mgrid[0:h, 0:w]
    discs: list[Disc] = []
    remaining = outline
    while len(discs) < max_discs and len(remaining) >= MIN_FIT_POINTS:
        found = _best_arc(remaining, radius_range)
        if found is None:
            break
        disc, on_arc = found
        if np.count_nonzero(on_arc) < MIN_ARC_SHARE * 2.0 * math.pi * disc.radius:
            break
        area = (xs - disc.x) ** 2 + (ys - disc.y) ** 2 <= disc.radius * disc.radius
        if np.count_nonzero(area & inside) < MIN_INSIDE * np.count_nonzero(area):
            return None  # not a whole disc: part of one partly hidden
        discs.append(disc)
        outside = (
            np.hypot(remaining[:, 0] - disc.x, remaining[:, 1] - disc.y) > disc.radius + ARC_TOLERANCE_PX
        )
        remaining = remaining[outside]
    return discs if len(discs) >= 2 else None


def _split(region: np.ndarray, pixels: np.ndarray, boundary: np.ndarray, k: int) -> list[Disc] | None:
    """``k`` discs of the region (module doc), None where a part gives no circle."""
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_MAX_ITER, 20, 0.01)
    cv2.setRNGSeed(k)  # k-means++ seeding: the same split every run
    stride = max(1, len(pixels) // KMEANS_PIXELS)  # every stride-th pixel: the same parts, far cheaper
    _, _, centres = cv2.kmeans(pixels[::stride], k, None, criteria, 3, cv2.KMEANS_PP_CENTERS)
    centres = centres.astype(np.float64)  # (k, 2)
    distance = np.linalg.norm(boundary[:, None, :] - centres[None, :, :], axis=2)  # (M, k)
    order = np.argsort(distance, axis=1)
    own = order[:, 0]
    nearest = np.take_along_axis(distance, order[:, :2], axis=1)
    away_from_necks = nearest[:, 0] <= NECK_RATIO * nearest[:, 1]
    discs = []
    for part in range(k):
        fit = _circle_fit(boundary[(own == part) & away_from_necks])
        if fit is None:
            return None
        # boundary pixels' centres lie half a pixel inside the edge
        discs.append(Disc(fit[0], fit[1], fit[2] + 0.5))
    return discs


def split_discs(
    region: np.ndarray, *, radius_range: tuple[float, float], max_discs: int = 3
) -> list[Disc] | None:
    """The discs a merged region is made of (module doc), or None where it is one disc.

    Args:
        region: (h, w) uint8, nonzero inside the filled region, with an empty border.
        radius_range: (least, most) radius of one marker in this camera, pixels.
        max_discs: try up to this many discs.
    """
    found = cv2.findNonZero(region)
    if found is None:
        return None
    pixels = found.reshape(-1, 2).astype(np.float32)
    contours, _ = cv2.findContours(region, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    contour = max(contours, key=len)
    if len(contour) < 4:
        return None
    try:
        defects = cv2.convexityDefects(contour, cv2.convexHull(contour, returnPoints=False))
    except cv2.error:
        # a self-touching contour (a one-pixel neck or hole) has a hull whose indices
        # are not monotonous: a region the split cannot analyse stays one region
        return None
    depths = np.zeros(0) if defects is None else np.asarray(defects).reshape(-1, 4)[:, 3] / 256.0
    if not np.any(depths >= MIN_NECK_PX):
        return None  # convex: one disc, maybe partly hidden
    boundary = contour.reshape(-1, 2).astype(np.float64)
    area = float(len(pixels))
    centre = pixels.mean(axis=0)
    single = _cover(region, [Disc(float(centre[0]), float(centre[1]), math.sqrt(area / math.pi))])
    least, most = radius_range
    best: tuple[float, list[Disc]] | None = None
    for k in range(2, max_discs + 1):
        if area < k * math.pi * least * least * 0.5 or len(pixels) < 3 * k:
            break
        discs = _split(region, pixels, boundary, k)
        if discs is None or not all(least <= d.radius <= most for d in discs):
            continue
        separated = all(
            math.hypot(a.x - b.x, a.y - b.y) >= 0.5 * (a.radius + b.radius)
            for n, a in enumerate(discs)
            for b in discs[n + 1 :]
        )
        if not separated:
            continue
        cover = _cover(region, discs)
        if cover >= MIN_COVER and cover >= single + MIN_GAIN and (best is None or cover > best[0] + 0.02):
            best = (cover, discs)
    arcs = (
        None
        if best is not None and best[0] >= CLEAN_COVER
        else _arc_discs(region, boundary, radius_range, max_discs)
    )
    if arcs is not None:
        cover = _cover(region, arcs)
        if cover >= MIN_COVER and cover >= single + MIN_GAIN and (best is None or cover >= best[0]):
            best = (cover, arcs)
    return best[1] if best is not None else None


def _union_area(radius: float, distance: float) -> float:
    """Area of the union of two discs of ``radius`` whose centres lie ``distance`` apart."""
    if distance >= 2.0 * radius:
        return 2.0 * math.pi * radius * radius
    half = distance / 2.0
    lens = 2.0 * radius * radius * math.acos(half / radius) - 2.0 * half * math.sqrt(
        radius * radius - half * half
    )
    return 2.0 * math.pi * radius * radius - lens


def split_pair_by_moments(
    area: float,
    centroid: tuple[float, float],
    mu20: float,
    mu02: float,
    mu11: float,
    *,
    radius_range: tuple[float, float],
) -> list[Disc] | None:
    """Two equal discs whose union has these moments, or None where the region is not such a pair.

    For markers a few pixels across the outline has no neck to find (:func:`split_discs`
    needs one); the moments alone still tell two touching discs: across the pair's axis the
    second moment per area is one disc's, ``r^2 / 4``, along it ``r^2 / 4 + (d / 2)^2``
    (``d`` the centres' distance). The pair is taken where that ``r`` is a marker's radius
    in this camera (``radius_range``, pixels), the discs are apart (``d >= r``) and the
    region's area is the union's of two such discs (within :data:`PAIR_AREA_TOLERANCE`).
    Centres and radii are in the coordinates of ``centroid``.
    """
    if area <= 0:
        return None
    trace = mu20 + mu02
    root = math.sqrt((mu20 - mu02) ** 2 + 4.0 * mu11 * mu11)
    along, across = (trace + root) / (2.0 * area), (trace - root) / (2.0 * area)
    if not across > 0:
        return None
    radius = 2.0 * math.sqrt(across)
    distance = 2.0 * math.sqrt(max(along - across, 0.0))
    least, most = radius_range
    if not (least <= radius <= most and distance >= radius):
        return None
    union = _union_area(radius, distance)
    if abs(area - union) > PAIR_AREA_TOLERANCE * union:
        return None
    angle = 0.5 * math.atan2(2.0 * mu11, mu20 - mu02)  # the major axis
    dx, dy = 0.5 * distance * math.cos(angle), 0.5 * distance * math.sin(angle)
    cx, cy = centroid
    return [Disc(cx - dx, cy - dy, radius), Disc(cx + dx, cy + dy, radius)]
