"""Markers of a far hand (3-10 px regions at 640x480 and 880-1000 mm) against drawn ground truth.

The images are drawn here, independently of the renderer (:mod:`handle_app.core.synth`): shaded
discs of a marker colour on a grey wall, supersampled, slightly blurred, with sensor noise and a
JPEG round trip (its 4:2:0 chroma smears the colour of a marker of a few pixels). Two 3 x 3
median passes wear such a marker down to a speck of 1-3 px, which the noise floor refuses: the
image stage must segment such an image with lighter filters, keep the markers and still refuse
specks of a marker's colour.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handle_app.core.errors import HandleError
from handle_app.core.hand.anatomy import Finger
from handle_app.core.imaging.blobs import CameraDetections, MarkerKind
from handle_app.core.imaging.marker_sizes import MarkerSizes
from handle_app.core.imaging.parameters import ImagingParameters
from handle_app.core.imaging.segmentation import detect_markers
from handle_app.core.session import ColorThresholds, HsvBound, HsvRange, MarkerColor

THRESHOLDS = ColorThresholds(
    [
        MarkerColor("green", Finger.INDEX, [HsvRange(HsvBound(50, 110, 110), HsvBound(70, 256, 256))]),
        MarkerColor(
            "yellow", Finger.THUMB, [HsvRange(HsvBound(20, 110, 110), HsvBound(34, 256, 256))], wrist=True
        ),
    ]
)
GREEN_BGR = (40.0, 200.0, 40.0)
YELLOW_BGR = (30.0, 210.0, 220.0)
WALL_BGR = (95.0, 100.0, 105.0)
FOCAL_PX = 528.0
FINGER_DIAMETER_MM = 6.0
SIZES = MarkerSizes.of_camera(
    np.diag([FOCAL_PX, FOCAL_PX, 1.0]),
    (180.0, 1790.0),  # a working volume out to where a finger marker is one pixel in radius
    finger_diameter_mm=FINGER_DIAMETER_MM,
    wrist_diameter_mm=15.0,
)
OVERSAMPLE = 8


def _draw(discs: list[tuple[float, float, float, tuple[float, float, float]]], seed: int) -> np.ndarray:
    """(96, 160, 3) BGR image of shaded ``discs`` (x, y, radius px, BGR), noise and JPEG 90."""
    height, width = 96, 160
    ys, xs = np.mgrid[0 : height * OVERSAMPLE, 0 : width * OVERSAMPLE]
    xs = (xs + 0.5) / OVERSAMPLE - 0.5
    ys = (ys + 0.5) / OVERSAMPLE - 0.5
    fine = np.empty((height * OVERSAMPLE, width * OVERSAMPLE, 3))
    fine[:] = WALL_BGR
    for x, y, radius, bgr in discs:
        d2 = ((xs - x) ** 2 + (ys - y) ** 2) / radius**2
        inside = d2 < 1.0
        shade = 0.35 + 0.65 * np.sqrt(1.0 - d2[inside])  # a sphere lit from the camera
        fine[inside] = np.array(bgr)[None] * shade[:, None]
    image = fine.reshape(height, OVERSAMPLE, width, OVERSAMPLE, 3).mean(axis=(1, 3))
    image = cv2.GaussianBlur(image, (0, 0), 0.5)
    image += np.random.default_rng(seed).normal(0.0, 2.0, image.shape)
    ok, data = cv2.imencode(
        ".jpg", np.clip(np.round(image), 0, 255).astype(np.uint8), [cv2.IMWRITE_JPEG_QUALITY, 90]
    )
    assert ok
    decoded = cv2.imdecode(data, cv2.IMREAD_COLOR)
    assert decoded is not None
    return decoded


def _grid(radius: float, seed: int) -> list[tuple[float, float, float, tuple[float, float, float]]]:
    """Two rows of green (finger) and one of yellow (thumb, the wrist colour) markers."""
    rng = np.random.default_rng(seed)
    return [
        (14.0 + 24.0 * i + rng.uniform(-0.5, 0.5), 14.0 + 30.0 * j + rng.uniform(-0.5, 0.5), radius, bgr)
        for i in range(6)
        for j, bgr in enumerate((GREEN_BGR, GREEN_BGR, YELLOW_BGR))
    ]


def _found(detections: CameraDetections, x: float, y: float, color: str) -> list[float]:
    """Distances (px) of the blobs of ``color`` within 1 px of (x, y)."""
    distances = [float(np.hypot(*(b.centroid - (x, y)))) for b in detections.blobs[color]]
    return [d for d in distances if d < 1.0]


def _color(bgr: tuple[float, float, float]) -> str:
    return "green" if bgr == GREEN_BGR else "yellow"


@pytest.mark.parametrize("depth_mm", [880.0, 930.0])
@pytest.mark.parametrize("with_sizes", [True, False])
def test_far_markers_are_kept(depth_mm: float, with_sizes: bool) -> None:
    """At 880-930 mm a 6 mm marker is 1.7-1.8 px in radius (about 10 px): at least 90 % are
    found, each once and within a pixel of its centre (the thumb's as a finger-sized blob of the wrist
    colour), and nothing else is."""
    radius = FOCAL_PX * FINGER_DIAMETER_MM / 2.0 / depth_mm
    found = total = 0
    for seed in (1, 2):
        discs = _grid(radius, seed)
        det = detect_markers(_draw(discs, seed), THRESHOLDS, camera=1, sizes=SIZES if with_sizes else None)
        hits = [_found(det, x, y, _color(bgr)) for x, y, _, bgr in discs]
        assert all(len(h) <= 1 for h in hits)  # each within 1 px of its centre
        assert det.count() == sum(len(h) for h in hits)  # no blob off a marker
        found += sum(len(h) for h in hits)
        total += len(discs)
        if with_sizes:
            assert all(b.kind is not MarkerKind.WRIST for b in det.blobs["yellow"])
    assert found >= 0.9 * total, f"{found} of {total} markers found"


def test_specks_of_a_marker_colour_are_refused() -> None:
    """Specks of 1-2 px (a point, a segment) of pure marker colour beside far markers stay
    noise: without the medians they reach the regions, and the noise floor refuses them."""
    discs = _grid(1.8, 3)
    image = _draw(discs, 3)
    specks = [(26, 28, 1), (50, 58, 2), (74, 28, 1), (98, 58, 2), (122, 28, 1), (146, 58, 2)]
    for x, y, pixels in specks:  # between the markers' rows and columns
        for k in range(pixels):
            image[y + k // 2, x + k % 2] = (40, 200, 40) if x % 48 == 26 else (30, 210, 220)
    det = detect_markers(image, THRESHOLDS, camera=1, sizes=SIZES)
    for x, y, _ in specks:
        assert not any(np.hypot(*(b.centroid - (x, y))) < 3.0 for bs in det.blobs.values() for b in bs)
    assert det.count() == len(discs)


def test_unfiltered_floor_is_checked() -> None:
    with pytest.raises(HandleError, match="min area unfiltered"):
        ImagingParameters(min_area=4.0, min_area_unfiltered=5.0)


def test_near_markers_keep_the_thesis_filters() -> None:
    """Markers of 3 px radius or more are found with the thesis's two medians as before: the
    same blobs whether or not the filters may be scaled."""
    discs = _grid(3.0, 4)
    image = _draw(discs, 4)
    scaled = detect_markers(image, THRESHOLDS, camera=1, sizes=SIZES)
    thesis = detect_markers(
        image, THRESHOLDS, camera=1, sizes=SIZES, parameters=ImagingParameters(scale_filters=False)
    )
    assert scaled.count() == len(discs)
    for color in ("green", "yellow"):
        np.testing.assert_array_equal(
            [b.centroid for b in scaled.blobs[color]], [b.centroid for b in thesis.blobs[color]]
        )
