"""Find the markers in one camera image (thesis 2.2-2.5, 5.2.6).

Per image: two passes of a 3 x 3 median filter (per BGR channel, as OpenCV does), the
conversion to HSV (OpenCV's 0-180 hue), per colour the union of its lower/upper
threshold pairs (:mod:`~handle_app.core.imaging.thresholding`), one morphological
closing, the outer contours (``cv2.findContours`` ``RETR_EXTERNAL``, Suzuki and Abe),
and for each the moments of the region inside it (holes filled,
:mod:`~handle_app.core.imaging.moments`). Regions smaller than a finger marker, more
eccentric than ``max_eccentricity`` (thesis: 3), hollow (less than ``min_solidity`` of
the filled region in the mask: a ring) or bigger than their kind allows are rejected
with the reason; this removes the red slivers and rings on an orange marker's
perimeter (thesis 5.2.6). How big a marker can be comes from the camera's
:class:`~handle_app.core.imaging.marker_sizes.MarkerSizes` (its K, the marker
diameters and its depth range); blobs of the wrist colour are wrist or thumb markers
where their size says so, else undecided (the stereo stage decides at their depth).
A region of touching same-colour markers is split into its discs
(:mod:`~handle_app.core.imaging.disc_split`).

The image's own finger markers (the median area of those found, at least
:data:`MIN_REFERENCE_MARKERS`) give the size one marker has in this image: where it is
less than the filters reach, the image is segmented again with lighter filters
(``scale_filters``); where they are so small that a median pass wears some of them away
(:data:`SMALLEST_FILTERED_RADIUS`; or where too few are found to tell and the camera's depth
range allows such markers), it is segmented without the medians, and that is used where its
markers are that small (the noise floor ``min_area_unfiltered`` still refuses specks); an
elongated region of two such markers' area whose moments fit two touching discs is split into them;
a solid elongated region of a third to one marker's area is a partly hidden or shaded
marker (a crescent; of the wrist colour, a thumb marker) and is used, unless it lies inside
a marker of another colour (a sliver on its rim).

All of this runs only inside regions of interest (:mod:`~handle_app.core.imaging.roi`),
which gives exactly the full-image result at a fraction of the time.

Centroids (``ImagingParameters.centroid``). The binary region's centroid (thesis eq.
2.14, 2.15) is pulled towards the light: the markers' shaded side loses more edge
pixels below the value threshold. The default, ``COVERAGE_WEIGHTED``, weighs every
pixel of the region and of a one-pixel ring around it by its estimated coverage
(:mod:`~handle_app.core.imaging.coverage`: the pixel's linear light projected on the
colour's hue, so a grey, checked or black background and the glove count for nothing),
so edge pixels count in proportion to how much marker they show. On the synthetic rig
(tip-to-tip, noise 2, JPEG 90, markers at least 95 % visible) the median error against
the projected centres is about 0.15 px for it, 0.23 px for the binary centroid and
0.26 px for the plain value-weighted one, on a grey or checked wall 0.2, 0.28 and
0.27 px; it costs ~1-2 ms more per image (``benchmarks/bench_imaging.py`` prints all
three).
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, replace
from enum import StrEnum

import cv2
import numpy as np

from handle_app.core.errors import HandleError, ImageError
from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind, RejectedRegion
from handle_app.core.imaging.coverage import CoverageImage, coverage_weights
from handle_app.core.imaging.disc_split import Disc, maybe_merged, split_discs, split_pair_by_moments
from handle_app.core.imaging.marker_sizes import MarkerSizes
from handle_app.core.imaging.mask_mosaic import MaskWindow, mask_mosaic
from handle_app.core.imaging.moments import RegionMoments, eccentricity, region_moments
from handle_app.core.imaging.parameters import (
    CentroidMethod,
    ClosingElement,
    ImagingParameters,
)
from handle_app.core.imaging.region_table import region_table
from handle_app.core.imaging.roi import Box, regions_of_interest
from handle_app.core.imaging.thresholding import ColorMatcher, HsvPlanes, color_matchers
from handle_app.core.session.color_thresholds import ColorThresholds

__all__ = [
    "DEFAULT_PARAMETERS",
    "ImagingParameters",
    "RejectionReason",
    "detect_markers",
    "init_worker_process",
]

DEFAULT_PARAMETERS = ImagingParameters()


class RejectionReason(StrEnum):
    """Why a region was not taken for a marker (``RejectedRegion.reason``)."""

    TOO_SMALL = "too small"
    TOO_ECCENTRIC = "too eccentric"
    TOO_BIG = "too big"
    HOLLOW = "hollow"  # a ring: mostly hole inside its outer contour (red around an orange marker)


def init_worker_process() -> None:
    """Call once in each worker process: one OpenCV thread per process (the processes share the cores)."""
    cv2.setNumThreads(1)


def _kernel(element: ClosingElement) -> np.ndarray:
    if element is ClosingElement.ELLIPSE_5:
        return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    return cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


MIN_REFERENCE_MARKERS = 3
"""The least number of finger markers found in an image for their median area to tell
two touching markers (a region of twice that area) from one partly hidden marker."""
SMALLEST_FILTERED_RADIUS = 2.0
"""The least radius of the image's finger markers, in median half-widths, that a median pass
leaves whole: a pass keeps a pixel where most of its aperture is marker, so a marker of less
than two half-widths in radius (at 640x480 and 880-1000 mm: 3-10 px) can be worn down to a
speck the noise floor refuses (thumb and finger tips at 640x480 and 880 mm). Where the
image's markers are smaller and some region was refused, the image is segmented without the
medians; the noise floor ``min_area_unfiltered`` then keeps specks out (on the independent
rig at 880 mm this also gave better centroids than adding its markers to the filtered
image's: 3D median 0.72 against 0.75 mm)."""
MARKER_SIZE_SPREAD = 1.33
"""How much larger or smaller than the image's median one finger marker may be (its depth
differs from the others')."""


@dataclass(slots=True)
class _Region:  # not frozen: a frozen dataclass's __init__ costs several times as much (one per region)
    color: str
    moments: RegionMoments
    solidity: float  # the mask's share of the filled region (1: no holes)
    pair: list[Disc] | None = None  # two touching discs its moments fit (image coordinates)


@dataclass(frozen=True)
class _SplitLimits:
    """One colour's marker sizes in one camera, for splitting merged regions
    (:mod:`~handle_app.core.imaging.disc_split`): the least area of one marker and its
    (least, most) radius, pixels."""

    least_area: float
    radius_range: tuple[float, float]


def _split_limits(
    thresholds: ColorThresholds, sizes: MarkerSizes | None, parameters: ImagingParameters
) -> dict[str, _SplitLimits | None]:
    """Colour -> its :class:`_SplitLimits` (None: merged regions are not split)."""
    limits: dict[str, _SplitLimits | None] = {}
    for color in thresholds.colors:
        if not parameters.split_merged or parameters.max_merged < 2:
            limits[color.name] = None
            continue
        if sizes is None:
            least, most = parameters.min_area, math.inf
        else:
            kinds = [MarkerKind.FINGER, MarkerKind.WRIST] if color.wrist else [MarkerKind.FINGER]
            ranges = [sizes.area_range(kind) for kind in kinds]
            least, most = min(r[0] for r in ranges), max(r[1] for r in ranges)
        least = max(least, parameters.min_area)
        limits[color.name] = _SplitLimits(least, (math.sqrt(least / math.pi), math.sqrt(most / math.pi)))
    return limits


def _disc_regions(
    region: np.ndarray,
    *,
    corner: tuple[float, float],
    color: str,
    solidity: float,
    limits: _SplitLimits,
    max_discs: int,
) -> list[_Region] | None:
    """The discs of a merged region as regions (None: it is one disc).

    ``region``: (h, w) uint8 filled region with a border of one empty pixel, its
    ``[0, 0]`` at ``corner`` (x, y) in the image.
    """
    discs = split_discs(region, radius_range=limits.radius_range, max_discs=max_discs)
    if discs is None:
        return None
    return _regions_of_discs(discs, corner=corner, color=color, solidity=solidity)


def _regions_of_discs(
    discs: list[Disc], *, corner: tuple[float, float], color: str, solidity: float
) -> list[_Region]:
    """Discs (centres relative to ``corner`` (x, y) in the image) as regions of their own."""
    regions = []
    for disc in discs:
        area = math.pi * disc.radius**2
        second = area * disc.radius**2 / 4.0  # a disc's central second moment per axis
        moments = RegionMoments(
            area=area, centroid=(corner[0] + disc.x, corner[1] + disc.y), mu20=second, mu02=second, mu11=0.0
        )
        regions.append(_Region(color, moments, solidity))
    return regions


def _coverage_centroid(region: np.ndarray, signal: np.ndarray) -> tuple[float, float] | None:
    """Coverage-weighted centroid (x, y) of ``region``, relative to its window.

    Args:
        region: (h, w) uint8, the filled region with a border of one empty pixel.
        signal: (h, w) float32, the region's colour's coverage signal over the same window
            (:func:`~handle_app.core.imaging.coverage.coverage_signal`).

    Each pixel of the region and of the one-pixel ring around it weighs its estimated
    coverage by the marker (:func:`~handle_app.core.imaging.coverage.coverage_weights`).
    """
    m = cv2.moments(coverage_weights(signal, region))
    if m["m00"] <= 0:
        return None
    return (m["m10"] / m["m00"], m["m01"] / m["m00"])


def _regions_in_mask(
    mask: np.ndarray,
    *,
    unclosed: np.ndarray,
    color: str,
    origin: tuple[int, int],
    value: np.ndarray,
    padded_signal: np.ndarray | None,
    parameters: ImagingParameters,
    split_fused: bool = True,
    limits: _SplitLimits | None = None,
) -> list[_Region]:
    """Regions inside the outer contours of the (h, w) uint8 ``mask``; ``origin`` (x, y) of mask[0, 0].

    ``padded_signal``: (h + 2, w + 2) float32, the colour's coverage signal over the mask
    and a border of one pixel (None: no coverage-weighted centroids).

    A region too eccentric whose unclosed mask ``unclosed`` falls apart into several
    pieces (markers the closing fused) is replaced by those pieces; a region that is
    several touching discs (``limits``: the colour's marker sizes) by those discs.
    """
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    weighted = parameters.centroid is CentroidMethod.VALUE_WEIGHTED
    regions = []
    for contour in contours:
        x, y, w, h = cv2.boundingRect(contour)
        # the filled region with a border of one empty pixel (the coverage centroid's
        # window), drawn in place: ``local`` is its inside, (h, w)
        region = np.zeros((h + 2, w + 2), dtype=np.uint8)
        cv2.drawContours(region, [contour], -1, 1, thickness=cv2.FILLED, offset=(1 - x, 1 - y))
        local = region[1:-1, 1:-1]
        local_weights = value[y : y + h, x : x + w] if weighted else None
        moments = region_moments(local, origin=(origin[0] + x, origin[1] + y), weights=local_weights)
        if split_fused and moments.eccentricity > parameters.max_eccentricity and mask is not unclosed:
            pieces = cv2.bitwise_and(
                unclosed[y : y + h, x : x + w], unclosed[y : y + h, x : x + w], mask=local
            )
            count = len(cv2.findContours(pieces, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0])
            if count > 1:
                padded = np.zeros_like(mask)
                padded[y : y + h, x : x + w] = pieces
                regions.extend(
                    _regions_in_mask(
                        padded,
                        unclosed=padded,
                        color=color,
                        origin=origin,
                        value=value,
                        padded_signal=padded_signal,
                        parameters=parameters,
                        split_fused=False,
                        limits=limits,
                    )
                )
                continue
        window = unclosed[y : y + h, x : x + w]
        inside = cv2.countNonZero(cv2.bitwise_and(window, window, mask=local))
        if limits is not None and maybe_merged(
            moments.area, moments.mu20, moments.mu02, least_area=limits.least_area
        ):
            discs = _disc_regions(
                region,
                corner=(origin[0] + x - 1, origin[1] + y - 1),
                color=color,
                solidity=inside / moments.area,
                limits=limits,
                max_discs=parameters.max_merged,
            )
            if discs is not None:
                regions.extend(discs)
                continue
        if limits is not None and moments.eccentricity > parameters.max_eccentricity:
            # too small for a neck: two touching markers told by their moments alone
            pair = split_pair_by_moments(
                moments.area,
                moments.centroid,
                moments.mu20,
                moments.mu02,
                moments.mu11,
                radius_range=limits.radius_range,
            )
            if pair is not None:  # taken or refused by _classify, against this image's markers
                regions.append(_Region(color, moments, inside / moments.area, pair=pair))
                continue
        if padded_signal is not None:
            centre = _coverage_centroid(region, padded_signal[y : y + h + 2, x : x + w + 2])
            if centre is not None:
                moments = replace(
                    moments, centroid=(origin[0] + x - 1 + centre[0], origin[1] + y - 1 + centre[1])
                )
        regions.append(_Region(color, moments, inside / moments.area))
    return regions


def _measured_regions(
    windows: list[MaskWindow],
    *,
    names: list[str],
    origin: tuple[int, int],
    value: np.ndarray,
    coverage: CoverageImage | None,
    parameters: ImagingParameters,
    limits: list[_SplitLimits | None],
) -> list[_Region]:
    """The regions :func:`_regions_in_mask` finds in each window's mask (``names[window.key]`` its
    colour, ``limits[window.key]`` its sizes for splitting), measured all at once
    (:mod:`.mask_mosaic`, :mod:`.region_table`). ``coverage``: the region of interest's
    coverage image (None: no coverage-weighted centroids).

    A region too eccentric after the closing (maybe fused markers), one that may be
    several touching discs, or one whose coverage ring may touch another region, is
    measured alone by :func:`_regions_in_mask`.
    """
    weighted = parameters.centroid is CentroidMethod.VALUE_WEIGHTED
    mosaic = mask_mosaic(windows, value if weighted else None, coverage)
    if mosaic is None:
        return []
    table = region_table(
        mosaic.closed, unclosed=mosaic.unclosed, value_weights=mosaic.value, coverage=mosaic.coverage
    )
    closed = parameters.closing_iterations > 0
    by_key = {w.key: w for w in windows}
    regions: list[_Region] = []
    rows = zip(
        table.bbox.tolist(),
        table.area.tolist(),
        table.centroid.tolist(),
        table.mu20.tolist(),
        table.mu02.tolist(),
        table.mu11.tolist(),
        table.inside.tolist(),
        table.shared.tolist(),
        strict=True,
    )
    for k, ((x, y, w, h), area, (cx, cy), mu20, mu02, mu11, inside, shared) in enumerate(rows):
        tile = mosaic.tile_at(x)
        limit = limits[tile.key]
        merged = limit is not None and maybe_merged(area, mu20, mu02, least_area=limit.least_area)
        if shared or merged or (closed and eccentricity(mu20, mu02, mu11) > parameters.max_eccentricity):
            # alone, in a crop of the window around it (its bounding box grown by one)
            window = by_key[tile.key]
            bx, by = (int(v) for v in tile.to_mask(x, y))
            wh, ww = window.closed.shape[:2]
            x0, y0 = max(0, bx - window.x0 - 1), max(0, by - window.y0 - 1)
            x1, y1 = min(ww, bx - window.x0 + w + 1), min(wh, by - window.y0 + h + 1)
            mx, my = bx - window.x0 - x0, by - window.y0 - y0
            alone = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
            alone[my : my + h, mx : mx + w][table.region(k)] = 255
            vx, vy = window.x0 + x0, window.y0 + y0  # the crop's corner in the region of interest
            regions.extend(
                _regions_in_mask(
                    alone,
                    unclosed=np.ascontiguousarray(window.unclosed[y0:y1, x0:x1]),
                    color=names[tile.key],
                    origin=(origin[0] + vx, origin[1] + vy),
                    value=value[vy : vy + y1 - y0, vx : vx + x1 - x0],
                    padded_signal=None
                    if coverage is None
                    else coverage.signal(tile.key, vx - 1, vy - 1, vx + x1 - x0 + 1, vy + y1 - y0 + 1),
                    parameters=parameters,
                    split_fused=closed,
                    limits=limit,
                )
            )
            continue
        # the corner in the image, an integer, then the region's own centroid: the same
        # bits wherever the region of interest lies
        corner_x, corner_y = tile.to_mask(x, y)
        moments = RegionMoments(
            area=area,
            centroid=(origin[0] + corner_x + cx, origin[1] + corner_y + cy),
            mu20=mu20,
            mu02=mu02,
            mu11=mu11,
        )
        regions.append(_Region(names[tile.key], moments, inside / area))
    return regions


def _foreground_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(x, y, w, h) bounding box of the (h, w) uint8 ``mask``'s nonzero pixels, (0, 0, 0, 0) where
    it has none: ``cv2.boundingRect`` of the mask, from the points ``cv2.findNonZero`` gives (a
    mask's own bounding rectangle scans it at about twice the cost)."""
    points = cv2.findNonZero(mask)
    if points is None:
        return 0, 0, 0, 0
    x, y, w, h = cv2.boundingRect(points)
    return x, y, w, h


def _segment_box(
    image: np.ndarray,
    box: Box,
    matchers: list[ColorMatcher],
    parameters: ImagingParameters,
    limits: list[_SplitLimits | None],
) -> list[_Region]:
    """Every colour's regions inside ``box`` of the (H, W, 3) BGR ``image`` (``limits``: each
    matcher's colour's sizes for splitting merged regions)."""
    rows, cols = box.slices()
    filtered = image[rows, cols]
    for _ in range(parameters.median_passes):
        filtered = cv2.medianBlur(filtered, parameters.median_size)
    planes = HsvPlanes.of(cv2.cvtColor(filtered, cv2.COLOR_BGR2HSV))
    value = planes.planes[2]
    coverage = None
    if parameters.centroid is CentroidMethod.COVERAGE_WEIGHTED:
        coverage = CoverageImage.of(filtered, [m.coverage_axis for m in matchers])
    kernel = _kernel(parameters.closing)
    # the closing of a mask's part holding its foreground grown by twice the closing's
    # reach equals the whole mask's closing there (and is empty elsewhere)
    margin = 2 * parameters.closing_iterations * parameters.closing.radius
    height, width = value.shape
    windows: list[MaskWindow] = []
    for key, matcher in enumerate(matchers):
        full = matcher.mask(planes)
        x, y, w, h = _foreground_box(full)
        if w == 0 or h == 0:
            continue
        x0, y0 = max(0, x - margin), max(0, y - margin)
        y1, x1 = min(height, y + h + margin), min(width, x + w + margin)
        unclosed = np.ascontiguousarray(full[y0:y1, x0:x1])
        mask = unclosed
        if parameters.closing_iterations:
            mask = cv2.morphologyEx(
                unclosed, cv2.MORPH_CLOSE, kernel, iterations=parameters.closing_iterations
            )
        windows.append(MaskWindow(key, mask, unclosed, x0, y0))
    return _measured_regions(
        windows,
        names=[m.name for m in matchers],
        origin=(box.x0, box.y0),
        value=value,
        coverage=coverage,
        parameters=parameters,
        limits=limits,
    )


def _rejected(region: _Region, reason: RejectionReason) -> RejectedRegion:
    m = region.moments
    return RejectedRegion(
        centroid=m.centroid, area=m.area, eccentricity=m.eccentricity, color=region.color, reason=reason
    )


def _finger_marker_area(by_color: dict[str, list[_Region]], wrist_name: str | None) -> float | None:
    """The median area of the accepted regions of the finger colours in this image (one
    finger marker's size here), None where fewer than :data:`MIN_REFERENCE_MARKERS`."""
    areas = [r.moments.area for name, rs in by_color.items() if name != wrist_name for r in rs]
    return statistics.median(areas) if len(areas) >= MIN_REFERENCE_MARKERS else None


def _is_pair_of(area: float, reference: float | None) -> bool:
    """Whether a region of ``area`` pixels is two touching markers of ``reference`` pixels
    each: their union is 1.61 (centres one radius apart) to 2 times one marker's area,
    widened by the spread of marker sizes in one image (:data:`MARKER_SIZE_SPREAD`)."""
    if reference is None:
        return False
    return 1.61 * reference / MARKER_SIZE_SPREAD <= area <= 2.0 * reference * MARKER_SIZE_SPREAD


def _is_partly_hidden(
    region: _Region, reference: float | None, whole: list[_Region], parameters: ImagingParameters
) -> bool:
    """Whether an elongated region is a marker partly hidden or shaded (a crescent; of the
    wrist colour, a thumb marker: no larger than a finger marker, its kind then follows from
    its size, :func:`_classify`): solid (a ring around a marker is hollow), at least
    ``min_visible_share`` of one of the image's finger markers (``reference`` pixels, their
    median) and not larger than one, and its centroid outside every whole marker of another colour found (a
    sliver of another colour on a marker's rim, thesis 5.2.6, lies inside that marker's
    disc; the visible part of a marker hidden behind another lies outside it)."""
    if reference is None or region.solidity < parameters.min_solidity:
        return False
    area = region.moments.area
    if not parameters.min_visible_share * reference <= area <= reference * MARKER_SIZE_SPREAD:
        return False
    cx, cy = region.moments.centroid
    return all(
        math.hypot(cx - other.moments.centroid[0], cy - other.moments.centroid[1])
        > other.moments.equivalent_radius + 0.5
        for other in whole
        if other.color != region.color
    )


def _classify(
    regions: list[_Region],
    thresholds: ColorThresholds,
    camera: int,
    parameters: ImagingParameters,
    sizes: MarkerSizes | None,
) -> CameraDetections:
    detections = CameraDetections(camera=camera, blobs={c.name: [] for c in thresholds.colors})
    wrist_name = next((c.name for c in thresholds.colors if c.wrist), None)
    by_color: dict[str, list[_Region]] = {c.name: [] for c in thresholds.colors}
    elongated: list[_Region] = []
    # the noise floor (a disc split off a merged region keeps ``min_area``, _split_limits)
    floor = parameters.min_area if parameters.median_passes else parameters.min_area_unfiltered
    for region in regions:
        m = region.moments
        if m.area < floor:
            detections.rejected.append(_rejected(region, RejectionReason.TOO_SMALL))
        elif m.eccentricity > parameters.max_eccentricity:
            elongated.append(region)  # two touching markers, one partly hidden, or a sliver
        elif region.solidity < parameters.min_solidity:
            detections.rejected.append(_rejected(region, RejectionReason.HOLLOW))
        else:
            by_color[region.color].append(region)
    reference = _finger_marker_area(by_color, wrist_name)
    whole = [r for rs in by_color.values() for r in rs]
    for region in elongated:
        if region.pair is not None and _is_pair_of(region.moments.area, reference):
            by_color[region.color].extend(
                _regions_of_discs(
                    region.pair, corner=(0.0, 0.0), color=region.color, solidity=region.solidity
                )
            )
        elif _is_partly_hidden(region, reference, whole, parameters):
            by_color[region.color].append(region)
        else:
            detections.rejected.append(_rejected(region, RejectionReason.TOO_ECCENTRIC))
    for name, candidates in by_color.items():
        wrist_color = name == wrist_name
        for region in sorted(candidates, key=lambda r: (r.moments.centroid[1], r.moments.centroid[0])):
            m = region.moments
            if sizes is None:  # nothing known of the camera: every size, the kind undecided
                kinds = [MarkerKind.FINGER, MarkerKind.WRIST] if wrist_color else [MarkerKind.FINGER]
            else:
                kinds = sizes.kinds_of_area(m.area, wrist_color=wrist_color)
            if not kinds:
                small = sizes is not None and m.area < sizes.area_range(MarkerKind.FINGER)[0]
                reason = RejectionReason.TOO_SMALL if small else RejectionReason.TOO_BIG
                detections.rejected.append(_rejected(region, reason))
                continue
            detections.blobs[name].append(
                Blob(
                    centroid=np.array(m.centroid, dtype=np.float64),
                    area=m.area,
                    eccentricity=m.eccentricity,
                    color=name,
                    kind=kinds[0] if len(kinds) == 1 else MarkerKind.UNDECIDED,
                )
            )
    return detections


def _check_image(image: np.ndarray, camera: int) -> np.ndarray:
    array = np.asarray(image)
    if array.ndim != 3 or array.shape[2] != 3 or array.dtype != np.uint8 or array.size == 0:
        raise ImageError(
            f"camera {camera}: expected an (H, W, 3) uint8 BGR image, got {array.dtype} {array.shape}"
        )
    return array


def detect_markers(
    image: np.ndarray,
    thresholds: ColorThresholds,
    *,
    camera: int,
    parameters: ImagingParameters = DEFAULT_PARAMETERS,
    sizes: MarkerSizes | None = None,
    regions_of_interest_only: bool = True,
) -> CameraDetections:
    """The marker blobs of every colour in one camera image.

    Args:
        image: (H, W, 3) uint8 BGR, the distorted image as recorded.
        thresholds: the session's colours.
        camera: 1, 2 or 3 (recorded in the result and named in errors).
        parameters: the image stage's settings.
        sizes: the camera's marker sizes (from the session); None knows nothing of
            the camera: any region above the noise floor is a marker and every blob
            of the wrist colour is undecided.
        regions_of_interest_only: False processes the whole image (the reference the
            region-of-interest path equals; slower).

    Returns:
        Accepted blobs per colour (every colour has a list, maybe empty; blobs ordered
        top to bottom) and the rejected regions with their reasons.

    Raises:
        ImageError: ``image`` is not a BGR image.
    """
    if camera not in (1, 2, 3):
        raise HandleError(f"camera must be 1, 2 or 3, is {camera}")
    array = _check_image(image, camera)
    detections = _detect(
        array, thresholds, camera=camera, parameters=parameters, sizes=sizes, roi=regions_of_interest_only
    )
    if not parameters.scale_filters:
        return detections
    radius = _finger_marker_radius(detections, thresholds)
    # first without the medians where they may have worn markers away: where the markers are
    # that small, the lighter filters would too
    if _may_be_worn_away(radius, detections, parameters, sizes):
        unfiltered = replace(parameters, median_passes=0, closing=_smallest_closing(), scale_filters=False)
        retry = _detect(
            array, thresholds, camera=camera, parameters=unfiltered, sizes=sizes, roi=regions_of_interest_only
        )
        small = SMALLEST_FILTERED_RADIUS * (parameters.median_size // 2)
        retry_radius = _finger_marker_radius(retry, thresholds)
        if retry_radius is not None and retry_radius < small:
            return retry
    scaled = _filters_for_markers(radius, parameters)
    if scaled is not None:
        detections = _detect(
            array, thresholds, camera=camera, parameters=scaled, sizes=sizes, roi=regions_of_interest_only
        )
    return detections


def _smallest_closing() -> ClosingElement:
    return min(ClosingElement, key=lambda element: element.radius)


def _finger_marker_radius(detections: CameraDetections, thresholds: ColorThresholds) -> float | None:
    """The radius (px) of the disc of the median area of the finger-colour blobs found, None where
    fewer than :data:`MIN_REFERENCE_MARKERS` were found."""
    wrist = {c.name for c in thresholds.colors if c.wrist}
    areas = [b.area for name, blobs in detections.blobs.items() if name not in wrist for b in blobs]
    if len(areas) < MIN_REFERENCE_MARKERS:
        return None
    return math.sqrt(statistics.median(areas) / math.pi)


def _may_be_worn_away(
    radius: float | None, detections: CameraDetections, used: ImagingParameters, sizes: MarkerSizes | None
) -> bool:
    """Whether the medians of ``used`` may have worn away markers of this image (found
    ``detections``, their finger markers' ``radius`` px): they are smaller than
    :data:`SMALLEST_FILTERED_RADIUS` half-widths and some region was refused, or too few were
    found to tell and the camera's finger markers can be that small at the far end of its
    depth range (:class:`~handle_app.core.imaging.marker_sizes.MarkerSizes`; unknown sizes:
    they can)."""
    if used.median_passes == 0:
        return False
    least = SMALLEST_FILTERED_RADIUS * (used.median_size // 2)
    if radius is not None:
        return radius < least and bool(detections.rejected)
    if sizes is None:
        return True
    return bool(sizes.radius_px(MarkerKind.FINGER, sizes.depth_range_mm[1]) < least)


def _filters_for_markers(radius: float | None, parameters: ImagingParameters) -> ImagingParameters | None:
    """Lighter filters where the image's finger markers (``radius``: px, from
    :func:`_finger_marker_radius`) are smaller than the filters reach, None where they are not
    (or their size is not known).

    Each median pass rounds a region's outline by its aperture's half width, the closing
    by its element's radius; a marker whose radius is less than that is worn away or fused
    with its neighbour. The medians keep as many passes, the closing the element, as reach
    no farther than the markers' radius.
    """
    if radius is None:
        return None
    step = parameters.median_size // 2
    passes = min(parameters.median_passes, int(radius // step))
    closing = parameters.closing
    if closing.radius > radius:
        closing = _smallest_closing()
    if passes == parameters.median_passes and closing is parameters.closing:
        return None
    return replace(parameters, median_passes=passes, closing=closing, scale_filters=False)


def _detect(
    array: np.ndarray,
    thresholds: ColorThresholds,
    *,
    camera: int,
    parameters: ImagingParameters,
    sizes: MarkerSizes | None,
    roi: bool,
) -> CameraDetections:
    """:func:`detect_markers` with these filters, on a checked (H, W, 3) BGR ``array``."""
    matchers = list(color_matchers(thresholds))
    height, width = array.shape[:2]
    if roi:
        reach = parameters.median_passes * (parameters.median_size // 2) + (
            parameters.closing_iterations * parameters.closing.radius
        )
        v_min = min((m.min_value for m in matchers), default=256)
        boxes = regions_of_interest(array, v_min=v_min, padding=reach + parameters.influence_radius)
    else:
        boxes = [Box(0, 0, width, height)]
    by_name = _split_limits(thresholds, sizes, parameters)
    split_limits = [by_name[m.name] for m in matchers]
    regions: list[_Region] = []
    for box in boxes:
        regions.extend(_segment_box(array, box, matchers, parameters, split_limits))
    return _classify(regions, thresholds, camera, parameters, sizes)
