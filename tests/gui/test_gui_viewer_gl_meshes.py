"""The 3D view's meshes placed on the CPU: against a copy-by-copy oracle."""

from __future__ import annotations

import numpy as np

from handle_app.gui.viewer.gl_meshes import (
    MeshBatch,
    place_instances,
    segment_transforms,
    sphere_transforms,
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
    transforms = list(sphere_transforms(rng.normal(size=(2, 3)) * 50, np.array([3.0, 7.5])))
    transforms += list(segment_transforms(rng.normal(size=(1, 3)) * 50, rng.normal(size=(1, 3)) * 50, [4.0]))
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
        unit_cylinder(slices=6),
        segment_transforms(point[None], point[None], [2.0]),
        np.array([(1.0, 0.0, 0.0)]),
    )
    np.testing.assert_allclose(batch.vertices[:, 2], 3.0, atol=1e-6)  # no length along z
    assert np.all(batch.normals == 0.0)


def test_a_cylinder_runs_from_start_to_end_with_its_radius() -> None:
    rng = np.random.default_rng(8)
    starts, ends = rng.normal(size=(5, 3)) * 40, rng.normal(size=(5, 3)) * 40
    ends[0] = starts[0] + (0.0, 25.0, 0.0)  # along y, and an axis near x (the other helper)
    ends[1] = starts[1] + (-30.0, 0.5, 0.0)
    radii = rng.uniform(1.0, 6.0, 5)
    for transform, start, end, radius in zip(
        segment_transforms(starts, ends, radii), starts, ends, radii, strict=True
    ):
        np.testing.assert_allclose(transform @ (0, 0, 0, 1), (*start, 1), atol=1e-9)
        np.testing.assert_allclose(transform @ (0, 0, 1, 1), (*end, 1), atol=1e-9)
        x, y, z = transform[:3, 0], transform[:3, 1], transform[:3, 2]
        np.testing.assert_allclose([np.linalg.norm(x), np.linalg.norm(y)], [radius, radius], rtol=1e-9)
        np.testing.assert_allclose(
            [x @ y, x @ z, y @ z], 0.0, atol=1e-9
        )  # the rim is round, square to the axis


def test_the_indexed_sphere_has_the_triangles_of_its_parametric_grid() -> None:
    slices, stacks = 8, 5
    mesh = unit_sphere(slices=slices, stacks=stacks)
    theta, phi = np.linspace(0, np.pi, stacks + 1), np.linspace(0, 2 * np.pi, slices + 1)

    def point(i: int, j: int) -> tuple[float, float, float]:
        return (np.sin(theta[i]) * np.cos(phi[j]), np.sin(theta[i]) * np.sin(phi[j]), np.cos(theta[i]))

    expected = set()
    for i in range(stacks):
        for j in range(slices):
            a, b, c, d = point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)
            expected |= {(a, b, c), (a, c, d)}
    drawn = {tuple(tuple(float(v) for v in mesh.vertices[k]) for k in tri) for tri in mesh.triangles}
    rounded = {tuple(tuple(round(v, 5) for v in p) for p in tri) for tri in expected}
    assert {tuple(tuple(round(v, 5) for v in p) for p in tri) for tri in drawn} == rounded
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, rtol=1e-6)


def test_each_copy_indexes_its_own_vertices() -> None:
    mesh = unit_cylinder(slices=6)
    transforms = segment_transforms(np.zeros((3, 3)), np.eye(3) * 10, [1.0, 2.0, 3.0])
    batch = MeshBatch.concatenate(
        [
            place_instances(mesh, transforms[:1], np.ones((1, 3))),
            place_instances(mesh, transforms[1:], np.ones((2, 3))),
        ]
    )
    triangles = batch.indices.reshape(3, len(mesh.triangles), 3)
    for k in range(3):
        np.testing.assert_array_equal(triangles[k], mesh.triangles + k * mesh.count)
        corners = batch.vertices[triangles[k]]  # (T, 3, 3): the copy's triangles, placed
        np.testing.assert_allclose(
            corners,
            (np.c_[mesh.vertices, np.ones(mesh.count)] @ transforms[k].T)[:, :3][mesh.triangles],
            atol=1e-4,
        )


def test_no_copies_make_an_empty_batch() -> None:
    batch = place_instances(unit_sphere(), np.zeros((0, 4, 4)), np.zeros((0, 3)))
    assert batch.count == 0 and MeshBatch.concatenate([batch, batch]).count == 0
