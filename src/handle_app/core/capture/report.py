"""``recording.xml``: what happened while a session was recorded (drops, discards, rates).

Not part of the session contract (readers of the contract ignore files they do not
know); written beside root.xml at every flush of the frame lists and at the end::

    <recording version="1">
      <started>2026-12-13T10:00:00.000000+00:00</started>
      <stopped>...</stopped>                  <!-- absent while recording -->
      <fps>60</fps>
      <stopped_by>request</stopped_by>        <!-- or the fault, in words -->
      <camera id="1" device="/dev/video0" frames="3598" recorded="3598" written="3598"
              dropped="2" dropped_sequence="1" dropped_timestamp="1" discarded="0"
              collisions="0" measured_fps="59.940" max_deviation_ms="4.210">
        <drop index="120" count="1" kind="sequence"/>   <!-- frame sets 120.. lack this camera -->
        <discard index="300"/>                           <!-- recorder threw frame 300 away -->
        <discard index="400" count="5"/>                 <!-- ... and frames 400-404 -->
      </camera>
      ...
      <!-- every camera fault, in the order they began: start and reported (when the
           recorder saw it) are absolute seconds on the recording clock, offset seconds
           since the session started, duration absent while it goes on -->
      <fault camera="2" kind="stall" start="1765620002.017" offset="2.017" duration="1.500">camera 2
        (synthetic:tip-to-tip) delivered no frame for 0.5 s; ...</fault>
    </recording>
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import TypeVar

from lxml import etree

from handle_app.core.capture.drops import DropKind
from handle_app.core.capture.faults import CameraFault
from handle_app.core.capture.stats import CameraStats
from handle_app.core.session.xmlio import XML_DECLARATION

VERSION = 1
T = TypeVar("T")


class IndexRuns:
    """Frame-set indices kept as runs ``[first, count]``: a long run of discards stays one entry."""

    def __init__(self) -> None:
        self.runs: list[list[int]] = []

    def add(self, index: int) -> None:
        """One more index (consecutive ones extend the last run)."""
        if self.runs and self.runs[-1][0] + self.runs[-1][1] == index:
            self.runs[-1][1] += 1
        else:
            self.runs.append([index, 1])

    def __len__(self) -> int:
        return sum(count for _, count in self.runs)

    def snapshot(self) -> list[tuple[int, int]]:
        """The runs as ``(first, count)`` pairs."""
        return [(first, count) for first, count in self.runs]


@dataclass(frozen=True, slots=True)
class DropRecord:
    """Frame sets ``index .. index + count - 1`` lack this camera's frame (it lost them)."""

    index: int
    count: int
    kind: DropKind


class ReportCache:
    """Event elements of recording.xml serialised once each and kept between rewrites.

    A recording rewrites recording.xml every flush; with thousands of drops, discard
    runs or faults, building them anew every time would make the writer's cost grow
    with what went wrong. Elements that can no longer change are kept as bytes, so a
    rewrite costs a copy of them.
    """

    def __init__(self) -> None:
        self._done: dict[tuple[str, int], tuple[int, bytes]] = {}

    def join(
        self, key: tuple[str, int], items: Sequence[T], final: int, render: Callable[[T], bytes]
    ) -> bytes:
        """``render`` of every item, the first ``final`` (which no longer change) from the cache."""
        count, cached = self._done.get(key, (0, b""))
        final = min(final, len(items))
        if final > count:
            cached += b"".join(render(item) for item in items[count:final])
            count = final
            self._done[key] = (count, cached)
        return cached + b"".join(render(item) for item in items[count:])


def _line(element: etree._Element, indent: int) -> bytes:
    return b" " * indent + etree.tostring(element, encoding="UTF-8") + b"\n"


def _drop(drop: DropRecord) -> bytes:
    return _line(etree.Element("drop", index=str(drop.index), count=str(drop.count), kind=drop.kind.value), 4)


def _discard(run: tuple[int, int]) -> bytes:
    index, count = run
    attributes = {"index": str(index)} if count == 1 else {"index": str(index), "count": str(count)}
    return _line(etree.Element("discard", attributes), 4)


def _fault(fault: CameraFault) -> bytes:
    attributes = {
        "camera": str(fault.camera),
        "kind": fault.kind.value,
        "start": f"{fault.start:.6f}",
        "offset": f"{fault.offset:.3f}",
    }
    if fault.duration is not None:
        attributes["duration"] = f"{fault.duration:.3f}"
    if fault.reported is not None:
        attributes["reported"] = f"{fault.reported:.6f}"
    element = etree.Element("fault", attributes)
    element.text = fault.message
    return _line(element, 2)


def _camera_element(camera_id: int, stats: CameraStats) -> etree._Element:
    return etree.Element(
        "camera",
        id=str(camera_id),
        device=stats.device,
        frames=str(stats.frames),
        recorded=str(stats.recorded),
        written=str(stats.written),
        dropped=str(stats.dropped),
        dropped_sequence=str(stats.dropped_sequence),
        dropped_timestamp=str(stats.dropped_timestamp),
        discarded=str(stats.discarded),
        collisions=str(stats.collisions),
        measured_fps=f"{stats.measured_fps:.3f}",
        max_deviation_ms=f"{stats.max_deviation_ms:.3f}",
    )


def recording_report_bytes(
    *,
    started: datetime,
    stopped: datetime | None,
    fps: float,
    stopped_by: str | None,
    cameras: Mapping[int, CameraStats],
    drops: Mapping[int, Sequence[DropRecord]],
    discards: Mapping[int, Sequence[tuple[int, int]]],
    faults: Sequence[CameraFault] = (),
    cache: ReportCache | None = None,
) -> bytes:
    """The document of recording.xml (``cache`` keeps its event elements between calls)."""
    cache = cache or ReportCache()
    out = [XML_DECLARATION, f'<recording version="{VERSION}">\n'.encode()]
    simple = [("started", started.isoformat(timespec="microseconds"))]
    if stopped is not None:
        simple.append(("stopped", stopped.isoformat(timespec="microseconds")))
    simple.append(("fps", f"{fps:g}"))
    if stopped_by is not None:
        simple.append(("stopped_by", stopped_by))
    for tag, text in simple:
        element = etree.Element(tag)
        element.text = text
        out.append(_line(element, 2))
    for camera_id, stats in sorted(cameras.items()):
        children = []
        if stats.error:
            error = etree.Element("error")
            error.text = stats.error
            children.append(_line(error, 4))
        camera_drops = drops.get(camera_id, ())
        camera_discards = discards.get(camera_id, ())
        children.append(cache.join(("drop", camera_id), camera_drops, len(camera_drops), _drop))
        children.append(
            cache.join(("discard", camera_id), camera_discards, len(camera_discards) - 1, _discard)
        )
        body = b"".join(children)
        head = _line(_camera_element(camera_id, stats), 2)
        out.append(head if not body else head[:-3] + b">\n" + body + b"  </camera>\n")
    ongoing = next((i for i, fault in enumerate(faults) if fault.ongoing), len(faults))
    out.append(cache.join(("fault", 0), faults, ongoing, _fault))
    out.append(b"</recording>\n")
    return b"".join(out)
