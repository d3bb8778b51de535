"""C3D read back with ezc3d: labels, rate, units, first frame, residuals, positions."""

from __future__ import annotations

from pathlib import Path

import ezc3d
import numpy as np
import pytest

from handle_app.core.export import ExportFormat, ExportOptions, export_session
from handle_app.core.export.points import POINT_LABELS
from handle_app.core.session import Session

from .conftest import hide


def _positions_from_xml(session: Session, frame: int) -> dict[str, np.ndarray]:
    config = session.read_output(frame)
    assert config is not None
    out = {f"{m.finger}_{m.name}": m.position for m in config.markers}
    out.update({f"{j.finger}_{j.name}_JC": j.position for j in config.joint_centres})
    return out


def test_round_trip(processed: Session, tmp_path: Path) -> None:
    report = export_session(processed, ExportFormat.C3D, tmp_path / "hand.c3d")
    assert report.files == [tmp_path / "hand.c3d"] and not report.problems
    c3d = ezc3d.c3d(str(tmp_path / "hand.c3d"))
    point = c3d["parameters"]["POINT"]
    assert tuple(point["LABELS"]["value"]) == POINT_LABELS
    assert point["DESCRIPTIONS"]["value"][POINT_LABELS.index("index_pip_JC")].startswith("joint centre")
    assert point["UNITS"]["value"] == ["mm"]
    assert point["RATE"]["value"][0] == pytest.approx(60.0, rel=1e-4)
    assert point["SCALE"]["value"][0] < 0  # floating-point data
    assert c3d["header"]["points"]["first_frame"] == 0  # ezc3d counts from 0: frame 1
    assert c3d["parameters"]["TRIAL"]["ACTUAL_START_FIELD"]["value"][0] == 1
    assert c3d["parameters"]["ANALOG"]["USED"]["value"][0] == 0
    assert c3d["data"]["analogs"].size == 0
    points = c3d["data"]["points"]  # (4, 44, n)
    residuals = c3d["data"]["meta_points"]["residuals"][0]  # (44, n)
    assert points.shape == (4, 44, 60)
    for frame in (0, 31, 59):
        for label, position in _positions_from_xml(processed, frame).items():
            column = POINT_LABELS.index(label)
            np.testing.assert_allclose(points[:3, column, frame], position, atol=0.01)
            assert residuals[column, frame] > 0  # measured


def test_missing_and_filled_samples_are_flagged(processed_copy: Session, tmp_path: Path) -> None:
    session = processed_copy
    hide(session, [20, 21], "index", "pip")  # marker and centre hidden for two frame sets
    session.output_path(40).unlink()  # one frame set unprocessed
    target = tmp_path / "plain.c3d"
    report = export_session(session, ExportFormat.C3D, target)
    assert report.finished_with_problems and "40" in report.problems[0]
    c3d = ezc3d.c3d(str(target))
    residuals = c3d["data"]["meta_points"]["residuals"][0]
    marker = POINT_LABELS.index("index_pip")
    assert residuals[marker, 20] == -1 and residuals[marker, 21] == -1 and (residuals[:, 40] == -1).all()
    assert np.isnan(c3d["data"]["points"][:3, marker, 20]).all()  # never a made-up zero

    filled = tmp_path / "filled.c3d"
    export_session(session, ExportFormat.C3D, filled, ExportOptions(fill_gaps=3))
    residuals = ezc3d.c3d(str(filled))["data"]["meta_points"]["residuals"][0]
    assert residuals[marker, 20] == 0 and residuals[marker, 21] == 0  # C3D's "interpolated"
    assert (residuals[:, 40] == 0).all() and residuals[marker, 19] > 0
