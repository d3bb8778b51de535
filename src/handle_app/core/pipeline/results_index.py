"""The results index: a processed session's outputs as columns, for opening and export.

``output/NNNNNN.xml`` stays the contract; ``output/.results-index.npz`` is a cache of
what the viewer's plots, ``check`` and every export need of every output file
(outcome, timestamp, joint centres, joint angles, fingertip distances, problem
counts; for the exports also the labelled markers, the base frame and each bone's DH
flexion axis), one row per file. Processing writes it as it writes the files (:class:`ResultsIndexBuilder`);
every reader validates it against the files (each file's size and modification
time, one ``scandir`` of ``output/``) and re-reads only the files that changed,
appeared or have no row (:func:`refresh_results_index`), then writes it back. A
missing, unreadable or older-format index is rebuilt from the files.

Opening a 108,000-frame-set session's index takes a fraction of a second where
parsing every file takes minutes (``benchmarks/bench_open.py``). The viewer and
``check`` load only the columns they show (:data:`VIEW_COLUMNS`); an index that is up to
date is returned as loaded, without copying.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handle_app.core.errors import HandleError
from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_MARKERS
from handle_app.core.hand.angles import angles_and_distances
from handle_app.core.hand.dh import FrameKind, frame_specs
from handle_app.core.hand.kinematics import HandKinematics, hand_kinematics
from handle_app.core.hand.limits import JOINT_DOFS
from handle_app.core.pipeline.outcome import FrameOutcome, outcome_of
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.output import WrittenConfiguration, output_file_name
from handle_app.core.session.output_reader import read_output_quickly
from handle_app.core.session.trajectories import JOINT_KEYS, SessionTrajectories

INDEX_FILE = ".results-index.npz"
FORMAT_VERSION = 2
"""2: the export columns (markers, base frames, bone axes) added; an index of another
version is rebuilt from the files."""
ANGLE_LABELS: tuple[str, ...] = tuple(d.label for d in JOINT_DOFS)
"""Every joint angle of the 26-DOF model (:attr:`Dof.label`), the angle columns."""
DISTANCE_LABELS: tuple[str, ...] = tuple(f"thumb.tip-{f.value}.tip" for f in FINGERS[1:])
MARKER_KEYS: tuple[str, ...] = (
    *(f"{WRIST}.{m}" for m in WRIST_MARKERS),
    *(f"{finger.value}.{joint}" for finger in FINGERS for joint in finger.marker_joints),
)
"""``finger.joint`` of the glove's 23 markers: the wrist fixture's three, then each finger's."""
BONE_KEYS: tuple[str, ...] = tuple(
    f"{finger.value}.{joint}" for finger in FINGERS for joint in finger.marker_joints
)
"""One bone per finger joint centre and tip: the bone that *ends* there (``index.mcp`` is
the index metacarpal, RU -> MCP; ``index.tip`` the distal phalanx)."""
OUTCOMES: tuple[FrameOutcome, ...] = tuple(FrameOutcome)
UNREADABLE = -1
"""The outcome code of a file that could not be read."""
OUTPUT_DIGITS = len(output_file_name(0)) - len(".xml")

RefreshProgress = Callable[[int, int, "ResultsIndex"], None]
"""Called with (files read, files to read, the index so far) while stale files are read."""


@dataclass(frozen=True)
class FileStamp:
    """What identifies one version of a file: its size and modification time."""

    size: int
    mtime_ns: int

    @classmethod
    def of(cls, path: Path) -> FileStamp:
        """The stamp of the file at ``path``."""
        return cls.of_status(path.stat())

    @classmethod
    def of_status(cls, status: os.stat_result) -> FileStamp:
        """The stamp of a file of status ``status`` (``os.stat``, ``os.fstat``)."""
        return cls(status.st_size, status.st_mtime_ns)


@dataclass(frozen=True, eq=False)
class OutputStamps:
    """The stamps of a folder's ``NNNNNN.xml`` files: (N,) arrays, ascending frame set."""

    frames: np.ndarray
    sizes: np.ndarray
    mtimes_ns: np.ndarray

    def __len__(self) -> int:
        return len(self.frames)

    def stamp(self, row: int) -> FileStamp:
        """The stamp of the file of ``row``."""
        return FileStamp(int(self.sizes[row]), int(self.mtimes_ns[row]))


def output_stamps(folder: Path) -> OutputStamps:
    """The stamps of every ``NNNNNN.xml`` in ``folder`` (none without a folder): one listing,
    one ``stat`` per file."""
    frames: list[int] = []
    sizes: list[int] = []
    mtimes: list[int] = []
    try:
        entries = os.scandir(folder)
    except (FileNotFoundError, NotADirectoryError):
        entries = None
    if entries is not None:
        with entries:
            for entry in entries:
                name = entry.name
                digits = name[:-4]
                if not (name.endswith(".xml") and digits.isdigit() and digits.isascii()):
                    continue
                frame = int(digits)
                if len(digits) != OUTPUT_DIGITS and output_file_name(frame) != name:
                    continue
                try:
                    stat = entry.stat()
                except OSError:
                    continue
                frames.append(frame)
                sizes.append(stat.st_size)
                mtimes.append(stat.st_mtime_ns)
    order = np.argsort(np.array(frames, dtype=np.int64), kind="stable")
    return OutputStamps(
        np.array(frames, dtype=np.int64)[order],
        np.array(sizes, dtype=np.int64)[order],
        np.array(mtimes, dtype=np.int64)[order],
    )


@dataclass(eq=False)
class ResultsIndex:
    """One row per output file, ascending frame set; NaN where a value was not reconstructed.

    Attributes:
        frames: (N,) frame-set index of each row.
        sizes, mtimes_ns: (N,) the file's stamp when its row was made.
        outcomes: (N,) int8 position in :data:`OUTCOMES`, :data:`UNREADABLE` for a file
            that could not be read (``unreadable`` says why).
        model_complete: (N,) bool.
        timestamps: (N,) Unix seconds the file gives (NaN where it gives none).
        joint_centres: (N, J, 3) mm, reference frame, J = :data:`JOINT_KEYS`.
        angles: (N, A) degrees, A = :data:`ANGLE_LABELS`.
        distances: (N, D) mm, D = :data:`DISTANCE_LABELS`.
        problem_counts: (N,) ``<problem>`` entries of the file.
        markers: (N, M, 3) mm, reference frame, M = :data:`MARKER_KEYS`.
        base_frames: (N, 4, 4) the base frame's ``base2ref`` (NaN without a base frame).
        bone_axes: (N, B, 3) unit DH flexion axis each bone of :data:`BONE_KEYS` turns
            about (:func:`bone_axes_of`), reference frame.
        kinematics_failed: (N,) bool: the file's DH chains could not be followed (no
            angles, no bone axes; a reader that needs them reads the file, which says why).
        unreadable: frame set -> the reader's message.

    The last four are the *export columns*: None in an index loaded without them
    (:meth:`load` with ``exports=False``), which then cannot be saved.
    """

    frames: np.ndarray
    sizes: np.ndarray
    mtimes_ns: np.ndarray
    outcomes: np.ndarray
    model_complete: np.ndarray
    timestamps: np.ndarray
    joint_centres: np.ndarray
    angles: np.ndarray
    distances: np.ndarray
    problem_counts: np.ndarray
    markers: np.ndarray | None = None
    base_frames: np.ndarray | None = None
    bone_axes: np.ndarray | None = None
    kinematics_failed: np.ndarray | None = None
    unreadable: dict[int, str] = field(default_factory=dict)

    @classmethod
    def empty(cls, rows: int = 0) -> ResultsIndex:
        """``rows`` rows of nothing (unreadable, NaN): filled by :meth:`set_row`."""
        return cls(
            frames=np.full(rows, -1, dtype=np.int64),
            sizes=np.full(rows, -1, dtype=np.int64),
            mtimes_ns=np.full(rows, -1, dtype=np.int64),
            outcomes=np.full(rows, UNREADABLE, dtype=np.int8),
            model_complete=np.zeros(rows, dtype=bool),
            timestamps=np.full(rows, np.nan),
            joint_centres=np.full((rows, len(JOINT_KEYS), 3), np.nan),
            angles=np.full((rows, len(ANGLE_LABELS)), np.nan),
            distances=np.full((rows, len(DISTANCE_LABELS)), np.nan),
            problem_counts=np.zeros(rows, dtype=np.int32),
            markers=np.full((rows, len(MARKER_KEYS), 3), np.nan),
            base_frames=np.full((rows, 4, 4), np.nan),
            bone_axes=np.full((rows, len(BONE_KEYS), 3), np.nan),
            kinematics_failed=np.zeros(rows, dtype=bool),
        )

    def __len__(self) -> int:
        return len(self.frames)

    @property
    def has_export_columns(self) -> bool:
        """The export columns are loaded (class doc)."""
        return all(getattr(self, name) is not None for name in EXPORT_COLUMNS)

    def _columns(self) -> tuple[str, ...]:
        """The names of the columns this index holds."""
        return VIEW_COLUMNS + EXPORT_COLUMNS if self.has_export_columns else VIEW_COLUMNS

    @property
    def readable(self) -> np.ndarray:
        """(N,) bool: the row's file was read."""
        return self.outcomes != UNREADABLE

    @property
    def pending(self) -> np.ndarray:
        """(N,) bool: the row's file has not been read yet (an index returned early)."""
        unreadable = np.isin(
            self.frames, np.fromiter(self.unreadable, dtype=np.int64, count=len(self.unreadable))
        )
        return ~self.readable & ~unreadable

    def row(self, frame: int) -> int | None:
        """The row of frame set ``frame``, or None where it has no output file."""
        row = int(np.searchsorted(self.frames, frame))
        return row if row < len(self.frames) and int(self.frames[row]) == frame else None

    def outcome(self, row: int) -> FrameOutcome | None:
        """How the row's frame set ended; None where its file could not be read."""
        code = int(self.outcomes[row])
        return None if code == UNREADABLE else OUTCOMES[code]

    def stamp(self, row: int) -> FileStamp:
        """The file stamp the row was made from."""
        return FileStamp(int(self.sizes[row]), int(self.mtimes_ns[row]))

    def counts(self) -> dict[FrameOutcome, int]:
        """Rows per outcome (unreadable rows are not counted)."""
        return {o: int(np.count_nonzero(self.outcomes == i)) for i, o in enumerate(OUTCOMES)}

    def set_row(self, row: int, frame: int, stamp: FileStamp, config: HandConfiguration) -> None:
        """Fill ``row`` with frame set ``frame``'s configuration, read from a file of ``stamp``.

        Raises:
            ValueError: the index was loaded without its export columns.
        """
        if not self.has_export_columns:
            raise ValueError("a results index loaded without its export columns cannot take new rows")
        self.frames[row] = frame
        self.sizes[row], self.mtimes_ns[row] = stamp.size, stamp.mtime_ns
        self.outcomes[row] = OUTCOMES.index(outcome_of(config))
        self.model_complete[row] = config.model_complete
        self.timestamps[row] = np.nan if config.timestamp is None else config.timestamp
        self.joint_centres[row] = np.nan
        if config.joint_centres:  # one assignment of all (a few microseconds each)
            columns = [_JOINT_COLUMN[f"{j.finger}.{j.name}"] for j in config.joint_centres]
            self.joint_centres[row, columns] = [j.position for j in config.joint_centres]
        angles: dict[str, float] = {}
        distances: dict[str, float] = {}
        kinematics, failed = _kinematics_of(config)
        if kinematics is not None:
            with contextlib.suppress(HandleError):  # a joint the angles cannot follow
                angles, distances = angles_and_distances(config, kinematics)
        self.angles[row] = [angles.get(label, np.nan) for label in ANGLE_LABELS]
        self.distances[row] = [distances.get(label, np.nan) for label in DISTANCE_LABELS]
        self.problem_counts[row] = len(config.problems)
        self.unreadable.pop(frame, None)
        assert self.markers is not None and self.base_frames is not None  # has_export_columns
        assert self.bone_axes is not None and self.kinematics_failed is not None
        self.markers[row] = np.nan
        glove = [  # the glove's markers only (what the exports write)
            (column, marker.position)
            for marker in config.markers
            if (column := _MARKER_COLUMN.get(f"{marker.finger}.{marker.name}")) is not None
        ]
        if glove:
            self.markers[row, [c for c, _ in glove]] = [p for _, p in glove]
        self.base_frames[row] = np.nan if config.base_frame is None else config.base_frame.base2ref
        self.bone_axes[row] = np.nan if kinematics is None else bone_axes_of(kinematics)
        self.kinematics_failed[row] = failed

    def set_unreadable(self, row: int, frame: int, stamp: FileStamp, message: str) -> None:
        """Mark ``row`` as frame set ``frame``'s file that could not be read, and why."""
        self.copy_row(row, ResultsIndex.empty(1), 0)
        self.frames[row] = frame
        self.sizes[row], self.mtimes_ns[row] = stamp.size, stamp.mtime_ns
        self.unreadable[frame] = message

    def copy_row(self, row: int, source: ResultsIndex, source_row: int) -> None:
        """Make ``row`` a copy of ``source``'s ``source_row``."""
        for name in self._columns():
            getattr(self, name)[row] = _column(source, name)[source_row]
        frame = int(source.frames[source_row])
        if frame in source.unreadable:
            self.unreadable[frame] = source.unreadable[frame]

    def copy_rows(self, rows: np.ndarray, source: ResultsIndex, source_rows: np.ndarray) -> None:
        """Make ``rows`` copies of ``source``'s ``source_rows`` (arrays of row numbers)."""
        for name in self._columns():
            getattr(self, name)[rows] = _column(source, name)[source_rows]
        copied = set(source.frames[source_rows].tolist())
        self.unreadable.update({f: m for f, m in source.unreadable.items() if f in copied})

    def select(self, rows: np.ndarray) -> ResultsIndex:
        """A new index of ``rows`` (a bool mask or row numbers) of this one."""
        picked = ResultsIndex(**{name: getattr(self, name)[rows].copy() for name in self._columns()})
        picked.unreadable = {
            int(f): self.unreadable[int(f)] for f in picked.frames if int(f) in self.unreadable
        }
        return picked

    # storage -------------------------------------------------------------------------
    def save(self, folder: Path) -> Path:
        """Write the index to ``folder/.results-index.npz`` (atomically; a cache, not fsynced).

        Raises:
            ValueError: the index was loaded without its export columns.
        """
        if not self.has_export_columns:
            raise ValueError("a results index loaded without its export columns cannot be saved")
        buffer = io.BytesIO()
        unreadable = sorted(self.unreadable.items())
        np.savez(
            buffer,
            version=np.array(FORMAT_VERSION),
            angle_labels=np.array(ANGLE_LABELS),
            distance_labels=np.array(DISTANCE_LABELS),
            joint_keys=np.array(JOINT_KEYS),
            marker_keys=np.array(MARKER_KEYS),
            bone_keys=np.array(BONE_KEYS),
            outcome_names=np.array([o.value for o in OUTCOMES]),
            unreadable_frames=np.array([f for f, _ in unreadable], dtype=np.int64),
            unreadable_messages=np.array([m for _, m in unreadable], dtype=np.str_),
            **{name: getattr(self, name) for name in VIEW_COLUMNS + EXPORT_COLUMNS},
        )
        path = Path(folder) / INDEX_FILE
        handle, temporary = tempfile.mkstemp(prefix=".results-index-", suffix=".tmp", dir=folder)
        try:
            with os.fdopen(handle, "wb") as file:
                file.write(buffer.getbuffer())
            os.chmod(temporary, 0o644)  # as the files it indexes, not mkstemp's 0600
            os.replace(temporary, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(temporary)
            raise
        return path

    @classmethod
    def load(cls, folder: Path, *, exports: bool = True) -> ResultsIndex | None:
        """The index in ``folder``, or None where there is none or it is unusable (then rebuild).

        Without ``exports`` the export columns are not read (they are None; class doc).
        """
        path = Path(folder) / INDEX_FILE
        columns = VIEW_COLUMNS + EXPORT_COLUMNS if exports else VIEW_COLUMNS
        try:
            with path.open("rb") as file, np.load(file, allow_pickle=False) as data:
                if (
                    int(data["version"]) != FORMAT_VERSION
                    or tuple(data["angle_labels"].tolist()) != ANGLE_LABELS
                    or tuple(data["distance_labels"].tolist()) != DISTANCE_LABELS
                    or tuple(data["joint_keys"].tolist()) != JOINT_KEYS
                    or tuple(data["marker_keys"].tolist()) != MARKER_KEYS
                    or tuple(data["bone_keys"].tolist()) != BONE_KEYS
                    or tuple(data["outcome_names"].tolist()) != tuple(o.value for o in OUTCOMES)
                ):
                    return None
                index = cls(**{name: data[name] for name in columns})
                messages = data["unreadable_messages"].tolist()
                index.unreadable = dict(zip(data["unreadable_frames"].tolist(), messages, strict=True))
        except (
            OSError,
            ValueError,
            KeyError,
            TypeError,
            EOFError,
            zipfile.BadZipFile,
        ):  # torn, foreign: rebuild
            return None
        rows = len(index.frames)
        if any(len(getattr(index, name)) != rows for name in columns) or np.any(np.diff(index.frames) <= 0):
            return None
        return index


VIEW_COLUMNS: tuple[str, ...] = (
    "frames",
    "sizes",
    "mtimes_ns",
    "outcomes",
    "model_complete",
    "timestamps",
    "joint_centres",
    "angles",
    "distances",
    "problem_counts",
)
"""The columns the viewer and ``check`` read (and the stamps)."""
EXPORT_COLUMNS: tuple[str, ...] = ("markers", "base_frames", "bone_axes", "kinematics_failed")
"""The columns only the exports read (:class:`ResultsIndex`)."""
_JOINT_COLUMN = {key: i for i, key in enumerate(JOINT_KEYS)}
_MARKER_COLUMN = {key: i for i, key in enumerate(MARKER_KEYS)}


def _column(index: ResultsIndex, name: str) -> np.ndarray:
    column = getattr(index, name)
    if column is None:
        raise ValueError(f"the results index was loaded without its {name!r} column")
    return column


def _kinematics_of(config: HandConfiguration) -> tuple[HandKinematics | None, bool]:
    """``config``'s forward kinematics (None without a base frame or wrist chain), and
    whether its DH chains could not be followed (then None too)."""
    if config.base_frame is None or not config.wrist_chain:
        return None, False
    try:
        return hand_kinematics(config.base_frame, config.wrist_chain, config.chains), False
    except HandleError:
        return None, True


def bone_axes_of(kinematics: HandKinematics) -> np.ndarray:
    """(B, 3) each bone's DH flexion axis, B = :data:`BONE_KEYS` (NaN where the chain
    does not reach the bone), reference frame.

    The axis of the bone ending at a chain's ``k``-th centre is the Z axis of the DH frame
    before the frame that reaches it (thesis eq. 4.7: that frame turns about it).
    """
    axes = np.full((len(BONE_KEYS), 3), np.nan)
    if kinematics.frame1 is None:
        return axes
    row = 0
    for finger in FINGERS:
        poses = kinematics.poses.get(finger, [])
        for i, spec in enumerate(frame_specs(finger)):
            if spec.kind is FrameKind.REACH and i < len(poses):
                before = kinematics.frame1 if i == 0 else poses[i - 1]
                axes[row + spec.target] = before[:3, 2]
        row += len(finger.marker_joints)
    return axes


class ResultsIndexBuilder:
    """Rows made while processing writes the files: no file is read back.

    :meth:`add` after each file is written; :meth:`commit` once the files are in
    ``output/``. Rows are kept in arrays (a few kB per frame set), not the
    configurations.
    """

    def __init__(self, capacity: int = 1024) -> None:
        self._index = ResultsIndex.empty(capacity)
        self._count = 0

    def __len__(self) -> int:
        return self._count

    def add(self, written: WrittenConfiguration, status: os.stat_result) -> None:
        """The row of the configuration ``written`` (which names its frame set), just
        written to a file of ``status`` (its ``os.stat``).

        The row holds what the file says (``written.read_back``: its numbers rounded as
        written), not the unrounded values in memory, and no file is read.
        """
        read_back = written.read_back
        if read_back.frame is None:
            raise ValueError("a configuration in the results index must name its frame set")
        if self._count == len(self._index):
            grown = ResultsIndex.empty(2 * len(self._index))
            for name in VIEW_COLUMNS + EXPORT_COLUMNS:
                getattr(grown, name)[: self._count] = getattr(self._index, name)
            self._index = grown
        self._index.set_row(self._count, read_back.frame, FileStamp.of_status(status), read_back)
        self._count += 1

    def build(self) -> ResultsIndex:
        """The rows added, as an index (ascending frame set)."""
        frames = self._index.frames[: self._count]
        return self._index.select(np.argsort(frames, kind="stable"))

    def commit(self, session: Session) -> ResultsIndex:
        """Write ``session``'s index: these rows, and the old index's or the files' for other files."""
        return refresh_results_index(session, known=self.build())


def refresh_results_index(
    session: Session,
    *,
    known: ResultsIndex | None = None,
    progress: RefreshProgress | None = None,
    stop_requested: Callable[[], bool] | None = None,
    write: bool = True,
) -> ResultsIndex:
    """The index of ``session``'s output files as they are now.

    Rows come from ``known`` (rows just made), then the index on disk, wherever the
    file's stamp still matches; every other file is read. The result is written back
    when anything changed (``write``; a folder that cannot be written keeps its old
    index: it is a cache). An index on disk whose every row is current (and no
    ``known``) is returned as loaded, without its export columns (:meth:`ResultsIndex.load`).

    Args:
        progress: called every few files read with the index so far (rows not read
            yet are unreadable without a message in ``unreadable``).
        stop_requested: polled between files; when true the index so far is returned
            (not written).
    """
    folder = session.output_folder
    stamps = output_stamps(folder)
    frames, sizes, mtimes = stamps.frames, stamps.sizes, stamps.mtimes_ns
    on_disk = ResultsIndex.load(folder, exports=False)
    if on_disk is not None and known is None and _is_current(on_disk, stamps):
        return on_disk
    if on_disk is not None:
        on_disk = ResultsIndex.load(folder)  # rows are copied: all of them
    index = ResultsIndex.empty(len(frames))
    index.frames[:] = frames  # rows not read yet: unreadable without a message (pending)
    assigned = np.zeros(len(frames), dtype=bool)
    changed = on_disk is None or len(on_disk) != len(index)
    for source in (s for s in (known, on_disk) if s is not None and len(s)):
        rows = np.minimum(np.searchsorted(source.frames, frames), len(source) - 1)
        match = (
            ~assigned
            & (source.frames[rows] == frames)
            & (source.sizes[rows] == sizes)
            & (source.mtimes_ns[rows] == mtimes)
        )
        index.copy_rows(np.flatnonzero(match), source, rows[match])
        assigned |= match
        changed = changed or (source is not on_disk and bool(match.any()))
    stale = [(int(row), int(frames[row])) for row in np.flatnonzero(~assigned)]
    changed = changed or bool(stale)
    _read_rows(session, index, stale, stamps, progress=progress, stop_requested=stop_requested)
    if stop_requested is not None and stop_requested():
        return index
    if write and changed and folder.is_dir():
        with contextlib.suppress(OSError):
            index.save(folder)
    return index


def _is_current(index: ResultsIndex, stamps: OutputStamps) -> bool:
    """Every row of ``index`` is that of the file of ``stamps`` at its place, and no file lacks one."""
    return (
        len(index) == len(stamps)
        and bool(np.array_equal(index.frames, stamps.frames))
        and bool(np.array_equal(index.sizes, stamps.sizes))
        and bool(np.array_equal(index.mtimes_ns, stamps.mtimes_ns))
    )


def _read_rows(
    session: Session,
    index: ResultsIndex,
    rows: Iterable[tuple[int, int]],
    stamps: OutputStamps,
    *,
    progress: RefreshProgress | None,
    stop_requested: Callable[[], bool] | None,
) -> None:
    todo = list(rows)
    for done, (row, frame) in enumerate(todo, start=1):
        if stop_requested is not None and stop_requested():
            return
        _read_row(index, row, frame, session.output_path(frame), stamps.stamp(row))
        if progress is not None and (done % PROGRESS_EVERY == 0 or done == len(todo)):
            progress(done, len(todo), index)


def _read_row(index: ResultsIndex, row: int, frame: int, path: Path, stamp: FileStamp) -> None:
    try:
        config = read_output_quickly(path)  # labelled output/NNNNNN.xml in its errors
    except HandleError as error:
        index.set_unreadable(row, frame, stamp, str(error))
    else:
        index.set_row(row, frame, stamp, config)


PROGRESS_EVERY = 200
"""Files read between two progress reports."""


def session_trajectories(index: ResultsIndex, frames: np.ndarray) -> SessionTrajectories:
    """The trajectories over the session's (F,) ``frames`` from ``index`` (no file is read).

    A frame set without a row, or whose row is unreadable (or not read yet), is not processed.
    """
    frames = np.asarray(frames, dtype=np.int64)
    rows = np.searchsorted(index.frames, frames)
    rows = np.minimum(rows, max(len(index) - 1, 0))
    present = (index.frames[rows] == frames) if len(index) else np.zeros(len(frames), dtype=bool)
    processed = present & index.readable[rows] if len(index) else present
    centres = np.full((len(frames), len(JOINT_KEYS), 3), np.nan)
    centres[processed] = index.joint_centres[rows[processed]]
    angles: dict[str, np.ndarray] = {}
    if np.any(processed):
        for column, label in enumerate(ANGLE_LABELS):
            series = np.full(len(frames), np.nan)
            series[processed] = index.angles[rows[processed], column]
            angles[label] = series
    in_session = set(frames.tolist())
    unreadable = {f: m for f, m in index.unreadable.items() if f in in_session}
    return SessionTrajectories(
        frames=frames, processed=processed, joint_centres=centres, unreadable=unreadable, angles=angles
    )
