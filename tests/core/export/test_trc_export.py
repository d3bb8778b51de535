"""TRC read the way OpenSim's TRCFileAdapter reads it (its documented layout)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handle_app.core.export import ExportFormat, ExportOptions, export_session
from handle_app.core.export.points import POINT_LABELS
from handle_app.core.session import Session

from .conftest import hide

# The metadata keys OpenSim's TRCFileAdapter requires, written out from its documented
# layout (not taken from trc_export, whose header this checks: the expectation is independent).
OPENSIM_KEYS = [
    "DataRate",
    "CameraRate",
    "NumFrames",
    "NumMarkers",
    "Units",
    "OrigDataRate",
    "OrigDataStartFrame",
    "OrigNumFrames",
]


def read_trc_as_opensim(path: Path) -> tuple[dict[str, str], list[str], np.ndarray, np.ndarray]:
    """Metadata, marker labels, (n,) times and (n, m, 3) positions (NaN for empty cells).

    Follows OpenSim::TRCFileAdapter::extendRead: line 1 starts with PathFileType; line 2
    the eight keys; line 3 their values; line 4 Frame#, Time and the labels (empty
    tokens dropped); line 5 X1 Y1 Z1 ...; blank lines skipped; each data row exactly
    2 + 3m tab-separated tokens, an empty one a missing coordinate.
    """
    lines = path.read_text().split("\n")
    assert lines[0].split("\t")[0] == "PathFileType"
    keys = [k for k in lines[1].split("\t") if k]
    values = [v for v in lines[2].split("\t") if v]
    assert keys == OPENSIM_KEYS and len(values) == len(keys)
    meta = dict(zip(keys, values, strict=True))
    labels = [t for t in lines[3].split("\t") if t]
    count = int(meta["NumMarkers"])
    assert labels[:2] == ["Frame#", "Time"] and len(labels) == count + 2
    xyz = [t for t in lines[4].split("\t") if t]
    assert xyz == [f"{axis}{i}" for i in range(1, count + 1) for axis in "XYZ"]
    rows = [line for line in lines[5:] if line]
    times, positions = [], []
    for row in rows:
        tokens = row.split("\t")
        assert len(tokens) == 2 + 3 * count
        times.append(float(tokens[1]))
        positions.append([float(t) if t else np.nan for t in tokens[2:]])
    return meta, labels[2:], np.array(times), np.array(positions).reshape(len(rows), count, 3)


def test_round_trip(processed_copy: Session, tmp_path: Path) -> None:
    session = processed_copy
    hide(session, [7], "thumb", "tip", centres=False)
    target = tmp_path / "hand.trc"
    export_session(session, ExportFormat.TRC, target)
    meta, labels, times, positions = read_trc_as_opensim(target)
    assert meta["Units"] == "mm" and float(meta["DataRate"]) == pytest.approx(60.0, rel=1e-4)
    assert (meta["NumFrames"], meta["OrigDataStartFrame"], meta["NumMarkers"]) == ("60", "1", "44")
    assert tuple(labels) == POINT_LABELS
    assert times[0] == 0.0 and times[1] == pytest.approx(1 / 60.0, rel=1e-4)
    for frame in (0, 7, 59):
        config = session.read_output(frame)
        assert config is not None
        for m in config.markers:
            column = labels.index(f"{m.finger}_{m.name}")
            np.testing.assert_allclose(positions[frame, column], m.position, atol=0.01)
        for j in config.joint_centres:
            column = labels.index(f"{j.finger}_{j.name}_JC")
            np.testing.assert_allclose(positions[frame, column], j.position, atol=0.01)
    assert np.isnan(positions[7, labels.index("thumb_tip")]).all()  # empty cells: missing


def test_filled_values_go_to_the_side_table(processed_copy: Session, tmp_path: Path) -> None:
    session = processed_copy
    hide(session, [12], "ring", "tip", centres=False)
    report = export_session(session, ExportFormat.TRC, tmp_path / "f.trc", ExportOptions(fill_gaps=1))
    assert report.files == [tmp_path / "f.trc", tmp_path / "f.trc.filled.csv"]
    _meta, labels, _times, positions = read_trc_as_opensim(tmp_path / "f.trc")
    assert np.isfinite(positions[12, labels.index("ring_tip")]).all()
    table = (tmp_path / "f.trc.filled.csv").read_text().splitlines()
    header = table[0].split(",")
    assert header[:2] == ["frame", "time"]
    assert table[13].split(",")[header.index("ring_tip")] == "1"
    assert table[12].split(",")[header.index("ring_tip")] == "0"


def test_lowpass_smooths_without_moving_the_trajectory(processed: Session, tmp_path: Path) -> None:
    export_session(processed, ExportFormat.TRC, tmp_path / "raw.trc")
    export_session(processed, ExportFormat.TRC, tmp_path / "smooth.trc", ExportOptions(lowpass_hz=6.0))
    _meta, _labels, _times, raw = read_trc_as_opensim(tmp_path / "raw.trc")
    _meta, _labels, _times, smooth = read_trc_as_opensim(tmp_path / "smooth.trc")
    assert np.isfinite(smooth).all() == np.isfinite(raw).all()
    change = np.linalg.norm(smooth - raw, axis=2)
    assert 0.0 < np.nanmedian(change) < 0.5  # measurement noise removed, the motion kept
    assert _jitter(smooth) < _jitter(raw)


def _jitter(positions: np.ndarray) -> float:
    """Median size of the second difference of (n, m, 3) positions: frame-to-frame noise."""
    return float(np.nanmedian(np.linalg.norm(np.diff(positions, 2, axis=0), axis=2)))
