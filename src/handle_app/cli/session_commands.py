"""``handle-app check``, ``process`` and ``export``: open, validate, process and export a session."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from handle_app.cli.exit_codes import ExitCode
from handle_app.cli.progress import ProgressBar
from handle_app.core.session import ImageCensus, Session, Severity

if TYPE_CHECKING:
    from handle_app.core.stereo.parameters import StereoParameters

MAX_LISTED = 10


def add_check(subparsers: argparse._SubParsersAction) -> None:
    """Register ``check``."""
    parser = subparsers.add_parser(
        "check",
        help="open a session, validate every file and list what is wrong",
        description="Open SESSION, read and validate every file of the session format, and "
        "list problems (missing images, differing frame counts). Exit 0 when clean, 1 when "
        "the session is usable with problems, 2 when it cannot be used.",
    )
    parser.add_argument("session", type=Path, metavar="SESSION", help="the session folder")
    parser.set_defaults(run=run_check)


def add_process(subparsers: argparse._SubParsersAction) -> None:
    """Register ``process``."""
    parser = subparsers.add_parser(
        "process",
        help="reconstruct the hand in every frame set of a session",
        description="Validate SESSION, then process every frame set into output/NNNNNN.xml.",
    )
    parser.add_argument("session", type=Path, metavar="SESSION", help="the session folder")
    parser.add_argument("--workers", type=int, default=None, help="image-stage worker processes")
    parser.add_argument("--frames", default=None, metavar="FIRST:LAST", help="frame sets to process")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output folder")
    parser.add_argument(
        "--thesis-pairs",
        action="store_true",
        help="reconstruct from pairs (1,2) and (2,3) only, merged by thresholds, as the thesis did "
        "(default: all three cameras, any two of them suffice)",
    )
    parser.set_defaults(run=run_process)


EXPORT_FORMATS = ("c3d", "trc", "bvh", "shadow", "csv")


def add_export(subparsers: argparse._SubParsersAction) -> None:
    """Register ``export``."""
    parser = subparsers.add_parser(
        "export",
        help="export a processed session as C3D, TRC, BVH, Shadow hand angles or CSV",
        description="Write SESSION's results (output/ files) in a format other tools read: c3d "
        "(markers and joint centres), trc (the same for OpenSim), bvh (a skeleton for Blender), "
        "shadow (Shadow Dexterous Hand joint angles: a JSON joint trajectory and a CSV), csv "
        "(joint angles, thumb-tip distances, joint centres). Exit 0 when every frame set was "
        "exported, 1 when some were missing or unprocessed (listed), 2 when nothing could be done.",
    )
    parser.add_argument("session", type=Path, metavar="SESSION", help="a processed session folder")
    parser.add_argument("--format", choices=EXPORT_FORMATS, default="csv", help="output format (default csv)")
    parser.add_argument(
        "--output", type=Path, default=None, metavar="PATH", help="default: SESSION/export/<format's name>"
    )
    parser.add_argument(
        "--fill-gaps",
        type=int,
        default=0,
        metavar="N",
        help="fill gaps of at most N frames from their neighbours (smoothing spline); marked as filled",
    )
    parser.add_argument(
        "--lowpass", type=float, default=None, metavar="HZ", help="zero-phase Butterworth low-pass at HZ"
    )
    parser.set_defaults(run=run_export)


def run_export(args: argparse.Namespace) -> int:
    """Run ``export``."""
    from handle_app.core.export import ExportFormat, ExportOptions, export_session  # noqa: PLC0415

    options = ExportOptions(fill_gaps=args.fill_gaps, lowpass_hz=args.lowpass)  # checked before opening
    session = Session.open(args.session)
    report = export_session(session, ExportFormat(args.format), args.output, options)
    for path in report.files:
        print(f"wrote {path}")
    print(f"{report.samples} samples, {report.frame_sets} frame sets ({report.processed} processed)")
    for note in report.notes:
        print(f"note: {note}")
    for problem in report.problems:
        print(f"problem: {problem}", file=sys.stderr)
    return ExitCode.PROBLEMS if report.finished_with_problems else ExitCode.OK


def open_and_report(path: Path, censuses: bool = False) -> tuple[Session, bool, dict[int, ImageCensus]]:
    """Open the session, print its summary and findings; True where there are findings, and
    each camera's image census where ``censuses`` (else none)."""
    session = Session.open(path)
    counts = ", ".join(f"camera {c}: {len(f.frames)}" for c, f in sorted(session.frames.items()))
    print(f"{session.description.name}: {len(session.frame_set_indices())} frame sets ({counts})")
    made = {c: session.image_census(c) for c in sorted(session.frames)} if censuses else {}
    issues = session.check(censuses=made or None)
    for issue in issues:
        print(f"{issue.severity.value}: {issue}", file=sys.stderr)
    return session, any(i.severity in (Severity.WARNING, Severity.ERROR) for i in issues), made


def report_results(session: Session) -> bool:
    """Print what ``output/`` holds (from the results index); True where a file is unreadable.

    A check is read-only: output files the index lacks or holds stale are read, the index
    is not written back (processing and the viewer write it).
    """
    from handle_app.core.pipeline.results_index import refresh_results_index  # noqa: PLC0415

    results = refresh_results_index(session, write=False)
    if not len(results):
        print("not processed (no output/ results)")
        return False
    counts = ", ".join(f"{outcome.value}: {n}" for outcome, n in results.counts().items())
    counts += f", unreadable: {len(results.unreadable)}" if results.unreadable else ""
    print(f"results: {len(results)} frame sets ({counts})")
    for _frame, message in sorted(results.unreadable.items())[:MAX_LISTED]:
        print(f"error: {message}", file=sys.stderr)
    if len(results.unreadable) > MAX_LISTED:
        print(
            f"error: {len(results.unreadable) - MAX_LISTED} more output files are unreadable", file=sys.stderr
        )
    return bool(results.unreadable)


def run_check(args: argparse.Namespace) -> int:
    """Run ``check``: the session's summary, what its images are, what is wrong."""
    session, has_findings, censuses = open_and_report(args.session, censuses=True)
    for _camera_id, census in sorted(censuses.items()):
        print(census.summary())
    has_findings = report_results(session) or has_findings
    if not has_findings:
        print("session is valid")
    return ExitCode.PROBLEMS if has_findings else ExitCode.OK


def stereo_parameters(args: argparse.Namespace) -> StereoParameters:
    """The stereo stage ``--thesis-pairs`` asks for (``process`` and ``batch``)."""
    from handle_app.core.stereo.parameters import PairScheme, StereoParameters  # noqa: PLC0415

    return StereoParameters(scheme=PairScheme.THESIS_PAIRS if args.thesis_pairs else PairScheme.ALL_CAMERAS)


def run_process(args: argparse.Namespace) -> int:
    """Run ``process``: validate, process every frame set, print the summary."""
    from handle_app.core.pipeline.runner import (  # noqa: PLC0415  (keeps `check` light)
        FrameRange,
        ProcessingOptions,
        process_session,
    )
    from handle_app.core.processes import start_worker_server  # noqa: PLC0415

    if (args.workers if args.workers is not None else os.cpu_count() or 1) > 1:
        start_worker_server()  # the workers' imports overlap opening the session
    session, _has_findings, _censuses = open_and_report(args.session)
    options = ProcessingOptions(
        workers=args.workers,
        frames=FrameRange.parse(args.frames) if args.frames else FrameRange(),
        overwrite=args.overwrite,
        stereo=stereo_parameters(args),
    )
    bar = ProgressBar(f"processing {session.description.name}")
    try:
        summary = process_session(session, options, progress=bar)
    finally:
        bar.close()
    print(summary.report())
    return ExitCode.PROBLEMS if summary.finished_with_problems else ExitCode.OK
