"""Meshes of the 3D view: a unit sphere and cylinder, and batches of their placed copies.

All are indexed triangle lists with per-vertex normals; (V, 3) float32 arrays. A frame
set's hand is one :class:`MeshBatch` (every joint and bone placed on the CPU with
NumPy), uploaded once per frame change and drawn with one call: per-copy GL calls
through PyOpenGL cost more than the drawing itself.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True, eq=False)
class Mesh:
    """Indexed triangles: vertices (V, 3) and normals (V, 3) float32, triangles (T, 3) uint32
    indices into them (a vertex shared by its triangles is lit once: with a software
    renderer the vertex work is most of a frame's drawing)."""

    vertices: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray

    @property
    def count(self) -> int:
        """Vertices."""
        return len(self.vertices)

    @functools.cached_property
    def homogeneous(self) -> np.ndarray:
        """(V, 4) float32: the vertices with a 1 appended (placed by one product with a (4, 3))."""
        return np.hstack([self.vertices, np.ones((self.count, 1), np.float32)])


def _grid_triangles(rows: int, columns: int) -> np.ndarray:
    """(2 (rows - 1) (columns - 1), 3) the triangles of a row-major grid of vertices, two per cell."""
    index = np.arange(rows * columns, dtype=np.uint32).reshape(rows, columns)
    a, b = index[:-1, :-1], index[1:, :-1]
    c, d = index[1:, 1:], index[:-1, 1:]
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])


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
    vertices = grid.reshape(-1, 3).astype(np.float32)
    return Mesh(vertices, vertices.copy(), _grid_triangles(stacks + 1, slices + 1))


def unit_cylinder(*, slices: int = 16) -> Mesh:
    """Radius 1 about the z axis from z = 0 to z = 1, open ends."""
    phi = np.linspace(0.0, 2.0 * np.pi, slices + 1)
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=-1)  # (slices + 1, 3)
    top = ring + np.array([0.0, 0.0, 1.0])
    vertices = np.stack([ring, top], axis=1).reshape(-1, 3).astype(np.float32)  # a (slices + 1, 2) grid
    normals = np.stack([ring, ring], axis=1).reshape(-1, 3).astype(np.float32)
    return Mesh(vertices, normals, _grid_triangles(slices + 1, 2))


def segment_transforms(starts: ArrayLike, ends: ArrayLike, radii: ArrayLike) -> np.ndarray:
    """(M, 4, 4) placing :func:`unit_cylinder` from each of (M, 3) ``starts`` to (M, 3) ``ends``
    with (M,) ``radii``; a zero-length segment is a flat disc (no length along its z)."""
    starts = np.asarray(starts, dtype=np.float64).reshape(-1, 3)
    axes = np.asarray(ends, dtype=np.float64).reshape(-1, 3) - starts  # (M, 3) z columns, unscaled
    radii = np.asarray(radii, dtype=np.float64).reshape(-1)
    lengths = np.linalg.norm(axes, axis=1)
    flat = lengths < 1e-9
    z = np.where(flat[:, None], (0.0, 0.0, 1.0), axes / np.where(flat, 1.0, lengths)[:, None])
    helpers = np.where((np.abs(z[:, 0]) < 0.9)[:, None], (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    x = _cross_rows(helpers, z)
    x /= np.linalg.norm(x, axis=1)[:, None]
    y = _cross_rows(z, x)
    transforms = np.zeros((len(starts), 4, 4))
    transforms[:, :3, 0] = x * radii[:, None]
    transforms[:, :3, 1] = y * radii[:, None]
    transforms[:, :3, 2] = np.where(flat[:, None], 0.0, axes)
    transforms[:, :3, 3] = starts
    transforms[:, 3, 3] = 1.0
    return transforms


def sphere_transforms(centres: ArrayLike, radii: ArrayLike) -> np.ndarray:
    """(N, 4, 4) placing :func:`unit_sphere` at each of (N, 3) ``centres`` with (N,) ``radii``."""
    centres = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii, dtype=np.float64).reshape(-1)
    transforms = np.zeros((len(centres), 4, 4))
    for axis in range(3):
        transforms[:, axis, axis] = radii
    transforms[:, :3, 3] = centres
    transforms[:, 3, 3] = 1.0
    return transforms


@dataclass(frozen=True, eq=False)
class MeshBatch:
    """Many placed, coloured copies of meshes in one indexed triangle list, drawn with one call.

    Attributes:
        vertices, normals, colors: (V, 3) float32 (``r g b`` in [0, 1]; normals not
            necessarily unit length).
        indices: (3 T,) uint32, three vertices per triangle.
    """

    vertices: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    indices: np.ndarray

    @property
    def count(self) -> int:
        """Vertices."""
        return len(self.vertices)

    @classmethod
    def empty(cls) -> MeshBatch:
        """No triangles."""
        none = np.zeros((0, 3), np.float32)
        return cls(none, none, none, np.zeros(0, np.uint32))

    @classmethod
    def concatenate(cls, batches: list[MeshBatch]) -> MeshBatch:
        """One batch drawing all of ``batches``."""
        if not batches:
            return cls.empty()
        offsets = np.cumsum([0] + [b.count for b in batches[:-1]])
        return cls(
            np.concatenate([b.vertices for b in batches]),
            np.concatenate([b.normals for b in batches]),
            np.concatenate([b.colors for b in batches]),
            np.concatenate([b.indices + np.uint32(o) for b, o in zip(batches, offsets, strict=True)]),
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
    first = np.arange(n, dtype=np.uint32)[:, None, None] * np.uint32(mesh.count)  # each copy's first vertex
    indices = (mesh.triangles[None] + first).reshape(-1)
    return MeshBatch(vertices.reshape(-1, 3), normals.reshape(-1, 3), vertex_colors, indices)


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
