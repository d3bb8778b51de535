"""An export reports the frame sets it read and, cancelled, stops before it writes anything."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.core.errors import CancelledError
from handle_app.core.export import ExportFormat, export_session
from handle_app.core.session import Session


@pytest.mark.parametrize("fmt", [ExportFormat.BVH, ExportFormat.CSV])
def test_an_export_reports_every_frame_set_read(
    processed: Session, tmp_path: Path, fmt: ExportFormat
) -> None:
    counts: list[tuple[int, int]] = []
    report = export_session(
        processed, fmt, tmp_path / f"out.{fmt.value}", progress=lambda *c: counts.append(c)
    )
    assert report.files[0].is_file()
    total = len(list(processed.frame_sets()))
    assert counts[-1] == (total, total) and all(t == total for _d, t in counts)


@pytest.mark.parametrize("stop_after", [0, 1])
def test_a_cancelled_export_leaves_no_file_old_or_partial(
    processed: Session, tmp_path: Path, stop_after: int
) -> None:
    """Stopped at its start (0 reports) or after reading (1 report, the sample's one chunk): the
    earlier file stays as it was, and the BVH's companion table is not written either."""
    target = tmp_path / "hand.bvh"
    target.write_text("an earlier export")
    reports: list[tuple[int, int]] = []
    with pytest.raises(CancelledError, match="the export was cancelled; nothing was written"):
        export_session(
            processed,
            ExportFormat.BVH,
            target,
            progress=lambda *c: reports.append(c),
            stop_requested=lambda: len(reports) >= stop_after,
        )
    assert len(reports) == stop_after
    assert target.read_text() == "an earlier export" and sorted(tmp_path.iterdir()) == [target]
