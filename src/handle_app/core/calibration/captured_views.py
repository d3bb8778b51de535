"""The checkerboard views captured for a calibration: listing, checking, deleting, coverage.

Views are stored in the rig layout (:mod:`~handle_app.core.calibration.view_capture`):
view ``N`` is ``DIR/pair_P/cam_C/N.jpg`` for each pair it was captured for. Here:

- :func:`list_views` and :func:`delete_view` / :func:`clear_views`: the views of a folder;
- :func:`detect_view`: which cameras see the board in a view (at capture time);
- :func:`view_errors`: each view's reprojection RMS per camera after a calibration, and
  why a dropped view was dropped;
- :func:`camera_coverage` (:func:`coverage_map`) and :func:`coverage_image`: where in a
  camera's image the board has been, as a grid of view counts (a calibration wants the
  whole image covered);
- :func:`findings`: a calibration's problems and warnings, most serious first.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.calibration.checkerboard import BoardSpec, detect_board
from handle_app.core.calibration.rig import RigCalibrationResult, pair_folders
from handle_app.core.calibration.stereo_pair import PairCalibrationResult
from handle_app.core.calibration.view_capture import view_file_name
from handle_app.core.errors import CalibrationError
from handle_app.core.session.calibration_index import PAIR_CAMERAS
from handle_app.core.severity import Severity

COVERAGE_CELLS = (8, 6)
"""The coverage grid: columns, rows over the image."""


@dataclass(frozen=True)
class CapturedView:
    """One captured view.

    Attributes:
        number: the view number (the files' stem).
        files: camera -> its image (camera 2's from pair 1 where both pairs have it).
        pairs: the pairs it was stored for.
    """

    number: int
    files: dict[int, Path]
    pairs: tuple[int, ...]


def list_views(directory: Path) -> list[CapturedView]:
    """The views stored in ``directory``, by number (an absent folder has none)."""
    found: dict[int, tuple[dict[int, Path], list[int]]] = {}
    for pair in PAIR_CAMERAS:
        for camera, folder in zip(PAIR_CAMERAS[pair], pair_folders(Path(directory), pair), strict=True):
            if not folder.is_dir():
                continue
            for path in sorted(folder.glob("*.jpg")):
                if not path.stem.isdigit():
                    continue
                files, pairs = found.setdefault(int(path.stem), ({}, []))
                files.setdefault(camera, path)
                if pair not in pairs:
                    pairs.append(pair)
    return [CapturedView(n, files, tuple(sorted(pairs))) for n, (files, pairs) in sorted(found.items())]


def delete_view(directory: Path, number: int) -> int:
    """Delete view ``number``'s images from every pair folder; how many files went.

    Raises:
        CalibrationError: a file cannot be deleted.
    """
    removed = 0
    name = view_file_name(number)
    for pair in PAIR_CAMERAS:
        for folder in pair_folders(Path(directory), pair):
            path = folder / name
            try:
                if path.is_file():
                    path.unlink()
                    removed += 1
            except OSError as error:
                raise CalibrationError(
                    f"{path}: cannot delete the view: {error.strerror or error}"
                ) from error
    return removed


def clear_views(directory: Path) -> None:
    """Delete every stored view (the ``pair_N`` folders) of ``directory``.

    Raises:
        CalibrationError: a folder cannot be deleted.
    """
    for pair in PAIR_CAMERAS:
        folder = Path(directory) / f"pair_{pair}"
        try:
            if folder.is_dir():
                shutil.rmtree(folder)
        except OSError as error:
            raise CalibrationError(f"{folder}: cannot delete the views: {error.strerror or error}") from error


@dataclass(frozen=True, eq=False)
class ViewDetection:
    """The board in each camera's image of one view.

    Attributes:
        corners: camera -> (N, 2) inner corners, or None where the board was not found.
        reasons: camera -> why not ("" where found).
        image_size: camera -> (width, height).
    """

    corners: dict[int, np.ndarray | None]
    reasons: dict[int, str]
    image_size: dict[int, tuple[int, int]] = field(default_factory=dict)

    @property
    def found(self) -> dict[int, bool]:
        """Camera -> the board was found."""
        return {c: v is not None for c, v in self.corners.items()}


def detect_view(files: Mapping[int, Path], board: BoardSpec) -> ViewDetection:
    """Look for ``board`` in each camera's image (camera -> file).

    Raises:
        CalibrationError: an image cannot be read.
    """
    corners: dict[int, np.ndarray | None] = {}
    reasons: dict[int, str] = {}
    sizes: dict[int, tuple[int, int]] = {}
    for camera, path in sorted(files.items()):
        gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if gray is None:
            raise CalibrationError(f"{path}: cannot read the captured image")
        detection = detect_board(gray, board, image=Path(path))
        corners[camera] = detection.corners if detection.found else None
        reasons[camera] = "" if detection.found else (detection.reason or "no board found")
        sizes[camera] = (gray.shape[1], gray.shape[0])
    return ViewDetection(corners, reasons, sizes)


@dataclass(frozen=True)
class ViewError:
    """What a calibration made of one view in one camera: its RMS (px), or why it was dropped."""

    rms: float | None
    dropped: str = ""


def _pair_results(
    result: PairCalibrationResult | RigCalibrationResult, pairs: Sequence[int]
) -> dict[int, PairCalibrationResult]:
    if isinstance(result, RigCalibrationResult):
        return dict(result.pairs)
    return {pairs[0]: result}


def _view_number(left_image: Path, index: int) -> int:
    """A calibrated view's number: its images' stem, else its index in the pair."""
    return int(left_image.stem) if left_image.stem.isdigit() else index


def view_errors(
    result: PairCalibrationResult | RigCalibrationResult, pairs: Sequence[int]
) -> dict[int, dict[int, ViewError]]:
    """View number -> camera -> its error in ``result`` (a pair's result is for ``pairs[0]``).

    Camera 2, in both pairs, gets the larger of its two errors.
    """
    out: dict[int, dict[int, ViewError]] = {}
    for pair, pair_result in _pair_results(result, pairs).items():
        left, right = PAIR_CAMERAS[pair]
        for view in pair_result.views:
            number = _view_number(view.left, view.index)
            cameras = out.setdefault(number, {})
            for camera, error in ((left, view.left_error), (right, view.right_error)):
                known = cameras.get(camera)
                if known is None or known.rms is None or (known.rms < error):
                    cameras[camera] = ViewError(float(error))
        for dropped in pair_result.dropped:
            number = _view_number(dropped.left, dropped.index)
            cameras = out.setdefault(number, {})
            for camera in (left, right):
                cameras[camera] = ViewError(None, dropped.reason)
    return out


def coverage_map(
    corner_sets: Iterable[np.ndarray], image_size: tuple[int, int], *, cells: tuple[int, int] = COVERAGE_CELLS
) -> np.ndarray:
    """(rows, columns) int: how many views' boards cover each cell of a camera's image.

    A board covers the cells whose centres lie inside the convex hull of its (N, 2) corners.
    """
    columns, rows = cells
    width, height = image_size
    xs = (np.arange(columns) + 0.5) * width / columns
    ys = (np.arange(rows) + 0.5) * height / rows
    centres = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2).astype(np.float32)
    counts = np.zeros(rows * columns, dtype=np.int64)
    for corners in corner_sets:
        hull = cv2.convexHull(np.asarray(corners, dtype=np.float32).reshape(-1, 1, 2))
        inside = [cv2.pointPolygonTest(hull, (float(x), float(y)), False) >= 0 for x, y in centres]
        counts += np.array(inside, dtype=np.int64)
    return counts.reshape(rows, columns)


@dataclass(frozen=True, eq=False)
class CameraCoverage:
    """Where the board has been in one camera's image.

    Attributes:
        grid: (rows, columns) how many views' boards cover each cell (:func:`coverage_map`).
        views: how many views saw the board in this camera.
    """

    grid: np.ndarray
    views: int

    @property
    def share(self) -> float:
        """The share of cells some view covers."""
        return coverage_share(self.grid)


def camera_coverage(
    detections: Iterable[ViewDetection], camera: int, *, cells: tuple[int, int] = COVERAGE_CELLS
) -> CameraCoverage | None:
    """The coverage of ``camera``'s image by the boards ``detections`` found in it (its image
    size from the first view that has one); None where no view saw the board there."""
    seen = list(detections)
    boards = [c for d in seen if (c := d.corners.get(camera)) is not None]
    sizes = [d.image_size[camera] for d in seen if camera in d.image_size]
    if not boards or not sizes:
        return None
    return CameraCoverage(coverage_map(boards, sizes[0], cells=cells), len(boards))


def coverage_share(coverage: np.ndarray) -> float:
    """The share of cells some view covers."""
    return float(np.count_nonzero(coverage)) / max(1, coverage.size)


def coverage_image(coverage: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(H, W, 3) uint8 BGR of ``size`` (width, height): uncovered cells dark red, covered ones green,
    brighter the more views cover them, a grid between cells."""
    width, height = size
    rows, columns = coverage.shape
    top = max(1, int(coverage.max()))
    cell = np.zeros((rows, columns, 3), dtype=np.uint8)
    covered = coverage > 0
    level = 90 + (165 * np.minimum(coverage, top) / top).astype(np.int64)
    cell[covered] = np.stack([np.zeros_like(level), level, np.zeros_like(level)], axis=-1)[covered]
    cell[~covered] = (30, 30, 110)
    out = cv2.resize(cell, (width, height), interpolation=cv2.INTER_NEAREST)
    for k in range(1, columns):
        out[:, k * width // columns] = (40, 40, 40)
    for k in range(1, rows):
        out[k * height // rows, :] = (40, 40, 40)
    return out


@dataclass(frozen=True)
class Finding:
    """One problem (an error: the calibration is not written) or warning of a calibration."""

    severity: Severity
    text: str


def findings(result: PairCalibrationResult | RigCalibrationResult) -> list[Finding]:
    """The result's problems, then its warnings (each pair's named), duplicates once."""
    pairs = list(result.pairs.values()) if isinstance(result, RigCalibrationResult) else [result]
    problems: list[str] = []
    warnings: list[str] = []
    for pair in pairs:
        problems += [f"{pair.label}: {p}" for p in pair.problems]
        warnings += [f"{pair.label}: {w}" for w in pair.warnings]
    if isinstance(result, RigCalibrationResult):
        problems += [f"rig: {p}" for p in result.problems]
        warnings += [f"rig: {w}" for w in result.warnings]
    out = [Finding(Severity.ERROR, t) for t in dict.fromkeys(problems)]
    return out + [Finding(Severity.WARNING, t) for t in dict.fromkeys(warnings)]
