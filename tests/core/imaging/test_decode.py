"""Decoding JPEG files and YUYV frames, and every bad image input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.errors import ImageError
from handle_app.core.imaging.decode import decode_jpeg, read_image, yuyv_to_bgr
from handle_app.core.synth.sensor import bgr_to_yuyv, encode_jpeg
from handle_app.core.synth.sensor import yuyv_to_bgr as oracle_yuyv_to_bgr

LABEL = "cam_2/000002.jpg"


@pytest.fixture(scope="module")
def picture() -> np.ndarray:
    y, x = np.mgrid[0:48, 0:64]
    return np.stack([x * 4, y * 5, (x + y) * 2], axis=-1).astype(np.uint8)  # smooth gradients


def test_decode_round_trip(picture: np.ndarray) -> None:
    data = encode_jpeg(picture, quality=95)
    image = decode_jpeg(data, label=LABEL)
    assert image.shape == picture.shape and image.dtype == np.uint8
    assert np.abs(image.astype(int) - picture.astype(int)).mean() < 3.0


def test_decode_gives_opencv_s_pixels_exactly() -> None:
    """The decoder (simplejpeg) against an independent one: cv2.imdecode, pixel for pixel."""
    sample = Path(__file__).parents[3] / "sessions_sample" / "tip-to-tip"
    files = sorted((sample / "cam_2").glob("*.jpg"))[:3] + sorted((sample / "cam_3").glob("*.jpg"))[:2]
    assert files
    for path in files:
        data = path.read_bytes()
        expected = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        np.testing.assert_array_equal(decode_jpeg(data, label=path.name), expected)


def test_reduced_decode_is_the_image_at_a_fraction_of_its_size() -> None:
    path = Path(__file__).parents[3] / "sessions_sample" / "tip-to-tip" / "cam_1" / "000004.jpg"
    full = read_image(path, label="cam_1/000004.jpg")
    for reduction in (2, 4):
        small = read_image(path, label="cam_1/000004.jpg", reduction=reduction)
        size = (640 // reduction, 480 // reduction)
        assert small.shape == (size[1], size[0], 3)
        oracle = cv2.resize(full, size, interpolation=cv2.INTER_AREA)
        assert np.abs(small.astype(int) - oracle.astype(int)).mean() < 2.0
    odd = cv2.imencode(".jpg", np.full((481, 641, 3), 90, np.uint8))[1].tobytes()
    assert decode_jpeg(odd, label="x", reduction=2).shape == (241, 321, 3)  # sides rounded up
    with pytest.raises(ValueError, match="reduction"):
        read_image(path, label="x", reduction=3)


@pytest.mark.parametrize("reduction", [1, 2])
def test_truncated_or_foreign_file_is_refused_at_any_size(reduction: int) -> None:
    good = cv2.imencode(".jpg", np.full((48, 64, 3), 90, np.uint8))[1].tobytes()
    with pytest.raises(ImageError, match=r"cam_3/000008\.jpg: truncated JPEG"):
        decode_jpeg(good[: len(good) // 2], label="cam_3/000008.jpg", reduction=reduction)
    with pytest.raises(ImageError, match="not a JPEG"):
        decode_jpeg(b"GIF89a" + good, label="x.jpg", reduction=reduction)
    with pytest.raises(ImageError, match="empty"):
        decode_jpeg(b"", label="x.jpg", reduction=reduction)


def test_read_image(tmp_path: Path, picture: np.ndarray) -> None:
    path = tmp_path / "000002.jpg"
    path.write_bytes(encode_jpeg(picture))
    np.testing.assert_array_equal(read_image(path, label=LABEL), decode_jpeg(path.read_bytes(), label=LABEL))


@pytest.mark.parametrize(
    ("data", "problem"),
    [
        (b"", "empty"),
        (b"this is not an image at all", "not a JPEG"),
        (b"\x89PNG\r\n\x1a\n" + bytes(100), "not a JPEG"),
    ],
)
def test_bad_bytes(data: bytes, problem: str) -> None:
    with pytest.raises(ImageError, match=problem) as info:
        decode_jpeg(data, label=LABEL)
    assert LABEL in str(info.value)


def test_truncated_jpeg(picture: np.ndarray) -> None:
    data = encode_jpeg(picture)
    for cut in (len(data) // 2, len(data) - 2, 10):
        with pytest.raises(ImageError, match="truncated JPEG") as info:
            decode_jpeg(data[:cut], label=LABEL)
        assert LABEL in str(info.value)


def test_corrupt_jpeg_body(picture: np.ndarray) -> None:
    data = bytearray(encode_jpeg(picture))
    data[2:40] = bytes(38)  # headers zeroed: markers and tables gone, end marker kept
    with pytest.raises(ImageError, match=LABEL):
        decode_jpeg(bytes(data), label=LABEL)


def test_missing_and_empty_file(tmp_path: Path) -> None:
    with pytest.raises(ImageError, match=f"{LABEL}: image file is missing"):
        read_image(tmp_path / "000002.jpg", label=LABEL)
    (tmp_path / "empty.jpg").write_bytes(b"")
    with pytest.raises(ImageError, match=f"{LABEL}: image file is empty"):
        read_image(tmp_path / "empty.jpg", label=LABEL)


def test_yuyv_matches_thesis_equation(picture: np.ndarray) -> None:
    """OpenCV's conversion against eq. 2.5 as the synthetic sensor implements it."""
    rng = np.random.default_rng(7)
    for image in (picture, rng.integers(0, 256, (30, 40, 3), dtype=np.uint8)):
        yuyv = bgr_to_yuyv(image)
        ours = yuyv_to_bgr(yuyv).astype(int)
        oracle = oracle_yuyv_to_bgr(yuyv).astype(int)
        assert ours.shape == image.shape
        assert np.abs(ours - oracle).max() <= 2


@pytest.mark.parametrize(
    "frame",
    [
        np.zeros((4, 6), np.uint8),
        np.zeros((4, 8, 2), np.uint8),
        np.zeros((4, 8), np.float32),
        np.zeros((0, 8), np.uint8),
    ],
)
def test_yuyv_bad_frame(frame: np.ndarray) -> None:
    with pytest.raises(ImageError, match="camera 1"):
        yuyv_to_bgr(frame, label="camera 1")
