"""The 3D view's meshes placed on the CPU: against a copy-by-copy oracle."""

from __future__ import annotations

import numpy as np

from handle_app.gui.viewer.gl_meshes import (
    MeshBatch,
    place_instances,
    segment_transform,
    sphere_transform,
    unit_cylinder,
    unit_sphere,
)


def _oracle(mesh_vertices: np.ndarray, mesh_normals: np.ndarray, transform: np.ndarray) -> tuple:
    """One copy placed the textbook way: homogeneous points, normals by the inverse transpose."""
    points = np.c_[mesh_vertices.astype(np.float64), np.ones(len(mesh_vertices))] @ transform.T
    normals = mesh_normals.astype(np.float64) @ np.linalg.inv(transform[:3, :3])
    return points[:, :3], normals


def test_placed_copies_match_the_copy_by_copy_oracle() -> None:
    rng = np.random.default_rng(4)
    sphere, cylinder = unit_sphere(slices=8, stacks=5), unit_cylinder(slices=6)
    transforms = [sphere_transform(rng.normal(size=3) * 50, r) for r in (3.0, 7.5)]
    transforms += [segment_transform(rng.normal(size=3) * 50, rng.normal(size=3) * 50, 4.0)]
    colors = rng.uniform(size=(3, 3))
    for mesh in (sphere, cylinder):
        batch = place_instances(mesh, np.stack(transforms), colors)
        assert batch.count == 3 * mesh.count
        for k, transform in enumerate(transforms):
            rows = slice(k * mesh.count, (k + 1) * mesh.count)
            points, normals = _oracle(mesh.vertices, mesh.normals, transform)
            np.testing.assert_allclose(batch.vertices[rows], points, atol=1e-3)
            # the batch's normals are the cofactor's: the inverse transpose times the determinant
            scale = np.linalg.det(transform[:3, :3])
            np.testing.assert_allclose(batch.normals[rows], normals * scale, rtol=1e-4, atol=1e-2)
            np.testing.assert_allclose(batch.colors[rows], np.tile(colors[k], (mesh.count, 1)), atol=1e-6)


def test_a_zero_length_bone_is_flat_and_unlit() -> None:
    point = np.array([1.0, 2.0, 3.0])
    batch = place_instances(
        unit_cylinder(slices=6), segment_transform(point, point, 2.0)[None], np.array([(1.0, 0.0, 0.0)])
    )
    np.testing.assert_allclose(batch.vertices[:, 2], 3.0, atol=1e-6)  # no length along z
    assert np.all(batch.normals == 0.0)


def test_no_copies_make_an_empty_batch() -> None:
    batch = place_instances(unit_sphere(), np.zeros((0, 4, 4)), np.zeros((0, 3)))
    assert batch.count == 0 and MeshBatch.concatenate([batch, batch]).count == 0
