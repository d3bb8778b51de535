"""Joint limits of thesis tables 4.4-4.6."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.hand.limits import (
    JOINT_DOFS,
    N_DOF,
    THESIS_LIMITS,
    AngleRange,
    Dof,
    DofKind,
    JointLimits,
    dof,
)


def deg(r: AngleRange) -> tuple[float, float]:
    return (round(float(np.degrees(r.lower)), 6), round(float(np.degrees(r.upper)), 6))


def test_the_model_has_26_dof():
    assert len(JOINT_DOFS) == 23
    assert N_DOF == 26
    assert len(set(JOINT_DOFS)) == 23
    two_dof = [d for d in JOINT_DOFS if d.kind is DofKind.ABDUCTION]
    assert {(d.finger, d.joint) for d in two_dof} == {
        (None, "ru"),
        (Finger.THUMB, "cmc"),
        (Finger.THUMB, "mcp"),
        *((f, "mcp") for f in FINGERS[1:]),
    }


@pytest.mark.parametrize(
    ("key", "expected"),
    [
        (dof(None, "ru"), (-55.0, 70.0)),  # table 4.6
        (dof(None, "ru", DofKind.ABDUCTION), (-30.0, 30.0)),
        (dof(Finger.THUMB, "cmc"), (-25.0, 20.0)),  # table 4.5
        (dof(Finger.THUMB, "cmc", DofKind.ABDUCTION), (-20.0, 20.0)),
        (dof(Finger.THUMB, "mcp"), (0.0, 60.0)),
        (dof(Finger.THUMB, "mcp", DofKind.ABDUCTION), (-15.0, 15.0)),
        (dof(Finger.THUMB, "ip"), (0.0, 60.0)),
        (dof(Finger.INDEX, "mcp"), (0.0, 90.0)),  # table 4.4
        (dof(Finger.LITTLE, "mcp", DofKind.ABDUCTION), (-15.0, 15.0)),
        (dof(Finger.MIDDLE, "pip"), (0.0, 110.0)),
        (dof(Finger.RING, "dip"), (0.0, 90.0)),
    ],
)
def test_thesis_limits(key: Dof, expected: tuple[float, float]):
    assert deg(THESIS_LIMITS[key]) == expected


def test_clip_and_violations():
    angles = np.zeros(len(JOINT_DOFS))
    assert THESIS_LIMITS.violations(angles) == []
    i = JOINT_DOFS.index(dof(Finger.INDEX, "pip"))
    angles[i] = np.radians(130.0)
    problems = THESIS_LIMITS.violations(angles)
    assert len(problems) == 1
    assert "index.pip.flexion" in problems[0]
    clipped = THESIS_LIMITS.clip(angles)
    assert clipped[i] == pytest.approx(np.radians(110.0))
    assert THESIS_LIMITS.violations(clipped) == []


def test_unknown_dof_and_incomplete_table_raise():
    with pytest.raises(KeyError):
        dof(Finger.INDEX, "ip")
    with pytest.raises(KeyError):
        dof(Finger.INDEX, "pip", DofKind.ABDUCTION)
    with pytest.raises(ValueError, match="lack"):
        JointLimits({JOINT_DOFS[0]: AngleRange(0.0, 1.0)})
