"""Lighting, backdrops and the lazy ray cache of the renderer; thresholds under any light."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.synth.glove import GLOVE_COLORS
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.ground_truth import clean_views
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.render import render_backdrop, render_camera, render_rig
from handle_app.core.synth.rig import Rig, thesis_rig
from handle_app.core.synth.scene import Light, Lighting, MarkerId, Quad, QuadTexture, Scene, Sphere
from handle_app.core.synth.sensor import SensorModel, capture_bgr
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session
from handle_app.core.synth.variants import Background, LightingKind, Variant
from handle_app.core.transforms import rigid

NO_AMBIENT = Lighting(direction=np.array([0.3, -0.8, -0.5]), intensity=0.6, ambient=0.0)


@pytest.fixture(scope="module")
def rig() -> Rig:
    return thesis_rig()


def _balls() -> list[Sphere]:
    return [
        Sphere(np.array([x, 0.0, 600.0]), 12.0, np.array([0.7, 0.5, 0.2]), MarkerId("index", j), "a")
        for x, j in ((-40.0, "mcp"), (40.0, "pip"))
    ]


def test_lights_add_up(rig: Rig) -> None:
    second = Light(np.array([-0.6, -0.3, -0.75]) / np.linalg.norm([-0.6, -0.3, -0.75]), 0.4, (0.5, 0.8, 1.0))
    camera = rig.camera(2)
    one = render_camera(Scene(spheres=_balls(), lighting=NO_AMBIENT), camera).image
    other = render_camera(
        Scene(
            spheres=_balls(),
            lighting=replace(NO_AMBIENT, direction=second.direction, intensity=0.4, color=second.color),
        ),
        camera,
    ).image
    both = render_camera(Scene(spheres=_balls(), lighting=replace(NO_AMBIENT, extra=(second,))), camera).image
    np.testing.assert_allclose(both, one + other, atol=1e-5)
    # the second light's tint: blue over red is (0.2 * 1.0) / (0.7 * 0.5) of the albedo's
    assert other[..., 2].max() / other[..., 0].max() == pytest.approx(0.2 / 0.35, rel=1e-4)


def test_tinted_ambient_light(rig: Rig) -> None:
    lighting = Lighting(intensity=0.0, ambient=1.0, ambient_color=(1.0, 0.5, 0.25))
    image = render_camera(Scene(spheres=_balls(), lighting=lighting), rig.camera(2)).image
    lit = image.reshape(-1, 3)[image.reshape(-1, 3).sum(axis=1) > 0]
    full = lit[np.argmax(lit.sum(axis=1))]
    np.testing.assert_allclose(full, np.array([0.7, 0.25, 0.05]), atol=1e-5)


def test_a_backdrop_is_the_wall_in_the_scene(rig: Rig) -> None:
    """Rendering in front of a pre-rendered wall gives the image of the wall in the scene
    (exact away from pixels partly covered by the balls, close at their edges)."""
    wall = Quad(
        rigid(np.eye(3), np.array([-2000.0, -2000.0, 1500.0])),
        (4000.0, 4000.0),
        np.array([0.2, 0.2, 0.2]),
        QuadTexture.CHECKERBOARD,
        150.0,
        np.array([0.4, 0.4, 0.4]),
    )
    lighting = Lighting()
    backdrops = render_backdrop([wall], lighting, rig)
    together = render_rig(Scene(spheres=_balls(), quads=[wall], lighting=lighting), rig)
    composed = render_rig(Scene(spheres=_balls(), lighting=lighting), rig, backdrops=backdrops)
    for a, b in zip(together, composed, strict=True):
        difference = np.abs(a.image - b.image)
        assert float(np.quantile(difference, 0.999)) < 1e-5
        assert float(difference.max()) < 0.05
        assert [m.coverage for m in a.markers] == [m.coverage for m in b.markers]


def test_rays_are_computed_lazily_and_exactly() -> None:
    lazy, full = thesis_rig().camera(1), thesis_rig().camera(1)
    rows = (100, 130)
    part = lazy.subsample_rays(2, rows)
    everything = full.subsample_rays(2)
    np.testing.assert_array_equal(part[rows[0] : rows[1]], everything[rows[0] : rows[1]])
    assert int(lazy._ray_chunks[2].sum()) < len(lazy._ray_chunks[2])
    np.testing.assert_array_equal(lazy.subsample_rays(2), everything)


def _in_thresholds(hsv: np.ndarray, name: str, lighting: Lighting) -> np.ndarray:
    color = next(c for c in glove_color_thresholds(lighting).colors if c.name == name)
    inside = np.zeros(hsv.shape[:2], dtype=bool)
    for r in color.ranges:
        lo, hi = r.lower, r.upper
        inside |= np.all(
            (hsv >= (lo.hue, lo.saturation, lo.value)) & (hsv < (hi.hue, hi.saturation, hi.value)), axis=-1
        )
    return inside


@pytest.mark.parametrize("kind", list(LightingKind))
def test_thresholds_segment_the_glove_under_its_lighting(rig: Rig, kind: LightingKind) -> None:
    """The thresholds a session of that lighting carries take in the middle of every
    marker colour's ball (an OpenCV inRange of our own, not the pipeline's thresholding)."""
    lighting = kind.lighting()
    camera = rig.camera(2)
    for color in GLOVE_COLORS.values():
        ball = Sphere(np.array([0.0, 0.0, 600.0]), 8.0, color.albedo, MarkerId("index", "pip"), color.name)
        image = render_camera(Scene(spheres=[ball], lighting=lighting), camera).image
        bgr = capture_bgr(image, sensor=SensorModel(noise_sigma=0.0))
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV).astype(np.float64)
        u, v = (round(float(c)) for c in camera.project(ball.centre.reshape(1, 3))[0])
        disc = np.hypot(*np.mgrid[-v : 480 - v, -u : 640 - u]) <= 0.7 * 8.0 * camera.K[0, 0] / 600.0
        share = _in_thresholds(hsv, color.name, lighting)[disc].mean()
        assert share >= 0.95, f"{color.name} under {kind.value}: {share:.2f}"


def test_clean_views() -> None:
    centres = np.array([[100.0, 100.0], [106.5, 100.0], [200.0, 100.0], [208.0, 100.0], [300.0, 300.0]])
    radii = np.array([3.0, 3.0, 3.0, 3.0, 3.0])
    colors = ["red", "red", "red", "blue", "green"]
    shown = np.array([10, 10, 10, 10, 10])
    coverage = np.array([1.0, 1.0, 1.0, 1.0, 0.7])
    clean = clean_views(colors, centres, radii, shown, coverage)
    # 0 and 1 are 0.5 px apart: merged; 2 and 3 touch but differ in colour; 4 is hidden too much
    assert clean.tolist() == [False, False, True, True, False]
    shown[1] = 0  # a marker the camera does not show merges with nothing
    assert clean_views(colors, centres, radii, shown, coverage).tolist() == [True, False, True, True, False]


def test_each_background_is_its_own(tmp_path: Path) -> None:
    """Backdrops are cached per worker: sessions of different walls in one process
    must each show their own."""
    images = {}
    for background in (Background.GREY, Background.TEXTURED):
        variant = replace(Variant.thesis(), name=background.value, background=background)
        path = tmp_path / background.value
        synthesize_session(path, SynthOptions(Motion.FIST, 1, workers=1, variant=variant))
        images[background] = cv2.imread(str(path / "cam_2" / "000000.jpg")).astype(np.float64)
    corner = (slice(0, 60), slice(0, 60))  # wall only
    assert np.std(images[Background.GREY][corner]) < 3.0
    assert np.std(images[Background.TEXTURED][corner]) > 10.0
