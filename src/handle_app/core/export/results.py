"""A processed session's results on a uniform time grid, as every export reads them.

The output files (``output/NNNNNN.xml``) are read once, through the session
(:meth:`Session.read_output`), into arrays over *samples*: sample ``k`` is the time
``start_time + k / rate``, ``rate`` the session's frame rate from its timestamps
(:func:`~handle_app.core.session.trajectories.session_frame_rate`). Each frame set
falls on the sample nearest its timestamp; a sample no frame set falls on (a dropped
frame) holds no data. Formats with a fixed rate (C3D, TRC, BVH) need this grid; gap
filling and filtering work on it too.

Every value that was not reconstructed is NaN, never a made-up number; the
``filled`` masks say which values gap filling added (:mod:`handle_app.core.export.gaps`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handle_app.core.errors import HandleError, ProcessingError
from handle_app.core.hand.kinematics import hand_kinematics
from handle_app.core.hand.limits import JOINT_DOFS
from handle_app.core.pipeline.outcome import outcome_of
from handle_app.core.pipeline.results_index import (
    BONE_KEYS,
    MARKER_KEYS,
    OUTCOMES,
    ResultsIndex,
    bone_axes_of,
    output_stamps,
)
from handle_app.core.processes import process_pool
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.output import OUTPUT_FOLDER, output_file_name
from handle_app.core.session.output_reader import read_output_quickly
from handle_app.core.session.trajectories import JOINT_KEYS, session_frame_rate

ANGLE_LABELS: tuple[str, ...] = tuple(d.label for d in JOINT_DOFS)
"""The 23 joint angles of the model (:attr:`Dof.label`), wrist first."""

UNPROCESSED = "unprocessed"
NO_FRAME_SET = "no frame set"
PARALLEL_FROM = 400
"""Sessions with at least this many output files are read by worker processes."""
MAX_WORKERS = 2
CHUNK = 250
"""Output files per worker task."""
_MARKER_COLUMN = {key: i for i, key in enumerate(MARKER_KEYS)}
_JOINT_COLUMN = {key: i for i, key in enumerate(JOINT_KEYS)}
_ANGLE_COLUMN = {label: i for i, label in enumerate(ANGLE_LABELS)}


@dataclass(eq=False)
class SessionResults:
    """Everything the exports write, over ``n`` samples (module doc).

    Attributes:
        session_name: the session's name (root.xml).
        rate: samples per second.
        start_time: Unix seconds of sample 0.
        first_frame: 1-based frame number of sample 0 counted from the session's first
            recorded frame (C3D's first frame, TRC's OrigDataStartFrame).
        frame_sets: (n,) the frame set on each sample, -1 where none.
        timestamps: (n,) the frame set's own timestamp, Unix seconds; NaN where none.
        outcomes: (n,) ``complete``/``degraded``/``failed``/``unprocessed``/``no frame set``.
        model_complete: (n,) the output's model_complete.
        markers: (n, 23, 3) mm, reference frame, :data:`MARKER_KEYS`.
        joints: (n, 21, 3) mm, :data:`JOINT_KEYS`.
        angles: (n, 23) degrees, :data:`ANGLE_LABELS`; None where not loaded.
        root_rotation: (n, 3, 3) the base frame's axes in the reference frame; None if
            not loaded.
        bone_axes: (n, 20, 3) unit flexion axis (DH Z) each bone of :data:`BONE_KEYS`
            turns about, from the DH chains; None if not loaded.
        filled: array name (``markers``, ``joints``, ``angles``, ``bone_axes``,
            ``root_rotation``) -> (n, k) True where gap filling set the value.
        has_markers: the markers were read (an export that writes none skips them).
        problems: what is missing or could not be read, one sentence each.
    """

    session_name: str
    rate: float
    start_time: float
    first_frame: int
    frame_sets: np.ndarray
    timestamps: np.ndarray
    outcomes: list[str]
    model_complete: np.ndarray
    markers: np.ndarray
    joints: np.ndarray
    angles: np.ndarray | None = None
    root_rotation: np.ndarray | None = None
    bone_axes: np.ndarray | None = None
    filled: dict[str, np.ndarray] = field(default_factory=dict)
    has_markers: bool = True
    problems: list[str] = field(default_factory=list)

    @property
    def samples(self) -> int:
        """How many samples the grid has."""
        return len(self.frame_sets)

    @property
    def times(self) -> np.ndarray:
        """(n,) seconds from sample 0."""
        return np.arange(self.samples) / self.rate

    def filled_mask(self, name: str, width: int) -> np.ndarray:
        """(n, width) the ``filled`` mask of array ``name`` (all False where nothing was filled)."""
        mask = self.filled.get(name)
        return mask if mask is not None else np.zeros((self.samples, width), dtype=bool)


def frame_ranges(frames: list[int], *, limit: int = 8) -> str:
    """``3, 7-9, 12``: ascending frame numbers as ranges (the first ``limit``, then how many more)."""
    parts: list[str] = []
    start = previous = None
    for frame in frames:
        if previous is not None and frame == previous + 1:
            previous = frame
            continue
        if start is not None:
            parts.append(str(start) if start == previous else f"{start}-{previous}")
        start = previous = frame
    if start is not None:
        parts.append(str(start) if start == previous else f"{start}-{previous}")
    if len(parts) > limit:
        return ", ".join(parts[:limit]) + f" and {len(parts) - limit} more ranges"
    return ", ".join(parts)


def _bone_axes(config: HandConfiguration) -> np.ndarray:
    """(20, 3) each bone's DH flexion axis (:func:`~handle_app.core.pipeline.results_index.bone_axes_of`;
    NaN where the chain does not reach the bone, all NaN without one wrist frame).

    Raises:
        ProcessingError: a chain that does not follow tables 4.9-4.11.
    """
    if config.base_frame is None or len(config.wrist_chain) != 1:
        return np.full((len(BONE_KEYS), 3), np.nan)
    return bone_axes_of(hand_kinematics(config.base_frame, config.wrist_chain, config.chains))


@dataclass(eq=False)
class _Rows:
    """What a run of output files gave, for samples ``slots`` (the arrays of :class:`SessionResults`)."""

    slots: np.ndarray
    outcomes: list[str]
    complete: np.ndarray
    markers: np.ndarray
    joints: np.ndarray
    angles: np.ndarray | None
    root: np.ndarray | None
    bone_axes: np.ndarray | None
    unprocessed: list[int]
    unreadable: list[str]


def read_rows(
    output_folder: Path,
    slots: np.ndarray,
    frame_sets: np.ndarray,
    angles: bool,
    kinematics: bool,
) -> _Rows:
    """Read the output files of ``frame_sets`` (m,), to go on samples ``slots`` (m,).

    Module-level (and given plain arguments) so that worker processes can run it.
    """
    from handle_app.core.hand.angles import joint_angles  # noqa: PLC0415  (FK only when asked)

    m = len(slots)
    rows = _Rows(
        slots=slots,
        outcomes=[UNPROCESSED] * m,
        complete=np.zeros(m, dtype=bool),
        markers=np.full((m, len(MARKER_KEYS), 3), np.nan),
        joints=np.full((m, len(JOINT_KEYS), 3), np.nan),
        angles=np.full((m, len(ANGLE_LABELS)), np.nan) if angles else None,
        root=np.full((m, 3, 3), np.nan) if kinematics else None,
        bone_axes=np.full((m, len(BONE_KEYS), 3), np.nan) if kinematics else None,
        unprocessed=[],
        unreadable=[],
    )
    for row, index in enumerate(frame_sets.tolist()):
        path = output_folder / output_file_name(index)
        try:
            config = read_output_quickly(path) if path.exists() else None
        except HandleError as error:
            rows.unreadable.append(str(error))
            config = None
        if config is None:
            rows.unprocessed.append(index)
            continue
        rows.outcomes[row] = outcome_of(config).value
        rows.complete[row] = config.model_complete
        for point in config.markers:
            column = _MARKER_COLUMN.get(f"{point.finger}.{point.name}")
            if column is not None:  # the glove's markers only (as the results index keeps them)
                rows.markers[row, column] = point.position
        for point in config.joint_centres:
            rows.joints[row, _JOINT_COLUMN[f"{point.finger}.{point.name}"]] = point.position
        try:
            if rows.angles is not None:
                for label, value in joint_angles(config).items():
                    rows.angles[row, _ANGLE_COLUMN[label]] = value
            if rows.root is not None and rows.bone_axes is not None and config.base_frame is not None:
                rows.root[row] = config.base_frame.base2ref[:3, :3]
                rows.bone_axes[row] = _bone_axes(config)
        except HandleError as error:
            rows.unreadable.append(f"{OUTPUT_FOLDER}/{path.name}: {error}")
    return rows


def _read_all(
    output_folder: Path,
    slots: np.ndarray,
    on_sample: np.ndarray,
    angles: bool,
    kinematics: bool,
) -> Iterator[_Rows]:
    """:func:`read_rows` over every sample of ``slots``: in worker processes for a long session."""
    workers = min(os.cpu_count() or 1, MAX_WORKERS)
    if len(slots) == 0:
        return
    if len(slots) < PARALLEL_FROM or workers < 2:
        yield read_rows(output_folder, slots, on_sample[slots], angles, kinematics)
        return
    chunks = np.array_split(slots, math.ceil(len(slots) / CHUNK))
    with process_pool(workers) as pool:
        futures = [
            pool.submit(read_rows, output_folder, chunk, on_sample[chunk], angles, kinematics)
            for chunk in chunks
        ]
        for future in futures:
            yield future.result()


def _index_rows(
    session: Session, frame_sets: np.ndarray, angles: bool, kinematics: bool
) -> tuple[ResultsIndex | None, np.ndarray]:
    """The results index and, for each of ``frame_sets`` (m,), its current row or -1.

    A row is current where the file's size and modification time are the ones it was
    made from and the file was readable; with ``angles``, also where it holds an angle
    (a row without any is read from the file, which says why: no base frame, a chain
    the kinematics cannot follow); with ``kinematics``, also where the DH chains could
    be followed (else the file says why). Every other file is read.
    """
    rows = np.full(len(frame_sets), -1, dtype=np.int64)
    index = ResultsIndex.load(session.output_folder)
    if index is None or not len(index) or not len(frame_sets):
        return index, rows
    stamps = output_stamps(session.output_folder)
    at = np.minimum(np.searchsorted(stamps.frames, frame_sets), max(len(stamps) - 1, 0))
    on_disk = (stamps.frames[at] == frame_sets) if len(stamps) else np.zeros(len(frame_sets), dtype=bool)
    found = np.minimum(np.searchsorted(index.frames, frame_sets), len(index) - 1)
    current = (
        on_disk
        & (index.frames[found] == frame_sets)
        & (index.sizes[found] == stamps.sizes[at])
        & (index.mtimes_ns[found] == stamps.mtimes_ns[at])
        & index.readable[found]
    )
    if angles:
        current &= np.isfinite(index.angles[found]).any(axis=1)
    if kinematics:
        assert index.kinematics_failed is not None  # loaded with its export columns
        current &= ~index.kinematics_failed[found]
    rows[current] = found[current]
    return index, rows


def load_results(
    session: Session,
    *,
    angles: bool = True,
    kinematics: bool = False,
    with_markers: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> SessionResults:
    """Read ``session``'s output files onto the time grid (module doc).

    Where the results index (:mod:`handle_app.core.pipeline.results_index`) has a
    current row of a file (its size and modification time those the row was made
    from), everything is taken from the row (it is what the file gives: outcome,
    markers, joint centres, angles, base frame, bone axes) and the file is not read.
    Every other file is read whole.

    Args:
        angles: compute the joint angles (:func:`handle_app.core.hand.angles.joint_angles`).
        kinematics: keep the base frames and the bones' DH axes (for BVH).
        with_markers: read the markers (without: ``markers`` is all NaN and ``has_markers`` False).
        progress: called with (done, total) after each frame set.

    Raises:
        ProcessingError: fewer than two frame sets with timestamps (no frame rate).
    """
    frame_sets = list(session.frame_sets())
    timed = [(fs.index, fs.timestamp) for fs in frame_sets if fs.timestamp is not None]
    rate = session_frame_rate(session)
    if rate is None or len(timed) < 2:
        raise ProcessingError(
            f"{session.path.name}: fewer than two frame sets with timestamps; the export needs "
            "the frame rate (check the cameras' data.xml)"
        )
    problems: list[str] = []
    untimed = [fs.index for fs in frame_sets if fs.timestamp is None]
    if untimed:
        problems.append(f"frame sets {frame_ranges(untimed)} have no timestamp and are left out")
    start = timed[0][1]
    recording_start = min(f.timestamp for frames in session.frames.values() for f in frames.frames)
    slots = [round((t - start) * rate) for _, t in timed]
    n = max(slots) + 1
    on_sample = np.full(n, -1, dtype=np.int64)
    timestamps = np.full(n, np.nan)
    collided: list[int] = []
    for (index, timestamp), slot in zip(timed, slots, strict=True):
        if on_sample[slot] >= 0:
            collided.append(index)
        else:
            on_sample[slot] = index
            timestamps[slot] = timestamp
    if collided:
        problems.append(
            f"frame sets {frame_ranges(collided)} fall on the same sample as the frame set before "
            f"them at {rate:.3f} Hz and are left out (irregular timestamps)"
        )

    markers = np.full((n, len(MARKER_KEYS), 3), np.nan)
    joints = np.full((n, len(JOINT_KEYS), 3), np.nan)
    angle_values = np.full((n, len(ANGLE_LABELS)), np.nan) if angles else None
    root = np.full((n, 3, 3), np.nan) if kinematics else None
    bone_axes = np.full((n, len(BONE_KEYS), 3), np.nan) if kinematics else None
    outcomes = [NO_FRAME_SET] * n
    complete = np.zeros(n, dtype=bool)
    unprocessed: list[int] = []
    unreadable: list[str] = []
    slots_used = np.flatnonzero(on_sample >= 0)
    results_index, index_rows = _index_rows(session, on_sample[slots_used], angles, kinematics)
    to_read = slots_used[index_rows < 0]
    done = len(slots_used) - len(to_read)
    for rows in _read_all(session.output_folder, to_read, on_sample, angles, kinematics):
        at = rows.slots
        markers[at], joints[at], complete[at] = rows.markers, rows.joints, rows.complete
        if angle_values is not None and rows.angles is not None:
            angle_values[at] = rows.angles
        if root is not None and rows.root is not None:
            root[at] = rows.root
        if bone_axes is not None and rows.bone_axes is not None:
            bone_axes[at] = rows.bone_axes
        for slot, outcome in zip(at.tolist(), rows.outcomes, strict=True):
            outcomes[slot] = outcome
        unprocessed.extend(rows.unprocessed)
        unreadable.extend(rows.unreadable)
        done += len(at)
        if progress is not None:
            progress(done, len(slots_used))
    if results_index is not None and np.any(index_rows >= 0):
        at, rows_at = slots_used[index_rows >= 0], index_rows[index_rows >= 0]
        assert results_index.markers is not None and results_index.base_frames is not None
        assert results_index.bone_axes is not None  # loaded with its export columns
        joints[at] = results_index.joint_centres[rows_at]
        complete[at] = results_index.model_complete[rows_at]
        if with_markers:
            markers[at] = results_index.markers[rows_at]
        if angle_values is not None:
            angle_values[at] = results_index.angles[rows_at]
        if root is not None and bone_axes is not None:
            root[at] = results_index.base_frames[rows_at, :3, :3]
            bone_axes[at] = results_index.bone_axes[rows_at]
        for slot, code in zip(at.tolist(), results_index.outcomes[rows_at].tolist(), strict=True):
            outcomes[slot] = OUTCOMES[code].value
    if progress is not None and not len(to_read):
        progress(len(slots_used), len(slots_used))
    if unprocessed:
        problems.append(
            f"frame sets {frame_ranges(unprocessed)} ({len(unprocessed)} of {len(timed)}) are not "
            "processed: run `handle-app process` (their values are left empty)"
        )
    problems.extend(unreadable)
    return SessionResults(
        session_name=session.description.name,
        rate=rate,
        start_time=start,
        first_frame=1 + round((start - recording_start) * rate),
        frame_sets=on_sample,
        timestamps=timestamps,
        outcomes=outcomes,
        model_complete=complete,
        markers=markers,
        joints=joints,
        angles=angle_values,
        root_rotation=root,
        bone_axes=bone_axes,
        has_markers=with_markers,
        problems=problems,
    )


def missing_summary(results: SessionResults) -> list[str]:
    """One note per marker or joint centre missing in processed frame sets (after filling).

    Occlusions are normal, so these are notes, not problems of the export.
    """
    processed = np.array([o not in (UNPROCESSED, NO_FRAME_SET) for o in results.outcomes])
    out: list[str] = []
    arrays = [("marker", MARKER_KEYS, results.markers)] if results.has_markers else []
    for what, keys, values in (*arrays, ("joint centre", JOINT_KEYS, results.joints)):
        missing = ~np.isfinite(values).all(axis=2) & processed[:, None]  # (n, k)
        for column in np.flatnonzero(missing.any(axis=0)).tolist():
            frames = results.frame_sets[missing[:, column]].tolist()
            out.append(
                f"{what} {keys[column]} is missing in {len(frames)} processed frame sets "
                f"({frame_ranges(frames)})"
            )
    return out
