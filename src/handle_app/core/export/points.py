"""The points the marker formats (C3D, TRC) carry: the 23 glove markers, then the 21 joint centres.

Labels use letters, digits and underscores only (every C3D and TRC reader takes
them): a marker is ``finger_joint`` (``index_pip``, ``wrist_w1``), a joint centre
``finger_joint_JC`` (``index_pip_JC``, ``wrist_ru_JC``: the radioulnar wrist joint).
"""

from __future__ import annotations

import numpy as np

from handle_app.core.export.results import MARKER_KEYS, SessionResults
from handle_app.core.session.trajectories import JOINT_KEYS

JOINT_CENTRE_SUFFIX = "_JC"


def _label(key: str) -> str:
    return key.replace(".", "_")


POINT_LABELS: tuple[str, ...] = (
    *(_label(key) for key in MARKER_KEYS),
    *(_label(key) + JOINT_CENTRE_SUFFIX for key in JOINT_KEYS),
)
"""44 labels: :data:`MARKER_KEYS` then :data:`JOINT_KEYS`."""

POINT_DESCRIPTIONS: tuple[str, ...] = (
    *(f"glove marker {key.replace('.', ' ')}" for key in MARKER_KEYS),
    *(f"joint centre {key.replace('.', ' ')} (from the markers)" for key in JOINT_KEYS),
)


def point_arrays(results: SessionResults) -> tuple[np.ndarray, np.ndarray]:
    """(n, 44, 3) positions in mm (NaN where missing) and (n, 44) filled mask, :data:`POINT_LABELS` order."""
    positions = np.concatenate([results.markers, results.joints], axis=1)
    filled = np.concatenate(
        [
            results.filled_mask("markers", len(MARKER_KEYS)),
            results.filled_mask("joints", len(JOINT_KEYS)),
        ],
        axis=1,
    )
    return positions, filled
