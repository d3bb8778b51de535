"""The ray caster: sub-pixel true marker images, occlusion, visibility, shading."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.errors import SynthError
from handle_app.core.synth import render
from handle_app.core.synth.render import MarkerVisibility, Rendering, render_camera, render_rig
from handle_app.core.synth.rig import CameraModel, Rig, thesis_rig
from handle_app.core.synth.scene import Box, Capsule, Lighting, MarkerId, Quad, QuadTexture, Scene, Sphere

RED = np.array([0.8, 0.05, 0.05])
GREY = np.array([0.3, 0.3, 0.3])
AMBIENT_ONLY = Lighting(direction=np.array([0.0, 0.0, -1.0]), intensity=0.0, ambient=1.0)
MARKER = MarkerId("index", "pip")


@pytest.fixture(scope="module")
def rig() -> Rig:
    return thesis_rig()


def _marker(centre: np.ndarray, radius: float = 3.0, joint: str = "pip") -> Sphere:
    return Sphere(np.asarray(centre, dtype=float), radius, RED, MarkerId("index", joint), "red")


def _translation(x: float, y: float, z: float) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform


def _intensity_centroid(image: np.ndarray, centre: np.ndarray, half: int) -> np.ndarray:
    """(2,) intensity-weighted centroid ``(u, v)`` in a window of ``image`` (H, W, 3)."""
    u0, v0 = (round(float(c)) for c in centre)
    window = image[v0 - half : v0 + half + 1, u0 - half : u0 + half + 1].sum(axis=2).astype(np.float64)
    vv, uu = np.mgrid[v0 - half : v0 + half + 1, u0 - half : u0 + half + 1]
    return np.array([(window * uu).sum(), (window * vv).sum()]) / window.sum()


def _ellipse_centre_offset(camera: CameraModel, centre_ref: np.ndarray, radius: float) -> float:
    """Pixels between a sphere's projected centre and the centre of its (pinhole) image ellipse.

    The silhouette cone is ``m^T (C C^T - (|C|^2 - r^2) I) m = 0`` for ``m = (x, y, 1)``.
    """
    C = camera.to_camera(centre_ref)[0]
    Q = np.outer(C, C) - (C @ C - radius**2) * np.eye(3)
    ellipse_centre = np.linalg.solve(Q[:2, :2], -Q[:2, 2])
    offset = ellipse_centre - C[:2] / C[2]
    return float(np.hypot(camera.K[0, 0] * offset[0], camera.K[1, 1] * offset[1]))


def test_marker_centroids_are_sub_pixel_true(rig: Rig) -> None:
    """6 mm markers at 500-800 mm: the intensity centroid is within 0.15 px (median) of the
    projected centre, in all three cameras, lens distortion included."""
    rng = np.random.default_rng(11)
    errors: list[float] = []
    offsets: list[float] = []
    for _ in range(25):
        centre = np.array([rng.uniform(-150, 150), rng.uniform(-110, 110), rng.uniform(500, 800)])
        scene = Scene(spheres=[_marker(centre)], lighting=AMBIENT_ONLY)
        for rendering, camera in zip(render_rig(scene, rig), rig.cameras, strict=True):
            entry = rendering.marker(MARKER)
            if not (entry.visible and entry.coverage == 1.0):
                continue  # outside this camera's image
            centroid = _intensity_centroid(rendering.image, entry.centre_px, half=7)
            errors.append(float(np.hypot(*(centroid - entry.centre_px))))
            offsets.append(_ellipse_centre_offset(camera, centre, 3.0))
    assert len(errors) > 50
    # The perspective ellipse's centre is off the projected centre by far less than
    # the tolerance at these sizes (about 1e-3 px), so the test measures the renderer.
    assert max(offsets) < 0.01
    assert np.median(errors) < 0.15
    assert np.median(errors) < 0.05  # what the 4 x 4 sub-sampling actually achieves
    assert max(errors) < 0.15


def test_supersampling_one_still_renders(rig: Rig) -> None:
    scene = Scene(spheres=[_marker(np.array([0.0, 0.0, 650.0]))], lighting=AMBIENT_ONLY)
    rendering = render_camera(scene, rig.camera(2), supersample=1)
    entry = rendering.marker(MARKER)
    assert entry.visible and entry.unoccluded_samples > 10
    assert rendering.supersample == 1


def _hidden_scene(occluder: str) -> Scene:
    """A marker at 650 mm on camera 2's axis, a grey occluder at 550 mm in front of it."""
    marker = _marker(np.array([0.0, 0.0, 650.0]))
    if occluder == "box":
        return Scene(
            spheres=[marker], boxes=[Box(_translation(0, 0, 550), np.array([10.0, 10.0, 5.0]), GREY)]
        )
    capsule = Capsule(np.array([-15.0, 0.0, 550.0]), np.array([15.0, 0.0, 550.0]), 8.0, GREY)
    return Scene(spheres=[marker], capsules=[capsule])


def _marker_coloured(rendering: Rendering, centre_px: np.ndarray, half: int = 8) -> np.ndarray:
    u0, v0 = (round(float(c)) for c in centre_px)
    window = rendering.image[v0 - half : v0 + half + 1, u0 - half : u0 + half + 1]
    return window[..., 0] > window[..., 1] + 0.02  # red clearly above green


@pytest.mark.parametrize("occluder", ["box", "capsule"])
def test_hidden_marker_is_invisible_and_absent(rig: Rig, occluder: str) -> None:
    renderings = render_rig(_hidden_scene(occluder), rig)
    hidden = renderings[1].marker(MARKER)  # camera 2
    assert not hidden.visible
    assert hidden.visible_samples == 0 and hidden.coverage == 0.0
    assert hidden.unoccluded_samples > 100  # it would be seen without the occluder
    assert not _marker_coloured(renderings[1], hidden.centre_px).any()
    # The occluder is there instead: grey, not black.
    u, v = (round(float(c)) for c in hidden.centre_px)
    assert renderings[1].image[v, u] == pytest.approx(GREY * renderings[1].image[v, u, 0] / GREY[0])
    assert renderings[1].image[v, u, 0] > 0.05
    # The side cameras look past the occluder.
    for side in (renderings[0], renderings[2]):
        entry = side.marker(MARKER)
        assert entry.visible and entry.coverage == 1.0
        assert _marker_coloured(side, entry.centre_px).sum() >= 9


def test_partly_hidden_marker_reports_its_coverage(rig: Rig) -> None:
    # A box whose left edge, as camera 2 sees it, runs 0.5 mm right of the marker's centre.
    half = 10.0
    edge = 0.5 * 550 / 650
    box = Box(_translation(edge + half, 0, 550), np.array([half, 10.0, 5.0]), GREY)
    scene = Scene(spheres=[_marker(np.array([0.0, 0.0, 650.0]))], boxes=[box])
    entry = render_camera(scene, rig.camera(2)).marker(MARKER)
    assert entry.coverage == pytest.approx(0.6, abs=0.05)
    assert entry.visible  # VISIBLE_FRACTION is 0.5
    assert not render_camera(scene, rig.camera(2), visible_fraction=0.9).marker(MARKER).visible


def test_marker_cut_by_the_image_border_counts_the_part_outside(rig: Rig) -> None:
    camera = rig.camera(2)
    # A point that projects onto the left image border (u = -0.5), at 650 mm.
    xy = camera.pixels_to_normalized(np.array([-0.5, 240.0]))
    centre = np.array([xy[0] * 650.0, xy[1] * 650.0, 650.0])
    entry = render_camera(Scene(spheres=[_marker(centre)]), camera).marker(MARKER)
    # The same lens with 100 more pixels on the left sees the whole marker, along the
    # very same sub-sample rays.
    K = camera.K.copy()
    K[0, 2] += 100.0
    wider = CameraModel(9, K, camera.D, (740, 480), camera.ref2cam)
    whole = render_camera(Scene(spheres=[_marker(centre)]), wider).marker(MARKER)
    assert whole.coverage == 1.0
    assert abs(entry.unoccluded_samples - whole.unoccluded_samples) <= 2
    assert entry.coverage == pytest.approx(0.5, abs=0.05)
    assert entry.visible_samples + 2 >= whole.unoccluded_samples * entry.coverage


def test_marker_outside_the_image_is_not_visible(rig: Rig) -> None:
    entry = render_camera(Scene(spheres=[_marker(np.array([900.0, 0.0, 650.0]))]), rig.camera(2)).marker(
        MARKER
    )
    assert not entry.visible and entry.unoccluded_samples == 0


def _busy_scene(lighting: Lighting) -> Scene:
    rng = np.random.default_rng(2)
    white = np.ones(3)
    spheres = [
        Sphere(rng.uniform((-80, -60, 600), (80, 60, 700)), 3.0, white, MarkerId("index", f"m{i}"), "white")
        for i in range(6)
    ]
    starts = rng.uniform((-80, -60, 600), (80, 60, 700), (6, 3))
    capsules = [Capsule(p, p + rng.normal(size=3) * 20, 6.0, white) for p in starts]
    tilted = np.eye(4)
    tilted[:3, :3] = np.linalg.qr(rng.normal(size=(3, 3)))[0] * np.array([1.0, 1.0, 1.0])
    if np.linalg.det(tilted[:3, :3]) < 0:
        tilted[:3, 0] *= -1
    tilted[:3, 3] = (0.0, 0.0, 700.0)
    boxes = [Box(tilted, np.array([30.0, 20.0, 10.0]), white)]
    return Scene(spheres=spheres, capsules=capsules, boxes=boxes, lighting=lighting)


def test_coarse_pass_loses_nothing(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """Growing the coarse pad tenfold (more candidate pixels) changes no pixel's coverage."""
    scene = _busy_scene(AMBIENT_ONLY)  # constant shading: any difference is coverage
    for camera in rig.cameras:
        normal = render_camera(scene, camera)
        monkeypatch.setattr(render, "COARSE_PAD_PX", 10.0)
        wide = render_camera(scene, camera)
        monkeypatch.undo()
        assert np.abs(normal.image - wide.image).max() < 1e-5
        assert [m.visible_samples for m in normal.markers] == [m.visible_samples for m in wide.markers]


def test_solid_pixels_change_only_smooth_shading(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """Pixels shaded by one ray differ from fully sub-sampled ones by a few % at most,
    and not at all on flat faces (box edges are sub-sampled)."""
    scene = _busy_scene(Lighting())
    flat = Scene(boxes=scene.boxes, lighting=scene.lighting)
    for camera in rig.cameras:
        fast, fast_flat = render_camera(scene, camera), render_camera(flat, camera)
        monkeypatch.setattr(render, "SOLID_PIXELS", False)
        exact, exact_flat = render_camera(scene, camera), render_camera(flat, camera)
        monkeypatch.undo()
        assert np.abs(fast.image - exact.image).max() < 0.03
        assert np.abs(fast_flat.image - exact_flat.image).max() < 1e-5
        assert [m.visible_samples for m in fast.markers] == [m.visible_samples for m in exact.markers]


def test_lambert_shading_and_black_background(rig: Rig) -> None:
    light = Lighting(direction=np.array([0.0, 0.0, -1.0]), intensity=0.8, ambient=0.2)  # from camera 2
    sphere = Sphere(np.array([0.0, 0.0, 650.0]), 40.0, np.ones(3))
    image = render_camera(Scene(spheres=[sphere], lighting=light), rig.camera(2)).image
    assert image.shape == (480, 640, 3) and image.dtype == np.float32
    centre = rig.camera(2).project(sphere.centre.reshape(1, 3))[0]
    u, v = (round(float(c)) for c in centre)
    assert image[v, u, 0] == pytest.approx(1.0, abs=0.01)  # facing the light: ambient + diffuse
    assert image[v, u + 28, 0] < image[v, u + 15, 0] < image[v, u, 0]  # darker towards the limb
    assert image[0, 0].max() == 0.0 and image[v, u + 60].max() == 0.0  # black background


def test_checkerboard_quad(rig: Rig) -> None:
    square = 30.0
    quad = Quad(
        _translation(-60, -60, 600), (120.0, 120.0), np.ones(3), QuadTexture.CHECKERBOARD, square, np.zeros(3)
    )
    scene = Scene(quads=[quad], lighting=AMBIENT_ONLY)
    rendering = render_camera(scene, rig.camera(2))
    camera = rig.camera(2)
    for (i, j), value in {(0, 0): 1.0, (1, 0): 0.0, (0, 1): 0.0, (1, 1): 1.0}.items():
        point = np.array([-60 + (i + 0.5) * square, -60 + (j + 0.5) * square, 600.0])
        u, v = (round(float(c)) for c in camera.project(point.reshape(1, 3))[0])
        assert rendering.image[v, u, 0] == pytest.approx(value, abs=1e-6)


def test_render_rig_renders_cameras_in_order(rig: Rig) -> None:
    scene = Scene(spheres=[_marker(np.array([0.0, 0.0, 650.0]))])
    renderings = render_rig(scene, rig)
    assert [r.camera for r in renderings] == [1, 2, 3]
    entry = renderings[1].marker(MARKER)
    assert isinstance(entry, MarkerVisibility)
    np.testing.assert_allclose(entry.centre_px, rig.camera(2).project(np.array([[0.0, 0.0, 650.0]]))[0])
    assert entry.depth == pytest.approx(650.0)


def test_empty_and_behind_scenes_are_black(rig: Rig) -> None:
    assert render_camera(Scene(), rig.camera(2)).image.max() == 0.0
    behind = Scene(spheres=[_marker(np.array([0.0, 0.0, -100.0]))])
    rendering = render_camera(behind, rig.camera(2))
    assert rendering.image.max() == 0.0 and not rendering.markers[0].visible


def test_bad_requests(rig: Rig) -> None:
    with pytest.raises(SynthError, match="supersample"):
        render_camera(Scene(), rig.camera(2), supersample=0)
    with pytest.raises(SynthError, match="radius"):
        render_camera(Scene(spheres=[Sphere(np.zeros(3), -1.0, RED)]), rig.camera(2))
    with pytest.raises(SynthError, match="albedo"):
        render_camera(
            Scene(spheres=[Sphere(np.array([0, 0, 600.0]), 3.0, np.array([-1.0, 0, 0]))]), rig.camera(2)
        )
    with pytest.raises(SynthError, match="no marker"):
        render_camera(Scene(), rig.camera(2)).marker(MARKER)
