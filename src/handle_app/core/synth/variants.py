"""Rig variety for the synthetic sessions: other cameras, rigs, gloves, hands and scenes.

A :class:`Variant` says everything about a synthetic recording that is not the motion:
the three cameras (image size, K, distortion), the rig's geometry (baselines, where the
optical axes converge, the middle camera higher or lower than the side cameras), the
wrist fixture (its triangle and how it is mounted on the forearm), the glove's marker
diameters, the subject's hand (bone lengths and joint diameters), where the hand is
(its distance from camera 2 and its orientation), the lighting and the background,
and whether hand_dimensions.xml carries a measured ``<fixture>``.

:meth:`Variant.thesis` is what the synthetic rig always rendered (the thesis's rig,
hand and glove, our fixture); :func:`random_variant` draws one from a seed, the same
for the same seed. :func:`variant_rig`, :func:`variant_dimensions` and
:func:`place_frames` turn a variant into what :mod:`handle_app.core.synth.synthesize`
renders; the session it writes describes exactly what was rendered (its calibration
files are the rendered cameras, its hand_dimensions.xml the rendered hand and glove,
its colour thresholds those the glove shows under the variant's lighting).

Frames: the reference frame is camera 2's (X right, Y down, Z forward, mm).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import numpy as np

from handle_app.core.errors import SynthError
from handle_app.core.hand.anatomy import FINGERS, Finger, Handedness
from handle_app.core.hand.limits import DofKind, dof
from handle_app.core.hand.pose import HandPose, rotation_x, rotation_y, rotation_z
from handle_app.core.session.hand_dimensions import FingerDimensions, HandDimensions, MarkerDimensions
from handle_app.core.session.xmlio import XmlExtras, fmt_float
from handle_app.core.synth.glove import DEFAULT_FIXTURE, Fixture
from handle_app.core.synth.motions import FrameContent, SceneObject
from handle_app.core.synth.rig import CameraModel, Rig, thesis_rig
from handle_app.core.synth.scene import Box, Light, Lighting, Quad, QuadTexture, Sphere
from handle_app.core.transforms import invert_rigid, rigid

RESOLUTIONS: tuple[tuple[int, int], ...] = ((640, 480), (1280, 720), (1280, 960))
"""(width, height) of the cameras a variant may have."""

THESIS_HAND_CENTRE_MM = 90.0
"""How far distal of the RU centre the middle of the thesis hand (wrist to fingertips)
lies, mm: the point a variant's placement puts at its distance."""

DEFAULT_HOME = np.array([20.0, 75.0, 640.0])
"""Where the motion scripts put the wrist at rest (see :mod:`~handle_app.core.synth.motions`)."""


class Orientation(StrEnum):
    """How the hand is held, relative to the scripts' fingers-up pose facing camera 2."""

    FINGERS_UP = "fingers-up"
    HORIZONTAL = "horizontal"  # fingers to the image's left (the thumb below)
    HORIZONTAL_RIGHT = "horizontal-right"  # fingers to the image's right (the thumb above)
    TOWARDS = "towards"  # fingers tipped 35 degrees towards the cameras
    TURNED = "turned"  # the back of the hand turned 30 degrees about the forearm

    def rotation(self) -> np.ndarray:
        """(3, 3) the rotation, in the reference frame, applied about the hand's centre."""
        return {
            Orientation.FINGERS_UP: np.eye(3),
            Orientation.HORIZONTAL: rotation_z(np.radians(-90.0)),
            Orientation.HORIZONTAL_RIGHT: rotation_z(np.radians(90.0)),
            Orientation.TOWARDS: rotation_x(np.radians(35.0)),
            Orientation.TURNED: rotation_y(np.radians(30.0)),
        }[self]


class LightingKind(StrEnum):
    """The scene's lighting."""

    DEFAULT = "default"  # the thesis lab's mostly diffuse daylight
    BRIGHT = "bright"
    DARK = "dark"
    WARM = "warm"  # tungsten-coloured
    COOL = "cool"  # bluish daylight
    TWO_LIGHTS = "two-lights"  # a second lamp from the other side

    def lighting(self) -> Lighting:
        """The :class:`Lighting` of this kind."""
        base = Lighting()
        if self is LightingKind.BRIGHT:
            return replace(base, intensity=0.8, ambient=0.85)
        if self is LightingKind.DARK:
            return replace(base, intensity=0.25, ambient=0.28)
        if self is LightingKind.WARM:
            return replace(base, color=(1.0, 0.82, 0.6), ambient_color=(1.0, 0.88, 0.72))
        if self is LightingKind.COOL:
            return replace(base, color=(0.82, 0.92, 1.0), ambient_color=(0.85, 0.93, 1.0))
        if self is LightingKind.TWO_LIGHTS:
            second = np.array([-0.6, -0.3, -0.75])
            return replace(
                base,
                ambient=0.4,
                extra=(Light(second / np.linalg.norm(second), 0.4),),
            )
        return base


class Background(StrEnum):
    """What is behind and beside the hand."""

    BLACK = "black"  # the thesis's black cloth (5.1.4)
    GREY = "grey"  # a grey wall
    TEXTURED = "textured"  # a grey checked wall
    BRIGHT_OBJECT = "bright-object"  # black, with a white box beside the hand


@dataclass(frozen=True)
class CameraSpec:
    """One camera's intrinsics.

    Attributes:
        focal: (fx, fy) px.
        principal: (cx, cy) px.
        distortion: OpenCV ``k1 k2 p1 p2 k3``.
    """

    focal: tuple[float, float]
    principal: tuple[float, float]
    distortion: tuple[float, float, float, float, float]

    def camera_matrix(self) -> np.ndarray:
        """(3, 3) K."""
        (fx, fy), (cx, cy) = self.focal, self.principal
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class RigSpec:
    """Three cameras and where they stand.

    Attributes:
        image_size: (width, height) of all three cameras.
        cameras: the intrinsics of cameras 1, 2, 3.
        baselines: mm from camera 2's optical centre to camera 1's and to camera 3's
            along X.
        forward: mm camera 1 and 3 stand in front of camera 2 (along Z).
        middle_height: mm camera 2 stands above the side cameras (negative: below).
        convergence: mm in front of camera 2 where the side cameras aim (on its axis).
        rolls_deg: the side cameras' roll about their optical axes, degrees.
    """

    image_size: tuple[int, int]
    cameras: tuple[CameraSpec, CameraSpec, CameraSpec]
    baselines: tuple[float, float] = (321.0, 322.0)
    forward: float = 80.0
    middle_height: float = 0.0
    convergence: float = 660.0
    rolls_deg: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True, eq=False)
class Variant:
    """Everything about a synthetic recording except its motion (module doc).

    Attributes:
        name: what to call it (``thesis``, ``v17`` ...).
        rig: the cameras; None: the thesis rig of tables 6.5-6.8.
        fixture: the wrist fixture and its mount.
        hand: the subject's hand and glove (bone lengths, joint and marker diameters).
        distance: mm from camera 2 to the middle of the hand; None: the scripts' own
            placement (about 640 mm, :data:`DEFAULT_HOME`).
        lateral: (x, y) mm offset of the hand's middle from camera 2's axis.
        orientation: how the hand is held.
        lighting: the lighting.
        background: the background.
        measured_fixture: hand_dimensions.xml carries the fixture as ``<fixture>``.
        supersample: rays per pixel side (fewer for large images: the same rays per marker).
        handedness: the hand rendered; a left one is the right one's mirror image
            (:func:`~handle_app.core.synth.skeleton.mirror_image`), its fixture too.
        declared_hand: hand_dimensions.xml says which hand it is (``<hand>``).
    """

    name: str = "thesis"
    rig: RigSpec | None = None
    fixture: Fixture = DEFAULT_FIXTURE
    hand: HandDimensions = field(default_factory=HandDimensions.thesis)
    distance: float | None = None
    lateral: tuple[float, float] = (0.0, 0.0)
    orientation: Orientation = Orientation.FINGERS_UP
    lighting: LightingKind = LightingKind.DEFAULT
    background: Background = Background.BLACK
    measured_fixture: bool = False
    supersample: int = 4
    handedness: Handedness = Handedness.RIGHT
    declared_hand: bool = False

    @classmethod
    def thesis(cls) -> Variant:
        """What the synthetic rig renders by default: thesis cameras, hand and glove."""
        return cls()

    @property
    def image_size(self) -> tuple[int, int]:
        """(width, height) of the cameras."""
        return self.rig.image_size if self.rig is not None else (640, 480)

    @property
    def is_thesis(self) -> bool:
        """Renders exactly what the default synthetic rig renders."""
        return self.describe() == Variant.thesis().describe()

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description (recorded in ground_truth.json)."""
        dims = self.hand
        markers = dims.markers
        assert markers is not None
        rig: dict[str, Any] | None = None
        if self.rig is not None:
            rig = {
                "image_size": list(self.rig.image_size),
                "cameras": [
                    {"focal": list(c.focal), "principal": list(c.principal), "distortion": list(c.distortion)}
                    for c in self.rig.cameras
                ],
                "baselines": list(self.rig.baselines),
                "forward": self.rig.forward,
                "middle_height": self.rig.middle_height,
                "convergence": self.rig.convergence,
                "rolls_deg": list(self.rig.rolls_deg),
            }
        return {
            "name": self.name,
            "rig": rig,
            "fixture": {
                "offsets": {k: [round(float(c), 4) for c in v] for k, v in self.fixture.offsets.items()},
                "turn_deg": self.fixture.turn_deg,
                "tilt_deg": self.fixture.tilt_deg,
            },
            "markers": [markers.finger_diameter, markers.wrist_diameter],
            "hand_length": round(hand_length(dims), 3),
            "distance": self.distance,
            "lateral": list(self.lateral),
            "orientation": self.orientation.value,
            "lighting": self.lighting.value,
            "background": self.background.value,
            "measured_fixture": self.measured_fixture,
            "supersample": self.supersample,
            # only where not the default, so a right hand's description is what it always was
            **({"hand": self.handedness.value} if self.handedness is not Handedness.RIGHT else {}),
            **({"declared_hand": True} if self.declared_hand else {}),
        }

    def summary(self) -> str:
        """One line for tables: resolution, distance, fixture, markers, orientation, scene."""
        w, h = self.image_size
        sides = "/".join(f"{s:.0f}" for s in self.fixture.sides.values())
        markers = self.hand.markers
        assert markers is not None
        distance = "~640" if self.distance is None else f"{self.distance:.0f}"
        mount = ""
        if self.fixture.turn_deg or self.fixture.tilt_deg:
            mount = f" mount {self.fixture.turn_deg:+.0f}/{self.fixture.tilt_deg:+.0f}deg"
        measured = " measured" if self.measured_fixture else ""
        return (
            f"{w}x{h} {distance}mm fixture {sides}{mount}{measured} markers "
            f"{markers.finger_diameter:g}/{markers.wrist_diameter:g} hand {hand_length(self.hand):.0f}mm "
            f"{self.orientation.value} {self.lighting.value} {self.background.value}"
            + (f" {self.handedness.value} hand" if self.handedness is not Handedness.RIGHT else "")
        )


def hand_length(dims: HandDimensions) -> float:
    """mm from the RU centre to the middle fingertip along the straight finger."""
    return float(sum(dims.fingers[Finger.MIDDLE].bones.values()))


# the rig ---------------------------------------------------------------------------------


def _look_at(centre: np.ndarray, target: np.ndarray, roll_deg: float) -> np.ndarray:
    """(4, 4) cam2ref of a camera at ``centre`` looking at ``target``, X level, Y down."""
    z = (target - centre) / np.linalg.norm(target - centre)
    x = np.cross(np.array([0.0, 1.0, 0.0]), z)
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z]) @ rotation_z(np.radians(roll_deg))
    return rigid(R, centre)


def variant_rig(variant: Variant) -> Rig:
    """The three cameras of ``variant`` (the thesis rig where it has none of its own)."""
    spec = variant.rig
    if spec is None:
        return thesis_rig()
    target = np.array([0.0, 0.0, spec.convergence])
    centres = (
        np.array([-spec.baselines[0], spec.middle_height, spec.forward]),
        np.array([spec.baselines[1], spec.middle_height, spec.forward]),
    )
    poses = (
        invert_rigid(_look_at(centres[0], target, spec.rolls_deg[0])),
        np.eye(4),
        invert_rigid(_look_at(centres[1], target, spec.rolls_deg[1])),
    )
    cameras = tuple(
        CameraModel(number, c.camera_matrix(), np.array(c.distortion), spec.image_size, pose)
        for number, (c, pose) in enumerate(zip(spec.cameras, poses, strict=True), start=1)
    )
    rig = Rig((cameras[0], cameras[1], cameras[2]))
    for camera in rig.cameras:
        camera.normalized_bounds()  # raises SynthError where the lens model folds inside the image
    return rig


# the hand and its dimensions ------------------------------------------------------------


def fixture_extras(fixture: Fixture) -> XmlExtras:
    """The ``<fixture>`` element of hand_dimensions.xml (session format) for ``fixture``."""
    from lxml import etree  # noqa: PLC0415

    element = etree.Element("fixture")
    for name in ("w1", "w2", "w3"):
        marker = etree.SubElement(element, "marker", name=name)
        for axis, value in zip("xyz", fixture.offsets[name], strict=True):
            etree.SubElement(marker, axis).text = fmt_float(float(value))
    return XmlExtras(children=(etree.tostring(element),))


def variant_dimensions(variant: Variant) -> HandDimensions:
    """The hand_dimensions.xml a session of ``variant`` carries: the rendered hand and
    glove, with ``<fixture>`` where the variant says the fixture was measured."""
    dims = variant.hand
    if variant.declared_hand:
        dims = replace(dims, hand=variant.handedness)
    if not variant.measured_fixture:
        return dims
    return replace(dims, wrist_extras=fixture_extras(variant.fixture.worn_on(variant.handedness)))


def scaled_hand(
    scale: float,
    *,
    rng: np.random.Generator | None = None,
    jitter: float = 0.0,
    markers: tuple[float, float] = (6.0, 15.0),
    wrist_offset: float | None = None,
) -> HandDimensions:
    """The thesis hand scaled by ``scale``, each bone by a further random ``1 +- jitter``,
    with ``markers`` (finger, wrist) mm diameters."""
    base = HandDimensions.thesis()
    fingers = {}
    for finger in FINGERS:
        d = base.fingers[finger]

        def factor() -> float:
            return scale * (1.0 + (jitter * float(rng.uniform(-1.0, 1.0)) if rng is not None else 0.0))

        fingers[finger] = FingerDimensions(
            bones={b: round(v * factor(), 2) for b, v in d.bones.items()},
            joints={j: round(v * scale, 2) for j, v in d.joints.items()},
            fingertip_diameter=round((d.fingertip_diameter or 9.0) * scale, 2),
        )
    return replace(
        base,
        fingers=fingers,
        wrist_offset=round(wrist_offset if wrist_offset is not None else base.wrist_offset * scale, 2),
        wrist_diameter=round(base.wrist_diameter * scale, 2),
        markers=MarkerDimensions(finger_diameter=markers[0], wrist_diameter=markers[1]),
    )


# placing the motion ----------------------------------------------------------------------


def hand_centre(pose: HandPose, dims: HandDimensions) -> np.ndarray:
    """(3,) the middle of the hand (wrist to fingertips) of ``pose``, reference frame."""
    along = THESIS_HAND_CENTRE_MM * hand_length(dims) / hand_length(HandDimensions.thesis())
    return pose.wrist_position + pose.forearm2ref @ np.array([along, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class Placement:
    """The rigid motion that takes the scripts' hand to the variant's place and the
    fixture mount applied to every pose.

    Attributes:
        moved2ref: (4, 4) applied to every scripted pose and object (reference frame).
        fixture: the fixture (its mount biases the wrist angles).
    """

    moved2ref: np.ndarray
    fixture: Fixture

    def pose(self, pose: HandPose) -> HandPose:
        """The scripted ``pose`` moved, its base frame the mounted fixture's.

        The scripted forearm frame is the anatomical forearm; the base frame (the
        fixture's) is that turned by the mount's inverse, and the wrist's deviation and
        flexion grow by the mount's turn and tilt so the hand stays where the script
        put it (exactly when the scripted deviation is zero)."""
        R = self.moved2ref[:3, :3]
        forearm = R @ pose.forearm2ref
        position = R @ pose.wrist_position + self.moved2ref[:3, 3]
        mount = self.fixture.mount_rotation()
        moved = pose.replace(wrist_position=position, forearm2ref=forearm @ mount.T)
        if self.fixture.turn_deg or self.fixture.tilt_deg:
            deviation = dof(None, "ru", DofKind.ABDUCTION)
            flexion = dof(None, "ru", DofKind.FLEXION)
            angles = moved.as_dict()
            moved = moved.replace(
                {
                    deviation: angles[deviation] + np.radians(self.fixture.turn_deg),
                    flexion: angles[flexion] + np.radians(self.fixture.tilt_deg),
                }
            )
        return moved

    def point(self, point: np.ndarray) -> np.ndarray:
        """(3,) a scripted point moved."""
        return self.moved2ref[:3, :3] @ np.asarray(point, dtype=np.float64) + self.moved2ref[:3, 3]


def placement(variant: Variant, home: HandPose) -> Placement:
    """Where ``variant`` puts the motion whose first pose is ``home``."""
    if (
        variant.distance is None
        and variant.orientation is Orientation.FINGERS_UP
        and variant.lateral == (0, 0)
    ):
        return Placement(np.eye(4), variant.fixture)
    centre = hand_centre(home, variant.hand)
    distance = variant.distance if variant.distance is not None else float(centre[2])
    target = np.array([variant.lateral[0], variant.lateral[1], distance])
    R = variant.orientation.rotation()
    return Placement(rigid(R, target - R @ centre), variant.fixture)


# background ------------------------------------------------------------------------------

GREY_WALL = np.array([0.22, 0.22, 0.22])
CHECK_DARK = np.array([0.06, 0.06, 0.06])
CHECK_LIGHT = np.array([0.30, 0.30, 0.30])
BRIGHT_BOX = np.array([0.9, 0.9, 0.9])
WALL_BEHIND_MM = 450.0
"""How far behind the hand's middle the wall stands."""


def background_objects(variant: Variant, centre: np.ndarray) -> tuple[Quad | Box, ...]:
    """The background of ``variant`` for a hand whose middle is at (3,) ``centre``."""
    if variant.background is Background.BLACK:
        return ()
    if variant.background is Background.BRIGHT_OBJECT:
        # a white box beside the hand, on the side away from the thumb, a little behind
        box2ref = rigid(rotation_y(np.radians(25.0)), centre + np.array([170.0, 40.0, 80.0]))
        return (Box(box2ref, np.array([40.0, 60.0, 40.0]), BRIGHT_BOX.copy()),)
    depth = float(centre[2]) + WALL_BEHIND_MM
    size = 10.0 * depth  # wider than any camera's view at that depth
    quad2ref = rigid(np.eye(3), np.array([-size / 2, -size / 2, depth]))
    if variant.background is Background.GREY:
        return (Quad(quad2ref, (size, size), GREY_WALL.copy()),)
    return (
        Quad(quad2ref, (size, size), CHECK_DARK.copy(), QuadTexture.CHECKERBOARD, 60.0, CHECK_LIGHT.copy()),
    )


def lighting_of(variant: Variant) -> Lighting:
    """The scene lighting of ``variant``."""
    return variant.lighting.lighting()


# random variants ------------------------------------------------------------------------


def random_camera(rng: np.random.Generator, image_size: tuple[int, int], hfov_deg: float) -> CameraSpec:
    """A camera of ``image_size`` whose horizontal field is about ``hfov_deg``: its own
    focal lengths, an off-centre principal point and some distortion."""
    width, height = image_size
    fx = (width / 2.0) / np.tan(np.radians(hfov_deg * rng.uniform(0.97, 1.03)) / 2.0)
    fy = fx * rng.uniform(0.99, 1.01)
    cx = width / 2.0 + rng.uniform(-0.04, 0.04) * width
    cy = height / 2.0 + rng.uniform(-0.05, 0.05) * height
    k1 = rng.uniform(-0.22, 0.04)
    k2 = rng.uniform(-0.05, 0.18)
    p1, p2 = rng.uniform(-0.003, 0.003, size=2)
    return CameraSpec((float(fx), float(fy)), (float(cx), float(cy)), (k1, k2, float(p1), float(p2), 0.0))


def lens_is_valid(spec: CameraSpec, image_size: tuple[int, int]) -> bool:
    """Whether the lens model of ``spec`` is invertible over the whole image (its
    distortion does not fold back inside the image and a margin around it)."""
    camera = CameraModel(0, spec.camera_matrix(), np.array(spec.distortion), image_size, np.eye(4))
    try:
        camera.normalized_bounds()
    except SynthError:
        return False
    return True


def valid_random_camera(rng: np.random.Generator, image_size: tuple[int, int], hfov_deg: float) -> CameraSpec:
    """:func:`random_camera`, drawn again until its lens model is valid over the image."""
    while True:
        spec = random_camera(rng, image_size, hfov_deg)
        if lens_is_valid(spec, image_size):
            return spec


FIXTURE_SHAPES = ("scalene", "isosceles", "near-equilateral")


def random_fixture(rng: np.random.Generator, shape: str | None = None, *, mounted: bool = True) -> Fixture:
    """A fixture of ``shape`` (random if None), 25-60 mm sides, maybe turned and tilted."""
    shape = shape or str(rng.choice(FIXTURE_SHAPES))
    side = rng.uniform(28.0, 60.0)
    if shape == "isosceles":
        half, height = side / 2.0, side * rng.uniform(0.45, 0.8)
        radial, ulnar = half, half
    elif shape == "near-equilateral":
        half = side / 2.0
        radial, ulnar = half * rng.uniform(0.97, 1.03), half * rng.uniform(0.97, 1.03)
        height = side * np.sqrt(3.0) / 2.0 * rng.uniform(0.98, 1.02)
    elif shape == "scalene":
        radial = side * rng.uniform(0.2, 0.45)
        ulnar = side - radial
        height = side * rng.uniform(0.35, 0.7)
    else:
        raise SynthError(f"there is no fixture shape '{shape}'; shapes are {', '.join(FIXTURE_SHAPES)}")
    turn = float(rng.uniform(-12.0, 12.0)) if mounted and rng.random() < 0.5 else 0.0
    tilt = float(rng.uniform(-12.0, 12.0)) if mounted and rng.random() < 0.5 else 0.0
    return Fixture.triangle(round(radial, 1), round(ulnar, 1), round(height, 1), turn_deg=turn, tilt_deg=tilt)


FIT_MARGIN_PX = 8.0
"""How far inside an image a marker's projected centre must be to count as in view."""
FIT_STEP = 1.08
"""Factor by which :func:`random_variant` moves a hand that does not fit farther away."""


def markers_in_view(variant: Variant, rig: Rig | None = None) -> np.ndarray:
    """(23,) how many cameras have each marker of the hand at rest (the scripts' home,
    placed as ``variant`` places it) inside their image, ``FIT_MARGIN_PX`` in."""
    from handle_app.core.hand.pose import FINGERS_UP_FOREARM2REF  # noqa: PLC0415
    from handle_app.core.synth.glove import glove_marker_positions  # noqa: PLC0415
    from handle_app.core.synth.skeleton import hand_skeleton  # noqa: PLC0415

    rig = rig or variant_rig(variant)
    home = HandPose.rest(wrist_position=DEFAULT_HOME, forearm2ref=FINGERS_UP_FOREARM2REF)
    pose = placement(variant, home).pose(home)
    points = np.array(
        list(
            glove_marker_positions(
                hand_skeleton(pose, variant.hand, variant.handedness),
                variant.hand,
                variant.fixture.worn_on(variant.handedness),
            ).values()
        )
    )
    counts = np.zeros(len(points), dtype=int)
    for camera in rig.cameras:
        width, height = camera.image_size
        in_front = camera.to_camera(points)[:, 2] > 50.0
        uv = camera.project(points)
        inside = (
            (uv[:, 0] >= FIT_MARGIN_PX)
            & (uv[:, 0] <= width - 1 - FIT_MARGIN_PX)
            & (uv[:, 1] >= FIT_MARGIN_PX)
            & (uv[:, 1] <= height - 1 - FIT_MARGIN_PX)
        )
        counts += in_front & inside
    return counts


def random_variant(seed: int) -> Variant:
    """A variant drawn from ``seed`` (the same for the same seed): every field varies.

    Where the hand at rest would not have every marker inside the images of at least
    two cameras (a big hand close to 1280x720 cameras), it is moved farther away (a
    user would step back), up to 1000 mm."""
    rng = np.random.default_rng((0x5EED, seed))
    image_size = RESOLUTIONS[int(rng.integers(len(RESOLUTIONS)))]
    distance = float(
        rng.choice([rng.uniform(350.0, 450.0), rng.uniform(450.0, 750.0), rng.uniform(850.0, 1000.0)])
    )
    hfov = rng.uniform(50.0, 72.0)
    baseline = rng.uniform(0.35, 0.6) * distance + rng.uniform(40.0, 120.0)
    rig = RigSpec(
        image_size=image_size,
        cameras=(
            valid_random_camera(rng, image_size, hfov),
            valid_random_camera(rng, image_size, hfov),
            valid_random_camera(rng, image_size, hfov),
        ),
        baselines=(baseline * rng.uniform(0.9, 1.1), baseline * rng.uniform(0.9, 1.1)),
        forward=float(rng.uniform(0.0, 100.0)),
        middle_height=float(rng.uniform(-80.0, 80.0)),
        convergence=distance * float(rng.uniform(0.85, 1.25)),
        rolls_deg=(float(rng.uniform(-3.0, 3.0)), float(rng.uniform(-3.0, 3.0))),
    )
    markers = (float(rng.choice([5.0, 6.0, 8.0, 10.0])), float(rng.choice([12.0, 15.0, 18.0, 20.0])))
    hand = scaled_hand(
        float(rng.uniform(0.85, 1.15)),
        rng=rng,
        jitter=0.05,
        markers=markers,
        wrist_offset=float(rng.uniform(22.0, 40.0)),
    )
    orientation = Orientation(rng.choice([o.value for o in Orientation], p=[0.4, 0.2, 0.1, 0.15, 0.15]))
    variant = Variant(
        name=f"v{seed}",
        rig=rig,
        fixture=random_fixture(rng),
        hand=hand,
        distance=round(distance, 1),
        lateral=(float(rng.uniform(-30.0, 30.0)), float(rng.uniform(-25.0, 25.0))),
        orientation=orientation,
        lighting=LightingKind(rng.choice([k.value for k in LightingKind])),
        background=Background(rng.choice([b.value for b in Background], p=[0.35, 0.3, 0.15, 0.2])),
        measured_fixture=bool(rng.random() < 0.5),
        supersample=4 if image_size[0] <= 640 else 2,
    )
    return fitted(variant)


def fitted(variant: Variant, limit: float = 1000.0) -> Variant:
    """``variant`` with its hand moved away (along camera 2's axis, the rig's aim with
    it) until every marker at rest is in view of two cameras, or at ``limit`` mm."""
    while variant.distance is not None and variant.rig is not None:
        if np.all(markers_in_view(variant) >= 2) or variant.distance >= limit:
            break
        distance = min(variant.distance * FIT_STEP, limit)
        rig = replace(variant.rig, convergence=variant.rig.convergence * distance / variant.distance)
        variant = replace(variant, distance=round(distance, 1), rig=rig)
    return variant


def thesis_rig_spec() -> RigSpec:
    """The thesis rig's cameras as a :class:`RigSpec` of its intrinsics, aimed as
    :func:`variant_rig` aims (close to, not exactly, the thesis's stereo transforms)."""
    rig = thesis_rig()
    specs = []
    for camera in rig.cameras:
        K, D = camera.K, camera.D
        specs.append(
            CameraSpec(
                (float(K[0, 0]), float(K[1, 1])),
                (float(K[0, 2]), float(K[1, 2])),
                (float(D[0]), float(D[1]), float(D[2]), float(D[3]), float(D[4])),
            )
        )
    return RigSpec((640, 480), (specs[0], specs[1], specs[2]))


def scaled_rig(spec: RigSpec, image_size: tuple[int, int]) -> RigSpec:
    """``spec``'s cameras with a sensor ``image_size[0] / width`` times finer: K scaled
    by the width ratio, rows cropped equally top and bottom where the aspect differs."""
    w0, h0 = spec.image_size
    w1, h1 = image_size
    s = w1 / w0
    crop = (h0 * s - h1) / 2.0
    cameras = tuple(
        CameraSpec(
            (c.focal[0] * s, c.focal[1] * s),
            ((c.principal[0] + 0.5) * s - 0.5, (c.principal[1] + 0.5) * s - 0.5 - crop),
            c.distortion,
        )
        for c in spec.cameras
    )
    return replace(spec, image_size=image_size, cameras=(cameras[0], cameras[1], cameras[2]))


def _moved_objects(objects: tuple[SceneObject, ...], place: Placement) -> tuple[SceneObject, ...]:
    """Scripted scene objects (the motions' held ball: spheres) moved by ``place``."""
    moved: list[SceneObject] = []
    for obj in objects:
        if isinstance(obj, Sphere):
            moved.append(Sphere(place.point(obj.centre), obj.radius, obj.albedo, obj.marker, obj.color))
        else:
            moved.append(obj)
    return tuple(moved)


def place_frames(contents: list[FrameContent], variant: Variant) -> list[FrameContent]:
    """The scripted hand-motion frames of ``contents`` where ``variant`` puts them, with
    its fixture mount and its background (calibration objects are left as they are)."""
    if not contents or contents[0].pose is None:
        return contents
    home = contents[0].pose
    place = placement(variant, home)
    background = background_objects(variant, place.point(hand_centre(home, variant.hand)))
    walls = tuple(b for b in background if isinstance(b, Quad))
    boxes = tuple(b for b in background if not isinstance(b, Quad))
    placed = []
    for content in contents:
        pose = place.pose(content.pose) if content.pose is not None else None
        objects = _moved_objects(content.objects, place) + boxes
        placed.append(replace(content, pose=pose, objects=objects, backdrop=walls))
    return placed


def supersample_for(image_size: tuple[int, int]) -> int:
    """Rays per pixel side for cameras of ``image_size``: 4 at 640 px wide, 2 from 1280
    (a marker then covers four times the pixels: about the same rays per marker)."""
    return 4 if image_size[0] <= 640 else 2


def with_resolution(variant: Variant, image_size: tuple[int, int]) -> Variant:
    """``variant`` with cameras of ``image_size`` (:func:`scaled_rig` of its own, or of
    the thesis cameras)."""
    if image_size not in RESOLUTIONS:
        sizes = ", ".join(f"{w}x{h}" for w, h in RESOLUTIONS)
        raise SynthError(f"cameras of {image_size[0]}x{image_size[1]} are not rendered; sizes are {sizes}")
    spec = variant.rig if variant.rig is not None else thesis_rig_spec()
    return replace(variant, rig=scaled_rig(spec, image_size), supersample=supersample_for(image_size))


def parse_fixture(text: str, seed: int = 0) -> Fixture:
    """A fixture from the command line: a shape name (``scalene``, ``isosceles``,
    ``near-equilateral``: sides drawn from ``seed``, mounted square) or
    ``RADIAL,ULNAR,HEIGHT[,TURN,TILT]`` in mm and degrees (:meth:`Fixture.triangle`)."""
    if text in FIXTURE_SHAPES:
        return random_fixture(np.random.default_rng((0xF1, seed)), text, mounted=False)
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (3, 5):
        raise SynthError(
            f"--fixture '{text}': give a shape ({', '.join(FIXTURE_SHAPES)}) "
            "or RADIAL,ULNAR,HEIGHT[,TURN,TILT]"
        )
    turn, tilt = (values[3], values[4]) if len(values) == 5 else (0.0, 0.0)
    return Fixture.triangle(values[0], values[1], values[2], turn_deg=turn, tilt_deg=tilt)


def with_markers(variant: Variant, finger: float, wrist: float) -> Variant:
    """``variant`` with a glove of ``finger`` and ``wrist`` mm markers."""
    if not (finger > 0 and wrist > 0):
        raise SynthError(f"marker diameters must be positive, are {finger} and {wrist}")
    return replace(
        variant,
        hand=replace(variant.hand, markers=MarkerDimensions(finger_diameter=finger, wrist_diameter=wrist)),
    )


def named_variants() -> dict[str, Variant]:
    """The cases issue 11 reports, by name: the thesis set-up as rendered, then with a
    fixture of other sides, cameras of 1280x960 (focal length doubled), and the hand at
    430 mm and at 880 mm, and a left hand; each one thing changed."""
    thesis = Variant.thesis()
    other_fixture = Fixture.triangle(22.0, 26.0, 38.0)
    return {
        "thesis": thesis,
        "fixture": replace(thesis, name="fixture", fixture=other_fixture),
        "1280x960": replace(with_resolution(thesis, (1280, 960)), name="1280x960"),
        "430mm": replace(thesis, name="430mm", distance=430.0),
        "880mm": replace(thesis, name="880mm", distance=880.0),
        "left-hand": replace(thesis, name="left-hand", handedness=Handedness.LEFT),
    }
