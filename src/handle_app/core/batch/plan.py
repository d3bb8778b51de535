"""What a batch will do with each session: process it, skip it as up to date, or leave it."""

from __future__ import annotations

import os
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

from handle_app.core.errors import HandleError
from handle_app.core.session import Session
from handle_app.core.session.calibration_index import FILE_NAME as CALIBRATION_FILE
from handle_app.core.session.output import output_file_name
from handle_app.core.session.root import FILE_NAME as ROOT_FILE


class PlanStep(StrEnum):
    """What the batch does with one session."""

    PROCESS = "process"  # no results yet, or stale ones and --overwrite, or --redo
    UP_TO_DATE = "up-to-date"  # complete results newer than every input: skipped (a resumed batch)
    EXISTS = "exists"  # stale or partial results and no --overwrite: left alone
    UNREADABLE = "unreadable"  # the session cannot be opened: reported, not processed


@dataclass(frozen=True)
class PlannedSession:
    """One session of a batch.

    Attributes:
        path: the session folder, absolute (workers on other machines read it by this path).
        step: what the batch does with it.
        frame_sets: how many frame sets it has (0 where it cannot be read).
        message: why it is skipped, left or unreadable (empty for :attr:`PlanStep.PROCESS`).
    """

    path: Path
    step: PlanStep
    frame_sets: int = 0
    message: str = ""


def session_inputs(session: Session) -> list[Path]:
    """The files a session's results are computed from: root.xml, the calibration files,
    every camera's data.xml (a change to any of them makes the results stale)."""
    index = session.calibration.index
    names = [ROOT_FILE, CALIBRATION_FILE, index.hand_dimensions_file, index.color_thresholds_file]
    names += [pair.file for pair in index.stereo_pairs]
    names += [camera.data for camera in session.description.cameras]
    return [session.path / name for name in names]


def results_are_current(session: Session, indices: list[int]) -> bool:
    """``output/`` holds a result for every one of ``indices``, each written after the
    last change to any of the session's inputs (as ``make`` decides what to rebuild)."""
    output = session.output_folder
    if not output.is_dir() or output.is_symlink():
        return False
    try:
        with os.scandir(output) as entries:
            written = {entry.name: entry.stat().st_mtime_ns for entry in entries}
        inputs_changed = max(path.stat().st_mtime_ns for path in session_inputs(session) if path.exists())
    except (OSError, ValueError):
        return False
    times = [written.get(output_file_name(i)) for i in indices]
    return all(t is not None and t >= inputs_changed for t in times)


def has_any_results(session: Session) -> bool:
    """``output/`` exists and is not empty."""
    output = session.output_folder
    if not output.is_dir():
        return False
    with os.scandir(output) as entries:
        return any(True for _ in entries)


def plan_session(path: Path, *, overwrite: bool, redo: bool) -> tuple[PlannedSession, Session | None]:
    """Open the session at ``path`` and decide what to do with it.

    Complete results newer than every input are up to date (a stopped batch resumes by
    skipping them) unless ``redo``; stale or partial results are processed again only
    with ``overwrite`` or ``redo`` (a run replaces them only when it completes).
    """
    path = Path(os.path.abspath(path))
    try:
        session = Session.open(path)
    except HandleError as error:
        return PlannedSession(path, PlanStep.UNREADABLE, message=str(error)), None
    indices = session.frame_set_indices()
    if not indices:
        message = "no frame sets (the cameras' data.xml list none)"
        return PlannedSession(path, PlanStep.UNREADABLE, message=message), None
    count = len(indices)
    if not redo and results_are_current(session, indices):
        message = "results are complete and newer than the session's files; pass --redo to process it again"
        return PlannedSession(path, PlanStep.UP_TO_DATE, count, message), session
    if has_any_results(session) and not (overwrite or redo):
        message = "output/ holds stale or partial results; pass --overwrite to replace them"
        return PlannedSession(path, PlanStep.EXISTS, count, message), session
    return PlannedSession(path, PlanStep.PROCESS, count), session
