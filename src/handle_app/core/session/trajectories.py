"""A processed session's results over time: every output file loaded once into arrays.

For plots over a session (thesis figures 6.9-6.13): joint centres per frame set,
the fingertip centre distance, and the joint angles of
``handle_app.core.hand.angles.joint_angles`` where that module is in the build.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from handle_app.core.errors import HandleError
from handle_app.core.hand.anatomy import FINGERS, FINGERTIP, WRIST, WRIST_JOINT, Finger
from handle_app.core.session.output import HandConfiguration
from handle_app.core.session.session import Session

JOINT_KEYS: tuple[str, ...] = (
    f"{WRIST}.{WRIST_JOINT}",
    *(f"{finger.value}.{joint}" for finger in FINGERS for joint in finger.marker_joints),
)
"""``finger.joint`` of every joint centre an output file can hold, wrist outwards."""

ANGLES_MODULE = "handle_app.core.hand.angles"
ANGLES_FUNCTION = "joint_angles"

AnglesFunction = Callable[[HandConfiguration], dict[str, float]]


def joint_key(finger: str, name: str) -> str:
    """``index.pip``: the key of a joint centre."""
    return f"{finger}.{name}"


@dataclass(eq=False)
class SessionTrajectories:
    """A session's outputs as arrays over its frame sets.

    Attributes:
        frames: (F,) frame-set indices, ascending (every frame set of the session).
        processed: (F,) an output file exists and could be read.
        joint_centres: (F, J, 3) mm, reference frame; NaN where not reconstructed.
        joint_keys: (J,) ``finger.joint`` of the second axis (:data:`JOINT_KEYS`).
        unreadable: frame set -> why its output file could not be read.
        angles: angle label (``index.pip.flexion``) -> (F,) degrees, NaN where missing.
        angles_note: why there are no angles (the angle module is not in this build),
            else None.
        filled: angle label or ``distance`` -> (F,) bool, True where the value was
            filled in (gap filling), not measured; the plots draw those dashed.
    """

    frames: np.ndarray
    processed: np.ndarray
    joint_centres: np.ndarray
    joint_keys: tuple[str, ...] = JOINT_KEYS
    unreadable: dict[int, str] = field(default_factory=dict)
    angles: dict[str, np.ndarray] = field(default_factory=dict)
    angles_note: str | None = None
    filled: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def processed_count(self) -> int:
        """Frame sets with a readable output."""
        return int(np.count_nonzero(self.processed))

    def position(self, frame: int) -> int | None:
        """Row of frame set ``frame`` in the arrays, or None if the session has no such set."""
        row = int(np.searchsorted(self.frames, frame))
        if row < len(self.frames) and int(self.frames[row]) == frame:
            return row
        return None

    def joint(self, key: str) -> np.ndarray:
        """(F, 3) mm: the centre of joint ``key`` (``thumb.tip``) over the session."""
        return self.joint_centres[:, self.joint_keys.index(key)]

    def fingertip_distance(self, a: Finger = Finger.THUMB, b: Finger = Finger.INDEX) -> np.ndarray:
        """(F,) mm: distance between the fingertip centres of ``a`` and ``b`` (thesis 6.3.1)."""
        tip_a = self.joint(joint_key(a.value, FINGERTIP))
        tip_b = self.joint(joint_key(b.value, FINGERTIP))
        return np.linalg.norm(tip_a - tip_b, axis=1)


def _angles_function() -> AnglesFunction | str:
    try:
        module = importlib.import_module(ANGLES_MODULE)
    except ModuleNotFoundError as exc:
        if exc.name is not None and ANGLES_MODULE.startswith(exc.name):
            return f"joint angles need {ANGLES_MODULE}.{ANGLES_FUNCTION}, which is not in this build"
        raise
    function = getattr(module, ANGLES_FUNCTION, None)
    if function is None:
        return f"{ANGLES_MODULE} has no {ANGLES_FUNCTION}(); joint angles are not in this build"
    return function


def load_trajectories(
    session: Session,
    *,
    progress: Callable[[int, int], None] | None = None,
    angles: AnglesFunction | None = None,
) -> SessionTrajectories:
    """Read every output file of ``session`` once.

    A missing output file is an unprocessed frame set; an unreadable one is listed in
    ``unreadable`` with the reader's message (the other frame sets still load).

    Args:
        progress: called with (done, total) after each frame set.
        angles: the joint-angle function (default: :data:`ANGLES_MODULE`'s, if present).
    """
    frames = np.array(session.frame_set_indices(), dtype=np.int64)  # (F,)
    count = len(frames)
    centres = np.full((count, len(JOINT_KEYS), 3), np.nan)
    processed = np.zeros(count, dtype=bool)
    unreadable: dict[int, str] = {}
    column = {key: i for i, key in enumerate(JOINT_KEYS)}
    angle_function: AnglesFunction | str = angles if angles is not None else _angles_function()
    angle_values: dict[str, np.ndarray] = {}
    for row, frame in enumerate(frames.tolist()):
        try:
            config = session.read_output(frame)
        except HandleError as exc:
            unreadable[frame] = str(exc)
            config = None
        if config is not None:
            processed[row] = True
            for joint in config.joint_centres:
                centres[row, column[joint_key(joint.finger, joint.name)]] = joint.position
            if not isinstance(angle_function, str):
                try:
                    values = angle_function(config)
                except HandleError:
                    values = {}
                for label, value in values.items():
                    series = angle_values.setdefault(label, np.full(count, np.nan))
                    series[row] = value
        if progress is not None:
            progress(row + 1, count)
    return SessionTrajectories(
        frames=frames,
        processed=processed,
        joint_centres=centres,
        unreadable=unreadable,
        angles=angle_values,
        angles_note=angle_function if isinstance(angle_function, str) else None,
    )


def session_frame_rate(session: Session) -> float | None:
    """Frames per second from the reference camera's timestamps (median interval), or None."""
    frames = session.frames.get(2) or next(iter(session.frames.values()), None)
    if frames is None or len(frames.frames) < 2:
        return None
    intervals = np.diff([f.timestamp for f in frames.frames])
    intervals = intervals[intervals > 0]
    if len(intervals) == 0:
        return None
    return float(1.0 / np.median(intervals))


def frame_set_times(session: Session, frames: np.ndarray | None = None) -> np.ndarray:
    """(F,) seconds from the first frame set to each of ``frames`` (default: every frame set).

    A frame set's time is its reference camera's timestamp, else the first camera's
    that has it (as :attr:`FrameSet.timestamp`); NaN where no camera gives one.
    """
    frames = np.asarray(session.frame_set_indices() if frames is None else frames, dtype=np.int64)
    times = np.full(len(frames), np.nan)
    for camera in (2, 1, 3):
        records = session.frames.get(camera)
        if records is None or not records.frames:
            continue
        indices = np.fromiter((r.index for r in records.frames), dtype=np.int64, count=len(records.frames))
        stamps = np.fromiter(
            (r.timestamp for r in records.frames), dtype=np.float64, count=len(records.frames)
        )
        rows = np.minimum(np.searchsorted(indices, frames), len(indices) - 1)
        found = (indices[rows] == frames) & np.isnan(times)
        times[found] = stamps[rows[found]]
    finite = np.isfinite(times)
    if not finite.any():
        return np.zeros(len(frames))
    return times - float(times[finite][0])
