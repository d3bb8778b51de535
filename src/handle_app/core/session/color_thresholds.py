"""``color_thresholds.xml``: HSV thresholds of each marker colour (thesis listing 1).

Hue is on OpenCV's 0-180 scale, saturation and value on 0-256. Thresholds come in
lower/upper pairs; a pixel belongs to a colour if it lies in any pair, the lower
bound inclusive and the upper bound exclusive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.session.xmlio import (
    NO_EXTRAS,
    Node,
    XmlExtras,
    fmt_float,
    read_root,
    sub,
    write_xml_atomic,
)

FILE_NAME = "color_thresholds.xml"
HUE_MAX = 180.0
SV_MAX = 256.0


@dataclass(frozen=True)
class HsvBound:
    """One bound: hue on 0-180, saturation and value on 0-256."""

    hue: float
    saturation: float
    value: float

    def as_tuple(self) -> tuple[float, float, float]:
        """(hue, saturation, value)."""
        return (self.hue, self.saturation, self.value)


@dataclass(frozen=True)
class HsvRange:
    """A lower (inclusive) / upper (exclusive) pair of bounds."""

    lower: HsvBound
    upper: HsvBound
    lower_extras: XmlExtras = NO_EXTRAS
    upper_extras: XmlExtras = NO_EXTRAS

    def overlaps(self, other: HsvRange) -> bool:
        """True where some HSV triple lies in both ranges."""
        return all(
            max(a_lo, b_lo) < min(a_hi, b_hi)
            for a_lo, a_hi, b_lo, b_hi in zip(
                self.lower.as_tuple(),
                self.upper.as_tuple(),
                other.lower.as_tuple(),
                other.upper.as_tuple(),
                strict=True,
            )
        )


@dataclass
class MarkerColor:
    """One marker colour.

    Attributes:
        name: the colour's name, e.g. ``"red"``.
        finger: the finger its markers are on (None where the file does not say,
            as in thesis listing 1; a session needs it).
        wrist: True for the colour that also marks the three wrist-fixture markers.
        ranges: the lower/upper pairs, in file order.
    """

    name: str
    finger: Finger | None
    ranges: list[HsvRange]
    wrist: bool = False
    extras: XmlExtras = NO_EXTRAS
    thresholds_extras: XmlExtras = NO_EXTRAS

    def display_hue(self) -> float | None:
        """The hue (0-180) the colour is shown in, by every view: the circular mean of the
        middles of its hue ranges (red's ranges either side of 0 give red); None without ranges."""
        if not self.ranges:
            return None
        angles = [math.radians((r.lower.hue + r.upper.hue) / 2.0 * 360.0 / HUE_MAX) for r in self.ranges]
        x, y = sum(math.cos(a) for a in angles), sum(math.sin(a) for a in angles)
        hue = (math.degrees(math.atan2(y, x)) * HUE_MAX / 360.0) % HUE_MAX
        return 0.0 if hue >= HUE_MAX else hue  # a hair below 0 rounds up to HUE_MAX


@dataclass
class ColorThresholds:
    """The whole ``color_thresholds.xml``: the colours in file order."""

    colors: list[MarkerColor] = field(default_factory=list)
    extras: XmlExtras = NO_EXTRAS

    def by_name(self, name: str) -> MarkerColor:
        """The colour called ``name``."""
        for color in self.colors:
            if color.name == name:
                return color
        raise KeyError(name)

    def for_finger(self, finger: Finger) -> MarkerColor:
        """The colour whose markers are on ``finger``."""
        for color in self.colors:
            if color.finger is finger:
                return color
        raise KeyError(finger.value)

    @property
    def wrist_color(self) -> MarkerColor:
        """The colour that also marks the wrist fixture."""
        for color in self.colors:
            if color.wrist:
                return color
        raise KeyError("wrist")

    def overlaps(self) -> list[tuple[str, str]]:
        """Pairs of colour names whose ranges overlap (such as red and orange)."""
        found: list[tuple[str, str]] = []
        for i, a in enumerate(self.colors):
            for b in self.colors[i + 1 :]:
                if any(ra.overlaps(rb) for ra in a.ranges for rb in b.ranges):
                    found.append((a.name, b.name))
        return found

    def problems_for_session(self) -> list[str]:
        """What stops this file from serving a session: fingers without colour, no wrist colour."""
        problems = []
        for color in self.colors:
            if color.finger is None:
                problems.append(f"colour '{color.name}' has no finger attribute")
        for finger in FINGERS:
            if not any(c.finger is finger for c in self.colors):
                problems.append(f"no colour is given for finger '{finger.value}'")
        wrist = [c for c in self.colors if c.wrist]
        if len(wrist) != 1:
            problems.append(f'{len(wrist)} colours have wrist="1"; exactly one must mark the wrist fixture')
        return problems


def _read_bound(node: Node, color: str) -> HsvBound:
    bound = HsvBound(node.float_child("hue"), node.float_child("saturation"), node.float_child("value"))
    if not 0.0 <= bound.hue <= HUE_MAX:
        raise node.error(f"colour '{color}': hue {bound.hue} is outside 0-180 (OpenCV's hue scale)")
    for what, value in (("saturation", bound.saturation), ("value", bound.value)):
        if not 0.0 <= value <= SV_MAX:
            raise node.error(f"colour '{color}': {what} {value} is outside 0-256")
    return bound


def read_color_thresholds(
    path: Path, label: str = FILE_NAME, *, named_by: str | None = None, for_session: bool = True
) -> ColorThresholds:
    """Read ``color_thresholds.xml``.

    ``for_session=True`` also requires what a session needs: a finger for every
    colour, every finger coloured, one wrist colour. ``False`` reads an extract such
    as thesis listing 1.
    """
    root = read_root(Path(path), label, "color_thresholds", named_by=named_by)
    colors: list[MarkerColor] = []
    for node in root.children("color"):
        name = node.attr("name")
        node.path = f"color[@name='{name}']"
        if any(c.name == name for c in colors):
            raise node.error(f"colour '{name}' is defined twice")
        finger_text = node.optional_attr("finger")
        finger = None
        if finger_text is not None:
            try:
                finger = Finger(finger_text)
            except ValueError:
                raise node.error(
                    f"colour '{name}': finger '{finger_text}' is not one of "
                    + " ".join(f.value for f in FINGERS)
                ) from None
        wrist_text = node.optional_attr("wrist")
        if wrist_text not in (None, "0", "1"):
            raise node.error(f"colour '{name}': wrist must be 0 or 1, is '{wrist_text}'")
        thresholds = node.child("thresholds")
        items = thresholds.children_where(lambda tag: tag.startswith("threshold_"))
        count = thresholds.attr_int("count")
        if count != len(items):
            raise thresholds.error(
                f"colour '{name}': count says {count} thresholds but {len(items)} are given"
            )
        if len(items) % 2 != 0 or not items:
            raise SessionFormatError(
                label,
                f"colour '{name}' has {len(items)} thresholds; they come in lower/upper pairs",
                element=thresholds.path,
            )
        ranges: list[HsvRange] = []
        for k in range(0, len(items), 2):
            lower_node, upper_node = items[k], items[k + 1]
            for offset, item, kind in ((1, lower_node, "lower"), (2, upper_node, "upper")):
                expected_tag = f"threshold_{k + offset}"
                if item.element.tag != expected_tag:
                    raise item.error(f"colour '{name}': expected <{expected_tag}> here")
                if item.attr("type") != kind:
                    raise item.error(
                        f"colour '{name}': <{expected_tag}> must be type=\"{kind}\"; "
                        "thresholds come in lower/upper pairs"
                    )
            lower = _read_bound(lower_node, name)
            upper = _read_bound(upper_node, name)
            if not all(lo < hi for lo, hi in zip(lower.as_tuple(), upper.as_tuple(), strict=True)):
                raise upper_node.error(
                    f"colour '{name}': upper bound {upper.as_tuple()} is not above lower bound "
                    f"{lower.as_tuple()} in every channel (a hue range across 180 is written as two pairs)"
                )
            ranges.append(HsvRange(lower, upper, lower_node.extras(), upper_node.extras()))
        colors.append(
            MarkerColor(
                name=name,
                finger=finger,
                ranges=ranges,
                wrist=wrist_text == "1",
                extras=node.extras(),
                thresholds_extras=thresholds.extras(),
            )
        )
    thresholds_file = ColorThresholds(colors=colors, extras=root.extras())
    if not colors:
        raise SessionFormatError(label, "defines no <color>")
    if for_session:
        problems = thresholds_file.problems_for_session()
        if problems:
            raise SessionFormatError(label, problems[0])
    return thresholds_file


def color_thresholds_tree(thresholds: ColorThresholds) -> etree._Element:
    """The XML tree of ``thresholds``."""
    root = etree.Element("color_thresholds")
    for color in thresholds.colors:
        attributes = {"name": color.name}
        if color.finger is not None:
            attributes["finger"] = color.finger.value
        if color.wrist:
            attributes["wrist"] = "1"
        node = sub(root, "color", **attributes)
        block = sub(node, "thresholds", count=str(2 * len(color.ranges)))
        for k, hsv_range in enumerate(color.ranges):
            for offset, kind, bound, extras in (
                (1, "lower", hsv_range.lower, hsv_range.lower_extras),
                (2, "upper", hsv_range.upper, hsv_range.upper_extras),
            ):
                item = sub(block, f"threshold_{2 * k + offset}", type=kind)
                sub(item, "hue", fmt_float(bound.hue))
                sub(item, "saturation", fmt_float(bound.saturation))
                sub(item, "value", fmt_float(bound.value))
                extras.apply(item)
        color.thresholds_extras.apply(block)
        color.extras.apply(node)
    thresholds.extras.apply(root)
    return root


def write_color_thresholds(path: Path, thresholds: ColorThresholds) -> None:
    """Write ``thresholds`` atomically to ``path``."""
    write_xml_atomic(Path(path), color_thresholds_tree(thresholds))
