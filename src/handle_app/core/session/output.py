"""``output/NNNNNN.xml``: one reconstructed hand configuration per frame set.

Thesis listings 3 and 4, plus labelled markers and joint centres. In the file every
length is millimetres times ``scale_factor`` (the thesis wrote 0.1) and angles are
degrees; the model here holds millimetres and radians.

One extension the contract's "readers ignore what they do not know" rule allows:
``<problems>`` lists why a frame set could not be (fully) processed, e.g.
``<problem stage="image" camera="2" file="cam_2/000002.jpg">not a JPEG image</problem>``.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT, WRIST_MARKERS, Finger
from handle_app.core.session.xmlio import (
    NO_EXTRAS,
    XML_DECLARATION,
    Node,
    XmlExtras,
    fmt_fixed,
    read_root,
    sub,
    sub_xyz,
    write_bytes_atomic,
    xml_bytes,
)

OUTPUT_FOLDER = "output"
THESIS_SCALE_FACTOR = 0.1


def output_file_name(frame: int) -> str:
    """``000012.xml`` for frame set 12."""
    return f"{frame:06d}.xml"


@dataclass(frozen=True)
class DHFrame:
    """One DH transform ``Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)`` (thesis eq. 4.7).

    Attributes:
        number: the frame's number in its chain (``frame_N``; the wrist is 1).
        theta, alpha: radians. d, a: millimetres.
    """

    number: int
    theta: float
    d: float
    a: float
    alpha: float
    extras: XmlExtras = NO_EXTRAS

    def matrix(self) -> np.ndarray:
        """(4, 4) homogeneous transform from frame ``number - 1`` to frame ``number``."""
        return np.array(self.elements()).reshape(4, 4)  # a flat list: half the time of a nested one

    def elements(self) -> list[float]:
        """The 16 entries of :meth:`matrix`, row by row."""
        ct, st = math.cos(self.theta), math.sin(self.theta)
        ca, sa = math.cos(self.alpha), math.sin(self.alpha)
        a, d = self.a, self.d
        return [
            ct,
            -st * ca,
            st * sa,
            a * ct,
            st,
            ct * ca,
            -ct * sa,
            a * st,
            0.0,
            sa,
            ca,
            d,
            0.0,
            0.0,
            0.0,
            1.0,
        ]


def dh_matrices(frames: list[DHFrame]) -> np.ndarray:
    """(n, 4, 4) :meth:`DHFrame.matrix` of each of ``frames``, made as one array."""
    flat: list[float] = []
    for frame in frames:
        flat += frame.elements()
    return np.array(flat, dtype=np.float64).reshape(len(frames), 4, 4)


@dataclass(frozen=True, eq=False)
class BaseFrame:
    """The hand's base frame (thesis 4.6.1) in the reference camera frame.

    Attributes:
        origin: (3,) mm. x_axis, y_axis, z_axis: (3,) unit vectors.
    """

    origin: np.ndarray
    x_axis: np.ndarray
    y_axis: np.ndarray
    z_axis: np.ndarray
    extras: XmlExtras = NO_EXTRAS

    @property
    def base2ref(self) -> np.ndarray:
        """(4, 4) transform from base-frame coordinates to the reference camera frame."""
        transform = np.eye(4)
        transform[:3, 0] = self.x_axis
        transform[:3, 1] = self.y_axis
        transform[:3, 2] = self.z_axis
        transform[:3, 3] = self.origin
        return transform

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BaseFrame):
            return NotImplemented
        return bool(np.array_equal(self.base2ref, other.base2ref)) and self.extras == other.extras


@dataclass(frozen=True, eq=False)
class LabelledPoint:
    """A labelled marker or a joint centre: ``finger`` is a finger name or ``wrist``.

    Attributes:
        finger: ``thumb`` ... ``little`` or ``wrist``.
        name: marker/joint name (``mcp``, ``tip``, ``w1``, ``ru``, ...).
        position: (3,) mm in the reference camera frame.
    """

    finger: str
    name: str
    position: np.ndarray
    extras: XmlExtras = NO_EXTRAS

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LabelledPoint):
            return NotImplemented
        return (
            (self.finger, self.name) == (other.finger, other.name)
            and bool(np.array_equal(self.position, other.position))
            and self.extras == other.extras
        )


@dataclass(frozen=True)
class Problem:
    """Why a frame set could not be (fully) processed."""

    stage: str
    message: str
    camera: int | None = None
    file: str | None = None


@dataclass(eq=False)
class HandConfiguration:
    """The whole output file of one frame set.

    Attributes:
        frame: frame set index (None where the file does not say, as in thesis listing 3).
        timestamp: the frame set's time, Unix seconds.
        model_complete: every chain reconstructed.
        scale_factor: file lengths = mm * scale_factor.
        base_frame: None where no base frame could be established.
        wrist_chain: the wrist's DH frames (``frame_1``).
        chains: finger -> its DH frames. An empty list is a finger that could not be
            reconstructed (``<finger_5 name="little" />``); a finger absent from the
            file is absent here.
        markers: labelled markers. unassigned: (3,) mm positions of unlabelled markers.
        joint_centres: approximated joint centres.
        problems: why the frame set failed or degraded.
    """

    model_complete: bool
    frame: int | None = None
    timestamp: float | None = None
    scale_factor: float = THESIS_SCALE_FACTOR
    base_frame: BaseFrame | None = None
    wrist_chain: list[DHFrame] = field(default_factory=list)
    chains: dict[Finger, list[DHFrame]] = field(default_factory=dict)
    markers: list[LabelledPoint] = field(default_factory=list)
    unassigned: list[np.ndarray] = field(default_factory=list)
    joint_centres: list[LabelledPoint] = field(default_factory=list)
    problems: list[Problem] = field(default_factory=list)
    has_dh_parameters: bool = True
    extras: XmlExtras = NO_EXTRAS
    dh_extras: XmlExtras = NO_EXTRAS
    markers_extras: XmlExtras = NO_EXTRAS
    joint_centres_extras: XmlExtras = NO_EXTRAS

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, HandConfiguration):
            return NotImplemented
        return (
            self.model_complete == other.model_complete
            and self.frame == other.frame
            and self.timestamp == other.timestamp
            and self.scale_factor == other.scale_factor
            and self.base_frame == other.base_frame
            and self.wrist_chain == other.wrist_chain
            and self.chains == other.chains
            and self.markers == other.markers
            and len(self.unassigned) == len(other.unassigned)
            and all(np.array_equal(a, b) for a, b in zip(self.unassigned, other.unassigned, strict=True))
            and self.joint_centres == other.joint_centres
            and self.problems == other.problems
            and self.has_dh_parameters == other.has_dh_parameters
            and (self.extras, self.dh_extras, self.markers_extras, self.joint_centres_extras)
            == (other.extras, other.dh_extras, other.markers_extras, other.joint_centres_extras)
        )


# reading -------------------------------------------------------------------------


def _read_chain(node: Node, scale: float) -> list[DHFrame]:
    frames: list[DHFrame] = []
    for item in node.children_where(lambda tag: tag.startswith("frame_")):
        tag = str(item.element.tag)
        try:
            number = int(tag.removeprefix("frame_"))
        except ValueError:
            raise item.error(f"<{tag}> is not frame_N") from None
        if frames and number != frames[-1].number + 1:
            raise item.error(f"<{tag}> follows frame_{frames[-1].number}; frames are consecutive")
        frames.append(
            DHFrame(
                number=number,
                theta=math.radians(item.float_child("theta")),
                d=item.float_child("d") / scale,
                a=item.float_child("a") / scale,
                alpha=math.radians(item.float_child("alpha")),
                extras=item.extras(),
            )
        )
    return frames


def _read_point(node: Node, name_attr: str, scale: float) -> LabelledPoint:
    finger = node.attr("finger")
    name = node.attr(name_attr)
    if finger != WRIST and finger not in {f.value for f in FINGERS}:
        raise node.error(f"finger '{finger}' is not wrist or one of thumb index middle ring little")
    allowed = (*WRIST_MARKERS, WRIST_JOINT) if finger == WRIST else Finger(finger).marker_joints
    if name not in allowed:
        raise node.error(f"{finger} has no '{name}'; expected one of {', '.join(allowed)}")
    return LabelledPoint(finger, name, np.array(node.xyz()) / scale, node.extras())


def read_hand_configuration(path: Path, label: str | None = None) -> HandConfiguration:
    """Read one output file."""
    path = Path(path)
    label = label or f"{OUTPUT_FOLDER}/{path.name}"
    root = read_root(path, label, "hand_configuration")
    frame = root.optional_attr_int("frame")
    timestamp_text = root.optional_attr("timestamp")
    timestamp = root.attr_float("timestamp") if timestamp_text is not None else None
    complete_text = root.text_child("model_complete")
    if complete_text not in ("0", "1"):
        raise root.child("model_complete").error(f"must be 0 or 1, is '{complete_text}'")
    scale = root.float_child("scale_factor")
    if scale <= 0:
        raise root.child("scale_factor").error(f"must be positive, is {scale}")

    base_node = root.optional_child("base_frame")
    base = None
    if base_node is not None:
        base = BaseFrame(
            origin=np.array(base_node.xyz_child("origin")) / scale,
            x_axis=np.array(base_node.xyz_child("x_axis")),
            y_axis=np.array(base_node.xyz_child("y_axis")),
            z_axis=np.array(base_node.xyz_child("z_axis")),
            extras=base_node.extras(),
        )

    dh_node = root.optional_child("dh_parameters")
    wrist_chain: list[DHFrame] = []
    chains: dict[Finger, list[DHFrame]] = {}
    dh_extras = NO_EXTRAS
    if dh_node is not None:
        wrist_node = dh_node.optional_child("wrist")
        if wrist_node is not None:
            wrist_chain = _read_chain(wrist_node, scale)
        for finger in FINGERS:
            chain_node = dh_node.optional_child(f"finger_{finger.number}")
            if chain_node is None:
                continue
            name = chain_node.optional_attr("name")
            if name is not None and name != finger.value:
                raise chain_node.error(f"finger_{finger.number} is '{finger.value}', not '{name}'")
            chains[finger] = _read_chain(chain_node, scale)
        dh_extras = dh_node.extras()

    markers: list[LabelledPoint] = []
    unassigned: list[np.ndarray] = []
    markers_node = root.optional_child("markers")
    markers_extras = NO_EXTRAS
    if markers_node is not None:
        markers = [_read_point(m, "joint", scale) for m in markers_node.children("marker")]
        unassigned = [np.array(u.xyz()) / scale for u in markers_node.children("unassigned")]
        markers_extras = markers_node.extras()

    joints_node = root.optional_child("joint_centers")
    joint_centres: list[LabelledPoint] = []
    joints_extras = NO_EXTRAS
    if joints_node is not None:
        joint_centres = [_read_point(j, "name", scale) for j in joints_node.children("joint")]
        joints_extras = joints_node.extras()

    problems: list[Problem] = []
    problems_node = root.optional_child("problems")
    if problems_node is not None:
        for item in problems_node.children("problem"):
            problems.append(
                Problem(
                    stage=item.attr("stage"),
                    message=item.text(),
                    camera=item.optional_attr_int("camera"),
                    file=item.optional_attr("file"),
                )
            )

    return HandConfiguration(
        model_complete=complete_text == "1",
        frame=frame,
        timestamp=timestamp,
        scale_factor=scale,
        base_frame=base,
        wrist_chain=wrist_chain,
        chains=chains,
        markers=markers,
        unassigned=unassigned,
        joint_centres=joint_centres,
        problems=problems,
        has_dh_parameters=dh_node is not None,
        extras=root.extras(),
        dh_extras=dh_extras,
        markers_extras=markers_extras,
        joint_centres_extras=joints_extras,
    )


def _as_read(value: float, written: float, read: float) -> float:
    """``value`` as the reader gets it back: written as ``value * written`` with six
    decimals, divided by the scale factor ``read`` as read."""
    return float(f"{value * written:.6f}") / read


def _xyz_as_read(xyz: np.ndarray, written: float = 1.0, read: float = 1.0) -> np.ndarray:
    x, y, z = np.asarray(xyz, dtype=np.float64).reshape(3).tolist()
    values = [float(f"{x * written:.6f}"), float(f"{y * written:.6f}"), float(f"{z * written:.6f}")]
    return np.array(values) / read


def _rows_as_read(positions: list[np.ndarray], written: float, read: float) -> list[np.ndarray]:
    """:func:`_xyz_as_read` of each (3,) position, all in one pass (the same numbers: each
    product and quotient is the same float operation, on the whole (N, 3) array)."""
    if not positions:
        return []
    flat = (np.array(positions, dtype=np.float64).reshape(-1) * written).tolist()
    return list(np.array([float(f"{v:.6f}") for v in flat]).reshape(-1, 3) / read)


def _angle_as_read(radians: float) -> float:
    return math.radians(float(f"{math.degrees(radians):.6f}"))


def _chain_as_read(frames: list[DHFrame], written: float, read: float) -> list[DHFrame]:
    return [
        DHFrame(
            f.number,
            _angle_as_read(f.theta),
            _as_read(float(f.d), written, read),
            _as_read(float(f.a), written, read),
            _angle_as_read(f.alpha),
            f.extras,
        )
        for f in frames
    ]


def as_read_back(config: HandConfiguration, *, unassigned: bool = True) -> HandConfiguration:
    """``config``'s numbers as :func:`read_hand_configuration` gets them from the file
    :func:`write_hand_configuration` writes (six decimals of each written number), without
    writing or reading: what a reader of the results sees, for whoever keeps what was
    written (the results index). Texts (problems) are kept as they are; without
    ``unassigned`` the unassigned points are left out (none in the result)."""
    written = config.scale_factor
    read = float(f"{written:.6f}")
    base = config.base_frame
    if base is not None:
        base = BaseFrame(
            _xyz_as_read(base.origin, written, read),
            _xyz_as_read(base.x_axis),
            _xyz_as_read(base.y_axis),
            _xyz_as_read(base.z_axis),
            base.extras,
        )

    def points(items: list[LabelledPoint]) -> list[LabelledPoint]:
        rows = _rows_as_read([p.position for p in items], written, read)
        return [LabelledPoint(p.finger, p.name, row, p.extras) for p, row in zip(items, rows, strict=True)]

    dh = config.has_dh_parameters
    return HandConfiguration(
        model_complete=config.model_complete,
        frame=config.frame,
        timestamp=None if config.timestamp is None else float(f"{config.timestamp:.6f}"),
        scale_factor=read,
        base_frame=base,
        wrist_chain=_chain_as_read(config.wrist_chain, written, read) if dh else [],
        chains={f: _chain_as_read(c, written, read) for f, c in config.chains.items()} if dh else {},
        markers=points(config.markers),
        unassigned=_rows_as_read(config.unassigned, written, read) if unassigned else [],
        joint_centres=points(config.joint_centres),
        problems=list(config.problems),
        has_dh_parameters=dh,
        extras=config.extras,
        dh_extras=config.dh_extras,
        markers_extras=config.markers_extras,
        joint_centres_extras=config.joint_centres_extras,
    )


# writing -------------------------------------------------------------------------


def _write_chain(parent: etree._Element, frames: list[DHFrame], scale: float) -> None:
    for frame in frames:
        node = sub(parent, f"frame_{frame.number}")
        sub(node, "theta", fmt_fixed(math.degrees(frame.theta)))
        sub(node, "d", fmt_fixed(frame.d * scale))
        sub(node, "a", fmt_fixed(frame.a * scale))
        sub(node, "alpha", fmt_fixed(math.degrees(frame.alpha)))
        frame.extras.apply(node)


def hand_configuration_tree(config: HandConfiguration) -> etree._Element:
    """The XML tree of one output file."""
    if config.scale_factor <= 0:
        raise SessionFormatError("output", f"scale_factor must be positive, is {config.scale_factor}")
    scale = config.scale_factor
    attributes = {}
    if config.frame is not None:
        attributes["frame"] = str(config.frame)
    if config.timestamp is not None:
        attributes["timestamp"] = f"{config.timestamp:.6f}"
    root = etree.Element("hand_configuration", attributes)
    sub(root, "model_complete", "1" if config.model_complete else "0")
    sub(root, "scale_factor", fmt_fixed(scale))
    if config.base_frame is not None:
        base = sub(root, "base_frame")
        sub_xyz(base, "origin", config.base_frame.origin * scale)
        sub_xyz(base, "x_axis", config.base_frame.x_axis)
        sub_xyz(base, "y_axis", config.base_frame.y_axis)
        sub_xyz(base, "z_axis", config.base_frame.z_axis)
        config.base_frame.extras.apply(base)
    if config.has_dh_parameters:
        dh = sub(root, "dh_parameters")
        if config.wrist_chain:
            _write_chain(sub(dh, "wrist"), config.wrist_chain, scale)
        for finger in FINGERS:
            if finger in config.chains:
                _write_chain(
                    sub(dh, f"finger_{finger.number}", name=finger.value), config.chains[finger], scale
                )
        config.dh_extras.apply(dh)
    if config.markers or config.unassigned or config.markers_extras:
        markers = sub(root, "markers")
        for marker in config.markers:
            node = sub_xyz(markers, "marker", marker.position * scale)
            node.set("finger", marker.finger)
            node.set("joint", marker.name)
            marker.extras.apply(node)
        for point in config.unassigned:
            sub_xyz(markers, "unassigned", np.asarray(point) * scale)
        config.markers_extras.apply(markers)
    if config.joint_centres or config.joint_centres_extras:
        joints = sub(root, "joint_centers")
        for joint in config.joint_centres:
            node = sub_xyz(joints, "joint", joint.position * scale)
            node.set("finger", joint.finger)
            node.set("name", joint.name)
            joint.extras.apply(node)
        config.joint_centres_extras.apply(joints)
    if config.problems:
        problems = sub(root, "problems")
        for problem in config.problems:
            item = sub(problems, "problem", problem.message, stage=problem.stage)
            if problem.camera is not None:
                item.set("camera", str(problem.camera))
            if problem.file is not None:
                item.set("file", problem.file)
    config.extras.apply(root)
    return root


# The processing pipeline writes one file per frame set, so the writer is on its
# critical path. Building the lxml tree (some 300 elements), indenting and
# serialising it costs several times what formatting the same text from templates
# does; :func:`hand_configuration_bytes` does the latter for configurations without
# kept extras, producing the same bytes as the tree (the tests compare both paths):
# two-space indentation, one element per line, ``<tag/>`` for an empty element,
# six-decimal numbers (``fmt_fixed``), lxml's escaping.

_XML_COMPATIBLE = re.compile("[\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]*")
_TEXT_ESCAPES = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", "\r": "&#13;"})
_ATTRIBUTE_ESCAPES = str.maketrans(
    {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "\n": "&#10;", "\t": "&#9;", "\r": "&#13;"}
)


def _attributes(**values: str | None) -> str:
    """`` name="value"`` for every value that is not None, escaped."""
    return "".join(
        f' {name}="{value.translate(_ATTRIBUTE_ESCAPES)}"'
        for name, value in values.items()
        if value is not None
    )


@functools.lru_cache(maxsize=256)
def _point_attributes(finger: str, name_attribute: str, name: str) -> str:
    """`` finger=".." joint=".."`` of a marker (``name_attribute`` "joint") or joint centre ("name")."""
    return _attributes(finger=finger, **{name_attribute: name})


@functools.lru_cache(maxsize=512)
def _xyz_piece(indent: str, tag: str, attributes: str = "") -> str:
    """``<tag><x/><y/><z/></tag>`` as :func:`sub_xyz` writes it, at ``indent``, each number
    a ``%s`` of the document's template (:func:`_written_text`)."""
    inner = indent + "  "
    return (
        f"{indent}<{tag}{attributes.replace('%', '%%')}>\n{inner}<x>%s</x>\n{inner}<y>%s</y>\n"
        f"{inner}<z>%s</z>\n{indent}</{tag}>\n"
    )


@functools.lru_cache(maxsize=64)
def _dh_frame_piece(number: int) -> str:
    """A DH frame (as :func:`_write_chain` writes it) in a chain, its four numbers ``%s``."""
    inner, leaf = "      ", "        "
    return (
        f"{inner}<frame_{number}>\n{leaf}<theta>%s</theta>\n{leaf}<d>%s</d>\n{leaf}<a>%s</a>\n"
        f"{leaf}<alpha>%s</alpha>\n{inner}</frame_{number}>\n"
    )


def _has_extras(config: HandConfiguration) -> bool:
    """Some element of ``config`` keeps extras (``is NO_EXTRAS`` first: what every
    configuration the hand stage makes has, cheaper than asking each one)."""
    if any(
        e is not NO_EXTRAS and e
        for e in (config.extras, config.dh_extras, config.markers_extras, config.joint_centres_extras)
    ):
        return True
    if config.base_frame is not None and config.base_frame.extras:
        return True
    items: list[DHFrame | LabelledPoint] = [*config.wrist_chain]
    for chain in config.chains.values():
        items += chain
    items += config.markers
    items += config.joint_centres
    return any(i.extras is not NO_EXTRAS and i.extras for i in items)


def _flat_xyz(positions: list[np.ndarray], scale: float) -> list[float]:
    """The (3,) ``positions`` times ``scale`` as one flat list (numpy's products: the same
    float operation as each ``x * scale``)."""
    if not positions:
        return []
    try:
        flat = np.array(positions, dtype=np.float64).reshape(-1)
    except ValueError:
        flat = np.concatenate([np.asarray(p, dtype=np.float64).reshape(3) for p in positions])
    if flat.size != 3 * len(positions):
        flat = np.concatenate([np.asarray(p, dtype=np.float64).reshape(3) for p in positions])
    return (flat * scale).tolist()


@dataclass(frozen=True)
class _WrittenText:
    """The document after the declaration, and where its numbers are.

    Attributes:
        text: the document after the declaration.
        numbers: every number written, as written (``%.6f``), in document order.
        points: index into ``numbers`` of the first marker coordinate (then the
            unassigned points', then the joint centres').
    """

    text: str
    numbers: list[str]
    points: int


def _written_text(config: HandConfiguration) -> _WrittenText | None:
    """The document after the declaration, or None where only the lxml tree can write
    it (kept extras, or text lxml refuses).

    Every number is formatted once, all in one ``%`` of a flat list (``f"{v:.6f}"``'s text),
    and put into a template of the elements; :func:`written_configuration` reads them back.
    """
    if _has_extras(config):
        return None
    texts = [t for p in config.problems for t in (p.stage, p.message, p.file) if t is not None]
    if not all(_XML_COMPATIBLE.fullmatch(t) for t in texts):
        return None
    scale = config.scale_factor
    values: list[float] = []
    frame = "" if config.frame is None else _attributes(frame=str(config.frame)).replace("%", "%%")
    timestamp = ""
    if config.timestamp is not None:
        values.append(config.timestamp)
        timestamp = ' timestamp="%s"'
    parts = [
        f"<hand_configuration{frame}{timestamp}>\n",
        f"  <model_complete>{'1' if config.model_complete else '0'}</model_complete>\n",
        f"  <scale_factor>{fmt_fixed(scale).replace('%', '%%')}</scale_factor>\n",
    ]
    if config.base_frame is not None:
        base = config.base_frame
        values += _flat_xyz([base.origin], scale)
        values += _flat_xyz([base.x_axis, base.y_axis, base.z_axis], 1.0)
        parts += [
            "  <base_frame>\n",
            _xyz_piece("    ", "origin"),
            _xyz_piece("    ", "x_axis"),
            _xyz_piece("    ", "y_axis"),
            _xyz_piece("    ", "z_axis"),
            "  </base_frame>\n",
        ]
    if config.has_dh_parameters:
        chains = [("wrist", "", config.wrist_chain)] if config.wrist_chain else []
        chains += [
            (f"finger_{f.number}", _attributes(name=f.value), config.chains[f])
            for f in FINGERS
            if f in config.chains
        ]
        if chains:
            parts.append("  <dh_parameters>\n")
            degrees = math.degrees
            for tag, attributes, frames in chains:
                escaped = attributes.replace("%", "%%")
                if not frames:
                    parts.append(f"    <{tag}{escaped}/>\n")
                    continue
                parts.append(f"    <{tag}{escaped}>\n")
                for f in frames:
                    parts.append(_dh_frame_piece(f.number))
                    values += (degrees(f.theta), float(f.d) * scale, float(f.a) * scale, degrees(f.alpha))
                parts.append(f"    </{tag}>\n")
            parts.append("  </dh_parameters>\n")
        else:
            parts.append("  <dh_parameters/>\n")
    points = len(values)
    if config.markers or config.unassigned:
        parts.append("  <markers>\n")
        parts += [
            _xyz_piece("    ", "marker", _point_attributes(m.finger, "joint", m.name)) for m in config.markers
        ]
        parts += [_xyz_piece("    ", "unassigned")] * len(config.unassigned)
        parts.append("  </markers>\n")
    if config.joint_centres:
        parts.append("  <joint_centers>\n")
        parts += [
            _xyz_piece("    ", "joint", _point_attributes(j.finger, "name", j.name))
            for j in config.joint_centres
        ]
        parts.append("  </joint_centers>\n")
    values += _flat_xyz(
        [
            *(m.position for m in config.markers),
            *config.unassigned,
            *(j.position for j in config.joint_centres),
        ],
        scale,
    )
    numbers = ("%.6f\n" * len(values) % tuple(values)).split("\n")[:-1]  # each f"{v:.6f}"
    text = "".join(parts) % tuple(numbers)
    if config.problems:
        problems = ["  <problems>\n"]
        for p in config.problems:
            attributes = _attributes(
                stage=p.stage, camera=None if p.camera is None else str(p.camera), file=p.file
            )
            problems.append(f"    <problem{attributes}>{p.message.translate(_TEXT_ESCAPES)}</problem>\n")
        problems.append("  </problems>\n")
        text += "".join(problems)
    return _WrittenText(text + "</hand_configuration>\n", numbers, points)


def hand_configuration_bytes(config: HandConfiguration) -> bytes:
    """The bytes of one output file (declaration, indented tree, final newline).

    The same bytes as serialising :func:`hand_configuration_tree`, formatted directly
    where the configuration allows it (see the note above).

    Raises:
        SessionFormatError: a scale factor that is not positive.
    """
    return _document(config)[0]


def _document(config: HandConfiguration) -> tuple[bytes, _WrittenText | None]:
    """The bytes of ``config``'s file, and the text they were formatted from (None: through
    the lxml tree)."""
    if config.scale_factor <= 0:
        raise SessionFormatError("output", f"scale_factor must be positive, is {config.scale_factor}")
    written = _written_text(config)
    if written is None:
        return xml_bytes(hand_configuration_tree(config)), None
    return XML_DECLARATION + written.text.encode("utf-8"), written


@dataclass(frozen=True, eq=False)
class WrittenConfiguration:
    """One output file's bytes and what a reader gets back from them.

    Attributes:
        data: :func:`hand_configuration_bytes` of the configuration.
        read_back: :func:`as_read_back` of it (the written numbers, six decimals).
    """

    data: bytes
    read_back: HandConfiguration


def written_configuration(config: HandConfiguration) -> WrittenConfiguration:
    """The bytes of ``config``'s output file and its read-back, each number formatted
    once for both (the processing runner writes the file and keeps the read-back in the
    results index).

    Raises:
        SessionFormatError: a scale factor that is not positive.
    """
    data, written = _document(config)
    read_back = as_read_back(config) if written is None else _read_back(config, written)
    return WrittenConfiguration(data, read_back)


def _read_back(config: HandConfiguration, written: _WrittenText) -> HandConfiguration:
    """:func:`as_read_back` of ``config`` from the numbers of its ``written`` text: the
    same operations on the same six-decimal texts (a length divided by the scale factor
    as read, an angle in radians)."""
    numbers = list(map(float, written.numbers))
    read = float(f"{config.scale_factor:.6f}")
    at = 0
    timestamp = None
    if config.timestamp is not None:
        timestamp, at = numbers[0], 1
    base = config.base_frame
    if base is not None:
        base = BaseFrame(
            np.array(numbers[at : at + 3]) / read,
            np.array(numbers[at + 3 : at + 6]),
            np.array(numbers[at + 6 : at + 9]),
            np.array(numbers[at + 9 : at + 12]),
            base.extras,
        )
        at += 12

    def chain(frames: list[DHFrame]) -> list[DHFrame]:
        nonlocal at
        out = []
        radians = math.radians
        for f in frames:
            theta, d, a, alpha = numbers[at : at + 4]
            out.append(DHFrame(f.number, radians(theta), d / read, a / read, radians(alpha), f.extras))
            at += 4
        return out

    wrist_chain: list[DHFrame] = []
    chains: dict[Finger, list[DHFrame]] = {}
    if config.has_dh_parameters:
        wrist_chain = chain(config.wrist_chain)
        in_file = {f: chain(config.chains[f]) for f in FINGERS if f in config.chains}  # the file's order
        chains = {f: in_file[f] for f in config.chains}
    assert at == written.points  # the text's layout and this reading agree
    rows = list(np.array(numbers[at:]).reshape(-1, 3) / read) if len(numbers) > at else []
    markers, joints = len(config.markers), len(config.joint_centres)
    unassigned = len(rows) - markers - joints
    return HandConfiguration(
        model_complete=config.model_complete,
        frame=config.frame,
        timestamp=timestamp,
        scale_factor=read,
        base_frame=base,
        wrist_chain=wrist_chain,
        chains=chains,
        markers=[
            LabelledPoint(p.finger, p.name, r, p.extras) for p, r in zip(config.markers, rows, strict=False)
        ],
        unassigned=rows[markers : markers + unassigned],
        joint_centres=[
            LabelledPoint(p.finger, p.name, r, p.extras)
            for p, r in zip(config.joint_centres, rows[markers + unassigned :], strict=True)
        ],
        problems=list(config.problems),
        has_dh_parameters=config.has_dh_parameters,
        extras=config.extras,
        dh_extras=config.dh_extras,
        markers_extras=config.markers_extras,
        joint_centres_extras=config.joint_centres_extras,
    )


def write_hand_configuration(path: Path, config: HandConfiguration, *, durable: bool = True) -> None:
    """Write one output file.

    Args:
        path: the file.
        config: its content.
        durable: write atomically and fsync the file and its folder (a crash leaves
            the old file or the new one). False writes the file directly, for a
            private staging folder that is made durable and moved into place as a
            whole (the pipeline's runner): an fsync per file costs more than
            everything else the writer does.
    """
    data = hand_configuration_bytes(config)
    if durable:
        write_bytes_atomic(Path(path), data)
    else:
        Path(path).write_bytes(data)
