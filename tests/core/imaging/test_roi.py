"""Regions of interest give exactly the full-image result (and the boxes are what they claim)."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.imaging.blobs import CameraDetections
from handle_app.core.imaging.parameters import CentroidMethod, ClosingElement, ImagingParameters
from handle_app.core.imaging.roi import Box, bright_mask, merge_boxes, regions_of_interest
from handle_app.core.imaging.segmentation import detect_markers
from handle_app.core.synth.glove_thresholds import glove_color_thresholds

GLOVE_BGR = [(10, 215, 215), (220, 60, 20), (60, 24, 221), (40, 190, 30), (24, 103, 232)]


def random_scene(seed: int) -> np.ndarray:
    """Noisy black image with discs, bars and specks of the glove colours, some cut by the image border."""
    rng = np.random.default_rng(seed)
    height, width = 480, 640
    image = np.clip(rng.normal(4.0, 3.0, (height, width, 3)), 0, 255).astype(np.uint8)
    y, x = np.mgrid[0:height, 0:width]
    for _ in range(60):
        bgr = np.array(GLOVE_BGR[rng.integers(len(GLOVE_BGR))], dtype=np.float64) * rng.uniform(0.5, 1.1)
        cx, cy = rng.uniform(-5, width + 5), rng.uniform(-5, height + 5)
        if rng.random() < 0.2:  # a bar
            inside = (np.abs(x - cx) < rng.uniform(1, 15)) & (np.abs(y - cy) < rng.uniform(1, 4))
        else:
            inside = np.hypot(x - cx, y - cy) <= rng.uniform(0.8, 11.0)
        image[inside] = np.clip(bgr + rng.normal(0, 6, (int(inside.sum()), 3)), 0, 255).astype(np.uint8)
    return image


def summary(det: CameraDetections) -> tuple[list[tuple[object, ...]], list[tuple[object, ...]]]:
    blobs: list[tuple[object, ...]] = sorted(
        (b.color, b.kind, tuple(b.centroid), b.area, b.eccentricity) for b in det.all_blobs()
    )
    rejected: list[tuple[object, ...]] = sorted(
        (r.color, r.reason, r.centroid, r.area, r.eccentricity) for r in det.rejected
    )
    return blobs, rejected


PARAMETERS = [
    ImagingParameters(),
    ImagingParameters(centroid=CentroidMethod.BINARY, closing=ClosingElement.CROSS_3),
    ImagingParameters(median_passes=3, closing_iterations=2, centroid=CentroidMethod.VALUE_WEIGHTED),
]


@pytest.mark.parametrize("parameters", PARAMETERS, ids=["default", "cross", "more-passes"])
def test_roi_equals_full_frame(parameters: ImagingParameters) -> None:
    thresholds = glove_color_thresholds()
    found = 0
    for seed in range(4):
        image = random_scene(seed)
        fast = detect_markers(image, thresholds, camera=2, parameters=parameters)
        full = detect_markers(
            image, thresholds, camera=2, parameters=parameters, regions_of_interest_only=False
        )
        assert summary(fast) == summary(full), f"seed {seed}"
        found += full.count()
    assert found > 20  # the scenes do contain markers


def test_boxes_hold_the_grown_bright_pixels() -> None:
    image = random_scene(9)
    padding = 10
    boxes = regions_of_interest(image, v_min=60, padding=padding)
    covered = np.zeros(image.shape[:2], dtype=bool)
    for i, a in enumerate(boxes):
        covered[a.slices()] = True
        assert all(not a.overlaps(b) for b in boxes[i + 1 :])
    rows, cols = np.nonzero(bright_mask(image, 60))
    for dy, dx in ((-padding, -padding), (padding, padding), (-padding, padding), (padding, -padding)):
        yy = np.clip(rows + dy, 0, image.shape[0] - 1)
        xx = np.clip(cols + dx, 0, image.shape[1] - 1)
        assert covered[yy, xx].all()
    assert regions_of_interest(np.zeros((48, 64, 3), np.uint8), v_min=60, padding=padding) == []


def test_bright_mask_is_the_largest_channel() -> None:
    rng = np.random.default_rng(2)
    image = rng.integers(0, 256, (30, 40, 3), dtype=np.uint8)
    for v_min in (0, 1, 100, 255, 256):
        np.testing.assert_array_equal(bright_mask(image, v_min) > 0, image.max(axis=2) >= v_min)


def test_merge_boxes() -> None:
    a, b, far = Box(0, 0, 10, 10), Box(5, 5, 20, 20), Box(300, 300, 310, 310)
    assert merge_boxes([a, b, far], slack=0) == [Box(0, 0, 20, 20), far]
    assert merge_boxes([a, far], slack=10**6) == [Box(0, 0, 310, 310)]


def test_too_little_padding_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    """The comparison above can fail: boxes without the padding lose or change regions."""
    from handle_app.core.imaging import roi, segmentation

    original = roi.regions_of_interest
    monkeypatch.setattr(roi, "BLOCK_PX", 2)
    monkeypatch.setattr(
        segmentation,
        "regions_of_interest",
        lambda image, *, v_min, padding: original(image, v_min=v_min, padding=0, slack=0),
    )
    thresholds = glove_color_thresholds()
    image = random_scene(0)
    fast = segmentation.detect_markers(image, thresholds, camera=2)
    full = segmentation.detect_markers(image, thresholds, camera=2, regions_of_interest_only=False)
    assert summary(fast) != summary(full)
