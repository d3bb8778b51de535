"""``handle-app check`` and ``handle-app process``: open and validate a session."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from handle_app.cli.exit_codes import ExitCode
from handle_app.cli.progress import ProgressBar
from handle_app.core.session import Session, Severity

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
    parser.set_defaults(run=run_process)


def add_export(subparsers: argparse._SubParsersAction) -> None:
    """Register ``export``."""
    parser = subparsers.add_parser(
        "export",
        help="export joint angles and joint centres of a processed session",
        description="Write one CSV row per frame set: joint angles (degrees), thumb-tip distances "
        "and joint centres (mm) from the session's output/ files.",
    )
    parser.add_argument("session", type=Path, metavar="SESSION", help="a processed session folder")
    parser.add_argument("--format", choices=["csv"], default="csv", help="output format (csv)")
    parser.add_argument(
        "--output", type=Path, default=None, metavar="FILE", help="default: SESSION/export/joint_angles.csv"
    )
    parser.set_defaults(run=run_export)


def run_export(args: argparse.Namespace) -> int:
    """Run ``export``."""
    from handle_app.core.pipeline.export import export_csv  # noqa: PLC0415

    session = Session.open(args.session)
    output = args.output or session.path / "export" / "joint_angles.csv"
    summary = export_csv(session, output)
    print(f"{summary.path}: {summary.rows} frame sets ({summary.processed} processed)")
    return ExitCode.OK if summary.processed == summary.rows else ExitCode.PROBLEMS


def open_and_report(path: Path) -> tuple[Session, bool]:
    """Open the session, print its summary and findings; True where there are findings."""
    session = Session.open(path)
    counts = ", ".join(f"camera {c}: {len(f.frames)}" for c, f in sorted(session.frames.items()))
    print(f"{session.description.name}: {len(session.frame_set_indices())} frame sets ({counts})")
    issues = session.check()
    for issue in issues:
        print(f"{issue.severity.value}: {issue}", file=sys.stderr)
    return session, any(i.severity in (Severity.WARNING, Severity.ERROR) for i in issues)


def report_results(session: Session) -> bool:
    """Print what ``output/`` holds (from the results index); True where a file is unreadable."""
    from handle_app.core.pipeline.results_index import refresh_results_index  # noqa: PLC0415

    results = refresh_results_index(session)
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
    """Run ``check``."""
    session, has_findings = open_and_report(args.session)
    has_findings = report_results(session) or has_findings
    if not has_findings:
        print("session is valid")
    return ExitCode.PROBLEMS if has_findings else ExitCode.OK


def run_process(args: argparse.Namespace) -> int:
    """Run ``process``: validate, process every frame set, print the summary."""
    from handle_app.core.pipeline.runner import (  # noqa: PLC0415  (keeps `check` light)
        FrameRange,
        ProcessingOptions,
        process_session,
    )

    session, _has_findings = open_and_report(args.session)
    options = ProcessingOptions(
        workers=args.workers,
        frames=FrameRange.parse(args.frames) if args.frames else FrameRange(),
        overwrite=args.overwrite,
    )
    bar = ProgressBar(f"processing {session.description.name}")
    try:
        summary = process_session(session, options, progress=bar)
    finally:
        bar.close()
    print(summary.report())
    return ExitCode.PROBLEMS if summary.finished_with_problems else ExitCode.OK
