"""The image stage on a synthetic session against its ground truth, and on bad input."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from handle_app.core.errors import HandleError, ImageError
from handle_app.core.imaging.blobs import CameraDetections, MarkerKind
from handle_app.core.imaging.decode import read_image
from handle_app.core.imaging.marker_sizes import MarkerSizes
from handle_app.core.imaging.parameters import CentroidMethod, ImagingParameters
from handle_app.core.imaging.segmentation import RejectionReason, detect_markers
from handle_app.core.pipeline.image_stage import FrameStage
from handle_app.core.session import ColorThresholds, HsvBound, HsvRange, MarkerColor, Session
from handle_app.core.synth.ground_truth import FrameTruth, MarkerTruth, read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session

FRAMES = 8
GOOD_COVERAGE = 0.95


@dataclass
class Recorded:
    thresholds: ColorThresholds
    truth: list[FrameTruth]
    images: dict[tuple[int, int], np.ndarray]  # (frame, camera) -> BGR
    sizes: dict[int, MarkerSizes]  # camera -> its marker sizes, from the session


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Recorded:
    path = tmp_path_factory.mktemp("imaging") / "tip_to_tip"
    synthesize_session(path, SynthOptions(Motion.TIP_TO_TIP, FRAMES, seed=3, noise_sigma=2.0, workers=1))
    session = Session.open(path)
    truth = read_ground_truth(path / "ground_truth.json")
    images = {
        (frame.index, camera): read_image(path / f"cam_{camera}" / f"{frame.index:06d}.jpg", label="x")
        for frame in truth.frames
        for camera in (1, 2, 3)
    }
    sizes = FrameStage.create(session.calibration, ImagingParameters()).sizes
    return Recorded(session.calibration.color_thresholds, truth.frames, images, sizes)


@pytest.fixture(scope="module")
def detections(recorded: Recorded) -> dict[tuple[int, int], CameraDetections]:
    return {
        key: detect_markers(image, recorded.thresholds, camera=key[1], sizes=recorded.sizes[key[1]])
        for key, image in recorded.images.items()
    }


FOCAL_PX = 545.0
"""About the focal length of the sample rig's cameras (only for which markers the tests count)."""


def _radius_px(marker: MarkerTruth) -> float:
    return FOCAL_PX * marker.radius / float(marker.centre[2])


def _separate(marker: MarkerTruth, frame: FrameTruth, camera: int) -> bool:
    """No other marker of its colour overlaps or touches its image (that is occlusion, not segmentation)."""
    return all(
        np.linalg.norm(other.pixel[camera - 1] - marker.pixel[camera - 1])
        > 1.1 * (_radius_px(marker) + _radius_px(other)) + 1.0
        for other in frame.markers
        if other is not marker and other.color == marker.color
    )


def _matches(detections: CameraDetections, marker: MarkerTruth, camera: int) -> list[np.ndarray]:
    pixel = marker.pixel[camera - 1]
    return [
        b.centroid for b in detections.blobs[str(marker.color)] if np.linalg.norm(b.centroid - pixel) < 1.5
    ]


def test_markers_found_once_and_accurately(
    recorded: Recorded, detections: dict[tuple[int, int], CameraDetections]
) -> None:
    errors, eligible, found = [], 0, 0
    for frame in recorded.truth:
        for camera in (1, 2, 3):
            det = detections[frame.index, camera]
            for marker in frame.markers:
                if marker.coverage[camera - 1] < GOOD_COVERAGE or not _separate(marker, frame, camera):
                    continue
                eligible += 1
                matches = _matches(det, marker, camera)
                assert len(matches) <= 1, (
                    f"frame {frame.index} camera {camera} {marker.key}: {len(matches)} blobs"
                )
                if matches:
                    found += 1
                    errors.append(float(np.linalg.norm(matches[0] - marker.pixel[camera - 1])))
    assert eligible > FRAMES * 3 * 15
    assert found / eligible >= 0.99
    assert float(np.median(errors)) <= 0.25
    assert float(np.percentile(errors, 95)) <= 0.6


def test_no_blob_on_a_marker_of_another_colour(
    recorded: Recorded, detections: dict[tuple[int, int], CameraDetections]
) -> None:
    """Includes the thesis's red/orange case: no red blob on an orange marker's perimeter."""
    checked = 0
    for frame in recorded.truth:
        for camera in (1, 2, 3):
            det = detections[frame.index, camera]
            for marker in frame.markers:
                if not marker.visible[camera - 1]:
                    continue
                reach = 1.5 + (_radius_px(marker) + 1.0 if marker.color == "orange" else 0.0)
                for blob in det.all_blobs():
                    if blob.color != marker.color:
                        checked += 1
                        assert np.linalg.norm(blob.centroid - marker.pixel[camera - 1]) >= reach, (
                            f"frame {frame.index} camera {camera}: {blob.color} blob on {marker.key}"
                        )
    assert checked > 0


def _orange_with_red_perimeter(*, full_ring: bool) -> np.ndarray:
    """Orange discs (the glove's orange, lit) with red-hued pixels on their perimeter, as the
    thesis saw them (5.2.6): a 2 px ring, or only its upper half."""
    y, x = np.mgrid[0:80, 0:160].astype(np.float64)
    image = np.zeros((80, 160, 3), np.uint8)
    for cx, radius in ((40.0, 2.5), (110.0, 4.0)):
        r = np.hypot(x - cx, y - 40.0)
        ring = (r > radius) & (r <= radius + 2.0)
        if not full_ring:
            ring &= y < 40.0
        image[ring] = (60, 24, 221)  # red
        image[r <= radius] = (24, 103, 232)  # orange
    return image


@pytest.mark.parametrize("full_ring", [False, True])
def test_red_on_orange_perimeter_is_not_a_marker(recorded: Recorded, full_ring: bool) -> None:
    image = _orange_with_red_perimeter(full_ring=full_ring)
    det = detect_markers(image, recorded.thresholds, camera=1)
    assert len(det.blobs["orange"]) == 2
    assert det.blobs["red"] == []
    assert any(r.color == "red" for r in det.rejected)


def test_wrist_and_thumb_markers_never_mistaken(
    recorded: Recorded, detections: dict[tuple[int, int], CameraDetections]
) -> None:
    """The image decides a kind only where the size says so; undecided is left to the depth."""
    kinds = {MarkerKind.WRIST: 0, MarkerKind.FINGER: 0, MarkerKind.UNDECIDED: 0}
    for frame in recorded.truth:
        for camera in (1, 2, 3):
            det = detections[frame.index, camera]
            for marker in frame.markers:
                if marker.color != "yellow" or marker.coverage[camera - 1] < GOOD_COVERAGE:
                    continue
                pixel = marker.pixel[camera - 1]
                for blob in det.blobs["yellow"]:
                    if np.linalg.norm(blob.centroid - pixel) < 1.5:
                        expected = MarkerKind.WRIST if marker.finger == "wrist" else MarkerKind.FINGER
                        assert blob.kind in {expected, MarkerKind.UNDECIDED}, (
                            f"frame {frame.index} camera {camera} {marker.key}"
                        )
                        kinds[blob.kind] += 1
    assert sum(kinds.values()) > 0
    for det in detections.values():
        for name, blobs in det.blobs.items():
            if name != "yellow":
                assert all(b.kind is MarkerKind.FINGER for b in blobs)


def _disc_image(radii: list[float], *, bgr: tuple[int, int, int] = (10, 215, 215)) -> np.ndarray:
    """Area-sampled discs of ``radii`` in a row on black, 16 x 16 sub-samples per pixel."""
    s = 16
    width = 40 + int(sum(2 * r + 20 for r in radii))
    y, x = np.mgrid[0 : 60 * s, 0 : width * s]
    cover = np.zeros((60 * s, width * s), dtype=bool)
    cx = 20.0
    for r in radii:
        cx += r + 10.0
        cover |= ((x + 0.5) / s - 0.5 - cx) ** 2 + ((y + 0.5) / s - 0.5 - 30.3) ** 2 <= r * r
        cx += r + 10.0
    fraction = cover.reshape(60, s, width, s).mean(axis=(1, 3))
    return np.clip(np.round(fraction[..., None] * np.array(bgr)), 0, 255).astype(np.uint8)


def _sizes(near: float, far: float, focal: float = 545.0) -> MarkerSizes:
    return MarkerSizes.of_camera(
        np.diag([focal, focal, 1.0]), (near, far), finger_diameter_mm=6.0, wrist_diameter_mm=15.0
    )


@pytest.mark.parametrize("focal", [545.0, 1090.0])
def test_kinds_from_the_cameras_sizes(recorded: Recorded, focal: float) -> None:
    """Over 550-600 mm a thumb and a wrist marker never look alike (with the tolerances for
    partly hidden markers and blur); over 200-1600 mm they can."""
    narrow, wide = _sizes(550.0, 600.0, focal), _sizes(200.0, 1600.0, focal)
    radii = [float(narrow.radius_px(kind, 575.0)) for kind in (MarkerKind.FINGER, MarkerKind.WRIST)]
    image = _disc_image(radii)
    for sizes, expected in (
        (narrow, [MarkerKind.FINGER, MarkerKind.WRIST]),
        (wide, [MarkerKind.UNDECIDED, MarkerKind.UNDECIDED]),
        (None, [MarkerKind.UNDECIDED, MarkerKind.UNDECIDED]),
    ):
        det = detect_markers(image, recorded.thresholds, camera=2, sizes=sizes)
        blobs = sorted(det.blobs["yellow"], key=lambda b: b.centroid[0])
        assert [b.kind for b in blobs] == expected, (sizes, radii)
    # a finger colour knows one kind only, whatever the size range
    red = _disc_image(radii, bgr=(0, 0, 230))
    det = detect_markers(red, recorded.thresholds, camera=2, sizes=wide)
    assert [b.kind for b in det.blobs["red"]] == [MarkerKind.FINGER] * 2


def test_area_limits_follow_the_camera(recorded: Recorded) -> None:
    """A disc too big for any marker at 545 px focal length is a marker at twice the focal length."""
    radius = 1.5 * float(_sizes(400.0, 850.0).radius_px(MarkerKind.WRIST, 400.0))
    image = _disc_image([radius])
    small = detect_markers(image, recorded.thresholds, camera=1, sizes=_sizes(400.0, 850.0))
    assert small.blobs["yellow"] == [] and [r.reason for r in small.rejected] == [RejectionReason.TOO_BIG]
    big = detect_markers(image, recorded.thresholds, camera=1, sizes=_sizes(400.0, 850.0, 1090.0))
    assert [b.kind for b in big.blobs["yellow"]] == [MarkerKind.WRIST]


def test_centroid_methods_all_accurate(recorded: Recorded) -> None:
    frame = recorded.truth[1]
    for method in CentroidMethod:
        errors = []
        for camera in (1, 2, 3):
            det = detect_markers(
                recorded.images[frame.index, camera],
                recorded.thresholds,
                camera=camera,
                parameters=ImagingParameters(centroid=method),
            )
            for marker in frame.markers:
                if marker.coverage[camera - 1] >= GOOD_COVERAGE and _separate(marker, frame, camera):
                    errors += [
                        float(np.linalg.norm(m - marker.pixel[camera - 1]))
                        for m in _matches(det, marker, camera)
                    ]
        assert len(errors) > 45
        assert float(np.median(errors)) < 0.4, method


def test_rejections_say_why(recorded: Recorded) -> None:
    image = np.zeros((480, 640, 3), np.uint8)
    image[100:104, 100:104] = (0, 0, 230)  # 16 px: a marker (the medians round its corners)
    image[200:203, 50:53] = (0, 0, 230)  # 9 px: one pixel is left after the medians, too small
    image[300:304, 400:440] = (0, 0, 230)  # a bar: too eccentric
    image[20:60, 500:560] = (0, 0, 230)  # a plate: too big
    det = detect_markers(
        image,
        recorded.thresholds,
        camera=2,
        parameters=ImagingParameters(closing_iterations=0),
        sizes=recorded.sizes[2],
    )
    reasons = {
        (round(r.centroid[0]), round(r.centroid[1])): r.reason for r in det.rejected if r.color == "red"
    }
    assert reasons[(51, 201)] == RejectionReason.TOO_SMALL
    assert reasons[(420, 302)] == RejectionReason.TOO_ECCENTRIC
    assert reasons[(530, 40)] == RejectionReason.TOO_BIG
    assert any(np.allclose(b.centroid, (101.5, 101.5)) for b in det.blobs["red"])


def test_thresholds_that_find_nothing(recorded: Recorded) -> None:
    nothing = ColorThresholds(
        [MarkerColor("grey", None, [HsvRange(HsvBound(90, 250, 250), HsvBound(91, 256, 256))], wrist=True)]
    )
    det = detect_markers(recorded.images[recorded.truth[0].index, 1], nothing, camera=1)
    assert det.count() == 0 and det.blobs == {"grey": []} and det.camera == 1


def test_black_and_degenerate_images(recorded: Recorded) -> None:
    black = np.zeros((480, 640, 3), np.uint8)
    for roi in (True, False):
        det = detect_markers(black, recorded.thresholds, camera=3, regions_of_interest_only=roi)
        assert (
            det.count() == 0
            and not det.rejected
            and set(det.blobs) == {c.name for c in recorded.thresholds.colors}
        )
    tiny = np.full((1, 1, 3), 200, np.uint8)
    assert detect_markers(tiny, recorded.thresholds, camera=1).count() == 0


@pytest.mark.parametrize(
    "image",
    [
        np.zeros((48, 64), np.uint8),
        np.zeros((48, 64, 3), np.float32),
        np.zeros((48, 64, 4), np.uint8),
        np.zeros((0, 0, 3), np.uint8),
    ],
)
def test_not_an_image(recorded: Recorded, image: np.ndarray) -> None:
    with pytest.raises(ImageError, match="camera 2"):
        detect_markers(image, recorded.thresholds, camera=2)


def test_bad_options(recorded: Recorded) -> None:
    with pytest.raises(HandleError, match="camera"):
        detect_markers(np.zeros((8, 8, 3), np.uint8), recorded.thresholds, camera=4)
    for options in (
        {"median_size": 4},
        {"max_eccentricity": 0.5},
        {"min_area": -1.0},
        {"area_tolerance": 0.5},
        {"min_visible_share": 0.0},
        {"max_merged": 0},
        {"median_passes": -1},
    ):
        with pytest.raises(HandleError, match="imaging"):
            ImagingParameters(**options)
    with pytest.raises(HandleError, match="markers"):
        MarkerSizes.of_camera(np.eye(3), (400.0, 850.0), finger_diameter_mm=15.0, wrist_diameter_mm=6.0)
