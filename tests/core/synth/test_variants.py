"""Rig variants: reproducible, and the session written describes exactly what was rendered."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from lxml import etree

from handle_app.cli.main import main
from handle_app.core.errors import SynthError
from handle_app.core.hand.anatomy import Handedness
from handle_app.core.hand.pose import FINGERS_UP_FOREARM2REF, HandPose
from handle_app.core.session import Session
from handle_app.core.synth.glove import Fixture, glove_marker_positions
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.skeleton import hand_skeleton
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session
from handle_app.core.synth.variants import (
    DEFAULT_HOME,
    RESOLUTIONS,
    Background,
    LightingKind,
    Orientation,
    Variant,
    markers_in_view,
    parse_fixture,
    placement,
    random_variant,
    variant_rig,
    with_resolution,
)

MOUNTED = 0
"""random_variant(0): 640x480, a mounted near-isosceles fixture written as <fixture>,
6/12 mm markers, horizontal hand, two lights (checked in test_the_mounted_variant)."""


@pytest.fixture(scope="module")
def mounted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Variant]:
    variant = replace(random_variant(MOUNTED), background=Background.GREY)
    path = tmp_path_factory.mktemp("variant") / "mounted"
    synthesize_session(path, SynthOptions(Motion.TIP_TO_TIP, 2, variant=variant, workers=1))
    return path, variant


def test_the_mounted_variant() -> None:
    variant = random_variant(MOUNTED)
    assert variant.image_size == (640, 480)
    assert variant.fixture.turn_deg != 0 and variant.fixture.tilt_deg != 0
    assert variant.measured_fixture
    assert variant.lighting is LightingKind.TWO_LIGHTS


def test_random_variants_are_reproducible_and_varied() -> None:
    first = [random_variant(seed).describe() for seed in range(16)]
    assert first == [random_variant(seed).describe() for seed in range(16)]
    assert len({str(d) for d in first}) == 16
    assert {tuple(d["rig"]["image_size"]) for d in first} == set(RESOLUTIONS)
    assert {d["orientation"] for d in first} >= {"fingers-up", "horizontal-right", "turned", "towards"}
    distances = [d["distance"] for d in first]
    assert min(distances) < 450 and max(distances) > 850


@pytest.mark.parametrize("seed", range(12))
def test_every_marker_of_a_random_variant_is_in_view_of_two_cameras(seed: int) -> None:
    assert np.all(markers_in_view(random_variant(seed)) >= 2)


def test_calibration_files_are_the_rendered_cameras(mounted: tuple[Path, Variant]) -> None:
    path, variant = mounted
    session = Session.open(path)
    assert session.check() == []
    truth = read_ground_truth(path / "ground_truth.json")
    rig = variant_rig(variant)
    width, height = variant.image_size
    assert session.description.camera(1).width == width and session.description.camera(3).height == height
    for frame in truth.frames:
        centres = np.array([m.centre for m in frame.markers])
        pixels = np.array([m.pixel for m in frame.markers])  # (23, 3, 2)
        for pair, (left, right) in ((1, (1, 2)), (2, (2, 3))):
            stereo = session.calibration.stereo[pair]
            assert stereo.image_size == (width, height)
            # camera 2 is the reference; camera 1's frame follows from X_2 = R X_1 + T
            left_points = centres if left == 2 else (centres - stereo.T.reshape(3)) @ stereo.R
            for camera, K, D, points in (
                (left, stereo.K_left, stereo.D_left, left_points),
                (right, stereo.K_right, stereo.D_right, left_points @ stereo.R.T + stereo.T.reshape(3)),
            ):
                projected, _ = cv2.projectPoints(points, np.zeros(3), np.zeros(3), K, D)
                np.testing.assert_allclose(projected.reshape(-1, 2), pixels[:, camera - 1], atol=1e-6)
                np.testing.assert_allclose(
                    rig.camera(camera).project(centres), projected.reshape(-1, 2), atol=1e-6
                )


def test_hand_dimensions_are_the_rendered_hand_and_fixture(mounted: tuple[Path, Variant]) -> None:
    path, variant = mounted
    dims = Session.open(path).calibration.hand_dimensions
    assert dims.markers == variant.hand.markers
    assert dims.fingers == variant.hand.fingers
    assert dims.wrist_offset == variant.hand.wrist_offset
    fixture = etree.parse(str(path / "hand_dimensions.xml")).find("joint_dimensions/wrist/fixture")
    assert fixture is not None
    for marker in fixture.findall("marker"):
        written = np.array([float(marker.findtext(axis) or "nan") for axis in "xyz"])
        np.testing.assert_allclose(written, variant.fixture.offsets[str(marker.get("name"))], atol=1e-6)


def test_no_fixture_element_unless_measured(tmp_path: Path) -> None:
    variant = replace(Variant.thesis(), name="custom", distance=500.0)
    synthesize_session(tmp_path / "s", SynthOptions(Motion.TIP_TO_TIP, 1, variant=variant, workers=1))
    assert etree.parse(str(tmp_path / "s" / "hand_dimensions.xml")).find(".//fixture") is None


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def test_the_truth_follows_the_session_formats_base_frame(mounted: tuple[Path, Variant]) -> None:
    """From the three wrist markers alone, the format's conventions give the truth's base
    frame and RU centre (P the foot of w3 on w1-w2, X towards the hand, Z to w3)."""
    path, variant = mounted
    dims = variant.hand
    assert dims.markers is not None
    for frame in read_ground_truth(path / "ground_truth.json").frames:
        w1, w2, w3 = (frame.marker(f"wrist.w{k}").centre for k in (1, 2, 3))
        base = _unit(w1 - w2)
        P = w2 + np.dot(w3 - w2, base) * base
        Z = _unit(w3 - P)
        X = _unit(np.cross(w1 - w2, w3 - w2))
        towards_hand = frame.joint_centres["middle.mcp"] - P
        X = X if np.dot(X, towards_hand) > 0 else -X
        Y = np.cross(Z, X)
        assert frame.base2ref is not None
        np.testing.assert_allclose(np.column_stack([X, Y, Z]), frame.base2ref[:3, :3], atol=1e-9)
        ru = P + dims.wrist_offset * X - (dims.wrist_diameter / 2 + dims.markers.wrist_diameter / 2) * Z
        np.testing.assert_allclose(ru, frame.joint_centres["wrist.ru"], atol=1e-9)
        assert np.dot(w1 - P, Y) > 0  # w1 radial


def test_a_mount_moves_the_fixture_not_the_hand() -> None:
    """The wrist's turn and tilt absorb the mount: the fingers stay where they were."""
    home = HandPose.rest(wrist_position=DEFAULT_HOME, forearm2ref=FINGERS_UP_FOREARM2REF)
    square = Variant.thesis()
    mounted = replace(square, fixture=Fixture.triangle(20.0, 40.0, 25.0, turn_deg=9.0, tilt_deg=-11.0))
    positions = []
    for variant in (square, mounted):
        pose = placement(variant, home).pose(home)
        positions.append(
            glove_marker_positions(hand_skeleton(pose, variant.hand), variant.hand, variant.fixture)
        )
    for key, position in positions[0].items():
        if key.finger != "wrist":
            np.testing.assert_allclose(positions[1][key], position, atol=1e-9)
    assert np.linalg.norm(positions[1][key] - positions[0][key]) > 1.0  # the fixture moved


def test_the_truth_says_which_markers_cameras_see_cleanly(mounted: tuple[Path, Variant]) -> None:
    truth = read_ground_truth(mounted[0] / "ground_truth.json")
    for frame in truth.frames:
        for marker in frame.markers:
            assert marker.clean.shape == (3,) and marker.radius_px.shape == (3,)
            assert not np.any(marker.clean & (marker.coverage < 0.8))
            assert np.all(marker.radius_px > 0)
        assert sum(m.clean_cameras >= 2 for m in frame.markers) >= 15


def test_resolution_scales_k() -> None:
    variant = with_resolution(Variant.thesis(), (1280, 960))
    thesis, big = variant_rig(Variant.thesis()), variant_rig(variant)
    assert big.camera(2).image_size == (1280, 960) and variant.supersample == 2
    np.testing.assert_allclose(big.camera(2).K[0, 0], 2 * thesis.camera(2).K[0, 0])
    with pytest.raises(SynthError, match="1024x768"):
        with_resolution(Variant.thesis(), (1024, 768))


def test_fixture_from_the_command_line() -> None:
    assert parse_fixture("25,35,30").sides["w1-w2"] == pytest.approx(60.0)
    mounted = parse_fixture("25,35,30,5,-4")
    assert (mounted.turn_deg, mounted.tilt_deg) == (5.0, -4.0)
    sides = parse_fixture("isosceles").sides
    assert sides["w1-w3"] == pytest.approx(sides["w2-w3"])
    with pytest.raises(SynthError, match="RADIAL,ULNAR,HEIGHT"):
        parse_fixture("round")


def test_cli_renders_a_variant(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        [
            "synth",
            str(tmp_path / "v"),
            "--motion",
            "finger-flex",
            "--frames",
            "1",
            "--workers",
            "1",
            "--fixture",
            "near-equilateral",
            "--distance",
            "450",
            "--orientation",
            Orientation.HORIZONTAL.value,
            "--markers",
            "8,18",
            "--lighting",
            "warm",
            "--measured-fixture",
        ]
    )
    assert code == 0
    assert "variant custom" in capsys.readouterr().out
    truth = read_ground_truth(tmp_path / "v" / "ground_truth.json")
    assert truth.variant is not None and truth.variant["markers"] == [8.0, 18.0]
    assert truth.variant["lighting"] == "warm"
    assert (
        main(["synth", str(tmp_path / "w"), "--motion", "fist", "--frames", "1", "--resolution", "9x9"]) == 2
    )


def test_random_lenses_are_valid_over_their_images() -> None:
    """Every random variant's distortion is invertible over its images (redrawn where not)."""
    for seed in range(100):
        rig = variant_rig(random_variant(seed))  # raises SynthError where a lens folds back
        assert all(camera.image_size == rig.camera(2).image_size for camera in rig.cameras)


def test_cli_renders_a_declared_left_hand(tmp_path: Path) -> None:
    args = ["synth", str(tmp_path / "l"), "--motion", "fist", "--frames", "1", "--workers", "1"]
    assert main([*args, "--hand", "left", "--declare-hand", "--measured-fixture"]) == 0
    truth = read_ground_truth(tmp_path / "l" / "ground_truth.json")
    assert truth.variant is not None and truth.variant["hand"] == "left" and truth.variant["declared_hand"]
    dims = Session.open(tmp_path / "l").calibration.hand_dimensions
    assert dims.hand is Handedness.LEFT
    assert dims.fixture is not None and dims.fixture.markers["w1"][1] < 0.0  # radial is -Y on a left hand
    frame = truth.frames[0]
    assert frame.base2ref is not None
    y = frame.base2ref[:3, 1]
    thumb, little = frame.marker("thumb.tip").centre, frame.marker("little.tip").centre
    assert np.dot(thumb - little, y) < 0.0  # the thumb on the base frame's -Y
    assert "left hand" in replace(Variant.thesis(), handedness=Handedness.LEFT).summary()
    assert "hand" not in Variant.thesis().describe()  # a right hand's description is what it was
