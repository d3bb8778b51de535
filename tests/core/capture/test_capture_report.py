"""recording.xml: the same document with or without the cache of its event elements."""

from __future__ import annotations

from datetime import UTC, datetime

from lxml import etree

from handle_app.core.capture.drops import DropKind
from handle_app.core.capture.faults import CameraFault, FaultKind
from handle_app.core.capture.report import DropRecord, IndexRuns, ReportCache, recording_report_bytes
from handle_app.core.capture.stats import CameraStats


def _stats(camera: int, written: int, error: str | None = None) -> CameraStats:
    return CameraStats(
        camera, f"/dev/video{camera}", written, written, written, 0, 0, 0, 0, 0, 60.0, 1.0, 0, error=error
    )


def test_the_cached_report_is_the_report_and_parses() -> None:
    cache = ReportCache()
    runs = IndexRuns()
    drops: list[DropRecord] = []
    faults: list[CameraFault] = []
    started = datetime(2026, 12, 13, 10, tzinfo=UTC)
    for step in range(40):
        runs.add(1000 + step if step < 20 else 2000 + 2 * step)  # one run of 20, then single discards
        if step % 7 == 0:
            drops.append(DropRecord(step, 2, DropKind.SEQUENCE))
        ongoing = CameraFault(2, FaultKind.STALL, 10.0 + step, float(step), f"stall <{step}> & more")
        faults.append(ongoing)
        if len(faults) > 1:
            faults[-2] = CameraFault(
                2, FaultKind.STALL, faults[-2].start, faults[-2].offset, faults[-2].message, 1.0
            )
        arguments = {
            "started": started,
            "stopped": None,
            "fps": 60.0,
            "stopped_by": None,
            "cameras": {c: _stats(c, step, "gone" if c == 3 else None) for c in (1, 2, 3)},
            "drops": {1: list(drops)},
            "discards": {2: runs.snapshot()},
            "faults": list(faults),
        }
        cached = recording_report_bytes(**arguments, cache=cache)  # type: ignore[arg-type]
        assert cached == recording_report_bytes(**arguments)  # type: ignore[arg-type]
    root = etree.fromstring(cached)
    camera_2 = root.find("camera[@id='2']")
    assert camera_2 is not None and camera_2.find("discard").attrib == {"index": "1000", "count": "20"}
    assert len(root.findall("camera[@id='1']/drop")) == 6 and root.findtext("camera[@id='3']/error") == "gone"
    assert (
        root.findall("fault")[0].text == "stall <0> & more"
        and "duration" not in root.findall("fault")[-1].attrib
    )
