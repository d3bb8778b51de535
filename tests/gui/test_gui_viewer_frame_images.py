"""Viewer images prepared off the GUI thread: decoding, rectification, the LRU bound, prefetch and
the newest request winning."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtGui import QImage

from handle_app.core.imaging.decode import read_image
from handle_app.core.stereo.rectification import Side
from handle_app.core.stereo.rectification_maps import RectificationMaps
from handle_app.gui.session_model import MB, BoundedLru, SessionModel
from handle_app.gui.viewer import frame_images
from handle_app.gui.viewer.frame_images import (
    DisplayGeometry,
    FrameImageLoader,
    FrameImages,
    ImageRequest,
    ImageSet,
    prepare_frame_images,
    to_qimage,
)
from helpers.truth_outputs import processed_sample_copy

MISSING_FRAME = 7  # camera 2's image of this frame set is deleted
TRUNCATED_FRAME = 8  # camera 3's image of this frame set is cut short


@pytest.fixture(scope="module")
def session_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = processed_sample_copy(tmp_path_factory.mktemp("frame-images"))
    (path / "cam_2" / f"{MISSING_FRAME:06d}.jpg").unlink()
    truncated = path / "cam_3" / f"{TRUNCATED_FRAME:06d}.jpg"
    truncated.write_bytes(truncated.read_bytes()[:3000])
    return path


@pytest.fixture
def model(session_path: Path) -> SessionModel:
    model = SessionModel()
    model.open(session_path)
    return model


def _bgr(image: QImage) -> np.ndarray:
    """(H, W, 3) BGR pixels of a Format_RGB32 picture."""
    assert image.format() == QImage.Format.Format_RGB32
    data = np.frombuffer(image.constBits(), np.uint8, image.sizeInBytes())
    return data.reshape(image.height(), image.bytesPerLine())[:, : image.width() * 4].reshape(
        image.height(), image.width(), 4
    )[:, :, :3]


def _prepare(model: SessionModel, frame: int, image_set: ImageSet, reduction: int) -> FrameImages:
    session, frame_set = model.session, model.frame_set(frame)
    assert session is not None and frame_set is not None
    images = prepare_frame_images(
        ImageRequest(frame, image_set, reduction),
        session=session,
        frame_set=frame_set,
        geometry=DisplayGeometry.of_model(model),
    )
    assert images is not None
    return images


# the LRU ---------------------------------------------------------------------------
def test_lru_is_bounded_in_bytes_and_drops_the_least_recently_used() -> None:
    cache: BoundedLru[int, bytes] = BoundedLru(10_000, size_of=len)
    for key in range(5):
        cache.put(key, bytes(3000))
        assert cache.total <= 10_000
    assert cache.keys() == [2, 3, 4]
    assert cache.get(2) is not None  # now the most recently used
    cache.put(5, bytes(3000))
    assert cache.keys() == [4, 2, 5] and cache.total == 9000
    cache.put(6, bytes(20_000))  # larger than the whole cache: not kept, nothing dropped
    assert 6 not in cache and cache.keys() == [4, 2, 5]
    cache.put(4, bytes(100))  # replacing a value counts its new size
    assert cache.total == 6100
    assert cache.get_or(9, lambda: bytes(1)) == bytes(1) and 9 in cache
    cache.clear()
    assert len(cache) == 0 and cache.total == 0


def test_model_image_cache_is_bounded_in_megabytes(session_path: Path) -> None:
    model = SessionModel(image_cache_mb=4.0)  # a frame set of three decoded images is 2.8 MB
    model.open(session_path)
    for frame in range(6):
        images = model.images(frame)
        assert images[1].image is not None and images[1].image.shape == (480, 640, 3)
        assert model._images.total <= 4.0 * MB
    assert len(model._images) == 1


# preparing one frame set ------------------------------------------------------------------
@pytest.mark.parametrize("reduction", [1, 2])
def test_camera_images_are_the_decoded_files(model: SessionModel, session_path: Path, reduction: int) -> None:
    images = _prepare(model, 20, ImageSet.CAMERAS, reduction)
    assert images.problems == []
    for camera in (1, 2, 3):
        shown = images.images[camera]
        assert shown.extent == (640, 480)
        assert shown.image is not None
        expected = read_image(session_path / f"cam_{camera}" / "000020.jpg", label="x", reduction=reduction)
        np.testing.assert_array_equal(_bgr(shown.image), expected)


@pytest.mark.parametrize("reduction", [1, 2])
def test_pair_images_are_the_core_rectification(
    model: SessionModel, session_path: Path, reduction: int
) -> None:
    images = _prepare(model, 21, ImageSet.PAIRS, reduction)
    for pair, side in frame_images.PAIRS:
        rectified = model.rectified_pair(pair)
        assert not isinstance(rectified, str)
        camera = rectified.camera(side)
        recorded = read_image(session_path / f"cam_{camera}" / "000021.jpg", label="x", reduction=reduction)
        expected = RectificationMaps.from_geometry(rectified.geometry, side, reduction=reduction).apply(
            recorded
        )
        shown = images.images[(pair, side)].image
        assert shown is not None and shown.width() == 640 // reduction
        np.testing.assert_array_equal(_bgr(shown), expected)
    if reduction == 1:  # the display rectification the viewer always had
        left = read_image(session_path / "cam_1" / "000021.jpg", label="x")
        rectified = model.rectified_pair(1)
        assert not isinstance(rectified, str)
        shown = images.images[(1, Side.LEFT)].image
        assert shown is not None
        np.testing.assert_array_equal(_bgr(shown), rectified.rectify_image(Side.LEFT, left))


def test_broken_images_become_problems_of_their_views(model: SessionModel) -> None:
    missing = _prepare(model, MISSING_FRAME, ImageSet.CAMERAS, 2)
    assert missing.images[2].image is None
    assert missing.images[2].problem == f"cam_2/{MISSING_FRAME:06d}.jpg: image file is missing"
    assert missing.images[1].image is not None and missing.images[3].image is not None
    truncated = _prepare(model, TRUNCATED_FRAME, ImageSet.PAIRS, 2)
    assert truncated.images[(2, Side.RIGHT)].image is None
    assert "truncated JPEG" in (truncated.images[(2, Side.RIGHT)].problem or "")
    assert truncated.images[(2, Side.LEFT)].image is not None


def test_a_pair_that_cannot_be_rectified_says_why(model: SessionModel) -> None:
    session, frame_set = model.session, model.frame_set(3)
    assert session is not None and frame_set is not None
    geometry = DisplayGeometry(
        {1: (640, 480), 2: (640, 480), 3: (640, 480)}, {1: "pair 1: bad", 2: "pair 2: bad"}
    )
    images = prepare_frame_images(
        ImageRequest(3, ImageSet.PAIRS, 1), session=session, frame_set=frame_set, geometry=geometry
    )
    assert images is not None
    assert images.problems == ["pair 1: bad", "pair 1: bad", "pair 2: bad", "pair 2: bad"]


def test_abandoned_job_stops(model: SessionModel) -> None:
    session, frame_set = model.session, model.frame_set(3)
    assert session is not None and frame_set is not None
    result = prepare_frame_images(
        ImageRequest(3, ImageSet.CAMERAS, 2),
        session=session,
        frame_set=frame_set,
        geometry=DisplayGeometry.of_model(model),
        abandoned=lambda: True,
    )
    assert result is None


def test_qimage_owns_its_pixels() -> None:
    bgr = np.zeros((4, 6, 3), np.uint8)
    bgr[1, 2] = (10, 20, 30)
    image = to_qimage(bgr)
    bgr[:] = 255
    color = image.pixelColor(2, 1)
    assert (color.red(), color.green(), color.blue()) == (30, 20, 10)


# the loader -------------------------------------------------------------------------
class _Gate:
    """Holds the preparation of chosen frame sets until released; counts preparations."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch, held: set[int]) -> None:
        self.held = held
        self.release = threading.Event()
        self.started = threading.Event()
        self.prepared: list[int] = []
        real = frame_images.prepare_frame_images

        def gated(request: ImageRequest, **kwargs: object) -> FrameImages | None:
            if request.frame in self.held:
                self.started.set()
                assert self.release.wait(10)
            self.prepared.append(request.frame)
            return real(request, **kwargs)  # type: ignore[arg-type]

        monkeypatch.setattr(frame_images, "prepare_frame_images", gated)


def _settle(loader: FrameImageLoader, qtbot) -> None:
    qtbot.waitUntil(lambda: not loader.pending, timeout=10000)


def test_cache_hit_answers_at_once_and_a_miss_by_signal(model: SessionModel, qtbot) -> None:
    loader = FrameImageLoader(model, prefetch_ahead=0, prefetch_behind=0)
    request = ImageRequest(4, ImageSet.CAMERAS, 2)
    with qtbot.waitSignal(loader.ready, timeout=10000) as ready:
        assert loader.request(request) is None
    assert ready.args[0].request == request
    emitted: list[FrameImages] = []
    loader.ready.connect(emitted.append)
    again = loader.request(request)
    assert again is ready.args[0]
    qtbot.wait(50)
    assert emitted == []
    loader.shutdown()


def test_newest_request_wins_and_superseded_results_are_not_shown(
    model: SessionModel, qtbot, monkeypatch: pytest.MonkeyPatch
) -> None:
    gate = _Gate(monkeypatch, held={10})
    loader = FrameImageLoader(model, prefetch_ahead=2, prefetch_behind=1)
    emitted: list[int] = []
    loader.ready.connect(lambda images: emitted.append(images.frame))
    first = ImageRequest(10, ImageSet.CAMERAS, 2)
    assert loader.request(first) is None
    assert gate.started.wait(10)  # frame set 10 is being prepared
    newest = ImageRequest(11, ImageSet.CAMERAS, 2)  # the user moved on before it was ready
    assert loader.request(newest) is None
    qtbot.waitUntil(lambda: emitted == [11], timeout=10000)
    gate.release.set()
    _settle(loader, qtbot)
    qtbot.wait(50)
    assert emitted == [11]  # frame set 10 came later and was not shown ...
    assert loader.cached(first) is not None  # ... but kept: it is a neighbour of 11
    assert loader.current == newest
    loader.shutdown()


def test_far_jump_abandons_what_is_no_longer_wanted(
    model: SessionModel, qtbot, monkeypatch: pytest.MonkeyPatch
) -> None:
    gate = _Gate(monkeypatch, held={10})
    loader = FrameImageLoader(model, prefetch_ahead=2, prefetch_behind=1)
    emitted: list[int] = []
    loader.ready.connect(lambda images: emitted.append(images.frame))
    assert loader.request(ImageRequest(10, ImageSet.CAMERAS, 2)) is None
    assert gate.started.wait(10)
    assert loader.request(ImageRequest(50, ImageSet.CAMERAS, 2)) is None
    qtbot.waitUntil(lambda: emitted == [50], timeout=10000)
    gate.release.set()
    _settle(loader, qtbot)
    qtbot.wait(50)
    assert emitted == [50]
    assert loader.cached(ImageRequest(10, ImageSet.CAMERAS, 2)) is None  # abandoned mid-way
    loader.shutdown()


def test_prefetch_follows_the_scrub_direction(model: SessionModel, qtbot) -> None:
    loader = FrameImageLoader(model, prefetch_ahead=4, prefetch_behind=1)
    with qtbot.waitSignal(loader.ready, timeout=10000):
        assert loader.request(ImageRequest(30, ImageSet.CAMERAS, 2)) is None
    _settle(loader, qtbot)
    assert sorted(request.frame for request in loader.cache) == [29, 30, 31, 32, 33, 34]
    assert loader.request(ImageRequest(29, ImageSet.CAMERAS, 2)) is not None  # prefetched: at once
    _settle(loader, qtbot)  # now backwards: four more behind
    assert sorted(request.frame for request in loader.cache) == list(range(25, 35))
    loader.shutdown()


def test_loader_cache_stays_within_its_megabytes(model: SessionModel, qtbot) -> None:
    loader = FrameImageLoader(model, cache_mb=1.5, prefetch_ahead=3, prefetch_behind=0)
    # a half-size frame set of three is 0.88 MB: one fits, two do not
    for frame in range(0, 12, 3):
        if loader.request(ImageRequest(frame, ImageSet.CAMERAS, 2)) is None:
            qtbot.waitSignal(loader.ready, timeout=10000).wait()
        assert loader.cache.total <= 1.5 * MB
    _settle(loader, qtbot)
    assert loader.cache.total <= 1.5 * MB and len(loader.cache) == 1
    loader.shutdown()


def test_another_session_drops_the_old_sessions_jobs(
    model: SessionModel, session_path: Path, qtbot, monkeypatch: pytest.MonkeyPatch
) -> None:
    gate = _Gate(monkeypatch, held={5})
    loader = FrameImageLoader(model, prefetch_ahead=0, prefetch_behind=0)
    emitted: list[FrameImages] = []
    loader.ready.connect(emitted.append)
    loader.request(ImageRequest(5, ImageSet.CAMERAS, 2))
    assert gate.started.wait(10)
    model.open(session_path)  # reopened: the cache and the jobs are forgotten
    gate.release.set()
    qtbot.wait(200)
    assert emitted == [] and len(loader.cache) == 0 and loader.current is None
    loader.shutdown()
