"""The viewer's gap filling: the export's fill_gaps over frame sets, with the filled masks."""

from __future__ import annotations

import numpy as np

from handle_app.core.export.gaps import fill_gaps
from handle_app.core.export.trajectory_gaps import DISTANCE_KEY, fill_trajectory_gaps
from handle_app.core.session.trajectories import JOINT_KEYS, SessionTrajectories


def _trajectories() -> SessionTrajectories:
    frames = np.arange(40)
    t = frames / 10.0
    centres = np.stack(
        [np.stack([t + j, np.sin(t), np.cos(t)], axis=1) for j in range(len(JOINT_KEYS))], axis=1
    )
    centres[10:12, JOINT_KEYS.index("thumb.tip")] = np.nan  # a 2-frame gap
    centres[20:26, JOINT_KEYS.index("index.tip")] = np.nan  # a 6-frame gap
    angle = 30 * np.sin(t)
    angle[5] = np.nan
    angle[30:34] = np.nan
    return SessionTrajectories(
        frames=frames,
        processed=np.ones(40, dtype=bool),
        joint_centres=centres,
        angles={"index.pip.flexion": angle},
    )


def test_short_gaps_filled_and_marked_long_ones_left() -> None:
    read = _trajectories()
    shown = fill_trajectory_gaps(read, 3)
    angle = shown.angles["index.pip.flexion"]
    assert np.flatnonzero(shown.filled["index.pip.flexion"]).tolist() == [5]
    assert np.isnan(angle[30:34]).all()
    expected, _mask = fill_gaps(read.angles["index.pip.flexion"][:, None], 3)
    np.testing.assert_array_equal(angle, expected[:, 0])
    assert abs(angle[5] - 30 * np.sin(0.5)) < 0.5
    assert np.flatnonzero(shown.filled[DISTANCE_KEY]).tolist() == [10, 11]
    assert np.isnan(shown.joint("index.tip")[20:26]).all()
    assert np.isnan(read.joint("thumb.tip")[10:12]).all()  # the input is not changed


def test_zero_fills_nothing() -> None:
    read = _trajectories()
    shown = fill_trajectory_gaps(read, 0)
    assert shown.filled == {}
    np.testing.assert_array_equal(shown.joint_centres, read.joint_centres)
