"""Board spec, image folders and corner detection against an independently drawn board."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.calibration import checkerboard
from handle_app.core.calibration.checkerboard import (
    BoardDetector,
    BoardSpec,
    detect_board,
    detect_folder,
    list_images,
    read_gray,
)
from handle_app.core.errors import CalibrationError, ImageError

SUPERSAMPLE = 4
SHIFT = 4  # fillConvexPoly's fixed-point bits: vertices to 1/16 of a pixel
BOARD = BoardSpec(9, 6, 25.0)


def _fixed(points: np.ndarray) -> np.ndarray:
    return np.round(points * (1 << SHIFT)).astype(np.int32)


def _homography() -> np.ndarray:
    """Board mm (x, y) -> image pixels: a tilted board in a 640 x 480 image."""
    board = np.array([[-25.0, -25.0], [250.0, -25.0], [250.0, 175.0], [-25.0, 175.0]], np.float32)
    image = np.array([[140.0, 110.0], [500.0, 90.0], [530.0, 370.0], [120.0, 350.0]], np.float32)
    return cv2.getPerspectiveTransform(board, image)


def draw_board(size: tuple[int, int] = (640, 480)) -> tuple[np.ndarray, np.ndarray]:
    """A grey image of BOARD drawn by area sampling, and its (54, 2) true inner corners."""
    H = _homography()
    s = SUPERSAMPLE
    width, height = size
    canvas = np.zeros((height * s, width * s), np.uint8)
    # a pixel (u, v) of the small image covers the big pixels s*u .. s*u+s-1
    to_big = np.array([[s, 0, (s - 1) / 2], [0, s, (s - 1) / 2], [0, 0, 1]]) @ H
    margin = np.array([[-50, -50], [275, -50], [275, 200], [-50, 200]], np.float64)
    outline = cv2.perspectiveTransform(margin.reshape(-1, 1, 2), to_big).reshape(-1, 2)
    cv2.fillConvexPoly(canvas, _fixed(outline), 230, shift=SHIFT)
    sq = BOARD.square
    for j in range(-1, BOARD.rows):
        for i in range(-1, BOARD.columns):
            if (i + j) % 2 == 0:
                quad = np.array([[i, j], [i + 1, j], [i + 1, j + 1], [i, j + 1]], np.float64) * sq
                pixels = cv2.perspectiveTransform(quad.reshape(-1, 1, 2), to_big).reshape(-1, 2)
                cv2.fillConvexPoly(canvas, _fixed(pixels), 20, shift=SHIFT)
    small = cv2.resize(canvas, size, interpolation=cv2.INTER_AREA)
    truth = cv2.perspectiveTransform(BOARD.object_points()[:, :2].reshape(-1, 1, 2).astype(np.float64), H)
    return small, truth.reshape(-1, 2)


def test_parse_board() -> None:
    board = BoardSpec.parse("9x6", 25)
    assert board.pattern == (9, 6)
    assert board.corner_count == 54
    assert BoardSpec.parse(" 7 X 5 ", 20.0).pattern == (7, 5)


@pytest.mark.parametrize("text", ["9-6", "9x", "nine by six", ""])
def test_parse_board_refuses_malformed(text: str) -> None:
    with pytest.raises(CalibrationError, match="COLUMNSxROWS"):
        BoardSpec.parse(text, 25.0)


@pytest.mark.parametrize(("columns", "rows", "square"), [(2, 6, 25.0), (9, 6, 0.0), (9, 6, float("nan"))])
def test_board_refuses_impossible(columns: int, rows: int, square: float) -> None:
    with pytest.raises(CalibrationError):
        BoardSpec(columns, rows, square)


def test_object_points_row_by_row() -> None:
    points = BOARD.object_points()
    assert points.shape == (54, 3)
    np.testing.assert_allclose(points[1], (25.0, 0.0, 0.0))
    np.testing.assert_allclose(points[9], (0.0, 25.0, 0.0))
    np.testing.assert_allclose(points[-1], (200.0, 125.0, 0.0))


def test_symmetric_orders_map_the_grid_onto_itself() -> None:
    points = BOARD.object_points()
    (name, order), *rest = BOARD.symmetric_orders()
    assert name == "reversed" and not rest  # a 9 x 6 grid only has the half turn
    turned = points[order]
    centre = points.mean(axis=0)
    np.testing.assert_allclose(turned, 2 * centre - points, atol=1e-5)  # half turn about the centre
    square = BoardSpec(5, 5, 10.0)
    assert len(square.symmetric_orders()) == 3
    for _, permutation in square.symmetric_orders():
        assert sorted(permutation) == list(range(25))


@pytest.mark.parametrize("detector", list(BoardDetector))
def test_detects_drawn_board_to_sub_pixel(detector: BoardDetector) -> None:
    image, truth = draw_board()
    found = detect_board(image, BOARD, detector=detector)
    assert found.found and found.corners is not None
    corners = found.corners
    if np.linalg.norm(corners[0] - truth[0]) > np.linalg.norm(corners[0] - truth[-1]):
        corners = corners[::-1]  # the detector may start at the opposite corner
    error = np.linalg.norm(corners - truth, axis=1)
    assert error.max() < 0.3
    assert np.sqrt(np.mean(error**2)) < 0.12


def test_detection_reports_a_missing_board_as_a_value() -> None:
    blank = detect_board(np.full((480, 640), 128, np.uint8), BOARD)
    assert not blank.found and blank.corners is None and "no 9x6 board found" in blank.reason


@pytest.mark.parametrize("detector", list(BoardDetector))
@pytest.mark.parametrize("pattern", [(7, 4), (8, 5), (9, 5), (8, 6)])
def test_a_smaller_grid_inside_the_board_is_not_taken(
    pattern: tuple[int, int], detector: BoardDetector
) -> None:
    image, _ = draw_board()
    found = detect_board(image, BoardSpec(*pattern, 25.0), detector=detector)
    assert not found.found
    assert "larger board" in found.reason or "board found" in found.reason


@pytest.mark.parametrize("shape", [(54, 1, 2), (54, 2)])
def test_both_corner_array_shapes_are_read(monkeypatch: pytest.MonkeyPatch, shape: tuple[int, ...]) -> None:
    image, _ = draw_board()
    real = cv2.findChessboardCorners

    def returning_shape(
        gray: np.ndarray, pattern: tuple[int, int], flags: int = 0
    ) -> tuple[bool, np.ndarray]:
        ok, corners = real(gray, pattern, flags=flags)
        return ok, np.asarray(corners).reshape(shape)

    monkeypatch.setattr(checkerboard.cv2, "findChessboardCorners", returning_shape)
    found = detect_board(image, BOARD, detector=BoardDetector.CLASSIC)
    assert found.method == "classic"
    assert found.corners is not None and found.corners.shape == (54, 2)


def test_list_images_sorted_and_filtered(tmp_path: Path) -> None:
    for name in ("b.png", "a.jpg", ".hidden.jpg", "notes.txt", "c.JPEG"):
        (tmp_path / name).write_bytes(b"x")
    assert [p.name for p in list_images(tmp_path)] == ["a.jpg", "b.png", "c.JPEG"]


def test_folder_without_images(tmp_path: Path) -> None:
    (tmp_path / "readme.txt").write_text("no images here")
    with pytest.raises(CalibrationError, match="holds no images"):
        list_images(tmp_path)
    with pytest.raises(CalibrationError, match="no such folder"):
        list_images(tmp_path / "missing")


def test_images_of_different_sizes_are_named(tmp_path: Path) -> None:
    image, _ = draw_board()
    cv2.imwrite(str(tmp_path / "000000.png"), image)
    cv2.imwrite(str(tmp_path / "000001.png"), cv2.resize(image, (320, 240)))
    with pytest.raises(CalibrationError, match=r"000001\.png: image is 320x240 but 000000\.png is 640x480"):
        detect_folder(tmp_path, BOARD)


def test_unreadable_image(tmp_path: Path) -> None:
    (tmp_path / "000000.jpg").write_bytes(b"not a jpeg")
    with pytest.raises(ImageError, match=r"000000\.jpg: cannot be read"):
        read_gray(tmp_path / "000000.jpg")


def test_detect_folder(tmp_path: Path) -> None:
    image, _ = draw_board()
    cv2.imwrite(str(tmp_path / "000000.png"), image)
    cv2.imwrite(str(tmp_path / "000001.png"), np.full_like(image, 128))
    views = detect_folder(tmp_path, BOARD)
    assert views.image_size == (640, 480)
    assert [d.found for d in views.detections] == [True, False]
    assert views.found_count == 1
