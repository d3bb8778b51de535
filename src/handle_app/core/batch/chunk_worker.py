"""The image and stereo stages of a batch, as they run in a worker process.

A batch's workers serve many sessions, so a chunk task names its session (a path every
worker can read: on a cluster, a shared file system) and the worker sets the session's
stages up on first use, keeping the few most recent. Tasks carry file names and
settings, never pixels; results carry the merged points, as in a single run.
"""

from __future__ import annotations

import os
import socket
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import cv2

from handle_app.core.errors import BatchError, HandleError
from handle_app.core.imaging.segmentation import ImagingParameters
from handle_app.core.memory import reuse_freed_memory
from handle_app.core.pipeline.image_stage import FrameStage, FrameStageResult, ImageTask
from handle_app.core.session.calibration_set import CalibrationSet
from handle_app.core.stereo.parameters import StereoParameters

STAGES_KEPT = 4
"""Sessions whose stages a worker keeps set up (a batch works on a few at a time)."""


@dataclass(frozen=True)
class ChunkTask:
    """Frame sets of one session for one worker call.

    Attributes:
        session: the session folder, as every worker sees it.
        imaging: the image stage's settings (the same for the whole batch).
        stereo: the stereo stage's settings (likewise).
        tasks: the frame sets, in frame order.
    """

    session: str
    imaging: ImagingParameters
    stereo: StereoParameters
    tasks: list[ImageTask]


_STAGES: OrderedDict[tuple[str, ImagingParameters, StereoParameters], FrameStage] = OrderedDict()


def worker_name() -> str:
    """This worker as a person finds it: host and process id (or the Dask worker's address)."""
    try:
        from distributed import get_worker  # noqa: PLC0415  (only on a Dask worker)

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()} (pid {os.getpid()})"


def init_batch_worker() -> None:
    """Worker initializer: one OpenCV thread per process, freed image buffers reused."""
    cv2.setNumThreads(1)
    reuse_freed_memory()


def check_session_visible(session: str) -> None:
    """Refuse a session folder this worker cannot see.

    Raises:
        BatchError: ``session`` is no folder here; the message names it and the worker.
    """
    if not os.path.isdir(session):
        raise BatchError(
            f"worker {worker_name()} cannot see session {session}: no such folder there; "
            "every worker must reach the sessions by the same path (a shared file system)"
        )


def stage_for(session: str, imaging: ImagingParameters, stereo: StereoParameters) -> FrameStage:
    """The session's stages, set up from its calibration on first use.

    Raises:
        BatchError: this worker cannot read the session's calibration; the message
            names the session and the worker.
    """
    key = (session, imaging, stereo)
    stage = _STAGES.get(key)
    if stage is not None:
        _STAGES.move_to_end(key)
        return stage
    path = Path(session)
    check_session_visible(session)
    try:
        calibration = CalibrationSet.load(path)
    except HandleError as error:
        raise BatchError(f"worker {worker_name()} cannot read session {session}: {error}") from error
    try:
        stage = FrameStage.create(calibration, imaging, stereo=stereo)
    except HandleError as error:
        raise BatchError(f"session {session}: {error}") from error
    _STAGES[key] = stage
    while len(_STAGES) > STAGES_KEPT:
        _STAGES.popitem(last=False)
    return stage


def run_chunk(chunk: ChunkTask) -> list[FrameStageResult]:
    """The image and stereo stages of every frame set of ``chunk``, in order.

    An image the worker cannot read is a problem of its frame set (as in a single run);
    a session folder it cannot see at all is a :class:`BatchError`.
    """
    stage = stage_for(chunk.session, chunk.imaging, chunk.stereo)
    if chunk.tasks and chunk.tasks[0].images:
        first_image = next(iter(chunk.tasks[0].images.values()))[0]
        if not os.path.isdir(os.path.dirname(first_image)):
            raise BatchError(
                f"worker {worker_name()} cannot see the images of session {chunk.session} "
                f"({os.path.dirname(first_image)} is missing there); share the sessions by the same path"
            )
    return [stage.run(task) for task in chunk.tasks]
