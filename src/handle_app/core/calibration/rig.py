"""The three-camera rig: both stereo pairs from one folder of checkerboard captures.

Folder layout (one folder per pair and camera, images paired by sorted file name
within a pair)::

    DIR/pair_1/cam_1/   left camera of pair 1 (camera 1)
    DIR/pair_1/cam_2/   right camera of pair 1 (camera 2)
    DIR/pair_2/cam_2/   left camera of pair 2 (camera 2)
    DIR/pair_2/cam_3/   right camera of pair 2 (camera 3)

A view all three cameras see may be copied into both pairs' folders. Each pair is
calibrated on its own (:mod:`.stereo_pair`); then the middle camera, calibrated once
in each pair, must agree with itself (focal lengths within ``middle_focal_tolerance``,
principal points within ``middle_principal_tolerance`` px), or neither file is written.
Optionally a three-camera refinement (:mod:`.multiview`) replaces the pairwise result
when it succeeds and passes the same checks.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handle_app.core.calibration.checkerboard import BoardDetector, BoardSpec, list_images
from handle_app.core.calibration.multiview import MultiviewResult, refine_rig
from handle_app.core.calibration.stereo_pair import (
    PairCalibrationResult,
    PairOptions,
    calibrate_pair_folders,
    epipolar_errors,
    pair_units,
)
from handle_app.core.errors import CalibrationError
from handle_app.core.progress import Steps
from handle_app.core.session.calibration_index import PAIR_CAMERAS
from handle_app.core.session.stereo import StereoCalibration, write_stereo
from handle_app.core.session.xmlio import check_write_target

STEREO_FILES: dict[int, str] = {1: "p1_stereo.xml", 2: "p2_stereo.xml"}
MIDDLE_FOCAL_TOLERANCE = 0.01
MIDDLE_PRINCIPAL_TOLERANCE = 6.0
MULTIVIEW_BASELINE_TOLERANCE = 0.01
"""A multiview baseline farther than this fraction from the pairwise one is refused."""


def pair_folders(directory: Path, pair: int) -> tuple[Path, Path]:
    """(left, right) image folders of ``pair`` in the rig layout."""
    left, right = PAIR_CAMERAS[pair]
    base = Path(directory) / f"pair_{pair}"
    return base / f"cam_{left}", base / f"cam_{right}"


@dataclass(frozen=True)
class RigOptions:
    """Options of a rig calibration.

    Attributes:
        pair: options of each pair's calibration.
        multiview: run the three-camera refinement (``cv2.calibrateMultiview``).
        middle_focal_tolerance: relative difference allowed between camera 2's
            focal lengths from the two pairs.
        middle_principal_tolerance: pixels allowed between its principal points.
    """

    pair: PairOptions = field(default_factory=PairOptions)
    multiview: bool = False
    middle_focal_tolerance: float = MIDDLE_FOCAL_TOLERANCE
    middle_principal_tolerance: float = MIDDLE_PRINCIPAL_TOLERANCE


@dataclass(eq=False)
class RigCalibrationResult:
    """Both pairs, the middle-camera check and the optional multiview refinement.

    Attributes:
        pairs: pair id -> its pairwise calibration.
        middle_focal_difference: (2,) relative fx, fy difference of camera 2 between
            the pairs.
        middle_principal_difference: pixels between camera 2's principal points.
        multiview: the three-camera refinement's result where it was run.
        final: pair id -> the pair to write (the multiview one where it was kept).
        problems: what stops the rig from being written.
        warnings: what does not.
    """

    pairs: dict[int, PairCalibrationResult]
    middle_focal_difference: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    middle_principal_difference: float = float("nan")
    multiview: MultiviewResult | None = None
    final: dict[int, StereoCalibration] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Both pairs passed, the middle camera agrees, both final pairs exist."""
        return not self.problems and set(self.final) == {1, 2} and all(p.ok for p in self.pairs.values())

    def __bool__(self) -> bool:
        return self.ok

    def failure(self) -> str:
        """One line on why nothing can be written ("" when it can)."""
        if self.ok:
            return ""
        reasons = [p.failure() for p in self.pairs.values() if not p.ok] + self.problems
        return "rig calibration failed its checks, nothing was written: " + "; ".join(reasons)


def check_middle_camera(result: RigCalibrationResult, options: RigOptions) -> None:
    """Compare camera 2 as pair 1's right and pair 2's left camera; add a problem if they differ."""
    first, second = result.pairs[1].calibration, result.pairs[2].calibration
    if first is None or second is None:
        return
    K_a, K_b = first.K_right, second.K_left
    focal = np.abs(np.diag(K_a)[:2] / np.diag(K_b)[:2] - 1.0)
    principal = float(np.linalg.norm(K_a[:2, 2] - K_b[:2, 2]))
    result.middle_focal_difference = focal
    result.middle_principal_difference = principal
    if focal.max() > options.middle_focal_tolerance or principal > options.middle_principal_tolerance:
        result.problems.append(
            f"camera 2 disagrees with itself between the pairs: focal lengths "
            f"({K_a[0, 0]:.1f}, {K_a[1, 1]:.1f}) against ({K_b[0, 0]:.1f}, {K_b[1, 1]:.1f}) px "
            f"({100 * focal.max():.2f} %, allowed {100 * options.middle_focal_tolerance:.2f} %), principal "
            f"points {principal:.1f} px apart (allowed {options.middle_principal_tolerance:g} px); "
            "check that pair_1/cam_2 and pair_2/cam_2 hold the same camera's images"
        )


def _accept_multiview(result: RigCalibrationResult, multiview: MultiviewResult, options: RigOptions) -> bool:
    """Whether the refined pairs pass the pairwise checks; a warning says why not."""
    if not multiview.ok:
        result.warnings.append(f"three-camera refinement not used: {multiview.problem}")
        return False
    for pair, refined in multiview.pairs.items():
        pairwise = result.pairs[pair]
        assert pairwise.calibration is not None
        change = abs(refined.baseline / pairwise.calibration.baseline - 1.0)
        if change > MULTIVIEW_BASELINE_TOLERANCE:
            result.warnings.append(
                f"three-camera refinement not used: pair {pair} baseline {refined.baseline:.2f} mm against "
                f"{pairwise.calibration.baseline:.2f} mm pairwise"
            )
            return False
        epipolar = epipolar_errors(refined, pairwise.left_corners, pairwise.right_corners)
        epipolar_rms = float(np.sqrt(np.mean(epipolar * epipolar)))
        if epipolar_rms > options.pair.max_view_error:
            result.warnings.append(
                f"three-camera refinement not used: pair {pair} epipolar error {epipolar_rms:.2f} px"
            )
            return False
    return True


def calibrate_rig(
    directory: Path,
    *,
    board: BoardSpec,
    options: RigOptions | None = None,
    detector: BoardDetector = BoardDetector.CLASSIC,
    steps: Steps | None = None,
) -> RigCalibrationResult:
    """Calibrate both pairs from ``directory`` in the rig layout (module docstring).

    Args:
        steps: counts each pair's :func:`pair_units`, one unit for the middle camera's
            check and, with the three-camera refinement, two per view of pair 1; may stop
            between images and between steps.

    Raises:
        CalibrationError: a pair folder is missing, or a pair's input is bad (see
            :func:`calibrate_pair_folders`).
        CancelledError: ``steps`` was asked to stop (nothing was computed).
    """
    options = options or RigOptions()
    directory = Path(directory)
    for pair in (1, 2):
        for folder in pair_folders(directory, pair):
            if not folder.is_dir():
                raise CalibrationError(
                    f"{folder}: missing; a rig folder holds pair_1/cam_1, pair_1/cam_2, pair_2/cam_2 and "
                    "pair_2/cam_3 (nothing was written)"
                )
    views = {pair: len(list_images(pair_folders(directory, pair)[0])) for pair in (1, 2)}
    counted = steps or Steps()
    multiview_units = 2 * views[1] if options.multiview else 0
    with counted.part(pair_units(views[1]) + pair_units(views[2]) + 1 + multiview_units):
        return _calibrate_rig(directory, board=board, options=options, detector=detector, steps=counted)


def _calibrate_rig(
    directory: Path, *, board: BoardSpec, options: RigOptions, detector: BoardDetector, steps: Steps
) -> RigCalibrationResult:
    pairs = {
        pair: calibrate_pair_folders(
            *pair_folders(directory, pair),
            board=board,
            options=options.pair,
            detector=detector,
            label=f"pair {pair}",
            steps=steps,
        )
        for pair in (1, 2)
    }
    result = RigCalibrationResult(pairs=pairs)
    if not all(p.ok for p in pairs.values()):
        return result
    steps.begin("camera 2 in both pairs: does it agree with itself?")
    check_middle_camera(result, options)
    steps.advance()
    result.final = {pair: p.calibration for pair, p in pairs.items() if p.calibration is not None}
    if options.multiview and not result.problems:
        steps.begin("three-camera refinement")
        first, second = pairs[1], pairs[2]
        assert first.calibration is not None and second.calibration is not None
        multiview = refine_rig(
            board.object_points(),
            {1: (first.left_corners, first.right_corners), 2: (second.left_corners, second.right_corners)},
            {
                1: (first.calibration.K_left, first.calibration.D_left),
                3: (second.calibration.K_right, second.calibration.D_right),
            },
            first.image_size,
            options=options.pair.intrinsics,
        )
        result.multiview = multiview
        if _accept_multiview(result, multiview, options):
            result.final = dict(multiview.pairs)
    return result


def write_rig_calibration(
    directory: Path, result: RigCalibrationResult, *, files: Mapping[int, str] | None = None
) -> tuple[Path, Path]:
    """Write both pairs of a passing result into ``directory``.

    ``files`` maps pair id (1, 2) to the file name relative to ``directory`` (a
    session's calibration.xml names them); without it ``p1_stereo.xml`` and
    ``p2_stereo.xml``.

    Raises:
        CalibrationError: the result did not pass (neither file is written).
        OutputTargetError: a file's place holds a folder, device, FIFO or link (neither
            file is written).
    """
    if not result.ok:
        raise CalibrationError(result.failure())
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    names = STEREO_FILES if files is None else files
    paths = (directory / names[1], directory / names[2])
    for path in paths:  # both first: neither is written where one is refused
        path.parent.mkdir(parents=True, exist_ok=True)
        check_write_target(path)
    for pair, path in zip((1, 2), paths, strict=True):
        write_stereo(path, result.final[pair])
    return paths
