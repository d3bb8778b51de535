"""``calibrate-pair``, ``calibrate-rig``, ``calibrate-thresholds`` and ``evaluate-rod``.

Every command prints its report on stdout. A calibration that fails its checks
writes nothing (an existing output file is left untouched) and ends with a one-line
error (exit 2); warnings do not change the exit code, except colour ranges that
still overlap (exit 1).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from handle_app.cli.exit_codes import ExitCode
from handle_app.cli.progress import ProgressBar
from handle_app.core.calibration.camera import IntrinsicsOptions
from handle_app.core.calibration.checkerboard import BoardDetector, BoardSpec
from handle_app.core.calibration.stereo_pair import MAX_VIEW_ERROR, MIN_VIEWS, PairOptions
from handle_app.core.calibration.thresholds import EDGE_SATURATION_FACTOR, HUE_OFFSET, ROI_SIZE, VALUE_OFFSET

LAYOUT_HELP = (
    "DIR holds pair_1/cam_1, pair_1/cam_2, pair_2/cam_2 and pair_2/cam_3, one folder of "
    "checkerboard images per pair and camera, paired by sorted file name within a pair"
)


def _add_board_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--board", required=True, metavar="COLSxROWS", help="inner corners of the board, e.g. 9x6"
    )
    parser.add_argument("--square", type=float, required=True, metavar="MM", help="square side in mm")
    parser.add_argument(
        "--max-view-error",
        type=float,
        default=MAX_VIEW_ERROR,
        metavar="PX",
        help=f"drop views whose reprojection RMS exceeds this ({MAX_VIEW_ERROR:g} px)",
    )
    parser.add_argument(
        "--min-views", type=int, default=MIN_VIEWS, metavar="N", help=f"views a pair must keep ({MIN_VIEWS})"
    )
    parser.add_argument("--k3", action="store_true", help="also estimate the radial term k3 (default k3 = 0)")
    parser.add_argument(
        "--no-refine", action="store_true", help="keep the intrinsics fixed (no joint refinement)"
    )
    parser.add_argument(
        "--detector",
        choices=[d.value for d in BoardDetector],
        default=BoardDetector.CLASSIC.value,
        help="corner detector: classic (default) or sector (findChessboardCornersSB, classic as fallback)",
    )


def _pair_options(args: argparse.Namespace) -> PairOptions:
    return PairOptions(
        intrinsics=IntrinsicsOptions(estimate_k3=args.k3),
        max_view_error=args.max_view_error,
        min_views=args.min_views,
        refine=not args.no_refine,
    )


def add_calibrate_pair(subparsers: argparse._SubParsersAction) -> None:
    """Register ``calibrate-pair``."""
    parser = subparsers.add_parser(
        "calibrate-pair",
        help="calibrate one stereo pair from checkerboard images",
        description="Calibrate a stereo pair from two folders of checkerboard images (paired by "
        "sorted file name): each camera's intrinsics, then the pair's R and T with the intrinsics "
        "fixed, then a joint refinement. Outlier views are dropped and named; the result is "
        "written only if it passes every check.",
    )
    parser.add_argument("left", type=Path, metavar="LEFT_DIR", help="images of the left camera")
    parser.add_argument("right", type=Path, metavar="RIGHT_DIR", help="images of the right camera")
    _add_board_options(parser)
    parser.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE",
        help="the pair file to write, e.g. p1_stereo.xml",
    )
    parser.set_defaults(run=run_calibrate_pair)


def run_calibrate_pair(args: argparse.Namespace) -> int:
    """Run ``calibrate-pair``."""
    from handle_app.core.calibration.report import pair_report  # noqa: PLC0415
    from handle_app.core.calibration.stereo_pair import (  # noqa: PLC0415
        calibrate_pair_folders,
        write_pair_calibration,
    )
    from handle_app.core.session.xmlio import check_write_target  # noqa: PLC0415

    check_write_target(args.output)  # before the work, not after it
    board = BoardSpec.parse(args.board, args.square)
    result = calibrate_pair_folders(
        args.left, args.right, board=board, options=_pair_options(args), detector=BoardDetector(args.detector)
    )
    print(pair_report(result))
    write_pair_calibration(args.output, result)  # CalibrationError when it failed: nothing written
    print(f"wrote {args.output}")
    return ExitCode.OK


def add_calibrate_rig(subparsers: argparse._SubParsersAction) -> None:
    """Register ``calibrate-rig``."""
    parser = subparsers.add_parser(
        "calibrate-rig",
        help="calibrate both stereo pairs of the rig",
        description="Calibrate both stereo pairs from checkerboard captures and check that the "
        f"middle camera agrees between them. {LAYOUT_HELP}. Writes p1_stereo.xml and "
        "p2_stereo.xml only if everything passes.",
    )
    parser.add_argument("directory", type=Path, metavar="DIR", help="the capture folder (see above)")
    _add_board_options(parser)
    parser.add_argument(
        "--output-dir", type=Path, default=None, metavar="DIR", help="where to write the two files (DIR)"
    )
    parser.add_argument(
        "--multiview",
        action="store_true",
        help="refine all three cameras jointly with cv2.calibrateMultiview (kept only if it passes)",
    )
    parser.set_defaults(run=run_calibrate_rig)


def run_calibrate_rig(args: argparse.Namespace) -> int:
    """Run ``calibrate-rig``."""
    from handle_app.core.calibration.report import rig_report  # noqa: PLC0415
    from handle_app.core.calibration.rig import RigOptions, calibrate_rig, write_rig_calibration  # noqa: PLC0415

    board = BoardSpec.parse(args.board, args.square)
    options = RigOptions(pair=_pair_options(args), multiview=args.multiview)
    result = calibrate_rig(
        args.directory, board=board, options=options, detector=BoardDetector(args.detector)
    )
    print(rig_report(result))
    paths = write_rig_calibration(args.output_dir or args.directory, result)
    print("wrote " + " and ".join(str(p) for p in paths))
    return ExitCode.OK


def add_calibrate_thresholds(subparsers: argparse._SubParsersAction) -> None:
    """Register ``calibrate-thresholds``."""
    parser = subparsers.add_parser(
        "calibrate-thresholds",
        help="compute colour thresholds from sample plates",
        description="Compute HSV thresholds of every marker colour from colour-plate images (thesis "
        "2.4.2, 5.2.4). PLATES_DIR holds one folder per colour named <colour>_<finger> (e.g. "
        "blue_index, yellow_thumb) with five images each, the plate covering the centre region. "
        "The thumb's colour also marks the wrist fixture unless --wrist-color says otherwise.",
    )
    parser.add_argument("plates", type=Path, metavar="PLATES_DIR", help="the colour-plate folder")
    parser.add_argument(
        "--output", type=Path, required=True, metavar="FILE", help="color_thresholds.xml to write"
    )
    parser.add_argument("--wrist-color", default=None, metavar="NAME", help="colour of the wrist markers")
    parser.add_argument(
        "--roi", type=int, default=ROI_SIZE, metavar="PX", help=f"centre region side ({ROI_SIZE})"
    )
    parser.add_argument(
        "--hue-offset", type=float, default=HUE_OFFSET, help=f"hue widening, 0-180 scale ({HUE_OFFSET:g})"
    )
    parser.add_argument(
        "--value-offset",
        type=float,
        default=VALUE_OFFSET,
        metavar="FRACTION",
        help=f"taken off the lowest value (brightness) measured ({VALUE_OFFSET:g})",
    )
    parser.add_argument(
        "--edge-saturation",
        type=float,
        default=EDGE_SATURATION_FACTOR,
        metavar="FACTOR",
        help="factor on the saturation bound for marker edges mixed with the black glove "
        f"({EDGE_SATURATION_FACTOR:g}; 1 = the thesis's bound)",
    )
    parser.add_argument(
        "--keep-overlaps", action="store_true", help="do not trim overlapping hue ranges (warn only)"
    )
    parser.set_defaults(run=run_calibrate_thresholds)


def run_calibrate_thresholds(args: argparse.Namespace) -> int:
    """Run ``calibrate-thresholds``."""
    from handle_app.core.calibration.thresholds import (  # noqa: PLC0415
        ThresholdOptions,
        calibrate_thresholds,
        threshold_report,
        write_threshold_calibration,
    )
    from handle_app.core.session.xmlio import check_write_target  # noqa: PLC0415

    check_write_target(args.output)  # before the work, not after it
    options = ThresholdOptions(
        roi_size=args.roi,
        hue_offset=args.hue_offset,
        value_offset=args.value_offset,
        edge_saturation_factor=args.edge_saturation,
        resolve_overlaps=not args.keep_overlaps,
        wrist_color=args.wrist_color,
    )
    calibration = calibrate_thresholds(args.plates, options=options)
    print(threshold_report(calibration))
    write_threshold_calibration(args.output, calibration)
    print(f"wrote {args.output}")
    overlapping = calibration.thresholds.overlaps()
    if overlapping:
        names = ", ".join(f"{a}/{b}" for a, b in overlapping)
        print(f"problem: hue ranges still overlap ({names}); adjust them before recording")
        return ExitCode.PROBLEMS
    return ExitCode.OK


def add_evaluate_rod(subparsers: argparse._SubParsersAction) -> None:
    """Register ``evaluate-rod``."""
    parser = subparsers.add_parser(
        "evaluate-rod",
        help="evaluate the rig with the 100 mm test object",
        description="Reconstruct the two 15 mm spheres of the test object in every frame set of "
        "SESSION and report the measured length per stereo pair and merged (thesis table 6.9), "
        "the coordinate differences between the pairs (tables 6.10, 6.11), suggested merge "
        "thresholds, and a plot of length against depth (figure 6.4) as PNG.",
    )
    parser.add_argument("session", type=Path, metavar="SESSION", help="recording of the test object")
    parser.add_argument(
        "--length", type=float, default=100.0, metavar="MM", help="sphere centre distance (100)"
    )
    parser.add_argument(
        "--plot", type=Path, default=None, metavar="FILE", help="PNG to write (SESSION/rod_length.png)"
    )
    parser.set_defaults(run=run_evaluate_rod)


def run_evaluate_rod(args: argparse.Namespace) -> int:
    """Run ``evaluate-rod``."""
    from handle_app.core.calibration.rod import evaluate_rod, rod_report  # noqa: PLC0415
    from handle_app.core.calibration.rod_plot import length_plot, write_png  # noqa: PLC0415
    from handle_app.core.calibration.rod_session import rod_frames  # noqa: PLC0415
    from handle_app.core.errors import OutputTargetError  # noqa: PLC0415
    from handle_app.core.session import Session  # noqa: PLC0415
    from handle_app.core.session.xmlio import check_write_target  # noqa: PLC0415

    session = Session.open(args.session)
    plot = args.plot or (args.session / "rod_length.png")
    if session.is_own_file(plot):
        raise OutputTargetError(f"{plot}: is one of the session's own files; write the plot elsewhere")
    check_write_target(plot)  # before the work, not after it
    bar = ProgressBar("reconstructing the rod")
    frames, problems = rod_frames(session, progress=bar)
    bar.close()
    evaluation = evaluate_rod(frames, nominal_length=args.length)
    print(rod_report(evaluation))
    write_png(plot, length_plot(evaluation))
    print(f"wrote {plot}")
    for problem in problems:
        print(f"problem: {problem}")
    if problems:
        return ExitCode.PROBLEMS
    return ExitCode.OK


def add_calibration_commands(subparsers: argparse._SubParsersAction) -> None:
    """Register the four calibration commands."""
    add_calibrate_pair(subparsers)
    add_calibrate_rig(subparsers)
    add_calibrate_thresholds(subparsers)
    add_evaluate_rod(subparsers)
