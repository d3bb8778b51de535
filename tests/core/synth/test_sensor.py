"""The synthetic PS Eye: gamma, noise, the Y'CbCr 4:2:2 round trip (thesis 2.3), JPEG."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handle_app.core.errors import SynthError
from handle_app.core.synth.sensor import (
    SensorModel,
    bgr_to_yuyv,
    capture_bgr,
    capture_yuyv,
    encode_jpeg,
    encode_srgb,
    encode_srgb_8bit,
    gaussian_noise,
    quantize,
    yuyv_to_bgr,
)


def _random_bgr(seed: int, shape: tuple[int, int] = (48, 64)) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, size=(*shape, 3), dtype=np.uint8)


def test_yuyv_to_bgr_matches_opencv() -> None:
    # Legal studio-range bytes (Y' 16-235, Cb Cr 16-240), also combinations out of the
    # RGB gamut that must be clipped. (Below Y' = 16 OpenCV clamps Y' first; eq. 2.5 does not.)
    rng = np.random.default_rng(1)
    yuyv = rng.integers(16, 241, size=(48, 128), dtype=np.uint8)
    yuyv[:, 0::2] = rng.integers(16, 236, size=(48, 64), dtype=np.uint8)
    reference = cv2.cvtColor(yuyv.reshape(48, 64, 2), cv2.COLOR_YUV2BGR_YUY2)
    ours = yuyv_to_bgr(yuyv)
    assert ours.shape == (48, 64, 3) and ours.dtype == np.uint8
    assert np.abs(ours.astype(int) - reference).max() <= 1


def test_bgr_to_yuyv_matches_opencv() -> None:
    image = _random_bgr(2)
    reference = cv2.cvtColor(image, cv2.COLOR_BGR2YUV_YUY2).reshape(48, 128)
    ours = bgr_to_yuyv(image)
    assert ours.shape == (48, 128) and ours.dtype == np.uint8
    assert np.abs(ours.astype(int) - reference).max() <= 1


def test_yuyv_layout_and_studio_range() -> None:
    image = np.zeros((2, 4, 3), dtype=np.uint8)
    image[:, 2:] = 255  # black pair, white pair
    yuyv = bgr_to_yuyv(image)
    np.testing.assert_array_equal(yuyv[0], [16, 128, 16, 128, 235, 128, 235, 128])  # Y0 U Y1 V
    blue = np.zeros((1, 2, 3), dtype=np.uint8)
    blue[..., 0] = 255
    assert tuple(bgr_to_yuyv(blue)[0]) == (41, 240, 41, 110)  # BT.601 studio-range blue


def test_round_trip_loses_only_chroma_detail() -> None:
    # Pairs of equal colour survive within the conversion's rounding; a pair of
    # different colours keeps its luma but shares its chroma.
    rng = np.random.default_rng(3)
    pairs = rng.integers(30, 220, size=(40, 32, 3), dtype=np.uint8)
    image = np.repeat(pairs, 2, axis=1)
    assert np.abs(yuyv_to_bgr(bgr_to_yuyv(image)).astype(int) - image).max() <= 2
    mixed = np.array([[[60, 60, 160], [60, 160, 60]]], dtype=np.uint8)  # reddish | greenish
    back = yuyv_to_bgr(bgr_to_yuyv(mixed)).astype(int)
    assert back[0, 0, 2] < 150 and back[0, 1, 1] < 150  # each lost some of its own colour
    difference = back[0, 0] - back[0, 1]  # one shared chroma: they differ by luma alone
    assert np.ptp(difference) <= 2


def test_noise_has_the_asked_sigma() -> None:
    rng = np.random.default_rng(4)
    noise = gaussian_noise(rng, (1000, 1000), 2.5)
    assert noise.dtype == np.float32
    assert noise.std() == pytest.approx(2.5, rel=0.01)
    assert abs(noise.mean()) < 0.01
    assert np.mean(np.abs(noise) < 2.5) == pytest.approx(0.6827, abs=0.005)  # Gaussian, not uniform
    # After 8-bit quantisation: sigma^2 + 1/12 around the exact level (the noise dithers).
    grey = np.full((500, 500, 3), 0.2, dtype=np.float32)
    noisy = quantize(grey, noise_sigma=3.0, rng=np.random.default_rng(5)).astype(np.float64)
    assert noisy.std() == pytest.approx(np.sqrt(9.0 + 1.0 / 12.0), rel=0.02)
    assert noisy.mean() == pytest.approx(255.0 * float(encode_srgb(np.array(0.2))), abs=0.05)
    assert quantize(grey)[0, 0, 0] == 124  # without noise: the rounded level


def test_noise_is_seeded() -> None:
    image = np.full((20, 20, 3), 0.3, dtype=np.float32)
    a = capture_bgr(image, rng=np.random.default_rng(7))
    b = capture_bgr(image, rng=np.random.default_rng(7))
    c = capture_bgr(image, rng=np.random.default_rng(8))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    with pytest.raises(SynthError, match="Generator"):
        quantize(image, noise_sigma=1.0)


def test_srgb_encoding() -> None:
    assert float(encode_srgb(np.array(0.5))) == pytest.approx(0.7354, abs=1e-4)
    assert float(encode_srgb(np.array(0.0))) == 0.0 and float(encode_srgb(np.array(1.0))) == pytest.approx(
        1.0
    )
    ramp = np.linspace(0.0, 1.2, 100_001, dtype=np.float32)
    exact = encode_srgb(ramp) * 255.0
    assert np.abs(encode_srgb_8bit(ramp) - exact).max() < 0.05
    # Channel order: linear RGB in, OpenCV BGR out; black stays 0 without noise.
    image = np.zeros((2, 2, 3), dtype=np.float32)
    image[0, 0] = (1.0, 0.0, 0.0)
    out = quantize(image)
    assert tuple(out[0, 0]) == (0, 0, 255) and out[1, 1].max() == 0


def test_capture_outputs() -> None:
    linear = np.zeros((480, 640, 3), dtype=np.float32)
    linear[200:260, 300:360] = (0.6, 0.1, 0.1)
    rng = np.random.default_rng(9)
    yuyv = capture_yuyv(linear, rng=rng)
    assert yuyv.shape == (480, 1280) and yuyv.dtype == np.uint8
    bgr = capture_bgr(linear, sensor=SensorModel(noise_sigma=0.0))
    assert bgr.shape == (480, 640, 3)
    red = bgr[230, 330]
    assert red[2] > 150 and red[1] < 120 and red[0] < 120
    plain = capture_bgr(linear, sensor=SensorModel(noise_sigma=0.0, chroma_subsampling=False))
    np.testing.assert_array_equal(plain, quantize(linear))


def test_jpeg_decodes_to_the_right_size() -> None:
    image = capture_bgr(np.full((480, 640, 3), 0.25, dtype=np.float32), rng=np.random.default_rng(10))
    data = encode_jpeg(image)
    assert data[:2] == b"\xff\xd8"
    decoded = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (480, 640, 3)
    assert np.abs(decoded.astype(int) - image).mean() < 3.0
    assert len(encode_jpeg(image, 50)) < len(encode_jpeg(image, 95))


def test_bad_sensor_requests() -> None:
    with pytest.raises(SynthError, match="quality"):
        encode_jpeg(np.zeros((8, 8, 3), np.uint8), 101)
    with pytest.raises(SynthError, match="quality"):
        SensorModel(jpeg_quality=-1)
    with pytest.raises(SynthError, match="exposure"):
        SensorModel(exposure=0.0)
    with pytest.raises(SynthError, match="even"):
        bgr_to_yuyv(np.zeros((2, 3, 3), np.uint8))
    with pytest.raises(SynthError, match="YUYV"):
        yuyv_to_bgr(np.zeros((2, 6), np.uint8))
    with pytest.raises(SynthError, match="RGB"):
        quantize(np.zeros((4, 4), np.float32))
