"""Touching markers of one colour split into their discs, against the discs drawn."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from handle_app.core.hand.anatomy import Finger
from handle_app.core.imaging.blobs import CameraDetections, MarkerKind
from handle_app.core.imaging.disc_split import split_discs, spread_ratio
from handle_app.core.imaging.marker_sizes import MarkerSizes
from handle_app.core.imaging.parameters import ImagingParameters
from handle_app.core.imaging.segmentation import detect_markers
from handle_app.core.session import ColorThresholds, HsvBound, HsvRange, MarkerColor

YELLOW_BGR = (10, 215, 215)
SUPERSAMPLE = 8


@pytest.fixture(scope="module")
def thresholds() -> ColorThresholds:
    """One wrist colour, yellow (hue 30 on OpenCV's scale)."""
    yellow = HsvRange(HsvBound(20, 120, 60), HsvBound(40, 256, 256))
    return ColorThresholds([MarkerColor("yellow", Finger.THUMB, [yellow], wrist=True)])


def _render(discs: list[tuple[float, float, float]], size: tuple[int, int] = (90, 120)) -> np.ndarray:
    """(h, w, 3) BGR: area-sampled yellow discs (x, y, r) on black, lit from above (a shaded edge)."""
    h, w = size
    s = SUPERSAMPLE
    y, x = np.mgrid[0 : h * s, 0 : w * s]
    px, py = (x + 0.5) / s - 0.5, (y + 0.5) / s - 0.5
    cover = np.zeros((h * s, w * s), dtype=bool)
    for cx, cy, r in discs:
        cover |= (px - cx) ** 2 + (py - cy) ** 2 <= r * r
    fraction = cover.reshape(h, s, w, s).mean(axis=(1, 3))
    return np.clip(np.round(fraction[..., None] * np.array(YELLOW_BGR)), 0, 255).astype(np.uint8)


def _sizes(focal: float) -> MarkerSizes:
    return MarkerSizes.of_camera(
        np.diag([focal, focal, 1.0]), (350.0, 1100.0), finger_diameter_mm=6.0, wrist_diameter_mm=15.0
    )


def _layouts(rng: np.random.Generator) -> list[list[tuple[float, float, float]]]:
    """Two touching or slightly overlapping discs, three in a row, three in a triangle."""
    layouts = []
    for _ in range(4):
        r = rng.uniform(4.0, 9.0)
        cx, cy = rng.uniform(45.0, 60.0), rng.uniform(40.0, 50.0)
        angle = rng.uniform(0.0, math.pi)
        d = r * rng.uniform(1.7, 2.05)
        u = np.array([math.cos(angle), math.sin(angle)])
        layouts.append([(cx, cy, r), (cx + d * u[0], cy + d * u[1], r * rng.uniform(0.9, 1.1))])
        r3 = r * 0.7
        layouts.append([(cx + t * 2.0 * r3 * u[0] - 20, cy + t * 2.0 * r3 * u[1], r3) for t in range(3)])
        layouts.append(
            [
                (cx + 2.0 * r3 * math.cos(angle + a), cy + 2.0 * r3 * math.sin(angle + a) / 1.0, r3)
                for a in (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
            ]
        )
    return layouts


@pytest.mark.parametrize("focal", [545.0, 1090.0])
def test_merged_discs_are_split_at_their_centres(thresholds: ColorThresholds, focal: float) -> None:
    rng = np.random.default_rng(int(focal))
    errors = []
    for layout in _layouts(rng):
        det = detect_markers(_render(layout), thresholds, camera=1, sizes=_sizes(focal))
        blobs = det.blobs["yellow"]
        assert len(blobs) == len(layout), layout
        for cx, cy, r in layout:
            nearest = min(blobs, key=lambda b: float(np.hypot(b.centroid[0] - cx, b.centroid[1] - cy)))
            errors.append(float(np.hypot(nearest.centroid[0] - cx, nearest.centroid[1] - cy)))
            assert math.sqrt(nearest.area / math.pi) == pytest.approx(r, abs=0.8)
    assert float(np.median(errors)) < 0.25
    assert max(errors) < 1.0


@pytest.mark.parametrize("overlap", [0.47, 0.55])
def test_discs_overlapping_by_much_are_split_by_their_arcs(
    thresholds: ColorThresholds, overlap: float
) -> None:
    """One marker half behind another of its colour, seen edge-on: centres ``overlap``
    diameters apart (k-means cannot part them; the outline's arcs can)."""
    rng = np.random.default_rng(int(100 * overlap))
    errors = []
    for _ in range(4):
        r = rng.uniform(9.0, 16.0)
        cx, cy, angle = rng.uniform(45.0, 55.0), rng.uniform(40.0, 50.0), rng.uniform(0.0, math.pi)
        d = 2.0 * r * overlap
        layout = [
            (cx, cy, r),
            (cx + d * math.cos(angle), cy + d * math.sin(angle), r * rng.uniform(0.92, 1.08)),
        ]
        blobs = detect_markers(_render(layout, (100, 130)), thresholds, camera=1, sizes=_sizes(1090.0)).blobs[
            "yellow"
        ]
        assert len(blobs) == 2, layout
        for x, y, _ in layout:
            errors.append(min(float(np.hypot(b.centroid[0] - x, b.centroid[1] - y)) for b in blobs))
    assert max(errors) < 0.6, errors


def test_a_disc_with_a_bite_out_of_it_is_not_split() -> None:
    """A marker partly hidden by something round (a finger in front): its outline has a
    neck and two arcs, but no second disc lies inside the region."""
    image = _render([(50.0, 40.0, 12.0)], (90, 120))[..., 1] > 100
    ys, xs = np.mgrid[0:90, 0:120]
    image &= (xs - 62.0) ** 2 + (ys - 48.0) ** 2 > 8.0**2
    region = np.pad(image.astype(np.uint8), 1)
    assert split_discs(region, radius_range=(2.0, 20.0)) is None


def test_split_can_be_switched_off(thresholds: ColorThresholds) -> None:
    layout = [(40.0, 40.0, 6.0), (52.0, 40.0, 6.0)]
    det = detect_markers(
        _render(layout),
        thresholds,
        camera=1,
        sizes=_sizes(545.0),
        parameters=ImagingParameters(split_merged=False),
    )
    assert det.count() == 0 and [r.reason for r in det.rejected] == ["too eccentric"]


@pytest.mark.parametrize(
    "layout",
    [
        [(50.0, 40.0, 7.0)],  # one disc
        [(50.0, 40.0, 3.0)],  # a small one
        [(30.0, 40.0, 6.0), (70.0, 40.0, 6.0)],  # two apart
    ],
)
def test_single_discs_are_not_split(
    thresholds: ColorThresholds, layout: list[tuple[float, float, float]]
) -> None:
    det = detect_markers(_render(layout), thresholds, camera=1, sizes=_sizes(545.0))
    assert len(det.blobs["yellow"]) == len(layout)
    for blob, (cx, cy, _) in zip(
        sorted(det.blobs["yellow"], key=lambda b: b.centroid[0]), layout, strict=True
    ):
        assert np.hypot(blob.centroid[0] - cx, blob.centroid[1] - cy) < 0.3


def test_a_partly_hidden_disc_is_not_split() -> None:
    """A half moon is spread like two discs but has no neck."""
    image = _render([(50.0, 40.0, 8.0)])[..., 1] > 100
    image[:, 51:] = False
    region = np.pad(image.astype(np.uint8), 1)
    m_area = float(region.sum())
    ys, xs = np.nonzero(region)
    assert spread_ratio(m_area, float(np.var(xs)) * m_area, float(np.var(ys)) * m_area) > 1.12
    assert split_discs(region, radius_range=(2.0, 20.0)) is None


def test_discs_outside_a_markers_size_are_not_made(thresholds: ColorThresholds) -> None:
    """Two touching discs smaller than any marker can be at this camera's depths stay one region."""
    region = (_render([(40.0, 40.0, 6.0), (52.0, 40.0, 6.0)])[..., 1] > 100).astype(np.uint8)
    assert split_discs(region, radius_range=(8.0, 20.0)) is None
    assert split_discs(region, radius_range=(2.0, 20.0)) is not None
    assert MarkerKind.WRIST in _sizes(545.0).kinds_of_area(math.pi * 36.0, wrist_color=True)


# a region whose outer contour touches itself at one-pixel necks: OpenCV's hull of it has
# indices that are not monotonous and cv2.convexityDefects refuses it
SELF_TOUCHING = """
.........
.#.#.....
..#...#..
..###.#..
.#.##..#.
..#.##.#.
.#.####..
...#.#...
.........
"""


def test_a_region_opencv_cannot_analyse_stays_one_region() -> None:
    rows = SELF_TOUCHING.split()
    region = np.array([[255 if c == "#" else 0 for c in row] for row in rows], dtype=np.uint8)
    contours, _ = cv2.findContours(region, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    contour = max(contours, key=len)
    with pytest.raises(cv2.error):  # the case is real: OpenCV raises on it
        cv2.convexityDefects(contour, cv2.convexHull(contour, returnPoints=False))
    assert split_discs(region, radius_range=(1.0, 3.0)) is None


@pytest.fixture(scope="module")
def finger_thresholds() -> ColorThresholds:
    """One finger colour, yellow."""
    yellow = HsvRange(HsvBound(20, 120, 60), HsvBound(40, 256, 256))
    return ColorThresholds([MarkerColor("yellow", Finger.INDEX, [yellow], wrist=False)])


SMALL_R = 2.4  # a finger marker a few pixels across: its outline shows no neck where two touch
LONE_SMALL = [(15.0, 15.0, SMALL_R), (100.0, 15.0, SMALL_R), (15.0, 75.0, SMALL_R), (100.0, 75.0, SMALL_R)]


@pytest.mark.parametrize("spacing", [1.6, 1.8, 2.0])
@pytest.mark.parametrize("angle", [0.0, 0.7, 1.9])
def test_two_touching_small_markers_are_split_by_their_moments(
    finger_thresholds: ColorThresholds, spacing: float, angle: float
) -> None:
    d = spacing * SMALL_R
    pair = [(55.0, 45.0, SMALL_R), (55.0 + d * math.cos(angle), 45.0 + d * math.sin(angle), SMALL_R)]
    det = detect_markers(_render([*LONE_SMALL, *pair]), finger_thresholds, camera=1, sizes=_sizes(545.0))
    blobs = det.blobs["yellow"]
    assert len(blobs) == 6 and not det.rejected
    for cx, cy, _ in pair:
        assert min(float(np.hypot(b.centroid[0] - cx, b.centroid[1] - cy)) for b in blobs) < 0.6


def test_a_small_half_hidden_marker_is_not_made_two(finger_thresholds: ColorThresholds) -> None:
    """Moments cannot tell a half moon from two overlapping discs; its area (about half the
    image's other markers', not twice) does."""
    image = _render([*LONE_SMALL, (55.0, 45.0, 1.3 * SMALL_R)])  # the largest a marker is here
    image[30:60, 56:70] = 0
    det = detect_markers(image, finger_thresholds, camera=1, sizes=_sizes(545.0))
    near = [b for b in det.blobs["yellow"] if np.hypot(b.centroid[0] - 54.0, b.centroid[1] - 45.0) < 5.0]
    assert len(near) + len(det.rejected) == 1
    assert len(det.blobs["yellow"]) - len(near) == 4


def test_an_elongated_region_alone_is_not_split(finger_thresholds: ColorThresholds) -> None:
    """Without other markers in the image there is no size to tell a pair by."""
    pair = [(55.0, 45.0, SMALL_R), (55.0 + 1.6 * SMALL_R, 45.0, SMALL_R)]  # overlapping: no neck
    det = detect_markers(_render(pair), finger_thresholds, camera=1, sizes=_sizes(545.0))
    assert det.count() == 0 and [r.reason for r in det.rejected] == ["too eccentric"]


TINY_R = 1.5  # a finger marker 3 px across (its shaded edge lost, 880 mm from a 640 x 480 camera)


def _noisy(image: np.ndarray, rng: np.random.Generator, sigma: float = 6.0) -> np.ndarray:
    """``image`` with sensor noise, through JPEG at quality 90, as recorded."""
    noisy = np.clip(image + rng.normal(0.0, sigma, image.shape), 0, 255).astype(np.uint8)
    ok, jpeg = cv2.imencode(".jpg", noisy, [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    decoded = cv2.imdecode(jpeg, cv2.IMREAD_COLOR)
    assert decoded is not None
    return decoded


def _thesis_and_scaled(
    image: np.ndarray, thresholds: ColorThresholds
) -> tuple[CameraDetections, CameraDetections]:
    """The detections with the thesis's filters, and with the filters scaled to the markers."""
    sizes = _sizes(545.0)
    thesis = detect_markers(
        image, thresholds, camera=1, sizes=sizes, parameters=ImagingParameters(scale_filters=False)
    )
    return thesis, detect_markers(image, thresholds, camera=1, sizes=sizes)


def test_filters_shrink_to_markers_a_few_pixels_across(finger_thresholds: ColorThresholds) -> None:
    rng = np.random.default_rng(4)
    discs = [
        (12.0 + 16.0 * i + rng.uniform(-0.5, 0.5), 12.0 + 16.0 * j + rng.uniform(-0.5, 0.5), TINY_R)
        for i in range(7)
        for j in range(5)
    ]
    image = _noisy(_render(discs), rng)
    thesis, scaled = _thesis_and_scaled(image, finger_thresholds)
    assert thesis.count() < 0.8 * len(discs)  # two 3 x 3 medians wear such markers away
    assert scaled.count() == len(discs)
    for cx, cy, _ in discs:
        assert min(float(np.hypot(b.centroid[0] - cx, b.centroid[1] - cy)) for b in scaled.all_blobs()) < 0.3


def test_filters_stay_the_thesiss_for_markers_of_today_s_samples(finger_thresholds: ColorThresholds) -> None:
    discs = [(12.0 + 16.0 * i, 12.0 + 16.0 * j, 2.3) for i in range(7) for j in range(5)]
    image = _render(discs)
    thesis, scaled = _thesis_and_scaled(image, finger_thresholds)
    assert [b.centroid.tolist() for b in scaled.all_blobs()] == [
        b.centroid.tolist() for b in thesis.all_blobs()
    ]


def _fraction(discs: list[tuple[float, float, float]], size: tuple[int, int] = (90, 120)) -> np.ndarray:
    """(h, w) share of each pixel the discs (x, y, r) cover (the render's coverage)."""
    return _render(discs, size)[..., 1].astype(np.float64) / YELLOW_BGR[1]


def test_a_half_hidden_marker_is_used(finger_thresholds: ColorThresholds) -> None:
    r = 4.0
    lone = [(15.0, 15.0, r), (100.0, 15.0, r), (15.0, 75.0, r), (100.0, 75.0, r)]
    image = _render([*lone, (55.0, 45.0, r)])
    image[_fraction([(59.5, 45.0, 4.5)]) > 0] = 0  # a crescent: the rest hidden behind something dark
    det = detect_markers(image, finger_thresholds, camera=1, sizes=_sizes(545.0))
    near = [b for b in det.blobs["yellow"] if np.hypot(b.centroid[0] - 55.0, b.centroid[1] - 45.0) < r]
    assert len(det.blobs["yellow"]) == 5 and len(near) == 1 and not det.rejected


def test_a_red_sliver_on_an_orange_markers_rim_stays_refused() -> None:
    """Thesis 5.2.6: red pixels on an orange marker's perimeter are no red marker, hollow or not."""
    red = HsvRange(HsvBound(0, 120, 60), HsvBound(7, 256, 256))
    orange = HsvRange(HsvBound(10, 120, 60), HsvBound(22, 256, 256))
    thresholds = ColorThresholds(
        [MarkerColor("red", Finger.MIDDLE, [red], wrist=False), MarkerColor("orange", Finger.INDEX, [orange])]
    )
    h, w = 90, 120
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    radius = np.hypot(x - 55.0, y - 45.0)
    rim = (radius > SMALL_R - 0.2) & (radius < SMALL_R + 1.3) & (np.abs(np.arctan2(y - 45.0, x - 55.0)) < 1.1)
    red_share = np.maximum(_fraction(LONE_SMALL), rim.astype(np.float64))
    orange_share = _fraction([(55.0, 45.0, SMALL_R)]) * ~rim
    image = np.zeros((h, w, 3), np.uint8)
    image[...] = np.clip(red_share[..., None] * (0, 0, 220) + orange_share[..., None] * (0, 140, 255), 0, 255)
    det = detect_markers(image, thresholds, camera=1, sizes=_sizes(545.0))
    assert len(det.blobs["red"]) == 4  # the lone red markers only
    assert all(np.hypot(b.centroid[0] - 55.0, b.centroid[1] - 45.0) > 2 * SMALL_R for b in det.blobs["red"])
