"""The results index: a processed session's outputs as columns, for opening and export.

``output/NNNNNN.xml`` stays the contract; ``output/.results-index.npz`` is a cache of
what the viewer's plots and the CSV export need of every output file (outcome,
timestamp, joint centres, joint angles, fingertip distances, problem counts), one
row per file. Processing writes it as it writes the files (:class:`ResultsIndexBuilder`);
every reader validates it against the files (each file's size and modification
time, one ``scandir`` of ``output/``) and re-reads only the files that changed,
appeared or have no row (:func:`refresh_results_index`), then writes it back. A
missing, unreadable or older-format index is rebuilt from the files.

Opening a 108,000-frame-set session's index takes a fraction of a second where
parsing every file takes minutes (``benchmarks/bench_open.py``).
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from handle_app.core.errors import HandleError
from handle_app.core.hand.anatomy import FINGERS
from handle_app.core.hand.angles import angles_and_distances
from handle_app.core.hand.limits import JOINT_DOFS
from handle_app.core.pipeline.runner import FrameOutcome, outcome_of
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.output import as_read_back, output_file_name
from handle_app.core.session.output_reader import read_output_quickly
from handle_app.core.session.trajectories import JOINT_KEYS, SessionTrajectories

INDEX_FILE = ".results-index.npz"
FORMAT_VERSION = 1
ANGLE_LABELS: tuple[str, ...] = tuple(d.label for d in JOINT_DOFS)
"""Every joint angle of the 26-DOF model (:attr:`Dof.label`), the angle columns."""
DISTANCE_LABELS: tuple[str, ...] = tuple(f"thumb.tip-{f.value}.tip" for f in FINGERS[1:])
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
        stat = path.stat()
        return cls(stat.st_size, stat.st_mtime_ns)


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
        unreadable: frame set -> the reader's message.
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
        )

    def __len__(self) -> int:
        return len(self.frames)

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
        """Fill ``row`` with frame set ``frame``'s configuration, read from a file of ``stamp``."""
        self.frames[row] = frame
        self.sizes[row], self.mtimes_ns[row] = stamp.size, stamp.mtime_ns
        self.outcomes[row] = OUTCOMES.index(outcome_of(config))
        self.model_complete[row] = config.model_complete
        self.timestamps[row] = np.nan if config.timestamp is None else config.timestamp
        self.joint_centres[row] = np.nan
        for joint in config.joint_centres:
            self.joint_centres[row, _JOINT_COLUMN[f"{joint.finger}.{joint.name}"]] = joint.position
        angles: dict[str, float] = {}
        distances: dict[str, float] = {}
        if config.base_frame is not None:
            with contextlib.suppress(HandleError):  # chains the kinematics cannot follow
                angles, distances = angles_and_distances(config)
        self.angles[row] = [angles.get(label, np.nan) for label in ANGLE_LABELS]
        self.distances[row] = [distances.get(label, np.nan) for label in DISTANCE_LABELS]
        self.problem_counts[row] = len(config.problems)
        self.unreadable.pop(frame, None)

    def set_unreadable(self, row: int, frame: int, stamp: FileStamp, message: str) -> None:
        """Mark ``row`` as frame set ``frame``'s file that could not be read, and why."""
        self.copy_row(row, ResultsIndex.empty(1), 0)
        self.frames[row] = frame
        self.sizes[row], self.mtimes_ns[row] = stamp.size, stamp.mtime_ns
        self.unreadable[frame] = message

    def copy_row(self, row: int, source: ResultsIndex, source_row: int) -> None:
        """Make ``row`` a copy of ``source``'s ``source_row``."""
        for name in _COLUMNS:
            getattr(self, name)[row] = getattr(source, name)[source_row]
        frame = int(source.frames[source_row])
        if frame in source.unreadable:
            self.unreadable[frame] = source.unreadable[frame]

    def copy_rows(self, rows: np.ndarray, source: ResultsIndex, source_rows: np.ndarray) -> None:
        """Make ``rows`` copies of ``source``'s ``source_rows`` (arrays of row numbers)."""
        for name in _COLUMNS:
            getattr(self, name)[rows] = getattr(source, name)[source_rows]
        copied = set(source.frames[source_rows].tolist())
        self.unreadable.update({f: m for f, m in source.unreadable.items() if f in copied})

    def select(self, rows: np.ndarray) -> ResultsIndex:
        """A new index of ``rows`` (a bool mask or row numbers) of this one."""
        picked = ResultsIndex(**{name: getattr(self, name)[rows].copy() for name in _COLUMNS})
        picked.unreadable = {
            int(f): self.unreadable[int(f)] for f in picked.frames if int(f) in self.unreadable
        }
        return picked

    # storage -------------------------------------------------------------------------
    def save(self, folder: Path) -> Path:
        """Write the index to ``folder/.results-index.npz`` (atomically; a cache, not fsynced)."""
        buffer = io.BytesIO()
        unreadable = sorted(self.unreadable.items())
        np.savez(
            buffer,
            version=np.array(FORMAT_VERSION),
            angle_labels=np.array(ANGLE_LABELS),
            distance_labels=np.array(DISTANCE_LABELS),
            joint_keys=np.array(JOINT_KEYS),
            outcome_names=np.array([o.value for o in OUTCOMES]),
            unreadable_frames=np.array([f for f, _ in unreadable], dtype=np.int64),
            unreadable_messages=np.array([m for _, m in unreadable], dtype=np.str_),
            **{name: getattr(self, name) for name in _COLUMNS},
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
    def load(cls, folder: Path) -> ResultsIndex | None:
        """The index in ``folder``, or None where there is none or it is unusable (then rebuild)."""
        path = Path(folder) / INDEX_FILE
        try:
            with path.open("rb") as file, np.load(file, allow_pickle=False) as data:
                if (
                    int(data["version"]) != FORMAT_VERSION
                    or tuple(data["angle_labels"].tolist()) != ANGLE_LABELS
                    or tuple(data["distance_labels"].tolist()) != DISTANCE_LABELS
                    or tuple(data["joint_keys"].tolist()) != JOINT_KEYS
                    or tuple(data["outcome_names"].tolist()) != tuple(o.value for o in OUTCOMES)
                ):
                    return None
                index = cls(**{name: data[name] for name in _COLUMNS})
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
        if any(len(getattr(index, name)) != rows for name in _COLUMNS) or np.any(np.diff(index.frames) <= 0):
            return None
        return index


_COLUMNS: tuple[str, ...] = (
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
_JOINT_COLUMN = {key: i for i, key in enumerate(JOINT_KEYS)}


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

    def add(self, config: HandConfiguration, written: Path) -> None:
        """The row of ``config`` (which names its frame set), just written to ``written``.

        The row holds what the file says (:func:`as_read_back`: its numbers rounded as
        written), not the unrounded values in memory, and no file is read.
        """
        if config.frame is None:
            raise ValueError("a configuration in the results index must name its frame set")
        if self._count == len(self._index):
            grown = ResultsIndex.empty(2 * len(self._index))
            for name in _COLUMNS:
                getattr(grown, name)[: self._count] = getattr(self._index, name)
            self._index = grown
        # a row holds no markers: they are left out of the read-back (half its time)
        indexed = replace(config, markers=[], unassigned=[])
        self._index.set_row(self._count, config.frame, FileStamp.of(written), as_read_back(indexed))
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
    index: it is a cache).

    Args:
        progress: called every few files read with the index so far (rows not read
            yet are unreadable without a message in ``unreadable``).
        stop_requested: polled between files; when true the index so far is returned
            (not written).
    """
    folder = session.output_folder
    stamps = output_stamps(folder)
    frames, sizes, mtimes = stamps.frames, stamps.sizes, stamps.mtimes_ns
    on_disk = ResultsIndex.load(folder)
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
