"""One stereo pair from checkerboard views, checked before anything is written.

Steps (:func:`calibrate_pair`):

1. views are paired by position in the sorted file lists; a view whose board is not
   found in both images is listed as dropped, not fatal;
2. each camera's intrinsics by Zhang's method (:mod:`.camera`); views whose per-view
   reprojection error exceeds ``max_view_error`` (1 px) are dropped one by one, worst
   first, and named;
3. the corner order of the two images of every view is made to agree
   (:mod:`.corner_order`): re-listed where the board's symmetry allows, else dropped;
4. the pair's ``R, T`` (``X_right = R X_left + T``, mm) by ``stereoCalibrate`` with
   the intrinsics fixed, outlier views dropped again;
5. optionally a joint refinement of intrinsics and extrinsics (``stereoCalibrate``
   from that start); kept only when it passes every check and lowers the RMS;
6. checks: at least ``min_views`` views kept, every kept view under the error
   limit, lens models that do not fold inside the image; the baseline and the
   epipolar error are reported.

The result is a value (:class:`PairCalibrationResult`) that says whether it passed
and why not; only a passing result can be written (:func:`write_pair_calibration`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.calibration.camera import (
    TERM_CRITERIA,
    CameraCalibration,
    IntrinsicsOptions,
    calibrate_camera,
    distortion_problems,
)
from handle_app.core.calibration.checkerboard import (
    BoardDetection,
    BoardDetector,
    BoardSpec,
    ViewFolder,
    detect_folder,
    list_images,
)
from handle_app.core.calibration.corner_order import check_corner_order
from handle_app.core.errors import CalibrationError
from handle_app.core.progress import Steps
from handle_app.core.session.stereo import StereoCalibration, write_stereo

MAX_VIEW_ERROR = 1.0
"""Default per-view reprojection RMS (pixels) above which a view is dropped."""
MIN_VIEWS = 8
"""Default number of views a pair calibration must keep."""
MIN_COVERAGE = 0.35
"""Fraction of the image the board corners should cover; less gives a warning."""
LISTED_NAMES = 8
"""How many file names an error message lists before '...'."""
CALIBRATION_UNITS_PER_VIEW = 4
"""Progress units of :func:`calibrate_pair` per view: both cameras' intrinsics (2), the
stereo step (1), the joint refinement (1); the checks count one unit more."""


def pair_units(views: int) -> int:
    """Progress units of a pair calibration of ``views`` views from its two folders: the
    board detection in each image (2 per view), then :func:`calibrate_pair`."""
    return (2 + CALIBRATION_UNITS_PER_VIEW) * views + 1


@dataclass(frozen=True)
class PairOptions:
    """How a pair is calibrated and checked.

    Attributes:
        intrinsics: the camera model (k3, aspect ratio, tangential terms).
        max_view_error: pixels; views above it are dropped.
        min_views: views that must remain.
        refine: jointly refine intrinsics and extrinsics after the fixed-intrinsics step.
    """

    intrinsics: IntrinsicsOptions = field(default_factory=IntrinsicsOptions)
    max_view_error: float = MAX_VIEW_ERROR
    min_views: int = MIN_VIEWS
    refine: bool = True

    def __post_init__(self) -> None:
        if not self.max_view_error > 0.0:
            raise CalibrationError(f"the per-view error limit must be positive, is {self.max_view_error}")
        if self.min_views < 3:
            raise CalibrationError(f"at least 3 views must be kept, not {self.min_views}")


@dataclass(frozen=True)
class PairView:
    """A view kept in the calibration and its stereo reprojection RMS per image (px)."""

    index: int
    left: Path
    right: Path
    left_error: float
    right_error: float

    @property
    def error(self) -> float:
        """The larger of the two images' errors."""
        return max(self.left_error, self.right_error)


@dataclass(frozen=True)
class DroppedView:
    """A view left out, and why."""

    index: int
    left: Path
    right: Path
    reason: str


@dataclass(eq=False)
class PairCalibrationResult:
    """A pair calibration and its checks.

    Attributes:
        label: what the pair is called in messages ("pair 1", or the folders).
        board: the board used.
        image_size: (width, height).
        calibration: the pair (``rms`` set), None where none could be computed.
        views: the kept views with their errors.
        dropped: views left out, with reasons.
        reordered: messages for views whose right-image corners were re-listed.
        left, right: the single-camera calibrations (before the stereo step).
        epipolar_rms, epipolar_max: symmetric distance of corners to their epipolar
            lines (undistorted pixels) over the kept views.
        refined: whether the joint refinement was kept.
        left_corners, right_corners: (N, 2) corners of each kept view, in the order
            of :attr:`views`, the right image's re-listed where needed.
        problems: what fails the checks (empty: it may be written).
        warnings: what is worth knowing but does not fail it.
    """

    label: str
    board: BoardSpec
    image_size: tuple[int, int]
    calibration: StereoCalibration | None = None
    views: list[PairView] = field(default_factory=list)
    dropped: list[DroppedView] = field(default_factory=list)
    reordered: list[str] = field(default_factory=list)
    left: CameraCalibration | None = None
    right: CameraCalibration | None = None
    epipolar_rms: float = float("nan")
    epipolar_max: float = float("nan")
    refined: bool = False
    left_corners: list[np.ndarray] = field(default_factory=list)
    right_corners: list[np.ndarray] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when there is a calibration and it passed every check."""
        return self.calibration is not None and not self.problems

    @property
    def rms(self) -> float:
        """Stereo reprojection RMS in pixels (nan without a calibration)."""
        if self.calibration is None or self.calibration.rms is None:
            return float("nan")
        return float(self.calibration.rms)

    @property
    def baseline(self) -> float:
        """mm between the optical centres (nan without a calibration)."""
        return float("nan") if self.calibration is None else self.calibration.baseline

    def __bool__(self) -> bool:
        return self.ok

    def failure(self) -> str:
        """One line saying why the result cannot be written ("" when it can)."""
        if self.ok:
            return ""
        reasons = self.problems or ["no calibration was computed"]
        return f"{self.label}: calibration failed its checks, nothing was written: " + "; ".join(reasons)


def _names(paths: list[Path]) -> str:
    shown = ", ".join(p.name for p in paths[:LISTED_NAMES])
    return shown + (f" and {len(paths) - LISTED_NAMES} more" if len(paths) > LISTED_NAMES else "")


def _check_views(
    left: list[BoardDetection], right: list[BoardDetection], board: BoardSpec, min_views: int, label: str
) -> list[int]:
    """Indices of the views usable for calibration; CalibrationError for bad input."""
    if len(left) != len(right):
        fewer, more = ("left", "right") if len(left) < len(right) else ("right", "left")
        longer = right if len(left) < len(right) else left
        extra = [d.image for d in longer[min(len(left), len(right)) :]]
        raise CalibrationError(
            f"{label}: {len(left)} left and {len(right)} right images; images are paired by sorted file "
            f"name, so both cameras need the same number ({fewer} has fewer; {more} images without a "
            f"partner: {_names(extra)}). Nothing was written"
        )
    usable = [i for i, (a, b) in enumerate(zip(left, right, strict=True)) if a.found and b.found]
    if not any(d.found for d in left) and not any(d.found for d in right):
        larger = sum("larger board" in d.reason for d in (*left, *right))
        seen = f" (a larger board was seen in {larger} images)" if larger else ""
        raise CalibrationError(
            f"{label}: a {board.columns}x{board.rows} board was found in none of the {len(left)} "
            f"views{seen}; check --board (inner corners, columns x rows: a board of 10 x 7 squares is 9x6). "
            "Nothing was written"
        )
    if len(usable) < min_views:
        missing = [d.image for pair in zip(left, right, strict=True) for d in pair if not d.found]
        where = f"; not found in {_names(missing)}" if missing else ""
        raise CalibrationError(
            f"{label}: only {len(usable)} of {len(left)} views show the {board.columns}x{board.rows} board "
            f"in both images, at least {min_views} are needed{where}. Record more views. Nothing was written"
        )
    return usable


@dataclass(eq=False)
class _Views:
    """The working state of one pair calibration.

    Attributes:
        obj: (N, 3) board corners, board frame.
        left, right: (N, 2) corners of every view by index ((0, 2) where not found);
            the right ones re-listed where the corner order is fixed.
        image_size: (width, height).
        options: the calibration's options.
        dropped: view index -> why it was left out.
    """

    obj: np.ndarray
    left: list[np.ndarray]
    right: list[np.ndarray]
    image_size: tuple[int, int]
    options: PairOptions
    dropped: dict[int, str] = field(default_factory=dict)

    def drop_worst(self, kept: list[int], errors: np.ndarray, step: str) -> list[int] | None:
        """``kept`` without its worst view if that exceeds the limit, else None.

        Args:
            errors: (V, 2) left and right RMS of the kept views.
        """
        worst = errors.max(axis=1)
        k = int(np.argmax(worst))
        if worst[k] <= self.options.max_view_error or len(kept) <= 3:
            return None
        side = "left" if errors[k, 0] >= errors[k, 1] else "right"
        self.dropped[kept[k]] = (
            f"{side} image reprojection error {worst[k]:.2f} px above "
            f"{self.options.max_view_error:g} px ({step})"
        )
        return kept[:k] + kept[k + 1 :]


def _mono_with_outliers(
    views: _Views, kept: list[int]
) -> tuple[CameraCalibration, CameraCalibration, list[int]]:
    """Both cameras' intrinsics, dropping the worst view while it exceeds the limit."""
    intrinsics = views.options.intrinsics
    while True:
        cal_l = calibrate_camera(
            views.obj, [views.left[i] for i in kept], views.image_size, options=intrinsics
        )
        cal_r = calibrate_camera(
            views.obj, [views.right[i] for i in kept], views.image_size, options=intrinsics
        )
        fewer = views.drop_worst(
            kept, np.column_stack([cal_l.view_errors, cal_r.view_errors]), "camera calibration"
        )
        if fewer is None:
            return cal_l, cal_r, kept
        kept = fewer


@dataclass(frozen=True, eq=False)
class _Stereo:
    rms: float
    K_left: np.ndarray
    D_left: np.ndarray
    K_right: np.ndarray
    D_right: np.ndarray
    R: np.ndarray
    T: np.ndarray
    view_errors: np.ndarray  # (V, 2) left, right

    @property
    def intrinsics(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return (self.K_left, self.D_left, self.K_right, self.D_right)


def _stereo(
    views: _Views,
    kept: list[int],
    *,
    start: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    flags: int,
    extrinsic_guess: tuple[np.ndarray, np.ndarray] | None = None,
) -> _Stereo:
    K_l, D_l, K_r, D_r = (np.array(a, dtype=np.float64, copy=True) for a in start)
    R0 = np.eye(3) if extrinsic_guess is None else np.array(extrinsic_guess[0], dtype=np.float64)
    T0 = np.zeros((3, 1)) if extrinsic_guess is None else np.array(extrinsic_guess[1], dtype=np.float64)
    if extrinsic_guess is not None:
        flags |= cv2.CALIB_USE_EXTRINSIC_GUESS
    try:
        out = cv2.stereoCalibrateExtended(
            [views.obj] * len(kept),
            [np.asarray(views.left[i], np.float32) for i in kept],
            [np.asarray(views.right[i], np.float32) for i in kept],
            K_l,
            D_l.reshape(1, 5),
            K_r,
            D_r.reshape(1, 5),
            views.image_size,
            R0,
            T0.reshape(3, 1),
            flags=flags,
            criteria=TERM_CRITERIA,
        )
    except cv2.error as exc:
        raise CalibrationError(f"OpenCV could not calibrate the stereo pair: {exc.err}") from None
    # retval, K1, D1, K2, D2, R, T, E, F, rvecs, tvecs, perViewErrors
    return _Stereo(
        float(out[0]),
        np.asarray(out[1], np.float64),
        np.asarray(out[2], np.float64).ravel()[:5],
        np.asarray(out[3], np.float64),
        np.asarray(out[4], np.float64).ravel()[:5],
        np.asarray(out[5], np.float64),
        np.asarray(out[6], np.float64).ravel(),
        np.asarray(out[-1], np.float64).reshape(-1, 2),
    )


def epipolar_errors(
    calibration: StereoCalibration, left: list[np.ndarray], right: list[np.ndarray]
) -> np.ndarray:
    """(M,) symmetric epipolar distances (undistorted pixels) of all corner pairs.

    For a corner pair ``x_l, x_r`` (undistorted, in pixels of each camera's K), the
    distance of ``x_r`` to the line ``F x_l`` and of ``x_l`` to ``F^T x_r``, averaged
    (root mean square of the two).
    """
    c = calibration
    tx = np.array([[0.0, -c.T[2], c.T[1]], [c.T[2], 0.0, -c.T[0]], [-c.T[1], c.T[0], 0.0]])
    F = np.linalg.inv(c.K_right).T @ tx @ c.R @ np.linalg.inv(c.K_left)
    pts_l = np.concatenate([np.asarray(p, np.float64).reshape(-1, 2) for p in left])
    pts_r = np.concatenate([np.asarray(p, np.float64).reshape(-1, 2) for p in right])
    ul = cv2.undistortPoints(pts_l.reshape(-1, 1, 2), c.K_left, c.D_left, P=c.K_left).reshape(-1, 2)
    ur = cv2.undistortPoints(pts_r.reshape(-1, 1, 2), c.K_right, c.D_right, P=c.K_right).reshape(-1, 2)
    hl = np.column_stack([ul, np.ones(len(ul))])
    hr = np.column_stack([ur, np.ones(len(ur))])
    lines_r = hl @ F.T  # F x_l, one per row
    lines_l = hr @ F  # F^T x_r
    d_r = np.abs(np.sum(lines_r * hr, axis=1)) / np.linalg.norm(lines_r[:, :2], axis=1)
    d_l = np.abs(np.sum(lines_l * hl, axis=1)) / np.linalg.norm(lines_l[:, :2], axis=1)
    return np.sqrt((d_r * d_r + d_l * d_l) / 2.0)


def corner_coverage(corners: list[np.ndarray], image_size: tuple[int, int]) -> float:
    """Fraction of the image inside the convex hull of all (N, 2) corner arrays."""
    points = np.concatenate([np.asarray(c, np.float32).reshape(-1, 2) for c in corners])
    hull = cv2.convexHull(points)
    return float(cv2.contourArea(hull)) / float(image_size[0] * image_size[1])


def _stereo_with_outliers(
    views: _Views, kept: list[int], *, start: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
) -> tuple[_Stereo, list[int]]:
    """The pair's R, T with the intrinsics fixed, dropping the worst view while it exceeds the limit."""
    guess: tuple[np.ndarray, np.ndarray] | None = None
    while True:
        stereo = _stereo(views, kept, start=start, flags=cv2.CALIB_FIX_INTRINSIC, extrinsic_guess=guess)
        fewer = views.drop_worst(kept, stereo.view_errors, "stereo")
        if fewer is None:
            return stereo, kept
        kept, guess = fewer, (stereo.R, stereo.T)


def _fix_corner_order(
    views: _Views, kept: list[int], cal_l: CameraCalibration, cal_r: CameraCalibration, *, board: BoardSpec,
    right: list[BoardDetection], reordered: list[str],
) -> list[int]:  # fmt: skip
    """Re-list right-image corners where the board's symmetry explains a disagreement; the views kept."""
    decisions, _ = check_corner_order(
        views.obj,
        [views.right[i] for i in kept],
        board2left=cal_l.board2cam,
        board2right=cal_r.board2cam,
        K_right=cal_r.K,
        D_right=cal_r.D,
        orders=board.symmetric_orders(),
    )
    still_kept = []
    for decision in decisions:
        i = kept[decision.view]
        if not decision.keep:
            views.dropped[i] = (
                "the board's pose in the two images disagrees with the other views (not one view?)"
            )
            continue
        if decision.order is not None:
            views.right[i] = views.right[i][decision.order]
            reordered.append(
                f"view {i} ({right[i].image.name}): right-image corners listed from another start "
                f"corner, {decision.order_name} to match the left image"
            )
        still_kept.append(i)
    return still_kept


def calibrate_pair(
    left: list[BoardDetection],
    right: list[BoardDetection],
    *,
    board: BoardSpec,
    image_size: tuple[int, int],
    options: PairOptions | None = None,
    label: str = "stereo pair",
    steps: Steps | None = None,
) -> PairCalibrationResult:
    """Calibrate a stereo pair from its views' board detections (see the module docstring).

    Args:
        left, right: one detection per view and camera, paired by position.
        board: the board (object points).
        image_size: (width, height) of both cameras' images.
        steps: counts :data:`CALIBRATION_UNITS_PER_VIEW` units per view and one for the
            checks; may stop between the steps.

    Raises:
        CalibrationError: bad input that leaves nothing to calibrate: different
            numbers of left and right images, a board found in no view, fewer than
            ``min_views`` views with the board in both images.
        CancelledError: ``steps`` was asked to stop.
    """
    counted = steps or Steps()
    with counted.part(CALIBRATION_UNITS_PER_VIEW * len(left) + 1):
        return _calibrate_pair(
            left, right, board=board, image_size=image_size, options=options or PairOptions(), label=label,
            steps=counted,
        )  # fmt: skip


def _calibrate_pair(
    left: list[BoardDetection], right: list[BoardDetection], *, board: BoardSpec, image_size: tuple[int, int],
    options: PairOptions, label: str, steps: Steps,
) -> PairCalibrationResult:  # fmt: skip
    usable = _check_views(left, right, board, options.min_views, label)
    result = PairCalibrationResult(label=label, board=board, image_size=image_size)
    empty = np.zeros((0, 2), np.float32)
    views = _Views(
        obj=board.object_points(),
        left=[d.corners if d.corners is not None else empty for d in left],
        right=[d.corners if d.corners is not None else empty for d in right],
        image_size=image_size,
        options=options,
    )
    for i, (a, b) in enumerate(zip(left, right, strict=True)):
        if not (a.found and b.found):
            missing = " and ".join(side for side, d in (("left", a), ("right", b)) if not d.found)
            views.dropped[i] = f"board not found in the {missing} image"

    n = len(left)
    steps.begin(f"{label}: both cameras' intrinsics from {len(usable)} views")
    cal_l, cal_r, kept = _mono_with_outliers(views, usable)
    steps.advance(2 * n)
    result.left, result.right = cal_l, cal_r
    steps.begin(f"{label}: the pair's rotation and translation")
    kept = _fix_corner_order(views, kept, cal_l, cal_r, board=board, right=right, reordered=result.reordered)
    if len(kept) >= 3:
        stereo, kept = _stereo_with_outliers(views, kept, start=(cal_l.K, cal_l.D, cal_r.K, cal_r.D))
        steps.advance(n)
        if options.refine and len(kept) >= options.min_views:
            steps.begin(f"{label}: joint refinement")
            refined = _refine(views, kept, stereo)
            if refined is not None:
                stereo = refined
                result.refined = True
            else:
                result.warnings.append("joint refinement did not improve the result; kept fixed intrinsics")
        steps.advance(n)
        steps.begin(f"{label}: checks")
        _fill(result, views, kept, stereo, left=left, right=right)
    else:
        result.problems.append(f"only {len(kept)} views survived the checks")
    result.dropped = [
        DroppedView(i, left[i].image, right[i].image, r) for i, r in sorted(views.dropped.items())
    ]
    return result


def _refine(views: _Views, kept: list[int], stereo: _Stereo) -> _Stereo | None:
    """Joint refinement from the fixed-intrinsics result; None where it is no better."""
    options = views.options
    flags = cv2.CALIB_USE_INTRINSIC_GUESS | options.intrinsics.flags()
    try:
        refined = _stereo(
            views, kept, start=stereo.intrinsics, flags=flags, extrinsic_guess=(stereo.R, stereo.T)
        )
    except CalibrationError:
        return None
    if not np.isfinite(refined.rms) or refined.rms > stereo.rms:
        return None
    if refined.view_errors.max() > options.max_view_error:
        return None
    size = views.image_size
    if distortion_problems(refined.K_left, refined.D_left, size, "left") or distortion_problems(
        refined.K_right, refined.D_right, size, "right"
    ):
        return None
    return refined


def _fill(
    result: PairCalibrationResult,
    views: _Views,
    kept: list[int],
    stereo: _Stereo,
    *,
    left: list[BoardDetection],
    right: list[BoardDetection],
) -> None:
    """Put the calibration, kept views, epipolar error and the checks' findings into ``result``."""
    size, options = result.image_size, views.options
    u, _, vt = np.linalg.svd(stereo.R)  # re-orthonormalise (OpenCV's is good to ~1e-15 already)
    calibration = StereoCalibration(
        image_size=size,
        K_left=stereo.K_left,
        D_left=stereo.D_left,
        K_right=stereo.K_right,
        D_right=stereo.D_right,
        R=u @ vt,
        T=stereo.T,
        rms=stereo.rms,
    )
    result.calibration = calibration
    result.views = [
        PairView(i, left[i].image, right[i].image, float(e[0]), float(e[1]))
        for i, e in zip(kept, stereo.view_errors, strict=True)
    ]
    result.left_corners = [views.left[i] for i in kept]
    result.right_corners = [views.right[i] for i in kept]
    epipolar = epipolar_errors(calibration, result.left_corners, result.right_corners)
    result.epipolar_rms = float(np.sqrt(np.mean(epipolar * epipolar)))
    result.epipolar_max = float(epipolar.max())
    if not np.isfinite(stereo.rms):
        result.problems.append("the stereo RMS is not a number")
    if len(kept) < options.min_views:
        result.problems.append(
            f"only {len(kept)} views kept after dropping outliers, at least {options.min_views} are needed"
        )
    worst = max((v.error for v in result.views), default=0.0)
    if worst > options.max_view_error:
        result.problems.append(f"a kept view has a reprojection error of {worst:.2f} px")
    result.problems += distortion_problems(stereo.K_left, stereo.D_left, size, "left camera")
    result.problems += distortion_problems(stereo.K_right, stereo.D_right, size, "right camera")
    if not calibration.baseline > 0.0:
        result.problems.append("the baseline is zero")
    for side, corners in (("left", result.left_corners), ("right", result.right_corners)):
        coverage = corner_coverage(corners, size)
        if coverage < MIN_COVERAGE:
            result.warnings.append(
                f"the board covered only {coverage:.0%} of the {side} image; distortion near the border "
                "is extrapolated (record views near the image corners)"
            )


def calibrate_pair_folders(
    left_dir: Path,
    right_dir: Path,
    *,
    board: BoardSpec,
    options: PairOptions | None = None,
    detector: BoardDetector = BoardDetector.CLASSIC,
    label: str | None = None,
    steps: Steps | None = None,
) -> PairCalibrationResult:
    """Detect the board in two folders of images (paired by sorted file name) and calibrate.

    Args:
        steps: counts :func:`pair_units` of the left folder's images; may stop between
            images and between the calibration's steps.

    Raises:
        CalibrationError: a folder without images, images of different sizes, unequal
            image counts, too few views with the board (all named).
        ImageError: an image cannot be decoded.
        CancelledError: ``steps`` was asked to stop (nothing was computed).
    """
    counted = steps or Steps()
    with counted.part(pair_units(len(list_images(Path(left_dir))))):
        left = detect_folder(Path(left_dir), board, detector=detector, steps=counted)
        right = detect_folder(
            Path(right_dir), board, detector=detector, image_size=left.image_size, steps=counted
        )
        return calibrate_detected_pair(left, right, board=board, options=options, label=label, steps=counted)


def calibrate_detected_pair(
    left: ViewFolder,
    right: ViewFolder,
    *,
    board: BoardSpec,
    options: PairOptions | None = None,
    label: str | None = None,
    steps: Steps | None = None,
) -> PairCalibrationResult:
    """:func:`calibrate_pair` on two folders' detections."""
    if left.image_size != right.image_size:
        raise CalibrationError(
            f"{left.folder} has {left.image_size[0]}x{left.image_size[1]} images, {right.folder} "
            f"{right.image_size[0]}x{right.image_size[1]}; both cameras must have the same image size"
        )
    return calibrate_pair(
        left.detections,
        right.detections,
        board=board,
        image_size=left.image_size,
        options=options,
        label=label or f"{left.folder.name}/{right.folder.name}",
        steps=steps,
    )


def write_pair_calibration(path: Path, result: PairCalibrationResult) -> None:
    """Write a passing result's pair atomically (session format, with ``rms``).

    Raises:
        CalibrationError: the result did not pass its checks (nothing is written).
    """
    if not result.ok or result.calibration is None:
        raise CalibrationError(result.failure())
    write_stereo(Path(path), result.calibration)
