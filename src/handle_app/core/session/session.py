"""The session: one recorded hand-motion sequence on disk, read and checked as a whole.

``Session.open(path)`` reads every file of the contract (``../shared/session-format.md``)
and raises :class:`SessionFormatError` for anything that makes the session unusable.
``Session.check()`` then lists what is usable but imperfect (frame counts that differ
between cameras, missing image files), for the user to see before processing.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from handle_app.core.errors import SessionError, SessionExistsError, SessionFormatError
from handle_app.core.session.calibration_index import read_calibration_index
from handle_app.core.session.calibration_set import CalibrationSet
from handle_app.core.session.frames import CameraFrames, FrameRecord, read_camera_frames, write_camera_frames
from handle_app.core.session.image_census import CameraImages, ImageCensus, take_census
from handle_app.core.session.lock import LOCK_FILE
from handle_app.core.session.output import (
    OUTPUT_FOLDER,
    HandConfiguration,
    output_file_name,
    write_hand_configuration,
)
from handle_app.core.session.output_folder import (
    OLD_PREFIX,
    PARTIAL_PREFIX,
    LeftoverPlan,
    input_digests,
    leftovers,
    read_manifest,
)
from handle_app.core.session.output_reader import read_output_quickly
from handle_app.core.session.paths import check_inside_session, is_inside
from handle_app.core.session.root import (
    CAMERA_IDS,
    CameraDescription,
    SessionDescription,
    read_session_description,
    write_session_description,
)
from handle_app.core.session.root import FILE_NAME as ROOT_FILE
from handle_app.core.severity import Severity

BUNDLED_FOLDERS = ("sessions_sample", "calibration_data")
"""Folders of a source checkout holding the bundled samples (the demo and the tests use them)."""
PAIR_CAMERAS = {1: (1, 2), 2: (2, 3)}
INTRINSICS_MISMATCH_PX = 5.0
MAX_LISTED = 10


@dataclass(frozen=True)
class SessionIssue:
    """Something usable but imperfect about a session, for the user to see."""

    severity: Severity
    file: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}: {self.message}"


def _image_of_frame(index: int, problem: str) -> str:
    """``image of frame 3 is missing``, ``image of frame 3: truncated JPEG (...)``."""
    problem = problem.removeprefix("image file ").removeprefix("image ")
    return f"image of frame {index}{' ' if problem.startswith('is ') else ': '}{problem}"


@dataclass(frozen=True)
class StaleResults:
    """Results made with other inputs than the session's now.

    Attributes:
        frames: the frame sets concerned, ascending.
        changed_files: the input files that changed (``p1_stereo.xml``, ...).
    """

    frames: list[int]
    changed_files: list[str]


@dataclass(frozen=True)
class FrameSet:
    """Frame set ``index``: each camera's frame, or None where that camera has none."""

    index: int
    frames: dict[int, FrameRecord | None]

    @property
    def complete(self) -> bool:
        """Every camera has a frame in this set."""
        return all(f is not None for f in self.frames.values())

    @property
    def timestamp(self) -> float | None:
        """The reference camera's time, else the first camera's that has one."""
        ordered = [self.frames.get(2), *(self.frames.get(c) for c in CAMERA_IDS)]
        for frame in ordered:
            if frame is not None:
                return frame.timestamp
        return None


@dataclass
class Session:
    """A session folder, with every file read.

    Attributes:
        path: the session folder.
        description: root.xml.
        calibration: calibration.xml and the files it names.
        frames: camera id -> its data.xml.
    """

    path: Path
    description: SessionDescription
    calibration: CalibrationSet
    frames: dict[int, CameraFrames] = field(default_factory=dict)

    # opening -----------------------------------------------------------------
    @classmethod
    def open(cls, path: str | Path) -> Session:
        """Read and check the session at ``path``.

        Raises:
            SessionFormatError: a file is missing, malformed or inconsistent; the
                message names the file and element.
        """
        path = Path(path)
        if not path.is_dir():
            raise SessionError(f"{path}: no such session folder")
        if not (path / ROOT_FILE).exists():
            raise SessionFormatError(
                ROOT_FILE, f"is missing: {path} is not a handle-app session folder (no root.xml)"
            )
        check_inside_session(path, ROOT_FILE, named_by="the session")
        description = read_session_description(path / ROOT_FILE)
        index_file = description.calibration_file
        check_inside_session(path, index_file, named_by=ROOT_FILE)
        if not (path / index_file).exists():
            raise SessionFormatError(index_file, "file is missing (named by root.xml); restore it")
        for name in read_calibration_index(path / index_file, index_file, named_by=ROOT_FILE).files():
            check_inside_session(path, name, named_by=index_file)
        calibration = CalibrationSet.load(path, index_file=index_file, named_by=ROOT_FILE)
        session = cls(path=path, description=description, calibration=calibration)
        session._check_calibration_against_cameras()
        for camera in description.cameras:
            folder = check_inside_session(path, camera.folder, named_by=ROOT_FILE)
            if not folder.is_dir():
                raise SessionFormatError(
                    camera.folder, f"folder of camera {camera.id} is missing (named by root.xml)"
                )
            data = check_inside_session(path, camera.data, named_by=ROOT_FILE)
            frames = read_camera_frames(data, camera.data, named_by=ROOT_FILE)
            if frames.camera != camera.id:
                raise SessionFormatError(
                    camera.data, f'says camera="{frames.camera}" but root.xml gives it to camera {camera.id}'
                )
            session.frames[camera.id] = frames
        return session

    def _check_calibration_against_cameras(self) -> None:
        for pair_id, (left, right) in PAIR_CAMERAS.items():
            stereo = self.calibration.stereo[pair_id]
            file = self.calibration.index.pair(pair_id).file
            for camera_id in (left, right):
                camera = self.description.camera(camera_id)
                if stereo.image_size != (camera.width, camera.height):
                    raise SessionFormatError(
                        file,
                        f"calibrated for {stereo.image_size[0]}x{stereo.image_size[1]} images but "
                        f"camera {camera_id} records {camera.width}x{camera.height}; recalibrate the pair",
                    )

    # creating ----------------------------------------------------------------
    @staticmethod
    def check_new_folder(path: str | Path) -> None:
        """Refuse a folder for a new session that exists and is not empty (what
        :meth:`create` checks; a command calls it before any work).

        Raises:
            SessionExistsError: ``path`` exists and is not an empty folder.
        """
        path = Path(path)
        if path.exists() and (not path.is_dir() or any(path.iterdir())):
            raise SessionExistsError(
                f"{path}: already exists and is not empty; choose a new folder (nothing was overwritten)"
            )

    @classmethod
    def create(
        cls,
        path: str | Path,
        calibration: CalibrationSet,
        *,
        name: str | None = None,
        description: str = "",
        cameras: list[CameraDescription] | None = None,
        created: datetime | None = None,
    ) -> Session:
        """Make a new session folder with its files and camera folders.

        Raises:
            SessionExistsError: ``path`` exists and is not an empty folder; nothing
                is touched.
        """
        path = Path(path)
        cls.check_new_folder(path)
        cameras = cameras or [CameraDescription.default(c) for c in CAMERA_IDS]
        if sorted(c.id for c in cameras) != list(CAMERA_IDS):
            raise SessionError("a session needs cameras 1, 2 and 3 exactly once each")
        session_description = SessionDescription(
            name=name or path.name,
            cameras=sorted(cameras, key=lambda c: c.id),
            created=created or datetime.now(UTC),
            description=description,
        )
        path.mkdir(parents=True, exist_ok=True)
        session = cls(path=path, description=session_description, calibration=calibration)
        session._check_calibration_against_cameras()
        calibration.save(path, index_file=session_description.calibration_file)
        for camera in session_description.cameras:
            (path / camera.folder).mkdir(parents=True, exist_ok=True)
            session.frames[camera.id] = CameraFrames(camera=camera.id)
            write_camera_frames(path / camera.data, session.frames[camera.id])
        write_session_description(path / ROOT_FILE, session_description)
        return session

    def save(self) -> None:
        """Write root.xml, the calibration files and every data.xml (each atomically)."""
        self.calibration.save(self.path, index_file=self.description.calibration_file)
        for camera in self.description.cameras:
            write_camera_frames(self.path / camera.data, self.frames[camera.id])
        write_session_description(self.path / ROOT_FILE, self.description)

    # frames --------------------------------------------------------------------
    def camera_folder(self, camera_id: int) -> Path:
        """The image folder of camera ``camera_id``."""
        return self.path / self.description.camera(camera_id).folder

    def image_path(self, camera_id: int, frame: FrameRecord) -> Path:
        """Where the image of ``frame`` of camera ``camera_id`` lies."""
        return self.camera_folder(camera_id) / frame.file

    def image_label(self, camera_id: int, frame: FrameRecord) -> str:
        """``cam_2/000002.jpg``: the image's name relative to the session, for messages."""
        return f"{self.description.camera(camera_id).folder}/{frame.file}"

    def frame_set_indices(self) -> list[int]:
        """Every frame-set index that at least one camera has, ascending."""
        indices: set[int] = set()
        for frames in self.frames.values():
            indices.update(frames.indices())
        return sorted(indices)

    def frame_sets(self) -> Iterator[FrameSet]:
        """The frame sets in index order."""
        by_camera = {c: f.by_index() for c, f in self.frames.items()}
        for index in self.frame_set_indices():
            yield FrameSet(index, {c: by_camera[c].get(index) for c in CAMERA_IDS})

    def frame_set(self, index: int) -> FrameSet:
        """Frame set ``index`` (a binary search per camera).

        Raises:
            KeyError: no camera has frame ``index``.
        """
        found = {c: self.frames[c].record(index) for c in CAMERA_IDS}
        if all(f is None for f in found.values()):
            raise KeyError(index)
        return FrameSet(index, found)

    # output ----------------------------------------------------------------------
    @property
    def output_folder(self) -> Path:
        """``SESSION/output``."""
        return self.path / OUTPUT_FOLDER

    def output_path(self, index: int) -> Path:
        """``SESSION/output/NNNNNN.xml`` of frame set ``index``."""
        return self.output_folder / output_file_name(index)

    def read_output(self, index: int) -> HandConfiguration | None:
        """The processed configuration of frame set ``index``, or None if not processed."""
        if self.output_folder.is_symlink():
            raise SessionFormatError(
                OUTPUT_FOLDER, "is a symbolic link; results are read only from the session"
            )
        path = self.output_path(index)
        if not path.exists():
            return None
        return read_output_quickly(path)

    def write_output(self, config: HandConfiguration) -> Path:
        """Write ``config`` (which must name its frame) to the output folder atomically."""
        if config.frame is None:
            raise SessionError("a hand configuration written to a session must name its frame set")
        self.output_folder.mkdir(exist_ok=True)
        path = self.output_path(config.frame)
        write_hand_configuration(path, config)
        return path

    def input_files(self) -> list[str]:
        """The files processing reads besides the images: calibration.xml and what it names."""
        return self.calibration.files(index_file=self.description.calibration_file)

    def input_digests(self) -> dict[str, str]:
        """SHA-256 of each of :meth:`input_files` as they are on disk now."""
        return input_digests(self.path, self.input_files())

    def stale_results(self) -> StaleResults | None:
        """The processed frame sets made with other calibration, thresholds or hand
        dimensions than the session's now, or None where every result is current (or
        there is no manifest to tell)."""
        manifest = read_manifest(self.output_folder) if self.output_folder.is_dir() else None
        if manifest is None:
            return None
        digests = self.input_digests()
        frames = manifest.stale_frames(digests)
        return StaleResults(frames, manifest.changed_files(digests)) if frames else None

    @property
    def is_bundled_sample(self) -> bool:
        """The session is one of the samples that come with handle-app (``sessions_sample/``
        of the source checkout): a save into it changes the demo and the tests."""
        checkout = Path(__file__).resolve().parents[4]
        return any(is_inside(checkout / folder, self.path) for folder in BUNDLED_FOLDERS)

    def is_own_file(self, path: Path) -> bool:
        """``path`` is one of the session's files or folders (root.xml, the calibration
        files, a camera's folder or data.xml, output/): a file a user's export must not
        replace."""
        target = os.path.realpath(path)
        owned = [ROOT_FILE, *self.input_files(), OUTPUT_FOLDER, LOCK_FILE]
        for camera in self.description.cameras:
            owned += [camera.folder, camera.data]
        for name in owned:
            real = os.path.realpath(self.path / name)
            if target == real or target.startswith(real.rstrip(os.sep) + os.sep):
                return True
        return os.path.basename(target).startswith((PARTIAL_PREFIX, OLD_PREFIX)) or any(
            part.startswith((PARTIAL_PREFIX, OLD_PREFIX)) for part in Path(target).parts
        )

    # checks ---------------------------------------------------------------------
    def _missing_images(self, camera_id: int, frames: CameraFrames) -> list[FrameRecord]:
        """The frames of ``camera_id`` whose image file is missing (one listing of the folder)."""
        folder = self.camera_folder(camera_id)
        try:
            with os.scandir(folder) as entries:
                files = {entry.name for entry in entries if entry.is_file()}
        except OSError:
            files = set()
        return [
            f
            for f in frames.frames
            if f.file not in files and ("/" not in f.file or not self.image_path(camera_id, f).is_file())
        ]

    def check(
        self, *, images: bool = True, headers: bool = True, censuses: dict[int, ImageCensus] | None = None
    ) -> list[SessionIssue]:
        """What is usable but imperfect: differing frame counts, incomplete sets, images
        that are missing or not usable, results made with another calibration, what a
        killed run left behind.

        Args:
            images: look at the image files at all.
            headers: open each image's JPEG header (:meth:`image_census`, two small reads
                per file: about a second for 10,000 frame sets) and name the empty,
                truncated, non-JPEG, greyscale and wrong-size ones; without it only
                missing images are found (one listing per camera folder), as a window
                that opens large sessions at once wants.
            censuses: camera id -> its :meth:`image_census`, made already (not made again).
        """
        issues: list[SessionIssue] = []
        counts = {c: len(f.frames) for c, f in self.frames.items()}
        if len(set(counts.values())) > 1:
            listing = ", ".join(f"camera {c}: {n}" for c, n in sorted(counts.items()))
            issues.append(
                SessionIssue(
                    Severity.WARNING,
                    ROOT_FILE,
                    f"cameras have different frame counts ({listing}); incomplete frame sets are "
                    "processed with the cameras they have",
                )
            )
        for camera_id, frames in sorted(self.frames.items()):
            label = self.description.camera(camera_id).data
            if not frames.frames:
                issues.append(SessionIssue(Severity.WARNING, label, "lists no frames"))
            if images and headers:
                census = censuses[camera_id] if censuses is not None else self.image_census(camera_id)
                issues += self._listed(camera_id, census.unusable, "not usable")
            elif images:
                missing = self._missing_images(camera_id, frames)
                issues += self._listed(camera_id, [(f, "image file is missing") for f in missing], "missing")
        k_right = self.calibration.stereo[1].K_right
        k_left = self.calibration.stereo[2].K_left
        if float(np.max(np.abs(k_right - k_left))) > INTRINSICS_MISMATCH_PX:
            issues.append(
                SessionIssue(
                    Severity.WARNING,
                    self.calibration.index.pair(2).file,
                    "camera 2's intrinsics differ by more than "
                    f"{INTRINSICS_MISMATCH_PX:g} px between the two pairs; check the calibration",
                )
            )
        issues += self._output_issues()
        return issues

    def image_census(self, camera_id: int) -> ImageCensus:
        """What camera ``camera_id``'s images are: each one's JPEG header, read cheaply or
        remembered from the last census where the file is the same
        (:mod:`~handle_app.core.session.image_census`; a bundled sample keeps no memory)."""
        camera = self.description.camera(camera_id)
        images = CameraImages(
            camera=camera_id,
            session=self.path,
            folder=self.camera_folder(camera_id),
            folder_label=camera.folder,
            frames=self.frames[camera_id].frames,
            width=camera.width,
            height=camera.height,
        )
        return take_census(images, remember=not self.is_bundled_sample)

    def _listed(
        self, camera_id: int, unusable: list[tuple[FrameRecord, str]], what: str
    ) -> list[SessionIssue]:
        """One issue per image in ``unusable`` (the first few), one for how many more."""
        data = self.description.camera(camera_id).data
        issues = [
            SessionIssue(
                Severity.ERROR,
                self.image_label(camera_id, frame),
                f"{_image_of_frame(frame.index, problem)} (listed in {data}); that frame set will be "
                "processed without it",
            )
            for frame, problem in unusable[:MAX_LISTED]
        ]
        if len(unusable) > MAX_LISTED:
            issues.append(
                SessionIssue(
                    Severity.ERROR,
                    data,
                    f"{len(unusable) - MAX_LISTED} more images listed here are {what}",
                )
            )
        return issues

    def _output_issues(self) -> list[SessionIssue]:
        """Results made with other inputs, what a killed run left, an output that is no folder."""
        issues: list[SessionIssue] = []
        output = self.output_folder
        if output.is_symlink() or (output.exists() and not output.is_dir()):
            kind = "a symbolic link" if output.is_symlink() else "a file"
            issues.append(
                SessionIssue(
                    Severity.ERROR,
                    OUTPUT_FOLDER,
                    f"is {kind}, not a folder; processing refuses to write there: replace it by a folder",
                )
            )
        else:
            try:
                stale = self.stale_results()
            except SessionFormatError as error:
                issues.append(SessionIssue(Severity.WARNING, error.file, error.problem))
                stale = None
            if stale is not None:
                issues.append(
                    SessionIssue(
                        Severity.WARNING,
                        OUTPUT_FOLDER,
                        f"{len(stale.frames)} results are stale: made before "
                        f"{', '.join(stale.changed_files) or 'the inputs'} changed; process the session "
                        "again with --overwrite",
                    )
                )
        for leftover in leftovers(self.path):
            issues.append(SessionIssue(Severity.WARNING, leftover.name, LeftoverPlan.of(leftover).foretold()))
        return issues
