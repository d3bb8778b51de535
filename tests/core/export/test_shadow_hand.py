"""The Shadow hand mapping: names, limits, signs, clamping, coupling, the JSON trajectory."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.export import ExportFormat, export_session
from handle_app.core.export.results import ANGLE_LABELS
from handle_app.core.export.shadow_hand import COUPLED_FINGERS, SHADOW_JOINTS, shadow_angles
from handle_app.core.hand.angles import joint_angles
from handle_app.core.session import Session

from .conftest import hide

EXPECTED_NAMES = (
    ["WRJ2", "WRJ1"]
    + [f"{f}J{i}" for f in ("FF", "MF", "RF") for i in (4, 3, 2, 1)]
    + ["LFJ5", "LFJ4", "LFJ3", "LFJ2", "LFJ1"]
    + [f"THJ{i}" for i in (5, 4, 3, 2, 1)]
)


def _angles(**degrees: float) -> np.ndarray:
    row = np.zeros((1, len(ANGLE_LABELS)))
    for label, value in degrees.items():
        row[0, ANGLE_LABELS.index(label.replace("__", "."))] = value
    return row


def test_every_joint_of_the_hand_with_its_limits() -> None:
    assert [j.name for j in SHADOW_JOINTS] == EXPECTED_NAMES
    limits = {j.name: (math.degrees(j.lower), math.degrees(j.upper)) for j in SHADOW_JOINTS}
    # sr_description/hand/xacro (Hand E): wrist, knuckle, proximal, middle, distal, thumb
    assert limits["WRJ1"] == pytest.approx((-40, 28)) and limits["WRJ2"] == pytest.approx((-30, 10))
    assert limits["FFJ4"] == pytest.approx((-20, 20)) and limits["MFJ3"] == pytest.approx((-15, 90))
    assert limits["RFJ2"] == pytest.approx((0, 90)) and limits["LFJ1"] == pytest.approx((0, 90))
    assert limits["LFJ5"] == pytest.approx((0, 45)) and limits["THJ4"] == pytest.approx((0, 70))
    assert limits["THJ1"] == pytest.approx((-15, 90)) and limits["THJ2"] == pytest.approx((-40, 40))
    assert {j.name for j in SHADOW_JOINTS if not j.driven} == {"LFJ5", "THJ4", "THJ5"}


def test_signs_clamping_and_coupling() -> None:
    row = _angles(
        index__mcp__abduction=10.0,  # radial: towards the thumb, FFJ4 negative
        ring__mcp__abduction=10.0,  # radial: towards the middle finger, RFJ4 positive
        index__pip__flexion=100.0,  # beyond J2's 90: clamped
        index__dip__flexion=30.0,
        wrist__ru__flexion=20.0,
    )
    result = shadow_angles(row, np.zeros_like(row, dtype=bool))
    names = [j.name for j in result.joints]
    position = dict(zip(names, result.positions[0], strict=True))
    clamped = dict(zip(names, result.clamped[0], strict=True))
    assert position["FFJ4"] == pytest.approx(math.radians(-10.0))
    assert position["RFJ4"] == pytest.approx(math.radians(10.0))
    assert position["WRJ1"] == pytest.approx(math.radians(20.0))
    assert position["FFJ2"] == pytest.approx(math.pi / 2) and clamped["FFJ2"]
    assert not clamped["FFJ1"] and not clamped["FFJ4"]
    ff = COUPLED_FINGERS.index("FF")
    assert result.coupled[0, ff] == pytest.approx(math.radians(90.0 + 30.0))  # J0 = J1 + J2


def test_export_matches_the_model_and_skips_incomplete_points(
    processed_copy: Session, tmp_path: Path
) -> None:
    session = processed_copy
    hide(session, [5], "middle", markers=False)
    report = export_session(session, ExportFormat.SHADOW, tmp_path / "shadow.json")
    assert report.files == [tmp_path / "shadow.json", tmp_path / "shadow.csv"]
    trajectory = json.loads((tmp_path / "shadow.json").read_text())
    names = trajectory["joint_names"]
    assert names[:3] == ["rh_WRJ2", "rh_WRJ1", "rh_FFJ4"] and "rh_LFJ5" not in names
    assert set(trajectory["not_driven"]) == {"rh_LFJ5", "rh_THJ4", "rh_THJ5"}
    assert trajectory["coupled"]["rh_FFJ0"] == ["rh_FFJ1", "rh_FFJ2"]
    frames = [p["frame"] for p in trajectory["points"]]
    assert 6 not in frames and len(frames) == 59  # frame set 5 (frame 6) lacks the middle finger
    point = next(p for p in trajectory["points"] if p["frame"] == 11)  # frame set 10
    expected = joint_angles(session.read_output(10))  # type: ignore[arg-type]
    joints = {j.name: j for j in SHADOW_JOINTS}
    for name, value in zip(names, point["positions"], strict=True):
        joint = joints[name.removeprefix("rh_")]
        assert joint.angle is not None
        model = math.radians(expected[joint.angle]) * joint.sign
        assert value == pytest.approx(min(max(model, joint.lower), joint.upper), abs=math.radians(0.01))
        assert (name in point["clamped"]) == (not joint.lower <= model <= joint.upper)
    assert point["time_from_start"]["sec"] == 0 and point["time_from_start"]["nanosec"] > 1.6e8
    with (tmp_path / "shadow.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert rows[5]["MFJ3"] == "" and rows[10]["FFJ0"] != ""
    ff = {name: float(rows[10][name]) for name in ("FFJ0", "FFJ1", "FFJ2")}
    assert ff["FFJ0"] == pytest.approx(ff["FFJ1"] + ff["FFJ2"], abs=1e-5)
