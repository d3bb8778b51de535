"""The viewer's trajectories with short gaps filled, by the export's gap filling.

:func:`fill_trajectory_gaps` runs :func:`~handle_app.core.export.gaps.fill_gaps` over
a session's frame sets (a frame set is a sample): every joint angle and joint centre
missing for at most ``max_gap`` consecutive frame sets between measured ones is filled,
and :attr:`SessionTrajectories.filled` says which values were (the plots draw them
dashed). Nothing is filled across a longer gap or at the ends.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from handle_app.core.export.gaps import fill_gaps
from handle_app.core.hand.anatomy import FINGERTIP, Finger
from handle_app.core.session.trajectories import SessionTrajectories, joint_key

DISTANCE_KEY = "distance"
"""The :attr:`SessionTrajectories.filled` key of the thumb-index fingertip distance."""


def fill_trajectory_gaps(trajectories: SessionTrajectories, max_gap: int) -> SessionTrajectories:
    """A copy of ``trajectories`` with gaps of at most ``max_gap`` frame sets filled (module doc).

    ``filled`` maps each angle label and :data:`DISTANCE_KEY` (a fingertip of the
    thumb-index distance filled) to an (F,) bool mask. ``max_gap`` 0 fills nothing.
    """
    if max_gap <= 0:
        return replace(trajectories, filled={})
    centres, centres_filled = fill_gaps(trajectories.joint_centres, max_gap)  # (F, J, 3), (F, J)
    labels = list(trajectories.angles)
    angles: dict[str, np.ndarray] = {}
    filled: dict[str, np.ndarray] = {}
    if labels:
        stacked = np.stack([trajectories.angles[label] for label in labels], axis=1)  # (F, A)
        values, mask = fill_gaps(stacked, max_gap)
        for column, label in enumerate(labels):
            angles[label] = values[:, column]
            filled[label] = mask[:, column]
    tips = [
        trajectories.joint_keys.index(joint_key(finger.value, FINGERTIP))
        for finger in (Finger.THUMB, Finger.INDEX)
    ]
    filled[DISTANCE_KEY] = np.asarray(centres_filled[:, tips].any(axis=1))
    return replace(trajectories, joint_centres=centres, angles=angles, filled=filled)


__all__ = ["DISTANCE_KEY", "fill_trajectory_gaps"]
