"""A small ray-casting renderer of spheres: Lambertian shading, several samples per pixel (soft,
anti-aliased edges), lens distortion through each camera's own ``k1 k2 p1 p2 k3`` model (every
sample's ray comes from undistorting its pixel position), sensor noise, JPEG at quality 90.

It shares no code with ``handle_app.core.synth``: only numpy and OpenCV.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from independent_rig.hand import Sphere
from independent_rig.rig import Camera

Array = npt.NDArray[np.float64]

# linear-RGB albedo of each marker colour this rig uses
ALBEDO = {
    "red": (0.80, 0.045, 0.035),
    "yellow": (0.82, 0.62, 0.04),
    "green": (0.06, 0.55, 0.10),
    "azure": (0.03, 0.30, 0.85),
    "magenta": (0.62, 0.04, 0.50),
}
GLOVE_ALBEDO = (0.045, 0.045, 0.05)
_AMBIENT = 0.22
_DIFFUSE = 0.95
# direction towards the light in the reference frame: above, in front, a little to the right
LIGHT_REF = np.array([0.25, -0.75, -0.6]) / np.linalg.norm([0.25, -0.75, -0.6])


@dataclass
class Rays:
    """Unit view rays (Hs, Ws, 3) float32 of every sample of one camera; ``samples`` per axis."""

    directions: npt.NDArray[np.float32]
    samples: int


def camera_rays(camera: Camera, samples: int) -> Rays:
    """The ray of each of samples x samples positions in every pixel (pixel centres at integers)."""
    offs = (np.arange(samples) + 0.5) / samples - 0.5
    us = (np.arange(camera.width)[:, None] + offs[None, :]).reshape(-1)
    vs = (np.arange(camera.height)[:, None] + offs[None, :]).reshape(-1)
    uu, vv = np.meshgrid(us, vs)
    pts = np.stack([uu.ravel(), vv.ravel()], axis=1).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10)
    norm = cv2.undistortPoints(pts, camera.K, camera.D, None, None, None, crit).reshape(-1, 2)
    d = np.concatenate([norm, np.ones((norm.shape[0], 1))], axis=1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return Rays(d.reshape(uu.shape[0], uu.shape[1], 3).astype(np.float32), samples)


@dataclass
class Rendered:
    """One camera's 8-bit BGR image (H, W, 3) and, per marker index, the share of its projected
    samples (inside the image) where it is the front-most surface, and whether its centre lies
    inside the image by at least its radius."""

    image: npt.NDArray[np.uint8]
    unoccluded: list[float]
    in_image: list[bool]


@functools.cache
def _background(height: int, width: int, samples: int) -> npt.NDArray[np.float32]:
    """A grey wall (linear RGB) with a soft vertical gradient and two darker panels."""
    hs, ws = height * samples, width * samples
    g = np.linspace(0.16, 0.10, hs, dtype=np.float32)[:, None]
    img = np.repeat(np.repeat(g, ws, axis=1)[:, :, None], 3, axis=2)
    img[:, : ws // 7] *= 0.55
    img[int(hs * 0.82) :, int(ws * 0.7) :] *= 0.6
    img *= np.array([1.0, 1.0, 1.05], dtype=np.float32)
    return img


def render(camera: Camera, rays: Rays, spheres: list[Sphere], rng: np.random.Generator) -> Rendered:
    """Render spheres given in this camera's frame (their centres already transformed)."""
    s = rays.samples
    hs, ws = camera.height * s, camera.width * s
    color = _background(camera.height, camera.width, s).copy()
    depth = np.full((hs, ws), np.inf, dtype=np.float32)
    ident = np.full((hs, ws), -1, dtype=np.int32)
    light = (camera.ref2cam_rotation @ LIGHT_REF).astype(np.float32)
    fx = float(camera.K[0, 0])
    n_markers = sum(1 for sp in spheres if sp.kind != "glove")
    hit_counts = np.zeros(n_markers, dtype=np.int64)
    in_image = [False] * n_markers
    centres = np.array([sp.centre for sp in spheres])
    uv = camera.project(centres)
    for idx, sp in enumerate(spheres):
        cz = float(sp.centre[2])
        if cz <= sp.radius * 1.5:
            continue
        r_px = fx * sp.radius / np.sqrt(cz * cz - sp.radius * sp.radius) * 1.3 + 2.0
        u, v = uv[idx]
        if idx < n_markers:
            in_image[idx] = bool(
                r_px <= u <= camera.width - 1 - r_px and r_px <= v <= camera.height - 1 - r_px
            )
        c0 = max(0, int(np.floor((u - r_px + 0.5) * s)))
        c1 = min(ws, int(np.ceil((u + r_px + 0.5) * s)))
        r0 = max(0, int(np.floor((v - r_px + 0.5) * s)))
        r1 = min(hs, int(np.ceil((v + r_px + 0.5) * s)))
        if c0 >= c1 or r0 >= r1:
            continue
        d = rays.directions[r0:r1, c0:c1]
        cen = sp.centre.astype(np.float32)
        b = d @ cen
        disc = b * b - (float(cen @ cen) - sp.radius * sp.radius)
        hit = disc > 0.0
        if not hit.any():
            continue
        t = b - np.sqrt(np.where(hit, disc, 0.0))
        if idx < n_markers:
            hit_counts[idx] = int(hit.sum())
        zbuf = depth[r0:r1, c0:c1]
        front = hit & (t > 0.0) & (t < zbuf)
        if not front.any():
            continue
        tf = t[front]
        normal = (tf[:, None] * d[front] - cen) / sp.radius
        shade = _AMBIENT + _DIFFUSE * np.clip(normal @ light, 0.0, None)
        albedo = np.array(GLOVE_ALBEDO if sp.color is None else ALBEDO[sp.color], dtype=np.float32)
        color[r0:r1, c0:c1][front] = shade[:, None] * albedo
        zbuf[front] = tf
        ident[r0:r1, c0:c1][front] = idx
    front_counts = np.bincount(ident[ident >= 0].ravel(), minlength=len(spheres))[:n_markers]
    unoccluded = [float(front_counts[i] / hit_counts[i]) if hit_counts[i] else 0.0 for i in range(n_markers)]
    lin = color.reshape(camera.height, s, camera.width, s, 3).mean(axis=(1, 3))
    srgb = np.where(
        lin <= 0.0031308, 12.92 * lin, 1.055 * np.power(np.clip(lin, 0.0031308, None), 1 / 2.4) - 0.055
    )
    img = srgb * 255.0 + rng.normal(0.0, 1.6, size=srgb.shape)
    rgb = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    return Rendered(np.ascontiguousarray(rgb[:, :, ::-1]), unoccluded, in_image)


def encode_jpeg(bgr: npt.NDArray[np.uint8], quality: int = 90) -> bytes:
    """JPEG bytes of a BGR image (OpenCV's encoder, 4:2:0 chroma)."""
    ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()
