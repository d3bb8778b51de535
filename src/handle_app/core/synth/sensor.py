"""From rendered linear RGB to the bytes a PlayStation Eye delivers and the recorder stores.

The stages follow the camera (thesis 2.1-2.3, 5.1.1): the sensor's linear light is
scaled by the exposure, gamma-encoded (sRGB curve) and quantised to 8 bits with
Gaussian sensor noise; the camera converts to Y'CbCr (ITU-R BT.601, studio range) with
4:2:2 horizontal chroma subsampling and sends packed YUYV; the host converts back to
RGB with the thesis's eq. 2.5 (clipped to 0-255) and the recorder stores JPEG.

Images are OpenCV's BGR channel order, uint8, (H, W, 3); YUYV frames are (H, 2 W)
uint8, ``Y0 U Y1 V`` per pair of pixels (V4L2 ``V4L2_PIX_FMT_YUYV``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from statistics import NormalDist

import cv2
import numpy as np

from handle_app.core.errors import SynthError

JPEG_QUALITY = 90
"""Default JPEG quality of stored frames."""

NOISE_SIGMA = 2.0
"""Default sensor noise, standard deviation in 8-bit levels per RGB channel."""

_NOISE_LEVELS = 1 << 16
_TABLE_LEVELS = 1 << 16


@dataclass(frozen=True)
class SensorModel:
    """How a synthetic PS Eye turns light into bytes.

    Attributes:
        exposure: factor on the linear image before encoding (1: a white surface fully
            lit is just white).
        noise_sigma: Gaussian noise in 8-bit levels, added per RGB channel after gamma
            encoding and before quantisation; 0 for none.
        chroma_subsampling: pass the image through the camera's YUYV (4:2:2) round trip.
        jpeg_quality: 0-100, for :func:`encode_jpeg`.
    """

    exposure: float = 1.0
    noise_sigma: float = NOISE_SIGMA
    chroma_subsampling: bool = True
    jpeg_quality: int = JPEG_QUALITY

    def __post_init__(self) -> None:
        if not self.exposure > 0:
            raise SynthError(f"exposure must be positive, is {self.exposure}")
        if not self.noise_sigma >= 0:
            raise SynthError(f"noise sigma must not be negative, is {self.noise_sigma}")
        if not 0 <= self.jpeg_quality <= 100:
            raise SynthError(f"JPEG quality must be 0-100, is {self.jpeg_quality}")


def encode_srgb(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer curve: linear light (...) in [0, 1] (clipped) to encoded (...) in [0, 1]."""
    x = np.clip(np.asarray(linear, dtype=np.float32), 0.0, 1.0)
    low = x * np.float32(12.92)
    high = np.float32(1.055) * np.power(x, np.float32(1.0 / 2.4)) - np.float32(0.055)
    return np.where(x <= 0.0031308, low, high)


@functools.cache
def _srgb_table() -> np.ndarray:
    """(65536,) float32 ``255 * encode_srgb(k / 65535)``."""
    return encode_srgb(
        np.arange(_TABLE_LEVELS, dtype=np.float32) / np.float32(_TABLE_LEVELS - 1)
    ) * np.float32(255)


def encode_srgb_8bit(linear: np.ndarray) -> np.ndarray:
    """``255 * encode_srgb(linear)`` (...) float32, by a table over 16-bit linear levels.

    The linear value is rounded to 1/65535 first: at most 0.05 of an 8-bit level.
    """
    index = np.asarray(linear, dtype=np.float32) * np.float32(_TABLE_LEVELS - 1) + np.float32(0.5)
    np.clip(index, 0.0, _TABLE_LEVELS - 0.5, out=index)
    return np.take(_srgb_table(), index.astype(np.uint16))


@functools.cache
def _normal_quantiles() -> np.ndarray:
    """(65536,) float32 standard normal quantiles at ``(k + 0.5) / 65536``, unit variance."""
    dist = NormalDist()
    q = np.array([dist.inv_cdf((k + 0.5) / _NOISE_LEVELS) for k in range(_NOISE_LEVELS // 2)])
    q = np.concatenate([q, -q[::-1]])
    q /= np.sqrt(np.mean(q * q))  # the table's variance is exactly 1
    return q.astype(np.float32)


def gaussian_noise(rng: np.random.Generator, shape: tuple[int, ...], sigma: float) -> np.ndarray:
    """Zero-mean Gaussian noise of standard deviation ``sigma``, float32 of ``shape``.

    Drawn by inverse transform from 16-bit uniform integers (a table of 65536 normal
    quantiles, tails cut at 4.3 sigma): about three times faster than
    ``rng.standard_normal`` and indistinguishable after 8-bit quantisation.
    """
    index = rng.integers(0, _NOISE_LEVELS, size=shape, dtype=np.uint16)
    return np.take(_normal_quantiles() * np.float32(sigma), index)


def _lit_window(image: np.ndarray) -> tuple[slice, slice] | None:
    """Rows and columns bounding the non-black pixels of (H, W, 3) ``image``, None if all black."""
    height, width = image.shape[:2]
    rows = np.flatnonzero(image.reshape(height, width * 3).max(axis=1) > 0)
    if len(rows) == 0:
        return None
    band = image[rows[0] : rows[-1] + 1].reshape(-1, width * 3)
    cols = np.flatnonzero(band.max(axis=0).reshape(width, 3).max(axis=1) > 0)
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


def quantize(
    linear_rgb: np.ndarray,
    *,
    exposure: float = 1.0,
    noise_sigma: float = 0.0,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """Linear RGB (H, W, 3) float to 8-bit gamma-encoded BGR (H, W, 3) uint8 with noise.

    ``round(255 * encode_srgb(exposure * linear) + noise)``, clipped to 0-255.

    Raises:
        SynthError: noise is asked for without a generator, or the image is not RGB.
    """
    image = np.asarray(linear_rgb, dtype=np.float32)
    if image.ndim != 3 or image.shape[2] != 3:
        raise SynthError(f"expected an (H, W, 3) RGB image, got shape {image.shape}")
    if noise_sigma > 0:
        if rng is None:
            raise SynthError("sensor noise needs a numpy.random.Generator")
        encoded = gaussian_noise(rng, image.shape, noise_sigma)
        encoded += np.float32(0.5)
    else:
        encoded = np.full(image.shape, 0.5, dtype=np.float32)
    window = _lit_window(image)  # renderings are mostly black background: encode only the rest
    if window is not None:
        rows, cols = window
        encoded[rows, cols] += encode_srgb_8bit(image[rows, cols, ::-1] * np.float32(exposure))
    np.clip(encoded, 0.0, 255.499, out=encoded)
    return encoded.astype(np.uint8)  # truncating value + 0.5 rounds


# BT.601 studio range, rows Y' Cb Cr, columns B G R and offset (8-bit values).
_BGR_TO_YCBCR = (
    np.array(
        [
            [24.966, 128.553, 65.481, 16.0 * 255.0],
            [112.0, -74.203, -37.797, 128.0 * 255.0],
            [-18.214, -93.786, 112.0, 128.0 * 255.0],
        ]
    )
    / 255.0
)
# Thesis eq. 2.5, rows B G R, columns Y' Cb Cr and offset.
_YCBCR_TO_BGR = np.array(
    [
        [1.164, 2.018, 0.0, -1.164 * 16.0 - 2.018 * 128.0],
        [1.164, -0.391, -0.813, -1.164 * 16.0 + (0.391 + 0.813) * 128.0],
        [1.164, 0.0, 1.596, -1.164 * 16.0 - 1.596 * 128.0],
    ]
)


def bgr_to_yuyv(image: np.ndarray) -> np.ndarray:
    """BGR (H, W, 3) uint8 to packed YUYV (H, 2 W) uint8: BT.601 studio range, 4:2:2.

    ``Y' = 16 + (65.481 R + 128.553 G + 24.966 B) / 255``,
    ``Cb = 128 + (-37.797 R - 74.203 G + 112 B) / 255``,
    ``Cr = 128 + (112 R - 93.786 G - 18.214 B) / 255``; each pair of pixels shares the
    Cb and Cr of its mean colour (the same as the mean of their Cb and Cr). W must be even.
    """
    bgr = np.asarray(image)
    if bgr.ndim != 3 or bgr.shape[2] != 3 or bgr.dtype != np.uint8:
        raise SynthError(f"expected an (H, W, 3) uint8 BGR image, got {bgr.dtype} {bgr.shape}")
    height, width = bgr.shape[:2]
    if width % 2:
        raise SynthError(f"YUYV needs an even image width, got {width}")
    luma = cv2.transform(bgr, _BGR_TO_YCBCR[:1])  # (H, W) uint8, rounded and saturated
    pairs = cv2.add(bgr[:, 0::2], bgr[:, 1::2], dtype=cv2.CV_32F) * np.float32(0.5)  # (H, W/2, 3) means
    chroma = cv2.transform(pairs, _BGR_TO_YCBCR[1:].astype(np.float32))  # (H, W/2, 2) float
    out = np.empty((height, width * 2), dtype=np.uint8)
    out[:, 0::2] = luma.reshape(height, width)
    out[:, 1::2] = np.clip(chroma + np.float32(0.5), 0.0, 255.0).astype(np.uint8).reshape(height, width)
    return out


def yuyv_to_bgr(yuyv: np.ndarray) -> np.ndarray:
    """Packed YUYV (H, 2 W) uint8 to BGR (H, W, 3) uint8 by thesis eq. 2.5, clipped.

    ``R = 1.164 (Y' - 16) + 1.596 (Cr - 128)``,
    ``G = 1.164 (Y' - 16) - 0.813 (Cr - 128) - 0.391 (Cb - 128)``,
    ``B = 1.164 (Y' - 16) + 2.018 (Cb - 128)``; both pixels of a pair use its chroma.
    """
    packed = np.asarray(yuyv)
    if packed.ndim != 2 or packed.dtype != np.uint8 or packed.shape[1] % 4:
        raise SynthError(
            f"expected an (H, 2 W) uint8 YUYV frame with even W, got {packed.dtype} {packed.shape}"
        )
    height, width = packed.shape[0], packed.shape[1] // 2
    ycbcr = np.empty((height, width, 3), dtype=np.uint8)
    ycbcr[..., 0] = packed[:, 0::2]
    ycbcr[:, 0::2, 1] = ycbcr[:, 1::2, 1] = packed[:, 1::4]
    ycbcr[:, 0::2, 2] = ycbcr[:, 1::2, 2] = packed[:, 3::4]
    return cv2.transform(ycbcr, _YCBCR_TO_BGR)  # rounded and saturated to 0-255


def capture_yuyv(
    linear_rgb: np.ndarray, *, sensor: SensorModel | None = None, rng: np.random.Generator | None = None
) -> np.ndarray:
    """What the camera sends: (H, 2 W) uint8 YUYV of a linear RGB (H, W, 3) rendering."""
    sensor = sensor or SensorModel()
    bgr = quantize(linear_rgb, exposure=sensor.exposure, noise_sigma=sensor.noise_sigma, rng=rng)
    return bgr_to_yuyv(bgr)


def capture_bgr(
    linear_rgb: np.ndarray, *, sensor: SensorModel | None = None, rng: np.random.Generator | None = None
) -> np.ndarray:
    """What the host holds after conversion: (H, W, 3) uint8 BGR of a linear RGB rendering.

    With ``sensor.chroma_subsampling`` the image has been through the YUYV round trip.
    """
    sensor = sensor or SensorModel()
    bgr = quantize(linear_rgb, exposure=sensor.exposure, noise_sigma=sensor.noise_sigma, rng=rng)
    return yuyv_to_bgr(bgr_to_yuyv(bgr)) if sensor.chroma_subsampling else bgr


def encode_jpeg(image: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    """JPEG bytes of a BGR (H, W, 3) uint8 image (cv2.imencode, OpenCV's default 4:2:0)."""
    if not 0 <= quality <= 100:
        raise SynthError(f"JPEG quality must be 0-100, is {quality}")
    ok, data = cv2.imencode(".jpg", np.ascontiguousarray(image), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise SynthError(f"OpenCV could not encode a {image.shape} image as JPEG")
    return data.tobytes()
