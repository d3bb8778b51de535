"""The thesis's three-camera rig (tables 6.5-6.8) as exact synthetic cameras.

Cameras are numbered 1 (left), 2 (middle, the reference) and 3 (right). Pair 1 is
(left camera 1, right camera 2), pair 2 is (left camera 2, right camera 3); a pair's
transform follows Bouguet / OpenCV, ``X_right = R @ X_left + T`` in mm.

The camera model is OpenCV's pinhole model with distortion ``k1 k2 p1 p2 k3``: a point
``X_cam`` maps to normalised ``x = X/Z, y = Y/Z``, then

    r2 = x^2 + y^2,  radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
    x_d = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
    y_d = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
    u = fx x_d + cx,  v = fy y_d + cy

with pixel (0, 0) the centre of the top-left pixel (OpenCV's convention).

Thesis values. The tables print the rotation vectors under "(deg.)" but they are the
toolbox's ``om``, a Rodrigues vector in radians: with them the baselines are the
331.0562 mm and 331.7844 mm the thesis states and the optical axes converge about
660 mm in front of camera 2 (both checked in the tests). Camera 2 appears twice
(pair 1 right, pair 2 left) with slightly different intrinsics; the synthetic rig has
one camera 2 and uses **pair 2's left-camera values** (table 6.7), the estimate with
the lower reprojection error in table 6.4 (0.077/0.081 px against 0.090/0.087 px).
Both pair files written by :func:`write_rig` carry those same values, so they describe
exactly the cameras that are rendered. The stereo transforms are the tables' own.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.errors import SynthError
from handle_app.core.session.stereo import StereoCalibration, write_stereo
from handle_app.core.transforms import invert_rigid, rigid

IMAGE_SIZE = (640, 480)
"""(width, height) of a PlayStation Eye frame in pixels."""

UNDISTORT_TOLERANCE = 1e-12
"""Newton iterations stop once every normalised residual is below this."""
UNDISTORT_MAX_ITERATIONS = 20
RAY_CHUNK_ROWS = 48


@dataclass(frozen=True)
class Intrinsics:
    """One camera's intrinsics as the Bouguet toolbox prints them (tables 6.5, 6.7)."""

    focal: tuple[float, float]
    principal: tuple[float, float]
    radial: tuple[float, float]
    tangential: tuple[float, float]

    def camera_matrix(self) -> np.ndarray:
        """(3, 3) K, no skew."""
        (fx, fy), (cx, cy) = self.focal, self.principal
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])

    def distortion(self) -> np.ndarray:
        """(5,) OpenCV ``k1 k2 p1 p2 k3`` with ``k3 = 0`` (the toolbox's default)."""
        return np.array([*self.radial, *self.tangential, 0.0])


# Table 6.5: first stereo pair (its right camera, camera 2 again, is not used: see the module docstring).
PAIR1_LEFT = Intrinsics(
    (539.59297, 544.48877), (289.59646, 259.95388), (-0.10789, 0.15179), (-0.00109, -0.00116)
)
# Table 6.6 (rotation vector in radians, see the module docstring).
PAIR1_OM = (0.02876, 0.49873, 0.00954)
PAIR1_T = (-321.18156, -3.65293, 80.17039)
# Table 6.7: second stereo pair.
PAIR2_LEFT = Intrinsics(
    (542.04782, 547.44179), (314.79313, 237.90660), (-0.11092, 0.15687), (-0.00248, -0.00181)
)
PAIR2_RIGHT = Intrinsics(
    (543.95326, 547.90733), (329.75157, 229.84456), (-0.11636, 0.16046), (-0.00015, -0.00474)
)
# Table 6.8.
PAIR2_OM = (0.02233, 0.50637, -0.00035)
PAIR2_T = (-320.54696, -1.92223, 85.59715)

CAMERA_2_INTRINSICS = PAIR2_LEFT
"""The one camera 2 of the synthetic rig (see the module docstring)."""


def distort_normalized(xy: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Apply OpenCV's distortion to undistorted normalised coordinates.

    Args:
        xy: (..., 2) undistorted normalised coordinates ``X/Z, Y/Z``.
        D: (5,) ``k1 k2 p1 p2 k3``.

    Returns:
        (..., 2) distorted normalised coordinates (pixels are ``K`` applied to them).
    """
    k1, k2, p1, p2, k3 = (float(c) for c in D)
    x, y = xy[..., 0], xy[..., 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.stack([xd, yd], axis=-1)


def undistort_normalized(xy_distorted: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Invert :func:`distort_normalized` exactly by Newton's method (float64).

    Args:
        xy_distorted: (..., 2) distorted normalised coordinates ``K^-1 (u, v, 1)``.
        D: (5,) ``k1 k2 p1 p2 k3``.

    Returns:
        (..., 2) undistorted normalised coordinates: the ray ``(x, y, 1)`` in the camera
        frame whose image is the given point, to ``UNDISTORT_TOLERANCE``.

    Raises:
        SynthError: the iteration does not converge, or converges where the radial
            model has folded back (no real ray: the point lies beyond the lens model's
            valid field).
    """
    k1, k2, p1, p2, k3 = (float(c) for c in D)
    target = np.asarray(xy_distorted, dtype=np.float64)
    xd, yd = target[..., 0], target[..., 1]
    x, y = xd.copy(), yd.copy()
    for _ in range(UNDISTORT_MAX_ITERATIONS):
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        dradial = k1 + r2 * (2.0 * k2 + r2 * 3.0 * k3)  # d radial / d r2
        fx = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) - xd
        fy = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y - yd
        # Jacobian of (fx, fy) with respect to (x, y).
        jxx = radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x
        jxy = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y
        jyx = jxy
        jyy = radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x
        det = jxx * jyy - jxy * jyx
        if float(np.max(np.abs(fx), initial=0.0)) < UNDISTORT_TOLERANCE and (
            float(np.max(np.abs(fy), initial=0.0)) < UNDISTORT_TOLERANCE
        ):
            # A root where the radial model has folded back (r * radial(r) not rising
            # from the centre) is no real ray.
            if np.any(radial <= 0.0) or np.any(radial + 2.0 * r2 * dradial <= 0.0):
                break
            return np.stack([x, y], axis=-1)
        x = x - (jyy * fx - jxy * fy) / det
        y = y - (jxx * fy - jyx * fx) / det
    raise SynthError("lens undistortion did not converge; the distortion is too strong for this image region")


def subsample_offsets(supersample: int) -> np.ndarray:
    """(S*S, 2) sub-sample positions ``(du, dv)`` relative to a pixel centre, row-major.

    A pixel ``(u, v)`` covers ``u - 0.5 .. u + 0.5``; its ``S x S`` sub-samples sit at
    the centres of an even ``S x S`` grid over that square.
    """
    if supersample < 1:
        raise SynthError(f"supersample must be at least 1, is {supersample}")
    steps = (np.arange(supersample) + 0.5) / supersample - 0.5
    dv, du = np.meshgrid(steps, steps, indexing="ij")
    return np.stack([du.ravel(), dv.ravel()], axis=-1)


@dataclass(frozen=True, eq=False)
class CameraModel:
    """One calibrated camera: OpenCV intrinsics plus its pose in the reference frame.

    Attributes:
        number: 1, 2 or 3.
        K: (3, 3) camera matrix.
        D: (5,) distortion ``k1 k2 p1 p2 k3``.
        image_size: (width, height) in pixels.
        ref2cam: (4, 4) maps reference-frame points (mm) to this camera's frame.
    """

    number: int
    K: np.ndarray
    D: np.ndarray
    image_size: tuple[int, int]
    ref2cam: np.ndarray
    _rays: dict[int, np.ndarray] = field(default_factory=dict, init=False, repr=False)
    _ray_chunks: dict[int, np.ndarray] = field(default_factory=dict, init=False, repr=False)
    _bounds: dict[float, tuple[float, float, float, float]] = field(
        default_factory=dict, init=False, repr=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", np.asarray(self.K, dtype=np.float64).reshape(3, 3))
        object.__setattr__(self, "D", np.asarray(self.D, dtype=np.float64).reshape(5))
        object.__setattr__(self, "ref2cam", np.asarray(self.ref2cam, dtype=np.float64).reshape(4, 4))
        R = self.ref2cam[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise SynthError(f"camera {self.number}: ref2cam is not a rigid transform")

    @property
    def R(self) -> np.ndarray:
        """(3, 3) rotation part of ``ref2cam``."""
        return self.ref2cam[:3, :3]

    @property
    def t(self) -> np.ndarray:
        """(3,) translation part of ``ref2cam`` (mm)."""
        return self.ref2cam[:3, 3]

    @property
    def cam2ref(self) -> np.ndarray:
        """(4, 4) maps this camera's frame to the reference frame."""
        return invert_rigid(self.ref2cam)

    @property
    def optical_centre(self) -> np.ndarray:
        """(3,) the centre of projection in the reference frame (mm)."""
        return -self.R.T @ self.t

    @property
    def optical_axis(self) -> np.ndarray:
        """(3,) unit viewing direction (camera +Z) in the reference frame."""
        return self.R.T @ np.array([0.0, 0.0, 1.0])

    def to_camera(self, points_ref: np.ndarray) -> np.ndarray:
        """(N, 3) reference-frame points to (N, 3) camera-frame points."""
        points = np.asarray(points_ref, dtype=np.float64).reshape(-1, 3)
        return points @ self.R.T + self.t

    def project(self, points_ref: np.ndarray) -> np.ndarray:
        """(N, 3) reference-frame points (mm) to (N, 2) distorted pixels (cv2.projectPoints)."""
        points = np.asarray(points_ref, dtype=np.float64).reshape(-1, 3)
        if len(points) == 0:
            return np.zeros((0, 2))
        rvec, _ = cv2.Rodrigues(self.R)
        pixels, _ = cv2.projectPoints(points, rvec, self.t, self.K, self.D)
        return pixels.reshape(-1, 2)

    def normalized_to_pixels(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) undistorted normalised coordinates to (..., 2) pixels, in numpy."""
        xy_d = distort_normalized(np.asarray(xy, dtype=np.float64), self.D)
        K = self.K
        return np.stack([K[0, 0] * xy_d[..., 0] + K[0, 2], K[1, 1] * xy_d[..., 1] + K[1, 2]], axis=-1)

    def pixels_to_normalized(self, uv: np.ndarray) -> np.ndarray:
        """(..., 2) pixels to (..., 2) undistorted normalised coordinates (exact inverse)."""
        uv = np.asarray(uv, dtype=np.float64)
        K = self.K
        xd = (uv[..., 0] - K[0, 2]) / K[0, 0]
        yd = (uv[..., 1] - K[1, 2]) / K[1, 1]
        return undistort_normalized(np.stack([xd, yd], axis=-1), self.D)

    def normalized_bounds(self, margin_px: float = 16.0) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the undistorted image border grown by ``margin_px``.

        Every ray through a pixel of the image (and ``margin_px`` around it) has its
        normalised ``(x, y)`` inside these bounds.
        """
        bounds = self._bounds.get(margin_px)
        if bounds is None:
            width, height = self.image_size
            us = np.linspace(-0.5 - margin_px, width - 0.5 + margin_px, 4 * width)
            vs = np.linspace(-0.5 - margin_px, height - 0.5 + margin_px, 4 * height)
            border = np.concatenate(
                [
                    np.stack([us, np.full_like(us, vs[0])], axis=-1),
                    np.stack([us, np.full_like(us, vs[-1])], axis=-1),
                    np.stack([np.full_like(vs, us[0]), vs], axis=-1),
                    np.stack([np.full_like(vs, us[-1]), vs], axis=-1),
                ]
            )
            xy = self.pixels_to_normalized(border)
            bounds = (
                float(xy[:, 0].min()),
                float(xy[:, 0].max()),
                float(xy[:, 1].min()),
                float(xy[:, 1].max()),
            )
            self._bounds[margin_px] = bounds
        return bounds

    def subsample_rays(self, supersample: int, rows: tuple[int, int] | None = None) -> np.ndarray:
        """The cached ray of every sub-sample of the image, computed once per ``supersample``.

        Rays are computed in chunks of ``RAY_CHUNK_ROWS`` rows when first asked for, so a
        scene that covers a third of the image costs a third of the cache.

        Args:
            supersample: S, sub-samples per pixel side.
            rows: ``(v0, v1)``: only rows ``v0 <= v < v1`` need to be valid (the others
                may not be computed yet); None: every row.

        Returns:
            (H, W, S*S, 2) float32 undistorted normalised coordinates ``(x, y)``: the
            sub-sample ``k`` of pixel ``(u, v)`` (offsets :func:`subsample_offsets`)
            sees along the camera-frame ray ``(x, y, 1)``. Read-only.
        """
        width, height = self.image_size
        cache = self._rays.get(supersample)
        if cache is None:
            cache = np.empty((height, width, supersample * supersample, 2), dtype=np.float32)
            self._rays[supersample] = cache
            self._ray_chunks[supersample] = np.zeros(-(-height // RAY_CHUNK_ROWS), dtype=bool)
        done = self._ray_chunks[supersample]
        v0, v1 = rows if rows is not None else (0, height)
        wanted = range(max(v0, 0) // RAY_CHUNK_ROWS, -(-min(v1, height) // RAY_CHUNK_ROWS))
        missing = [chunk for chunk in wanted if not done[chunk]]
        if missing:
            offsets = subsample_offsets(supersample)  # (S*S, 2)
            u = np.arange(width, dtype=np.float64)
            for chunk in missing:  # chunks keep float64 temporaries small
                start = chunk * RAY_CHUNK_ROWS
                v = np.arange(start, min(start + RAY_CHUNK_ROWS, height), dtype=np.float64)
                uv = np.empty((len(v), width, len(offsets), 2))
                uv[..., 0] = u[None, :, None] + offsets[None, None, :, 0]
                uv[..., 1] = v[:, None, None] + offsets[None, None, :, 1]
                cache[start : start + len(v)] = self.pixels_to_normalized(uv)
                done[chunk] = True
        view = cache.view()
        view.setflags(write=False)
        return view


@dataclass(frozen=True, eq=False)
class Rig:
    """Three cameras, 1 left, 2 middle (reference), 3 right."""

    cameras: tuple[CameraModel, CameraModel, CameraModel]

    def camera(self, number: int) -> CameraModel:
        """Camera 1, 2 or 3."""
        if number not in (1, 2, 3):
            raise SynthError(f"there is no camera {number}; cameras are 1, 2 and 3")
        return self.cameras[number - 1]

    def stereo_pair(self, pair: int) -> StereoCalibration:
        """Pair 1 = (left camera 1, right camera 2), pair 2 = (left camera 2, right camera 3)."""
        if pair not in (1, 2):
            raise SynthError(f"there is no stereo pair {pair}; pairs are 1 and 2")
        left, right = self.camera(pair), self.camera(pair + 1)
        if left.image_size != right.image_size:
            raise SynthError(f"pair {pair}: cameras {left.number} and {right.number} differ in image size")
        left2right = right.ref2cam @ left.cam2ref
        return StereoCalibration(
            image_size=left.image_size,
            K_left=left.K,
            D_left=left.D,
            K_right=right.K,
            D_right=right.D,
            R=left2right[:3, :3],
            T=left2right[:3, 3],
            rms=None,
        )

    def convergence_point(self) -> np.ndarray:
        """(3,) the reference-frame point nearest (least squares) to all three optical axes."""
        A = np.zeros((3, 3))
        b = np.zeros(3)
        for camera in self.cameras:
            a = camera.optical_axis
            P = np.eye(3) - np.outer(a, a)  # projects onto the plane normal to the axis
            A += P
            b += P @ camera.optical_centre
        return np.linalg.solve(A, b)


def thesis_rig() -> Rig:
    """The rig of thesis tables 6.5-6.8, camera 2 the reference (see the module docstring)."""
    R1, _ = cv2.Rodrigues(np.array(PAIR1_OM, dtype=np.float64))
    R2, _ = cv2.Rodrigues(np.array(PAIR2_OM, dtype=np.float64))
    cam1_to_ref = rigid(R1, np.array(PAIR1_T))  # pair 1: X_cam2 = R1 X_cam1 + T1
    ref2cam3 = rigid(R2, np.array(PAIR2_T))  # pair 2: X_cam3 = R2 X_cam2 + T2
    cameras = (
        CameraModel(
            1, PAIR1_LEFT.camera_matrix(), PAIR1_LEFT.distortion(), IMAGE_SIZE, invert_rigid(cam1_to_ref)
        ),
        CameraModel(
            2, CAMERA_2_INTRINSICS.camera_matrix(), CAMERA_2_INTRINSICS.distortion(), IMAGE_SIZE, np.eye(4)
        ),
        CameraModel(3, PAIR2_RIGHT.camera_matrix(), PAIR2_RIGHT.distortion(), IMAGE_SIZE, ref2cam3),
    )
    return Rig(cameras)


def write_rig(directory: Path, rig: Rig | None = None) -> tuple[Path, Path]:
    """Write ``p1_stereo.xml`` and ``p2_stereo.xml`` of ``rig`` (default the thesis rig).

    Returns:
        The two paths written.
    """
    rig = rig if rig is not None else thesis_rig()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = (directory / "p1_stereo.xml", directory / "p2_stereo.xml")
    for pair, path in enumerate(paths, start=1):
        write_stereo(path, rig.stereo_pair(pair))
    return paths
