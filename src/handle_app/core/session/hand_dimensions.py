"""``hand_dimensions.xml``: the subject's bone lengths, joint diameters, marker sizes.

Thesis listing 2 and tables 4.7 (bone segment lengths) and 4.8 (joint diameters).
All lengths in mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import FINGERS, Finger, Handedness
from handle_app.core.session.xmlio import (
    NO_EXTRAS,
    Node,
    XmlExtras,
    fmt_float,
    read_root,
    sub,
    write_xml_atomic,
)

FILE_NAME = "hand_dimensions.xml"
FIXTURE_MARKERS: tuple[str, ...] = ("w1", "w2", "w3")
"""The wrist fixture's marker names (``w1`` radial, ``w2`` ulnar end of the base, ``w3`` apex)."""


@dataclass
class FingerDimensions:
    """One finger's dimensions.

    Attributes:
        bones: bone name (``Finger.bones``) -> segment length in mm, wrist outwards.
        joints: joint name (``Finger.joints``) -> joint diameter in mm.
        fingertip_diameter: diameter of the fingertip in mm (None where not given).
    """

    bones: dict[str, float] = field(default_factory=dict)
    joints: dict[str, float] = field(default_factory=dict)
    fingertip_diameter: float | None = None
    bone_extras: XmlExtras = NO_EXTRAS
    joint_extras: XmlExtras = NO_EXTRAS


@dataclass(frozen=True)
class MarkerDimensions:
    """Marker sphere diameters in mm: the glove's finger markers and the wrist fixture's."""

    finger_diameter: float
    wrist_diameter: float
    extras: XmlExtras = NO_EXTRAS


@dataclass(frozen=True)
class MeasuredFixture:
    """The optional ``<fixture>`` of ``<wrist>``: the measured wrist-fixture triangle.

    Attributes:
        markers: ``w1 w2 w3`` -> (x, y, z) marker centre, mm, in the base frame with its
            origin at the fixture's reference point ``P`` (``../shared/session-format.md``,
            "The wrist fixture and the base frame").
    """

    markers: dict[str, tuple[float, float, float]]
    extras: XmlExtras = NO_EXTRAS
    marker_extras: dict[str, XmlExtras] = field(default_factory=dict)

    def side(self, a: str, b: str) -> float:
        """Distance (mm) between the markers ``a`` and ``b``."""
        return math.dist(self.markers[a], self.markers[b])

    def apex_height(self) -> float:
        """Distance (mm) of ``w3`` from the line ``w1 w2`` (0 for no triangle)."""
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = (self.markers[n] for n in FIXTURE_MARKERS)
        ux, uy, uz = ax - bx, ay - by, az - bz
        vx, vy, vz = cx - bx, cy - by, cz - bz
        base = math.sqrt(ux * ux + uy * uy + uz * uz)
        if base == 0.0:
            return 0.0
        area2 = math.sqrt((uy * vz - uz * vy) ** 2 + (uz * vx - ux * vz) ** 2 + (ux * vy - uy * vx) ** 2)
        return area2 / base


@dataclass
class HandDimensions:
    """The whole ``hand_dimensions.xml``.

    Attributes:
        fingers: dimensions per finger. A complete file has all five with every bone,
            every joint and the fingertip; :meth:`missing` lists what is not there.
        wrist_offset: distance of the wrist joint from the wrist fixture, mm.
        wrist_diameter: diameter of the radioulnar (RU) wrist joint, mm.
        markers: marker sizes; None only in a partial file (``<markers>`` absent).
        fixture: the measured wrist-fixture triangle, None where not measured (then
            the hand stage learns it from the session).
        hand: the optional ``<hand>`` (``left`` or ``right``): which hand wears the
            glove; None where not said (then the hand stage tells it from the markers).
    """

    fingers: dict[Finger, FingerDimensions]
    wrist_offset: float
    wrist_diameter: float
    markers: MarkerDimensions | None
    extras: XmlExtras = NO_EXTRAS
    bone_dimensions_extras: XmlExtras = NO_EXTRAS
    joint_dimensions_extras: XmlExtras = NO_EXTRAS
    wrist_extras: XmlExtras = NO_EXTRAS
    fixture: MeasuredFixture | None = None
    hand: Handedness | None = None

    @classmethod
    def thesis(cls) -> HandDimensions:
        """The thesis subject's hand: tables 4.7 and 4.8, 6 mm and 15 mm markers."""
        bones = {
            Finger.THUMB: (45.0, 49.5, 40.5, 31.5),
            Finger.INDEX: (95.0, 49.0, 27.0, 22.0),
            Finger.MIDDLE: (90.5, 53.0, 34.0, 23.5),
            Finger.RING: (86.0, 50.0, 31.5, 23.0),
            Finger.LITTLE: (82.0, 40.0, 23.0, 22.0),
        }
        joints = {
            Finger.THUMB: (25.0, 23.5, 16.0),
            Finger.INDEX: (25.0, 16.0, 12.0),
            Finger.MIDDLE: (27.5, 17.5, 13.0),
            Finger.RING: (25.0, 16.5, 12.0),
            Finger.LITTLE: (22.0, 15.0, 10.5),
        }
        tips = {
            Finger.THUMB: 9.5,
            Finger.INDEX: 9.0,
            Finger.MIDDLE: 9.5,
            Finger.RING: 9.0,
            Finger.LITTLE: 8.0,
        }
        fingers = {
            f: FingerDimensions(
                bones=dict(zip(f.bones, bones[f], strict=True)),
                joints=dict(zip(f.joints, joints[f], strict=True)),
                fingertip_diameter=tips[f],
            )
            for f in FINGERS
        }
        return cls(
            fingers=fingers,
            wrist_offset=30.0,
            wrist_diameter=42.0,
            markers=MarkerDimensions(finger_diameter=6.0, wrist_diameter=15.0),
        )

    # queries ------------------------------------------------------------------
    def missing(self) -> list[str]:
        """What a complete file would have and this one lacks, as readable phrases."""
        gaps: list[str] = []
        for finger in FINGERS:
            dims = self.fingers.get(finger)
            if dims is None:
                gaps.append(f"finger '{finger.value}'")
                continue
            gaps += [
                f"{finger.value} bone '{b}' in <bone_dimensions>" for b in finger.bones if b not in dims.bones
            ]
            gaps += [
                f"{finger.value} joint '{j}' in <joint_dimensions>"
                for j in finger.joints
                if j not in dims.joints
            ]
            if dims.fingertip_diameter is None:
                gaps.append(f"{finger.value} <fingertip> in <joint_dimensions>")
        if self.markers is None:
            gaps.append("<markers>")
        return gaps

    def bone_length(self, finger: Finger, bone: str) -> float:
        """Length in mm of ``bone`` of ``finger``."""
        return self.fingers[finger].bones[bone]

    def joint_diameter(self, finger: Finger, joint: str) -> float:
        """Diameter in mm of ``joint`` of ``finger``; ``tip`` gives the fingertip's."""
        dims = self.fingers[finger]
        if joint == "tip":
            if dims.fingertip_diameter is None:
                raise KeyError(f"{finger.value} fingertip")
            return dims.fingertip_diameter
        return dims.joints[joint]

    @property
    def finger_marker_diameter(self) -> float:
        """Diameter of the glove's finger markers, mm."""
        if self.markers is None:
            raise KeyError("markers")
        return self.markers.finger_diameter

    @property
    def wrist_marker_diameter(self) -> float:
        """Diameter of the wrist fixture's markers, mm."""
        if self.markers is None:
            raise KeyError("markers")
        return self.markers.wrist_diameter


# reading ---------------------------------------------------------------------------


def _positive(node: Node, value: float, what: str) -> float:
    if value <= 0.0:
        raise node.error(f"{what} must be positive, is {value}")
    return value


def read_hand_dimensions(
    path: Path, label: str = FILE_NAME, *, partial: bool = False, named_by: str | None = None
) -> HandDimensions:
    """Read ``hand_dimensions.xml``.

    With ``partial=False`` (what a session needs) every finger, bone, joint,
    fingertip and the markers must be present, else the first gap is named in a
    :class:`SessionFormatError`. ``partial=True`` reads an extract such as thesis
    listing 2 and leaves the gaps to :meth:`HandDimensions.missing`.
    """
    root = read_root(Path(path), label, "hand_dimensions", named_by=named_by)
    fingers: dict[Finger, FingerDimensions] = {}

    bones_node = root.child("bone_dimensions")
    for finger in FINGERS:
        node = bones_node.optional_child(finger.value)
        if node is None:
            continue
        dims = fingers.setdefault(finger, FingerDimensions())
        for bone in node.children("bone"):
            name = bone.attr("name")
            if name not in finger.bones:
                raise bone.error(
                    f"{finger.value} has no bone '{name}'; its bones are {', '.join(finger.bones)}"
                )
            if name in dims.bones:
                raise bone.error(f"{finger.value} bone '{name}' is given twice")
            bone.path = f"{node.path}/bone[@name='{name}']"
            dims.bones[name] = _positive(bone, bone.float_child("length"), f"{finger.value} {name} length")
        dims.bone_extras = node.extras()

    joints_node = root.child("joint_dimensions")
    wrist = joints_node.child("wrist")
    wrist_offset = wrist.float_child("offset")
    if wrist_offset < 0.0:
        raise wrist.error(f"offset must not be negative, is {wrist_offset}")
    ru_nodes = [j for j in wrist.children("joint") if j.attr("name") == "ru"]
    if len(ru_nodes) != 1:
        raise wrist.error('needs exactly one <joint name="ru"> with the wrist joint\'s diameter')
    wrist_diameter = _positive(ru_nodes[0], ru_nodes[0].float_child("diameter"), "wrist ru diameter")
    fixture_node = wrist.optional_child("fixture")
    fixture = None if fixture_node is None else _read_fixture(fixture_node)
    wrist_extras = wrist.extras()

    for finger in FINGERS:
        node = joints_node.optional_child(finger.value)
        if node is None:
            continue
        dims = fingers.setdefault(finger, FingerDimensions())
        for joint in node.children("joint"):
            name = joint.attr("name")
            if name not in finger.joints:
                raise joint.error(
                    f"{finger.value} has no joint '{name}'; its joints are {', '.join(finger.joints)}"
                )
            if name in dims.joints:
                raise joint.error(f"{finger.value} joint '{name}' is given twice")
            joint.path = f"{node.path}/joint[@name='{name}']"
            dims.joints[name] = _positive(
                joint, joint.float_child("diameter"), f"{finger.value} {name} diameter"
            )
        tip = node.optional_child("fingertip")
        if tip is not None:
            dims.fingertip_diameter = _positive(
                tip, tip.float_child("diameter"), f"{finger.value} fingertip diameter"
            )
        dims.joint_extras = node.extras()

    markers_node = root.optional_child("markers")
    markers = None
    if markers_node is not None:
        finger_marker = markers_node.child("finger")
        wrist_marker = markers_node.child("wrist")
        markers = MarkerDimensions(
            finger_diameter=_positive(finger_marker, finger_marker.float_child("diameter"), "diameter"),
            wrist_diameter=_positive(wrist_marker, wrist_marker.float_child("diameter"), "diameter"),
            extras=markers_node.extras(),
        )

    hand_node = root.optional_child("hand")
    hand = None
    if hand_node is not None:
        text = hand_node.text()
        if text not in {h.value for h in Handedness}:
            raise hand_node.error(f"must be left or right, is '{text}'")
        hand = Handedness(text)

    dimensions = HandDimensions(
        fingers=fingers,
        wrist_offset=wrist_offset,
        wrist_diameter=wrist_diameter,
        markers=markers,
        extras=root.extras(),
        bone_dimensions_extras=bones_node.extras(),
        joint_dimensions_extras=joints_node.extras(),
        wrist_extras=wrist_extras,
        fixture=fixture,
        hand=hand,
    )
    if not partial:
        gaps = dimensions.missing()
        if gaps:
            raise SessionFormatError(
                label, f"{gaps[0]} is missing" + (f" (and {len(gaps) - 1} more)" if len(gaps) > 1 else "")
            )
    return dimensions


def _read_fixture(node: Node) -> MeasuredFixture:
    """``<fixture>``: one ``<marker name=...>`` with ``<x> <y> <z>`` for each of ``w1 w2 w3``."""
    markers: dict[str, tuple[float, float, float]] = {}
    marker_extras: dict[str, XmlExtras] = {}
    for marker in node.children("marker"):
        name = marker.attr("name")
        if name not in FIXTURE_MARKERS:
            raise marker.error(
                f"the fixture has no marker '{name}'; its markers are {', '.join(FIXTURE_MARKERS)}"
            )
        if name in markers:
            raise marker.error(f"fixture marker '{name}' is given twice")
        marker.path = f"{node.path}/marker[@name='{name}']"
        markers[name] = marker.xyz()
        extras = marker.extras()
        if extras:
            marker_extras[name] = extras
    absent = [name for name in FIXTURE_MARKERS if name not in markers]
    if absent:
        raise node.error(
            f"fixture marker '{absent[0]}' is missing; give all of {', '.join(FIXTURE_MARKERS)} "
            "or remove <fixture> (handle-app measure-fixture writes it)"
        )
    fixture = MeasuredFixture(markers=markers, extras=node.extras(), marker_extras=marker_extras)
    if fixture.apex_height() <= 0.0:
        raise node.error("the fixture's markers lie on one line (no triangle); measure the fixture again")
    return fixture


# writing ---------------------------------------------------------------------------


def hand_dimensions_tree(dimensions: HandDimensions) -> etree._Element:
    """The XML tree of ``dimensions``."""
    root = etree.Element("hand_dimensions")
    bones = sub(root, "bone_dimensions")
    for finger in FINGERS:
        dims = dimensions.fingers.get(finger)
        if dims is None or not (dims.bones or dims.bone_extras):
            continue
        node = sub(bones, finger.value)
        for name in finger.bones:
            if name in dims.bones:
                sub(sub(node, "bone", name=name), "length", fmt_float(dims.bones[name]))
        dims.bone_extras.apply(node)
    dimensions.bone_dimensions_extras.apply(bones)

    joints = sub(root, "joint_dimensions")
    wrist = sub(joints, "wrist")
    sub(wrist, "offset", fmt_float(dimensions.wrist_offset))
    sub(sub(wrist, "joint", name="ru"), "diameter", fmt_float(dimensions.wrist_diameter))
    if dimensions.fixture is not None:
        _write_fixture(sub(wrist, "fixture"), dimensions.fixture)
    dimensions.wrist_extras.apply(wrist)
    for finger in FINGERS:
        dims = dimensions.fingers.get(finger)
        if dims is None or not (dims.joints or dims.fingertip_diameter is not None or dims.joint_extras):
            continue
        node = sub(joints, finger.value)
        for name in finger.joints:
            if name in dims.joints:
                sub(sub(node, "joint", name=name), "diameter", fmt_float(dims.joints[name]))
        if dims.fingertip_diameter is not None:
            sub(sub(node, "fingertip"), "diameter", fmt_float(dims.fingertip_diameter))
        dims.joint_extras.apply(node)
    dimensions.joint_dimensions_extras.apply(joints)

    if dimensions.markers is not None:
        markers = sub(root, "markers")
        sub(sub(markers, "finger"), "diameter", fmt_float(dimensions.markers.finger_diameter))
        sub(sub(markers, "wrist"), "diameter", fmt_float(dimensions.markers.wrist_diameter))
        dimensions.markers.extras.apply(markers)
    if dimensions.hand is not None:
        sub(root, "hand", dimensions.hand.value)
    dimensions.extras.apply(root)
    return root


def _write_fixture(node: etree._Element, fixture: MeasuredFixture) -> None:
    for name in FIXTURE_MARKERS:
        marker = sub(node, "marker", name=name)
        for axis, value in zip(("x", "y", "z"), fixture.markers[name], strict=True):
            sub(marker, axis, fmt_float(value))
        fixture.marker_extras.get(name, NO_EXTRAS).apply(marker)
    fixture.extras.apply(node)


def write_hand_dimensions(path: Path, dimensions: HandDimensions) -> None:
    """Write ``dimensions`` atomically to ``path``."""
    write_xml_atomic(Path(path), hand_dimensions_tree(dimensions))
