"""Output files read quickly, the strict reader their referee: the one way to read them.

:func:`~handle_app.core.session.output.read_hand_configuration` checks every element
through typed nodes that track what was read (to keep unknown elements); on a long
session that is most of the time of whatever reads every file (about 2.5 ms a file on a
2-core machine): the export, the results index, the session's :meth:`Session.read_output`.
:func:`read_output_quickly` parses the file (with the session's parser,
:func:`~handle_app.core.session.xmlio.parse_xml_file`) and walks the elements the
processing writes directly, building the same :class:`HandConfiguration`. Anything it
does not expect (an unknown or repeated element, an attribute, a missing or
non-finite number, a name the format does not have) hands the file to the strict
reader, which then either reads it (keeping the extras) or names what is wrong: the
result is always the strict reader's. The one element beyond the format it reads is
the ``<hand>left</hand>`` (or ``right``) a left hand's file ends with
(:mod:`handle_app.core.hand.mirroring`), kept as the strict reader keeps it: serialised
in the configuration's extras.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from lxml import etree

from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT, WRIST_MARKERS, Handedness
from handle_app.core.session.output import (
    OUTPUT_FOLDER,
    BaseFrame,
    DHFrame,
    HandConfiguration,
    LabelledPoint,
    Problem,
    read_hand_configuration,
)
from handle_app.core.session.xmlio import XmlExtras, parse_xml_file

_ROOT_CHILDREN = frozenset(
    {"model_complete", "scale_factor", "base_frame", "dh_parameters", "markers", "joint_centers", "problems"}
)
_POINT_NAMES = {
    WRIST: frozenset((*WRIST_MARKERS, WRIST_JOINT)),
    **{f.value: frozenset(f.marker_joints) for f in FINGERS},
}
_XYZ = ("x", "y", "z")
_DH = ("theta", "d", "a", "alpha")
_PROBLEM_ATTRIBUTES = frozenset({"stage", "camera", "file"})
_HAND = "hand"
"""The element naming the hand (``handle_app.core.hand.mirroring.HAND_ELEMENT``, which is not
imported here: mirroring imports the stereo package)."""
_HANDS = frozenset(h.value for h in Handedness)


class _UnexpectedError(Exception):
    """The file holds something the quick path does not read: the strict reader decides."""


def _children(element: etree._Element) -> list[etree._Element]:
    """The child elements (comments skipped)."""
    return [c for c in element if isinstance(c.tag, str)]


def _number(element: etree._Element) -> float:
    if element.attrib or len(element):
        raise _UnexpectedError
    value = float(element.text or "")
    if not math.isfinite(value):
        raise _UnexpectedError
    return value


def _values(element: etree._Element, tags: tuple[str, ...]) -> list[float]:
    children = _children(element)
    if [c.tag for c in children] != list(tags):
        raise _UnexpectedError
    return [_number(c) for c in children]


def _xyz(element: etree._Element) -> np.ndarray:
    return np.array(_values(element, _XYZ))


def _grandchild_values(items: list[etree._Element], tags: tuple[str, ...]) -> list[float]:
    """The numbers of each of ``items``' children, which must be ``tags`` in order: one list."""
    values = [c for item in items for c in item.iterchildren(etree.Element)]
    if [c.tag for c in values] != list(tags) * len(items) or any(c.attrib or len(c) for c in values):
        raise _UnexpectedError
    numbers = [float(c.text or "") for c in values]
    if not all(map(math.isfinite, numbers)):
        raise _UnexpectedError
    return numbers


def _chain(element: etree._Element, scale: float) -> list[DHFrame]:
    if element.attrib and set(element.attrib) != {"name"}:
        raise _UnexpectedError
    items = _children(element)
    numbers = [int(str(item.tag).removeprefix("frame_")) for item in items]
    consecutive = not numbers or numbers == list(range(numbers[0], numbers[0] + len(numbers)))
    if any(item.attrib for item in items) or not consecutive:
        raise _UnexpectedError
    v = _grandchild_values(items, _DH)
    return [
        DHFrame(
            number,
            math.radians(v[4 * k]),
            v[4 * k + 1] / scale,
            v[4 * k + 2] / scale,
            math.radians(v[4 * k + 3]),
        )
        for k, number in enumerate(numbers)
    ]


def _points(items: list[etree._Element], tag: str, name_attribute: str, scale: float) -> list[LabelledPoint]:
    """The points of ``items``, their coordinates parsed together (one list, one array)."""
    keys: list[tuple[str, str]] = []
    for item in items:
        if item.tag != tag or set(item.attrib) != {"finger", name_attribute}:
            raise _UnexpectedError
        finger, name = str(item.get("finger")), str(item.get(name_attribute))
        if name not in _POINT_NAMES.get(finger, ()):
            raise _UnexpectedError
        keys.append((finger, name))
    xyz = np.array(_grandchild_values(items, _XYZ)).reshape(-1, 3) / scale  # (k, 3)
    return [LabelledPoint(finger, name, xyz[i]) for i, (finger, name) in enumerate(keys)]


def _quick(path: Path, label: str, *, joint_centres: bool = True) -> HandConfiguration:
    root = parse_xml_file(path, label)
    if root.tag != "hand_configuration" or not set(root.attrib) <= {"frame", "timestamp"}:
        raise _UnexpectedError
    nodes: dict[str, etree._Element] = {}
    for child in _children(root):
        known = child.tag in _ROOT_CHILDREN or child.tag == _HAND
        if not known or child.tag in nodes or child.attrib:
            raise _UnexpectedError
        nodes[str(child.tag)] = child
    complete = (nodes["model_complete"].text or "").strip()
    scale = _number(nodes["scale_factor"])
    if complete not in ("0", "1") or scale <= 0:
        raise _UnexpectedError
    frame, timestamp = root.get("frame"), root.get("timestamp")
    config = HandConfiguration(
        model_complete=complete == "1",
        frame=None if frame is None else int(frame),
        timestamp=None if timestamp is None else float(timestamp),
        scale_factor=scale,
        has_dh_parameters="dh_parameters" in nodes,
    )
    if _HAND in nodes:
        hand = nodes[_HAND]
        if len(hand) or (hand.text or "").strip() not in _HANDS:
            raise _UnexpectedError
        config.extras = XmlExtras(children=(etree.tostring(hand),))  # as the strict reader keeps it
    if config.timestamp is not None and not math.isfinite(config.timestamp):
        raise _UnexpectedError
    if "base_frame" in nodes:
        axes = _children(nodes["base_frame"])
        if [a.tag for a in axes] != ["origin", "x_axis", "y_axis", "z_axis"]:
            raise _UnexpectedError
        origin, x, y, z = (_xyz(a) for a in axes)
        config.base_frame = BaseFrame(origin / scale, x, y, z)
    if "dh_parameters" in nodes:
        for chain in _children(nodes["dh_parameters"]):
            if chain.tag == "wrist" and not config.wrist_chain and not chain.attrib:
                config.wrist_chain = _chain(chain, scale)
                continue
            finger = FINGERS[int(str(chain.tag).removeprefix("finger_")) - 1]
            if finger in config.chains or chain.get("name", finger.value) != finger.value:
                raise _UnexpectedError
            config.chains[finger] = _chain(chain, scale)
    if "markers" in nodes:
        items = _children(nodes["markers"])
        unassigned = [m for m in items if m.tag == "unassigned"]
        config.markers = _points([m for m in items if m.tag != "unassigned"], "marker", "joint", scale)
        for item in unassigned:
            if item.attrib:
                raise _UnexpectedError
            config.unassigned.append(_xyz(item) / scale)
    if "joint_centers" in nodes and joint_centres:
        config.joint_centres = _points(_children(nodes["joint_centers"]), "joint", "name", scale)
    if "problems" in nodes:
        for item in _children(nodes["problems"]):
            if item.tag != "problem" or not set(item.attrib) <= _PROBLEM_ATTRIBUTES or len(item):
                raise _UnexpectedError
            camera = item.get("camera")
            config.problems.append(
                Problem(
                    stage=str(item.attrib["stage"]).strip(),
                    message=(item.text or "").strip(),
                    camera=None if camera is None else int(camera),
                    file=None if item.get("file") is None else str(item.get("file")).strip(),
                )
            )
    return config


def read_output_quickly(path: Path, *, joint_centres: bool = True) -> HandConfiguration:
    """The output file at ``path``, as :func:`read_hand_configuration` reads it (module doc).

    Without ``joint_centres`` the ``<joint_centers>`` element is not read (for a file the
    strict reader has read before, whose joint centres the results index holds).

    Raises:
        SessionFormatError: what the strict reader raises for the file.
    """
    label = f"{OUTPUT_FOLDER}/{path.name}"
    try:
        return _quick(path, label, joint_centres=joint_centres)
    except (_UnexpectedError, ValueError, TypeError, KeyError, IndexError, AttributeError):
        return read_hand_configuration(path, label)


def _quick_markers(path: Path, label: str) -> list[LabelledPoint]:
    root = parse_xml_file(path, label)
    scale_node, markers = root.find("scale_factor"), root.find("markers")
    if root.tag != "hand_configuration" or scale_node is None:
        raise _UnexpectedError
    scale = _number(scale_node)
    if scale <= 0:
        raise _UnexpectedError
    if markers is None:
        return []
    return _points([m for m in _children(markers) if m.tag != "unassigned"], "marker", "joint", scale)


def read_markers_quickly(path: Path) -> list[LabelledPoint]:
    """The labelled markers of the output file at ``path``, as :func:`read_output_quickly` reads them.

    Only the ``<markers>`` element (and the scale factor) is walked: for a file the
    strict reader has read before (a current row of the results index), whose other
    elements are known to be well-formed. Anything unexpected in them hands the file
    to :func:`read_output_quickly`.

    Raises:
        SessionFormatError: what the strict reader raises for the file.
    """
    label = f"{OUTPUT_FOLDER}/{path.name}"
    try:
        return _quick_markers(path, label)
    except (_UnexpectedError, ValueError, TypeError, KeyError, IndexError, AttributeError):
        return read_output_quickly(path).markers


__all__ = ["read_markers_quickly", "read_output_quickly"]
