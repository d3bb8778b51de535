"""``calibration.xml``: which calibration files belong to the session."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from handle_app.core.session.paths import check_relative_path
from handle_app.core.session.xmlio import (
    NO_EXTRAS,
    XmlExtras,
    fmt_float,
    read_root,
    sub,
    write_xml_atomic,
)

FILE_NAME = "calibration.xml"
PAIR_CAMERAS = {1: (1, 2), 2: (2, 3)}
THESIS_MERGE_THRESHOLDS = (6.0, 3.0, 7.0)


@dataclass(frozen=True)
class StereoPairReference:
    """One ``<stereo_pair>``: pair 1 = cameras (1, 2), pair 2 = cameras (2, 3)."""

    id: int
    left_camera: int
    right_camera: int
    file: str
    extras: XmlExtras = NO_EXTRAS


@dataclass
class CalibrationIndex:
    """The whole calibration.xml.

    Attributes:
        merge_thresholds: (x, y, z) mm under which the two pairs' points of one
            marker are merged by averaging (thesis 3.6; the thesis used 6/3/7).
    """

    hand_dimensions_file: str = "hand_dimensions.xml"
    color_thresholds_file: str = "color_thresholds.xml"
    reference_camera: int = 2
    stereo_pairs: list[StereoPairReference] = field(
        default_factory=lambda: [
            StereoPairReference(1, 1, 2, "p1_stereo.xml"),
            StereoPairReference(2, 2, 3, "p2_stereo.xml"),
        ]
    )
    merge_thresholds: tuple[float, float, float] = THESIS_MERGE_THRESHOLDS
    extras: XmlExtras = NO_EXTRAS
    hand_dimensions_extras: XmlExtras = NO_EXTRAS
    color_thresholds_extras: XmlExtras = NO_EXTRAS
    merge_extras: XmlExtras = NO_EXTRAS

    def pair(self, pair_id: int) -> StereoPairReference:
        """The stereo pair ``pair_id`` (1 or 2)."""
        for pair in self.stereo_pairs:
            if pair.id == pair_id:
                return pair
        raise KeyError(pair_id)

    def files(self) -> list[str]:
        """Every file this index names, in the order a session reads them."""
        return [
            self.hand_dimensions_file,
            self.color_thresholds_file,
            *(p.file for p in sorted(self.stereo_pairs, key=lambda p: p.id)),
        ]


def read_calibration_index(
    path: Path, label: str = FILE_NAME, *, named_by: str | None = None
) -> CalibrationIndex:
    """Read calibration.xml: both stereo pairs, camera 2 as reference, merge thresholds."""
    root = read_root(Path(path), label, "calibration", named_by=named_by)
    hand = root.child("hand_dimensions")
    colors = root.child("color_thresholds")
    reference = root.child("reference_camera").int_text()
    if reference != 2:
        raise root.child("reference_camera").error(
            f"reference camera is {reference}; the session format uses camera 2 (middle)"
        )
    pairs: list[StereoPairReference] = []
    for node in root.children("stereo_pair"):
        pair_id = node.attr_int("id")
        node.path = f"stereo_pair[@id='{pair_id}']"
        if pair_id not in PAIR_CAMERAS:
            raise node.error(f"stereo pair id {pair_id} is not 1 or 2")
        cameras = (node.attr_int("left_camera"), node.attr_int("right_camera"))
        if cameras != PAIR_CAMERAS[pair_id]:
            raise node.error(
                f"pair {pair_id} must have left_camera={PAIR_CAMERAS[pair_id][0]} and "
                f"right_camera={PAIR_CAMERAS[pair_id][1]}, not {cameras[0]} and {cameras[1]}"
            )
        pairs.append(
            StereoPairReference(
                pair_id,
                cameras[0],
                cameras[1],
                check_relative_path(node, node.attr("file"), "file"),
                node.extras(),
            )
        )
    ids = sorted(p.id for p in pairs)
    if ids != [1, 2]:
        raise root.error(f"needs <stereo_pair> 1 and 2 exactly once each; it has {ids or 'none'}")
    merge = root.child("merge_thresholds")
    thresholds = merge.xyz()
    if any(t <= 0 for t in thresholds):
        raise merge.error(f"merge thresholds {thresholds} must be positive millimetres")
    return CalibrationIndex(
        hand_dimensions_file=check_relative_path(hand, hand.attr("file"), "file"),
        color_thresholds_file=check_relative_path(colors, colors.attr("file"), "file"),
        reference_camera=reference,
        stereo_pairs=sorted(pairs, key=lambda p: p.id),
        merge_thresholds=thresholds,
        extras=root.extras(),
        hand_dimensions_extras=hand.extras(),
        color_thresholds_extras=colors.extras(),
        merge_extras=merge.extras(),
    )


def calibration_index_tree(index: CalibrationIndex) -> etree._Element:
    """The XML tree of calibration.xml."""
    root = etree.Element("calibration")
    index.hand_dimensions_extras.apply(sub(root, "hand_dimensions", file=index.hand_dimensions_file))
    index.color_thresholds_extras.apply(sub(root, "color_thresholds", file=index.color_thresholds_file))
    sub(root, "reference_camera", str(index.reference_camera))
    for pair in index.stereo_pairs:
        node = sub(
            root,
            "stereo_pair",
            id=str(pair.id),
            left_camera=str(pair.left_camera),
            right_camera=str(pair.right_camera),
            file=pair.file,
        )
        pair.extras.apply(node)
    merge = sub(root, "merge_thresholds")
    for name, value in zip("xyz", index.merge_thresholds, strict=True):
        sub(merge, name, fmt_float(value))
    index.merge_extras.apply(merge)
    index.extras.apply(root)
    return root


def write_calibration_index(path: Path, index: CalibrationIndex) -> None:
    """Write calibration.xml atomically."""
    write_xml_atomic(Path(path), calibration_index_tree(index))
