"""The independent rig's hand: a 26-DOF-like skeleton with the thesis's bone lengths (table 4.7)
and joint diameters (table 4.8), markers on the dorsal side of each joint, and a wrist fixture of
three larger markers whose triangle shape is a parameter.

Hand frame (mm): origin at the RU joint centre, X towards the fingers, Z dorsal, Y = Z x X
(radial, towards the thumb: a right hand). This is the session format's base frame moved to RU.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

FINGERS = ("thumb", "index", "middle", "ring", "little")
JOINTS = {"thumb": ("cmc", "mcp", "ip", "tip")} | {f: ("mcp", "pip", "dip", "tip") for f in FINGERS[1:]}

# table 4.7: segment lengths (thumb: wrist-CMC, CMC-MCP, MCP-IP, IP-tip; others wrist-MCP, ...)
BONES = {
    "thumb": (45.0, 49.5, 40.5, 31.5),
    "index": (95.0, 49.0, 27.0, 22.0),
    "middle": (90.5, 53.0, 34.0, 23.5),
    "ring": (86.0, 50.0, 31.5, 23.0),
    "little": (82.0, 40.0, 23.0, 22.0),
}
BONE_NAMES = {"thumb": ("carpal", "metacarpal", "proximal", "distal")} | {
    f: ("metacarpal", "proximal", "middle", "distal") for f in FINGERS[1:]
}
# table 4.8: joint diameters along each chain (thumb CMC MCP IP tip; others MCP PIP DIP tip)
JOINT_DIAMETERS = {
    "thumb": (25.0, 23.5, 16.0, 9.5),
    "index": (25.0, 16.0, 12.0, 9.0),
    "middle": (27.5, 17.5, 13.0, 9.5),
    "ring": (25.0, 16.5, 12.0, 9.0),
    "little": (22.0, 15.0, 10.5, 8.0),
}
RU_DIAMETER = 42.0
WRIST_OFFSET = 30.0
FINGER_MARKER_DIAMETER = 6.0
WRIST_MARKER_DIAMETER = 15.0

# the direction of each metacarpal head from the wrist, and each finger's rest direction (deg, in XY)
_MCP_SPLAY = {"index": 13.0, "middle": 2.5, "ring": -8.5, "little": -19.0}
_FINGER_HEADING = {"index": 6.0, "middle": 0.0, "ring": -6.0, "little": -13.0}


@dataclass(frozen=True)
class Fixture:
    """The wrist triangle in the base frame at P: ``w1 = (0, radial, 0)``, ``w2 = (0, -ulnar, 0)``,
    ``w3 = (0, 0, apex)`` (mm)."""

    name: str
    radial: float
    ulnar: float
    apex: float

    def sides(self) -> tuple[float, float, float]:
        """|w1 w2|, |w1 w3|, |w2 w3| in mm."""
        return (
            self.radial + self.ulnar,
            float(np.hypot(self.radial, self.apex)),
            float(np.hypot(self.ulnar, self.apex)),
        )


FIXTURES = {
    "scalene": Fixture("scalene", 14.0, 36.0, 21.0),  # sides 50.0, 25.2, 41.6
    "isosceles": Fixture("isosceles", 24.0, 24.0, 30.0),  # 48.0, 38.4, 38.4
    "near-equilateral": Fixture("near-equilateral", 25.0, 25.0, 41.0),  # 50.0, 48.0, 48.0
    "format-example": Fixture("format-example", 20.0, 40.0, 25.0),  # 60.0, 32.0, 47.2
}


@dataclass(frozen=True)
class Pose:
    """Joint angles in degrees: per finger (flexion 1, 2, 3) and abduction; thumb likewise."""

    name: str
    flexion: dict[str, tuple[float, float, float]]
    abduction: dict[str, float] = field(default_factory=dict)
    wrist_flexion: float = 0.0


def _pose(
    name: str, fingers: tuple[float, float, float], thumb: tuple[float, float, float], **kw: Any
) -> Pose:
    flex = {f: fingers for f in FINGERS[1:]}
    flex["thumb"] = thumb
    return Pose(name, flex, **kw)


POSES = {
    "flat": _pose("flat", (5.0, 8.0, 4.0), (5.0, 8.0, 6.0)),
    "fist": _pose("fist", (55.0, 70.0, 35.0), (20.0, 30.0, 25.0)),
    "pinch": Pose(
        "pinch",
        {
            "thumb": (22.0, 28.0, 18.0),
            "index": (38.0, 48.0, 22.0),
            "middle": (18.0, 22.0, 10.0),
            "ring": (22.0, 28.0, 12.0),
            "little": (26.0, 32.0, 14.0),
        },
        {"thumb": -10.0},
    ),
    "spread": _pose(
        "spread",
        (0.0, 4.0, 2.0),
        (0.0, 4.0, 4.0),
        abduction={"index": 8.0, "ring": -6.0, "little": -12.0, "thumb": 12.0},
    ),
}


def _unit(v: Array) -> Array:
    return v / np.linalg.norm(v)


def _rot(axis: Array, deg: float) -> Array:
    """Rotation matrix (3x3) about a unit axis by deg."""
    a = _unit(np.asarray(axis, dtype=np.float64))
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    x, y, z = a
    return np.array(
        [
            [c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
            [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
            [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)],
        ]
    )


@dataclass(frozen=True)
class Sphere:
    """A sphere of the scene in the hand frame: centre (3,), radius (mm) and what it is."""

    centre: Array
    radius: float
    kind: str  # "marker", "wrist", "glove"
    label: tuple[str, str] | None = None  # (finger or "wrist", joint) of a marker
    color: str | None = None


@dataclass(frozen=True)
class HandState:
    """Joint centres and markers of one pose in the hand frame."""

    joint_centres: dict[tuple[str, str], Array]
    markers: list[Sphere]
    occluders: list[Sphere]


def _chain(
    base: Array, u0: Array, n0: Array, lengths: tuple[float, ...], flexion: tuple[float, ...]
) -> tuple[list[Array], list[Array]]:
    """Joint centres (4 x (3,)) and dorsal normals at them, from the chain's base joint along u0,
    flexing towards -n0 (palmar) by the cumulative flexion angles."""
    joints = [base]
    normals = []
    phi = 0.0
    prev_phi = 0.0
    for length, flex in zip(lengths, flexion, strict=True):
        phi = prev_phi + np.radians(flex)
        mid = (prev_phi + phi) / 2.0
        normals.append(np.sin(mid) * u0 + np.cos(mid) * n0)
        u = np.cos(phi) * u0 - np.sin(phi) * n0
        joints.append(joints[-1] + length * u)
        prev_phi = phi
    normals.append(np.sin(phi) * u0 + np.cos(phi) * n0)
    return joints, normals


def hand_state(pose: Pose, fixture: Fixture, colors: dict[str, str], wrist_color: str) -> HandState:
    """Markers and occluding glove shapes of one pose (hand frame, mm)."""
    z = np.array([0.0, 0.0, 1.0])
    centres: dict[tuple[str, str], Array] = {("wrist", "ru"): np.zeros(3)}
    markers: list[Sphere] = []
    occluders: list[Sphere] = []
    wrist_rot = _rot(np.array([0.0, 1.0, 0.0]), pose.wrist_flexion)  # flexion: fingers towards -Z
    fr = FINGER_MARKER_DIAMETER / 2.0
    for finger in FINGERS:
        lengths = BONES[finger]
        diam = JOINT_DIAMETERS[finger]
        abd = pose.abduction.get(finger, 0.0)
        if finger == "thumb":
            cmc = lengths[0] * _unit(np.array([np.cos(np.radians(42.0)), np.sin(np.radians(42.0)), -0.12]))
            u0 = _unit(np.array([np.cos(np.radians(38.0 + abd)), np.sin(np.radians(38.0 + abd)), -0.08]))
            side = _unit(np.cross(z, u0))
            n_up = _unit(z - np.dot(z, u0) * u0)
            n0 = _unit(np.cos(np.radians(45.0)) * n_up + np.sin(np.radians(45.0)) * side)
            joints, normals = _chain(cmc, u0, n0, lengths[1:], pose.flexion[finger])
            palm_from = np.array([8.0, 8.0, -4.0])
        else:
            splay = np.radians(_MCP_SPLAY[finger])
            mcp = lengths[0] * np.array([np.cos(splay), np.sin(splay), 0.0])
            head = np.radians(_FINGER_HEADING[finger] + abd)
            u0 = np.array([np.cos(head), np.sin(head), 0.0])
            joints, normals = _chain(mcp, u0, z, lengths[1:], pose.flexion[finger])
            palm_from = np.array([10.0, 0.55 * mcp[1], 0.0])
        joints = [wrist_rot @ j for j in joints]
        normals = [wrist_rot @ n for n in normals]
        palm_from = wrist_rot @ palm_from
        for name, centre, normal, d in zip(JOINTS[finger], joints, normals, diam, strict=True):
            centres[(finger, name)] = centre
            markers.append(
                Sphere(centre + (d / 2.0 + fr) * normal, fr, "marker", (finger, name), colors[finger])
            )
        # glove: capsules as sphere chains along the segments, the palm as fat chains to the base joint
        radii = [d / 2.0 for d in diam]
        for k in range(3):
            _add_capsule(occluders, joints[k], joints[k + 1], radii[k] * 0.92, radii[k + 1] * 0.92)
        palm_r = 11.0 if finger != "thumb" else 10.0
        _add_capsule(occluders, palm_from, joints[0], palm_r, palm_r)
    # forearm along -X, radius of the RU joint
    _add_capsule(occluders, np.array([0.0, 0.0, 0.0]), np.array([-200.0, 0.0, 0.0]), RU_DIAMETER / 2.0, 24.0)
    _add_capsule(occluders, np.array([5.0, 12.0, -2.0]), np.array([5.0, -18.0, -2.0]), 16.0, 16.0)
    # wrist fixture: P = RU - offset X + (ru/2 + wm/2) Z
    wr = WRIST_MARKER_DIAMETER / 2.0
    p = np.array([-WRIST_OFFSET, 0.0, RU_DIAMETER / 2.0 + wr])
    for name, off in (
        ("w1", (0.0, fixture.radial, 0.0)),
        ("w2", (0.0, -fixture.ulnar, 0.0)),
        ("w3", (0.0, 0.0, fixture.apex)),
    ):
        centre = p + np.array(off)
        centres[("wrist", name)] = centre
        markers.append(Sphere(centre, wr, "wrist", ("wrist", name), wrist_color))
    # the fixture's dark plate under the base markers
    _add_capsule(
        occluders,
        p + np.array([0.0, fixture.radial, -wr - 2.0]),
        p + np.array([0.0, -fixture.ulnar, -wr - 2.0]),
        3.0,
        3.0,
    )
    return HandState(centres, markers, occluders)


def left_hand(state: HandState) -> HandState:
    """The left hand whose mirror image ``state`` is: every centre's Y negated in the hand
    frame (so the thumb and ``w1`` are on its -Y side; X, Z and ``Y = Z x X`` stay, the
    session format's base frame of a left hand)."""
    flip = np.array([1.0, -1.0, 1.0])

    def mirrored(spheres: list[Sphere]) -> list[Sphere]:
        return [Sphere(s.centre * flip, s.radius, s.kind, s.label, s.color) for s in spheres]

    return HandState(
        {k: c * flip for k, c in state.joint_centres.items()},
        mirrored(state.markers),
        mirrored(state.occluders),
    )


def _add_capsule(out: list[Sphere], a: Array, b: Array, ra: float, rb: float) -> None:
    """A tapered capsule from a to b as overlapping spheres (a step of 0.6 radius)."""
    length = float(np.linalg.norm(b - a))
    steps = max(2, int(np.ceil(length / (0.6 * min(ra, rb)))) + 1)
    for s in np.linspace(0.0, 1.0, steps):
        out.append(Sphere(a + s * (b - a), ra + s * (rb - ra), "glove"))


def hand2ref(
    depth: float, tilt_deg: float, turn_deg: float, shift: Array, roll_deg: float = 0.0
) -> tuple[Array, Array]:
    """Rotation (3x3) and translation (3,) of the hand frame into the reference camera frame.

    Rest: fingers up (-Y of the camera), dorsum towards the cameras (-Z), thumb on the image's
    left; ``tilt_deg`` turns the hand about its own X axis (pronation), ``roll_deg`` about its own Y
    axis (the forearm no longer upright, so the fixture's plane leaves the rows), ``turn_deg`` about the
    camera's vertical. The palm's centre (55 mm along X) sits at ``depth`` mm plus ``shift``.
    """
    R0 = np.column_stack(  # columns: the hand's X, Y, Z in the camera frame
        [[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]
    )
    R = (
        _rot(np.array([0.0, 1.0, 0.0]), turn_deg)
        @ R0
        @ _rot(np.array([0.0, 1.0, 0.0]), roll_deg)
        @ _rot(np.array([1.0, 0.0, 0.0]), tilt_deg)
    )
    palm = np.array([55.0, 0.0, 0.0])
    t = np.array([0.0, 0.0, depth]) + shift - R @ palm
    return R, t
