"""BVH loaded by bvhio (a maintained BVH library) reproduces the joint centres."""

from __future__ import annotations

from pathlib import Path

import bvhio
import numpy as np
import pytest
from pyglm import glm

from handle_app.core.export import ExportFormat, ExportOptions, export_session
from handle_app.core.export.bvh_export import BVH_JOINTS
from handle_app.core.hand.anatomy import FINGERS
from handle_app.core.session import Session

from .conftest import hide

ROTATIONS = ["Zrotation", "Yrotation", "Xrotation"]  # R = Rz Ry Rx, as the README states


def _bvh_centres(path: Path, frames: list[int]) -> dict[int, dict[str, np.ndarray]]:
    """frame -> ``finger_joint`` -> (3,) world position by bvhio.

    bvhio turns each joint's rest frame so that its +Y points along its bone (to its
    only child or End Site); a tip is then the last joint's point (0, bone length, 0).
    """
    root = bvhio.readAsHierarchy(str(path))
    tips = {joint.Name: glm.length(joint.EndSite) for joint, _, _ in bvhio.readAsBvh(str(path)).Root.layout()}
    out: dict[int, dict[str, np.ndarray]] = {}
    for frame in frames:
        root.loadPose(frame, recursive=True)
        centres = {}
        for joint, _index, _depth in root.layout():
            centres[joint.Name] = np.array(joint.PositionWorld)
            if joint.Name.endswith(("_dip", "_ip")):
                tip = joint.pointToWorld(glm.vec3(0.0, tips[joint.Name], 0.0))
                centres[joint.Name.rsplit("_", 1)[0] + "_tip"] = np.array(tip)
        out[frame] = centres
    return out


def test_hierarchy_channels_and_rate(processed: Session, tmp_path: Path) -> None:
    target = tmp_path / "hand.bvh"
    report = export_session(processed, ExportFormat.BVH, target)
    bvh = bvhio.readAsBvh(str(target))
    joints = [joint for joint, _, _ in bvh.Root.layout()]
    assert tuple(j.Name for j in joints) == BVH_JOINTS
    assert joints[0].Channels == ["Xposition", "Yposition", "Zposition", *ROTATIONS]
    assert all(j.Channels == ROTATIONS for j in joints[1:])
    assert bvh.FrameCount == 60 and 1.0 / bvh.FrameTime == pytest.approx(60.0, rel=1e-4)
    # offsets: the session's bone lengths (median measured), within the tracker's window
    index_pip = next(j for j in joints if j.Name == "index_pip")
    dims = processed.calibration.hand_dimensions
    assert np.linalg.norm(np.array(index_pip.Offset)) == pytest.approx(
        dims.bone_length(FINGERS[1], "proximal"), rel=0.05
    )
    assert any("BVH rebuilds the joint centres within" in note for note in report.notes)


def test_bvhio_reproduces_the_joint_centres(processed: Session, tmp_path: Path) -> None:
    target = tmp_path / "hand.bvh"
    export_session(processed, ExportFormat.BVH, target)
    frames = [0, 17, 33, 59]
    rebuilt = _bvh_centres(target, frames)
    errors = []
    for frame in frames:
        config = processed.read_output(frame)
        assert config is not None
        for centre in config.joint_centres:
            errors.append(np.linalg.norm(rebuilt[frame][f"{centre.finger}_{centre.name}"] - centre.position))
    assert len(errors) == 4 * 21
    assert max(errors) < 0.5


def test_a_missing_finger_holds_and_is_marked(processed_copy: Session, tmp_path: Path) -> None:
    session = processed_copy
    hide(session, [10, 11, 12], "ring", markers=False)
    target = tmp_path / "hand.bvh"
    report = export_session(session, ExportFormat.BVH, target)
    assert any("hold its last rotation" in note for note in report.notes)
    table = (tmp_path / "hand.bvh.filled.csv").read_text().splitlines()
    header = table[0].split(",")
    assert table[1 + 11].split(",")[header.index("ring_mcp")] == "-1"
    assert table[1 + 9].split(",")[header.index("ring_mcp")] == "0"
    filled = export_session(session, ExportFormat.BVH, tmp_path / "f.bvh", ExportOptions(fill_gaps=3))
    table = (tmp_path / "f.bvh.filled.csv").read_text().splitlines()
    assert table[1 + 11].split(",")[header.index("ring_mcp")] == "1"
    assert not any("hold its last rotation" in note for note in filled.notes)
