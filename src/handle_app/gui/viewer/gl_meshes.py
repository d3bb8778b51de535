"""Meshes of the 3D view: a unit sphere and cylinder, and batches of their placed copies.

All are triangle lists with per-vertex normals; (V, 3) float32 arrays. A frame
set's hand is one :class:`MeshBatch` (every joint and bone placed on the CPU with
NumPy), uploaded once per frame change and drawn with one call: per-copy GL calls
through PyOpenGL cost more than the drawing itself.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle list: vertices (V, 3) and normals (V, 3), float32, V a multiple of 3."""

    vertices: np.ndarray
    normals: np.ndarray

    @property
    def count(self) -> int:
        """Vertices (3 per triangle)."""
        return len(self.vertices)

    @functools.cached_property
    def homogeneous(self) -> np.ndarray:
        """(V, 4) float32: the vertices with a 1 appended (placed by one product with a (4, 3))."""
        return np.hstack([self.vertices, np.ones((self.count, 1), np.float32)])


def unit_sphere(*, slices: int = 20, stacks: int = 12) -> Mesh:
    """Radius 1 about the origin."""
    theta = np.linspace(0.0, np.pi, stacks + 1)  # polar
    phi = np.linspace(0.0, 2.0 * np.pi, slices + 1)
    grid = np.stack(
        [
            np.sin(theta)[:, None] * np.cos(phi)[None, :],
            np.sin(theta)[:, None] * np.sin(phi)[None, :],
            np.cos(theta)[:, None] * np.ones_like(phi)[None, :],
        ],
        axis=-1,
    )  # (stacks + 1, slices + 1, 3)
    a, b = grid[:-1, :-1], grid[1:, :-1]
    c, d = grid[1:, 1:], grid[:-1, 1:]
    triangles = np.concatenate([np.stack([a, b, c], -2), np.stack([a, c, d], -2)]).reshape(-1, 3)
    vertices = triangles.astype(np.float32)
    return Mesh(vertices, vertices.copy())


def unit_cylinder(*, slices: int = 16) -> Mesh:
    """Radius 1 about the z axis from z = 0 to z = 1, open ends."""
    phi = np.linspace(0.0, 2.0 * np.pi, slices + 1)
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=-1)  # (slices + 1, 3)
    top = ring + np.array([0.0, 0.0, 1.0])
    a, b, c, d = ring[:-1], ring[1:], top[1:], top[:-1]
    triangles = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).reshape(-1, 3)
    normals = triangles.copy()
    normals[:, 2] = 0.0
    return Mesh(triangles.astype(np.float32), normals.astype(np.float32))


def _cross(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def segment_transform(start: np.ndarray, end: np.ndarray, radius: float) -> np.ndarray:
    """(4, 4) placing :func:`unit_cylinder` from (3,) ``start`` to (3,) ``end`` with ``radius``.

    Plain floats: called for every bone on every frame change (``np.cross`` on (3,)
    vectors costs more than the whole frame's drawing).
    """
    sx, sy, sz = (float(v) for v in start)
    ax, ay, az = float(end[0]) - sx, float(end[1]) - sy, float(end[2]) - sz
    length = math.sqrt(ax * ax + ay * ay + az * az)
    transform = np.eye(4)
    transform[:3, 3] = (sx, sy, sz)
    if length < 1e-9:
        transform[:3, :3] = np.diag([radius, radius, 0.0])
        return transform
    z = (ax / length, ay / length, az / length)
    helper = (1.0, 0.0, 0.0) if abs(z[0]) < 0.9 else (0.0, 1.0, 0.0)
    x = _cross(helper, z)
    norm = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    x = (x[0] / norm, x[1] / norm, x[2] / norm)
    y = _cross(z, x)
    transform[:3, 0] = (x[0] * radius, x[1] * radius, x[2] * radius)
    transform[:3, 1] = (y[0] * radius, y[1] * radius, y[2] * radius)
    transform[:3, 2] = (ax, ay, az)
    return transform


def sphere_transform(centre: np.ndarray, radius: float) -> np.ndarray:
    """(4, 4) placing :func:`unit_sphere` at (3,) ``centre`` with ``radius``."""
    transform = np.diag([radius, radius, radius, 1.0])
    transform[:3, 3] = centre
    return transform


@dataclass(frozen=True, eq=False)
class MeshBatch:
    """Many placed, coloured copies of meshes in one triangle list, drawn with one call.

    Attributes:
        vertices, normals, colors: (V, 3) float32 (``r g b`` in [0, 1]; normals not
            necessarily unit length).
    """

    vertices: np.ndarray
    normals: np.ndarray
    colors: np.ndarray

    @property
    def count(self) -> int:
        """Vertices (3 per triangle)."""
        return len(self.vertices)

    @classmethod
    def empty(cls) -> MeshBatch:
        """No triangles."""
        none = np.zeros((0, 3), np.float32)
        return cls(none, none, none)

    @classmethod
    def concatenate(cls, batches: list[MeshBatch]) -> MeshBatch:
        """One batch drawing all of ``batches``."""
        if not batches:
            return cls.empty()
        return cls(
            np.concatenate([b.vertices for b in batches]),
            np.concatenate([b.normals for b in batches]),
            np.concatenate([b.colors for b in batches]),
        )


def place_instances(mesh: Mesh, transforms: np.ndarray, colors: np.ndarray) -> MeshBatch:
    """``mesh`` placed by each of (N, 4, 4) ``transforms`` (object2ref), coloured by (N, 3) ``colors``.

    Normals go through each transform's cofactor matrix (its inverse transpose up to
    scale, defined for the flat transform of a zero-length bone too); they are not
    unit length (draw with ``GL_NORMALIZE``), and a degenerate copy, which has no
    area to light, gets zero normals.
    """
    transforms = np.asarray(transforms, dtype=np.float32).reshape(-1, 4, 4)
    n = len(transforms)
    if n == 0:
        return MeshBatch.empty()
    # (V, 4) homogeneous @ (N, 4, 3) -> (N, V, 3): one batched product that also translates
    # (adding the (N, 1, 3) translations afterwards cost five times the product: NumPy's
    # loops over an inner axis of 3)
    vertices = mesh.homogeneous @ transforms[:, :3, :].transpose(0, 2, 1)
    linear = transforms[:, :3, :3]  # (N, 3, 3)
    a, b, c = linear[:, :, 0], linear[:, :, 1], linear[:, :, 2]  # columns (N, 3)
    cofactor = np.stack([_cross_rows(b, c), _cross_rows(c, a), _cross_rows(a, b)], axis=-1)  # (N, 3, 3)
    normals = mesh.normals @ cofactor.transpose(0, 2, 1)
    vertex_colors = np.repeat(np.asarray(colors, dtype=np.float32), mesh.count, axis=0)
    return MeshBatch(vertices.reshape(-1, 3), normals.reshape(-1, 3), vertex_colors)


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, 3) row-wise cross products of (N, 3) ``a`` and ``b`` (``np.cross``'s axis handling
    costs more than the products at this size)."""
    return np.stack(
        [
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ],
        axis=-1,
    )
