"""The synthetic rig's marker glove and wrist fixture (thesis 5.1.3 and 4.3), as renderable primitives.

This is our renderer's glove, one glove among many: processing never reads it (a
session's own glove is in its ``hand_dimensions.xml`` and ``color_thresholds.xml``).

Markers. Each finger carries four 6 mm spheres, one over each joint and one over
the fingertip, on the dorsal side: a marker's centre is at ``joint centre + (joint
radius + marker radius) * dorsal`` (the assumption thesis 4.4 inverts; ``dorsal`` from
:mod:`handle_app.core.synth.skeleton`). Five colours, one per finger; the thumb's colour
also marks the three 15 mm wrist-fixture spheres (:data:`GLOVE_COLORS`).

Wrist fixture. The three 15 mm spheres form a scalene triangle in the transverse plane
(the base frame's YZ plane through the fixture's reference point ``P``, which is
``wrist_offset`` proximal of the RU centre and ``ru radius + wrist marker radius``
dorsal of it). Offsets from ``P`` in the base frame (X distal, Y radial, Z dorsal):

- ``w1`` = (0, +20, 0) mm and ``w2`` = (0, -40, 0) mm: the base of the triangle,
  radial and ulnar, lying on the back of the forearm;
- ``w3`` = (0, 0, +25) mm: **the third vertex**, on a post, dorsal of the base.

The foot of the perpendicular from ``w3`` onto the base line ``w1 w2`` is ``P`` (thesis
4.3's wrist reference point). The sides are 60 (w1-w2), 32.0 (w1-w3) and 47.2 mm
(w2-w3), all different, so the markers can be told apart from their distances alone:
``w3`` is opposite the longest side, ``w1`` is the other end of the shortest side.
From them the base frame of thesis 4.6.1 follows: Z = unit(w3 - P) (dorsal),
Y = unit(w1 - w2) (radial), X = Y x Z (normal to the triangle, towards the hand).
:func:`handle_app.core.hand.base_frame.base_frame_from_fixture` computes exactly that.

Occluders. The glove is near black (albedo 0.03): a capsule along every phalanx with
radius ``min`` of its two end joints' radii less 0.5 mm (so no marker touches it), one along
each of the four metacarpals' distal part and the thumb's metacarpal, a box for the
palm, a capsule for the forearm and two boxes for the fixture's bar and post.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np

from handle_app.core.errors import SynthError
from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_MARKERS, Finger, Handedness
from handle_app.core.hand.pose import rotation_y, rotation_z
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.scene import Box, Capsule, MarkerId, Scene, Sphere
from handle_app.core.synth.skeleton import HandSkeleton
from handle_app.core.transforms import rigid

GLOVE_ALBEDO = np.array([0.03, 0.03, 0.03])
"""Linear-RGB albedo of the black cotton glove and the fixture mount."""


@dataclass(frozen=True, eq=False)
class GloveColor:
    """One marker colour.

    Attributes:
        name: the colour's name in ``color_thresholds.xml``.
        finger: the finger whose four markers have this colour.
        albedo: (3,) linear RGB in [0, 1].
        wrist: whether the wrist fixture's markers also have this colour.
    """

    name: str
    finger: Finger
    albedo: np.ndarray
    wrist: bool = False

    def hue_degrees(self, *, srgb: bool = True) -> float:
        """HSV hue in degrees [0, 360) of the albedo, sRGB-encoded (as an 8-bit image
        shows it) or of the linear values."""
        rgb = srgb_encode(self.albedo) if srgb else self.albedo
        return 360.0 * colorsys.rgb_to_hsv(*(float(c) for c in rgb))[0]


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """(..., 3) linear RGB in [0, 1] to sRGB-encoded values in [0, 1]."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1.0 / 2.4) - 0.055)


GLOVE_COLORS: dict[str, GloveColor] = {
    c.name: c
    for c in (
        # sRGB hues: yellow ~60, blue ~224, red ~349, green ~128, orange ~23 degrees;
        # red and orange only ~34 degrees apart, the thesis's hard case (5.2.4, 5.2.6)
        GloveColor("yellow", Finger.THUMB, np.array([0.75, 0.75, 0.02]), wrist=True),
        GloveColor("blue", Finger.INDEX, np.array([0.02, 0.10, 0.80])),
        GloveColor("red", Finger.MIDDLE, np.array([0.80, 0.01, 0.05])),
        GloveColor("green", Finger.RING, np.array([0.03, 0.55, 0.06])),
        GloveColor("orange", Finger.LITTLE, np.array([0.90, 0.15, 0.01])),
    )
}
"""Colour name -> :class:`GloveColor`; thumb and wrist share yellow."""

FINGER_COLORS: dict[Finger, GloveColor] = {c.finger: c for c in GLOVE_COLORS.values()}
WRIST_COLOR: GloveColor = next(c for c in GLOVE_COLORS.values() if c.wrist)

FIXTURE_OFFSETS_BASE: dict[str, np.ndarray] = {
    "w1": np.array([0.0, 20.0, 0.0]),
    "w2": np.array([0.0, -40.0, 0.0]),
    "w3": np.array([0.0, 0.0, 25.0]),
}
"""Wrist marker centres relative to the fixture point, base frame, mm (module doc)."""
FIXTURE_APEX = "w3"
"""The third vertex of the fixture triangle (thesis 4.3)."""


@dataclass(frozen=True, eq=False)
class Fixture:
    """A wrist fixture as built and mounted.

    The base frame is the fixture's (session format: X normal to the triangle towards
    the hand, Z from ``P`` to the apex ``w3``, Y radial), so the triangle is fixed in
    the base frame; the mount says where the forearm lies relative to it.

    Attributes:
        offsets: ``w1 w2 w3`` -> (3,) marker centre relative to ``P``, base frame, mm:
            ``w1 = (0, radial, 0)``, ``w2 = (0, -ulnar, 0)``, ``w3 = (0, 0, height)``.
        turn_deg: the forearm's axis turned about the base Z (towards the radial side
            positive) against the fixture's normal, degrees.
        tilt_deg: the forearm's axis tilted about the base Y, degrees.
    """

    offsets: dict[str, np.ndarray]
    turn_deg: float = 0.0
    tilt_deg: float = 0.0

    @classmethod
    def triangle(
        cls, radial: float, ulnar: float, height: float, *, turn_deg: float = 0.0, tilt_deg: float = 0.0
    ) -> Fixture:
        """The fixture whose base runs ``radial`` mm to ``w1`` and ``ulnar`` mm to ``w2``
        from ``P``, with the apex ``w3`` ``height`` mm dorsal of ``P`` (all > 0)."""
        if not (radial > 0 and ulnar > 0 and height > 0):
            raise SynthError(
                f"fixture sides must be positive: radial {radial}, ulnar {ulnar}, height {height}"
            )
        offsets = {
            "w1": np.array([0.0, float(radial), 0.0]),
            "w2": np.array([0.0, -float(ulnar), 0.0]),
            "w3": np.array([0.0, 0.0, float(height)]),
        }
        return cls(offsets, turn_deg=turn_deg, tilt_deg=tilt_deg)

    @property
    def sides(self) -> dict[str, float]:
        """Side lengths in mm, keyed by the two markers they join (``w1-w2`` ...)."""
        o = self.offsets
        return {
            f"{a}-{b}": float(np.linalg.norm(o[a] - o[b]))
            for a, b in (("w1", "w2"), ("w1", "w3"), ("w2", "w3"))
        }

    def worn_on(self, hand: Handedness) -> Fixture:
        """This fixture as worn on ``hand``: on a left hand, the mirror image of how it sits
        on a right one (``w1`` still radial, which is the base frame's -Y there; the turn
        towards the radial side with it), so that the same motion script and mount give
        the mirrored hand (:func:`handle_app.core.synth.skeleton.mirror_image`)."""
        if hand is Handedness.RIGHT:
            return self
        flip = np.array([1.0, -1.0, 1.0])
        return Fixture(
            {name: offset * flip for name, offset in self.offsets.items()},
            turn_deg=-self.turn_deg,
            tilt_deg=self.tilt_deg,
        )

    def mount_rotation(self) -> np.ndarray:
        """(3, 3) the anatomical forearm frame in the base frame: ``Rz(turn) @ Ry(tilt)``.

        A hand whose wrist angles are zero against its forearm has wrist deviation
        ``turn`` and flexion ``tilt`` against the base frame (exactly where only one
        of them is non-zero)."""
        return rotation_z(np.radians(self.turn_deg)) @ rotation_y(np.radians(self.tilt_deg))

    def forearm_axis_base(self) -> np.ndarray:
        """(3,) unit direction of the forearm (distal) in the base frame."""
        return self.mount_rotation()[:, 0]


DEFAULT_FIXTURE = Fixture(FIXTURE_OFFSETS_BASE)
"""Our renderer's own fixture (module doc): scalene, mounted square on the forearm."""

CAPSULE_CLEARANCE = 0.5
"""mm by which a phalanx capsule is thinner than the thinner of its two end joints, so
the markers of those joints rest just clear of it instead of touching it."""
PALM_DORSAL_CLEARANCE = 1.0
"""mm between the palm box's dorsal face and the lowest MCP marker."""
FOREARM_LENGTH = 260.0
"""mm from the RU centre back to the forearm's proximal end."""
FOREARM_START = -12.0
"""mm from the RU centre (distal positive) to the forearm capsule's distal end."""
FOREARM_RADIUS = 19.0


def wrist_marker_positions(
    skeleton: HandSkeleton, fixture: Fixture = DEFAULT_FIXTURE
) -> dict[str, np.ndarray]:
    """``w1 w2 w3`` -> (3,) marker centre in the reference frame, mm."""
    R = skeleton.base2ref[:3, :3]
    return {name: skeleton.fixture_point + R @ fixture.offsets[name] for name in WRIST_MARKERS}


def finger_marker_positions(skeleton: HandSkeleton, dims: HandDimensions) -> dict[MarkerId, np.ndarray]:
    """The 20 finger markers: MarkerId -> (3,) centre in the reference frame, mm."""
    r_marker = dims.finger_marker_diameter / 2.0
    out = {}
    for finger in FINGERS:
        for joint in finger.marker_joints:
            key = (finger, joint)
            offset = dims.joint_diameter(finger, joint) / 2.0 + r_marker
            out[MarkerId(finger.value, joint)] = skeleton.centres[key] + offset * skeleton.dorsal[key]
    return out


def glove_marker_positions(
    skeleton: HandSkeleton, dims: HandDimensions, fixture: Fixture = DEFAULT_FIXTURE
) -> dict[MarkerId, np.ndarray]:
    """All 23 markers (20 finger markers, then ``wrist`` ``w1 w2 w3``), reference frame."""
    out = finger_marker_positions(skeleton, dims)
    out.update({MarkerId(WRIST, n): p for n, p in wrist_marker_positions(skeleton, fixture).items()})
    return out


def marker_spheres(
    skeleton: HandSkeleton, dims: HandDimensions, fixture: Fixture = DEFAULT_FIXTURE
) -> list[Sphere]:
    """The 23 marker spheres with their MarkerId, colour name and albedo."""
    spheres = []
    r_finger = dims.finger_marker_diameter / 2.0
    for marker_id, centre in finger_marker_positions(skeleton, dims).items():
        color = FINGER_COLORS[Finger(marker_id.finger)]
        spheres.append(Sphere(centre, r_finger, color.albedo.copy(), marker_id, color.name))
    r_wrist = dims.wrist_marker_diameter / 2.0
    for name, centre in wrist_marker_positions(skeleton, fixture).items():
        spheres.append(
            Sphere(centre, r_wrist, WRIST_COLOR.albedo.copy(), MarkerId(WRIST, name), WRIST_COLOR.name)
        )
    return spheres


def glove_occluders(
    skeleton: HandSkeleton, dims: HandDimensions, fixture: Fixture = DEFAULT_FIXTURE
) -> tuple[list[Capsule], list[Box]]:
    """The black glove, forearm and fixture mount: (capsules, boxes) (module doc).

    The forearm runs along ``fixture``'s forearm axis through the point of the base
    frame's X axis under ``P``, so a mount turned or tilted swings the forearm about
    the fixture rather than into its markers."""
    capsules: list[Capsule] = []
    boxes: list[Box] = []
    albedo = GLOVE_ALBEDO
    ru = skeleton.wrist_centre
    for finger in FINGERS:
        names = finger.marker_joints
        radii = [dims.joint_diameter(finger, j) / 2.0 for j in names]
        points = [skeleton.centres[(finger, j)] for j in names]
        for k in range(len(names) - 1):
            capsules.append(
                Capsule(
                    points[k], points[k + 1], min(radii[k], radii[k + 1]) - CAPSULE_CLEARANCE, albedo.copy()
                )
            )
        if finger is not Finger.THUMB:  # distal part of the metacarpal, up to the MCP head
            start = ru + 0.45 * (points[0] - ru)
            capsules.append(Capsule(start, points[0], 0.8 * radii[0], albedo.copy()))

    # palm: a slab in the palm frame from near the wrist to just short of the MCP row
    palm2ref = skeleton.palm2ref
    R_palm = palm2ref[:3, :3]
    mcps_palm = np.array(
        [R_palm.T @ (skeleton.centres[(f, "mcp")] - ru) for f in FINGERS[1:]]
    )  # (4, 3) in the palm frame
    mcp_radius = min(dims.joint_diameter(f, "mcp") / 2.0 for f in FINGERS[1:])
    x_max = float(mcps_palm[:, 0].min()) - 0.3 * mcp_radius
    x_min = 10.0
    y_max = float(mcps_palm[:, 1].max())
    y_min = float(mcps_palm[:, 1].min()) - 0.5 * mcp_radius
    z_max = float(mcps_palm[:, 2].min()) + mcp_radius - PALM_DORSAL_CLEARANCE
    z_min = float(mcps_palm[:, 2].max()) - 1.6 * mcp_radius
    centre_palm = np.array([(x_min + x_max) / 2, (y_min + y_max) / 2, (z_min + z_max) / 2])
    half = np.array([(x_max - x_min) / 2, (y_max - y_min) / 2, (z_max - z_min) / 2])
    boxes.append(Box(rigid(R_palm, ru + R_palm @ centre_palm), half, albedo.copy()))

    # forearm: from just proximal of the wrist joint backwards
    R_base = skeleton.base2ref[:3, :3]
    x_base = R_base[:, 0]
    forearm = R_base @ fixture.forearm_axis_base()
    under_fixture = ru - dims.wrist_offset * x_base
    near_end = dims.wrist_offset + FOREARM_START  # mm distal of the point under P
    capsules.append(
        Capsule(
            under_fixture + near_end * forearm,
            under_fixture - (FOREARM_LENGTH - dims.wrist_offset) * forearm,
            FOREARM_RADIUS,
            albedo.copy(),
        )
    )

    # fixture: a bar under w1 and w2 and a post up to w3, clear of the spheres
    r_w = dims.wrist_marker_diameter / 2.0
    offsets = fixture.offsets
    bar_top = -r_w - 0.5
    bar = np.array([0.0, (offsets["w1"][1] + offsets["w2"][1]) / 2.0, bar_top - 2.5])
    bar_half = np.array([6.0, abs(offsets["w1"][1] - offsets["w2"][1]) / 2.0 + r_w, 2.5])
    post_bottom, post_top = bar_top, offsets["w3"][2] - r_w - 0.5
    post = np.array([0.0, 0.0, (post_bottom + post_top) / 2.0])
    post_half = np.array([2.5, 2.5, (post_top - post_bottom) / 2.0])
    for centre, half_extents in ((bar, bar_half), (post, post_half)):
        boxes.append(
            Box(rigid(R_base, skeleton.fixture_point + R_base @ centre), half_extents, albedo.copy())
        )
    return capsules, boxes


def glove_scene(skeleton: HandSkeleton, dims: HandDimensions, fixture: Fixture = DEFAULT_FIXTURE) -> Scene:
    """The gloved hand of ``skeleton``: 23 marker spheres plus the black occluders."""
    capsules, boxes = glove_occluders(skeleton, dims, fixture)
    return Scene(spheres=marker_spheres(skeleton, dims, fixture), capsules=capsules, boxes=boxes)
