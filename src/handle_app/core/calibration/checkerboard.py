"""Checkerboard views: the board, the image folders, corner detection with sub-pixel refinement.

The board is given by its inner-corner count (columns x rows, OpenCV's ``patternSize``)
and its square side in mm. Its object points lie in the board frame: origin at the
first inner corner, X along a row of ``columns`` corners, Y along a column, Z = 0,
listed row by row (OpenCV's corner order).

Detection uses OpenCV's classic detector (``findChessboardCorners``) refined by
``cornerSubPix`` with a window scaled to the board's squares in the image. The
sector-based detector (``findChessboardCornersSB`` with ``CALIB_CB_ACCURACY``, sub-pixel
by construction) is the alternative (:class:`BoardDetector`), falling back to the
classic one. The classic detector is the default: on the synthetic rig its corners give
the more accurate intrinsics (focal lengths within 0.05 % against 0.3 %, principal
points within 1.5 px against 2.2 px), although the sector corners fit with a lower RMS.

Both detectors also find a smaller grid inside a larger board (an 8x5 grid on a 9x6
board), so a wrong board size could go unnoticed: a found grid whose checker pattern
goes on beyond its border squares is refused (:func:`continues_beyond`).

A view whose board is not found is a value (:class:`BoardDetection` with ``corners is
None`` and a reason), never an error: the calibration lists it.
OpenCV 4.x returns corners as (N, 1, 2), 5.x as (N, 2); both are read as (N, 2).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.errors import CalibrationError, ImageError
from handle_app.core.progress import Steps

IMAGE_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"})
"""File suffixes (lower case) taken for calibration images."""

SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-5)
SUBPIX_WINDOW_FRACTION = 0.3
"""Half-size of the ``cornerSubPix`` window as a fraction of a square's side in pixels."""
SUBPIX_WINDOW_LIMITS = (2, 11)


class BoardDetector(StrEnum):
    """Which OpenCV detector finds the corners."""

    CLASSIC = "classic"  # findChessboardCorners + cornerSubPix
    SECTOR = "sector"  # findChessboardCornersSB (CALIB_CB_ACCURACY), the classic one as fallback


@dataclass(frozen=True)
class BoardSpec:
    """A planar checkerboard.

    Attributes:
        columns, rows: inner corners per row and per column (``9 x 6`` for a board
            of 10 x 7 squares).
        square: side of one square in mm.
    """

    columns: int
    rows: int
    square: float

    def __post_init__(self) -> None:
        if self.columns < 3 or self.rows < 3:
            raise CalibrationError(
                f"board {self.columns}x{self.rows}: a board needs at least 3 x 3 inner corners"
            )
        if not (np.isfinite(self.square) and self.square > 0.0):
            raise CalibrationError(f"board square size must be a positive number of mm, is {self.square}")

    @classmethod
    def parse(cls, pattern: str, square: float) -> BoardSpec:
        """``"9x6"`` (inner corners, columns x rows) and the square side in mm."""
        match = re.fullmatch(r"\s*(\d+)\s*[xX*]\s*(\d+)\s*", pattern)
        if match is None:
            raise CalibrationError(
                f"board '{pattern}' is not COLUMNSxROWS of inner corners, e.g. 9x6 for 10 x 7 squares"
            )
        return cls(int(match.group(1)), int(match.group(2)), float(square))

    @property
    def pattern(self) -> tuple[int, int]:
        """(columns, rows), OpenCV's ``patternSize``."""
        return (self.columns, self.rows)

    @property
    def corner_count(self) -> int:
        """columns * rows."""
        return self.columns * self.rows

    @property
    def label(self) -> str:
        """``9x6, 25 mm squares``."""
        return f"{self.columns}x{self.rows}, {self.square:g} mm squares"

    def object_points(self) -> np.ndarray:
        """(columns*rows, 3) float32 inner corners in the board frame, mm, row by row."""
        j, i = np.mgrid[0 : self.rows, 0 : self.columns]
        points = np.zeros((self.corner_count, 3), np.float32)
        points[:, 0] = i.ravel() * self.square
        points[:, 1] = j.ravel() * self.square
        return points

    def symmetric_orders(self) -> list[tuple[str, np.ndarray]]:
        """Re-orderings of the corner list that map the inner-corner grid onto itself.

        A detector may start the grid at another corner than a second camera's
        detector did; these are the orders it can produce. Returns (name, (N,)
        permutation) pairs, the identity excluded: the 180 degree turn (the list
        reversed) always, and for a square grid the two quarter turns.
        """
        n = self.corner_count
        orders: list[tuple[str, np.ndarray]] = [("reversed", np.arange(n)[::-1].copy())]
        if self.columns == self.rows:
            grid = np.arange(n).reshape(self.rows, self.columns)
            orders.append(("quarter turn", np.rot90(grid, 1).ravel().copy()))
            orders.append(("three-quarter turn", np.rot90(grid, 3).ravel().copy()))
        return orders


@dataclass(frozen=True, eq=False)
class BoardDetection:
    """The board in one image.

    Attributes:
        image: the image file.
        corners: (N, 2) float32 pixel positions of the inner corners in OpenCV's
            order (pixel centres at integer coordinates), or None where not found.
        reason: why the board was not found ("" when it was).
        method: which detector found it.
    """

    image: Path
    corners: np.ndarray | None
    reason: str = ""
    method: str = ""

    @property
    def found(self) -> bool:
        """Whether the board was found."""
        return self.corners is not None

    def reordered(self, order: np.ndarray) -> BoardDetection:
        """The same detection with the corners listed in ``order`` ((N,) permutation)."""
        if self.corners is None:
            return self
        return BoardDetection(self.image, self.corners[order].copy(), self.reason, self.method)


@dataclass(frozen=True, eq=False)
class ViewFolder:
    """The board detections of one folder of images of one camera.

    Attributes:
        folder: the folder.
        image_size: (width, height) in pixels shared by every image.
        detections: one per image, in sorted file-name order.
    """

    folder: Path
    image_size: tuple[int, int]
    detections: list[BoardDetection]

    @property
    def found_count(self) -> int:
        """Images in which the board was found."""
        return sum(d.found for d in self.detections)


def list_images(folder: Path) -> list[Path]:
    """The image files of ``folder`` sorted by file name (hidden files skipped).

    Raises:
        CalibrationError: ``folder`` does not exist, is no folder, or holds no image.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise CalibrationError(f"{folder}: no such folder of calibration images")
    images = sorted(
        (p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and not p.name.startswith(".")),
        key=lambda p: p.name,
    )
    if not images:
        suffixes = " ".join(sorted(IMAGE_SUFFIXES))
        raise CalibrationError(f"{folder}: holds no images (looked for {suffixes}); nothing was calibrated")
    return images


def read_gray(path: Path) -> np.ndarray:
    """(H, W) uint8 grey image of ``path``.

    Raises:
        ImageError: the file cannot be read or decoded.
    """
    data = np.fromfile(str(path), dtype=np.uint8) if Path(path).is_file() else None
    image = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE) if data is not None and data.size else None
    if image is None:
        raise ImageError(f"{path}: cannot be read as an image; replace or remove it")
    return image


def _subpix_window(corners: np.ndarray, board: BoardSpec) -> int:
    """Half-size of the cornerSubPix window: a fraction of the smallest square side in pixels."""
    grid = corners.reshape(board.rows, board.columns, 2)
    along_rows = np.linalg.norm(np.diff(grid, axis=1), axis=-1)
    along_cols = np.linalg.norm(np.diff(grid, axis=0), axis=-1)
    side = float(min(along_rows.min(), along_cols.min()))
    low, high = SUBPIX_WINDOW_LIMITS
    return int(np.clip(round(SUBPIX_WINDOW_FRACTION * side), low, high))


def _classic(gray: np.ndarray, board: BoardSpec) -> np.ndarray | None:
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, board.pattern, flags=flags)
    if not found or corners is None:
        return None
    corners = np.asarray(corners, dtype=np.float32).reshape(-1, 2)
    if len(corners) != board.corner_count:
        return None
    window = _subpix_window(corners, board)
    refined = cv2.cornerSubPix(gray, corners.reshape(-1, 1, 2), (window, window), (-1, -1), SUBPIX_CRITERIA)
    return np.asarray(refined, dtype=np.float32).reshape(-1, 2)


def _sector(gray: np.ndarray, board: BoardSpec) -> np.ndarray | None:
    flags = cv2.CALIB_CB_ACCURACY
    found, corners = cv2.findChessboardCornersSB(gray, board.pattern, flags=flags)
    if not found or corners is None:
        return None
    corners = np.asarray(corners, dtype=np.float32).reshape(-1, 2)
    return corners if len(corners) == board.corner_count else None


def _patch_mean(gray: np.ndarray, point: np.ndarray) -> float | None:
    """Mean grey level of the 3 x 3 pixels around ``point`` (x, y); None outside the image."""
    x, y = round(float(point[0])), round(float(point[1]))
    height, width = gray.shape
    if not (1 <= x < width - 1 and 1 <= y < height - 1):
        return None
    return float(gray[y - 1 : y + 2, x - 1 : x + 2].mean())


def continues_beyond(gray: np.ndarray, corners: np.ndarray, board: BoardSpec) -> str:
    """The side on which the checker pattern goes on past the detected grid ("" if none).

    Detectors also find a smaller grid inside a larger board (an 8x5 grid on a 9x6
    board), which a wrong ``--board`` would then go unnoticed with. Beyond the board's
    border squares there must be the plain margin; where instead the squares one
    further out alternate in the checker's parity (dark beside a bright border square,
    bright beside a dark one), the grid is part of a larger board.
    """
    cols, rows = board.pattern
    grid = np.stack(np.meshgrid(np.arange(cols, dtype=np.float32), np.arange(rows, dtype=np.float32)), -1)
    H, _ = cv2.findHomography(grid.reshape(-1, 2), corners.reshape(-1, 2))
    if H is None:
        return ""
    sides = {
        "left": ([(-0.5, j + 0.5) for j in range(-1, rows)], (-1.0, 0.0)),
        "right": ([(cols - 0.5, j + 0.5) for j in range(-1, rows)], (1.0, 0.0)),
        "top": ([(i + 0.5, -0.5) for i in range(-1, cols)], (0.0, -1.0)),
        "bottom": ([(i + 0.5, rows - 0.5) for i in range(-1, cols)], (0.0, 1.0)),
    }
    for side, (border, (dx, dy)) in sides.items():
        inner = np.array(border, np.float32)
        outer = inner + np.array([dx, dy], np.float32)
        points = cv2.perspectiveTransform(np.concatenate([inner, outer]).reshape(-1, 1, 2), H).reshape(-1, 2)
        values = [_patch_mean(gray, p) for p in points]
        if any(v is None for v in values):
            continue
        v = np.array(values, np.float64).reshape(2, -1)
        border_swing = np.abs(np.diff(v[0])).mean()
        outer_swing = np.abs(np.diff(v[1])).mean()
        if border_swing < 1e-6 or outer_swing < 0.5 * border_swing:
            continue
        a, b = v[0] - v[0].mean(), v[1] - v[1].mean()
        correlation = float(np.dot(a, b) / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-9))
        if correlation < -0.8:  # one square further out: the checker's parity flips
            return side
    return ""


def detect_board(
    gray: np.ndarray,
    board: BoardSpec,
    *,
    image: Path = Path(),
    detector: BoardDetector = BoardDetector.CLASSIC,
) -> BoardDetection:
    """Find the inner corners of ``board`` in one (H, W) uint8 grey image.

    A grid that is part of a larger board (:func:`continues_beyond`) is not taken.
    """
    attempts = [("classic", _classic)]
    if detector is BoardDetector.SECTOR:
        attempts.insert(0, ("sector", _sector))
    reason = f"no {board.columns}x{board.rows} board found"
    for name, find in attempts:
        corners = find(gray, board)
        if corners is None or not np.all(np.isfinite(corners)):
            continue
        side = continues_beyond(gray, corners, board)
        if side:
            reason = (
                f"the {board.columns}x{board.rows} grid found is part of a larger board (the squares go on "
                f"past its {side} side)"
            )
            continue
        return BoardDetection(Path(image), corners, method=name)
    return BoardDetection(Path(image), None, reason=reason)


def detect_folder(
    folder: Path,
    board: BoardSpec,
    *,
    detector: BoardDetector = BoardDetector.CLASSIC,
    image_size: tuple[int, int] | None = None,
    steps: Steps | None = None,
) -> ViewFolder:
    """Detect the board in every image of ``folder`` (sorted by file name).

    Args:
        image_size: (width, height) every image must have; None: that of the first.
        steps: counts one unit per image; may stop between images.

    Raises:
        CalibrationError: no images, or images of different sizes (named).
        ImageError: an image cannot be decoded.
        CancelledError: ``steps`` was asked to stop.
    """
    folder = Path(folder)
    paths = list_images(folder)
    counted = steps or Steps()
    detections: list[BoardDetection] = []
    size = image_size
    first = None
    with counted.part(len(paths)):
        counted.begin(f"finding the board in {folder.parent.name}/{folder.name} ({len(paths)} images)")
        for path in paths:
            counted.stop_point()
            gray = read_gray(path)
            this_size = (int(gray.shape[1]), int(gray.shape[0]))
            if size is None:
                size, first = this_size, path
            elif this_size != size:
                against = f"{first.name} is" if first is not None else "the other camera's images are"
                raise CalibrationError(
                    f"{path}: image is {this_size[0]}x{this_size[1]} but {against} {size[0]}x{size[1]}; "
                    "every calibration image must have the same size (nothing was written)"
                )
            detections.append(detect_board(gray, board, image=path, detector=detector))
            counted.advance()
    assert size is not None
    return ViewFolder(folder, size, detections)
