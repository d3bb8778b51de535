"""``handle-app measure-fixture``: the wrist fixture's triangle from a short static recording."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from handle_app.cli.exit_codes import ExitCode
from handle_app.cli.progress import ProgressBar
from handle_app.core.session import Session


def add_measure_fixture(subparsers: argparse._SubParsersAction) -> None:
    """Register ``measure-fixture``."""
    parser = subparsers.add_parser(
        "measure-fixture",
        help="measure the wrist fixture's triangle and write it into hand_dimensions.xml",
        description="From SESSION, a short recording with the hand still, identify the three wrist "
        "fixture markers in every frame set (from output/ where the session is processed, else by "
        "running the image, stereo and hand stages), check the triangle (enough frame sets, rigid, "
        "repeatable) and write it as <fixture> into the session's hand_dimensions.xml. A measurement "
        "that fails a check is not written. Exit 0 when written, 1 when a check failed, 2 for a "
        "session that cannot be read.",
    )
    parser.add_argument("session", type=Path, metavar="SESSION", help="the session folder")
    parser.add_argument(
        "--reprocess", action="store_true", help="run the stages even where output/ has every frame set"
    )
    parser.add_argument("--dry-run", action="store_true", help="measure and check, but write nothing")
    parser.set_defaults(run=run_measure_fixture)


def run_measure_fixture(args: argparse.Namespace) -> int:
    """Run ``measure-fixture``."""
    from handle_app.core.pipeline.measure_fixture import (  # noqa: PLC0415  (keeps start-up light)
        measure_session_fixture,
        write_measured_fixture,
    )

    session = Session.open(args.session)
    bar = ProgressBar(f"measuring the fixture of {session.description.name}")
    try:
        result = measure_session_fixture(session, reprocess=args.reprocess, progress=bar)
    finally:
        bar.close()
    m = result.measurement
    print(
        f"{session.description.name}: fixture markers identified in {m.frames_used + m.outliers} of "
        f"{m.frames_seen} frame sets ({result.source.value}), {m.outliers} off the median"
    )
    if m.sides is not None and m.spread is not None:
        w12, w23, w31 = m.sides
        print(
            f"  sides |w1 w2| {w12:.2f}, |w2 w3| {w23:.2f}, |w3 w1| {w31:.2f} mm; "
            f"spread (sd) up to {max(m.spread):.2f} mm"
        )
    if not m.ok:
        print(f"handle-app: the fixture is not written: {m.reason}", file=sys.stderr)
        return ExitCode.PROBLEMS
    if args.dry_run:
        print("  checks passed; --dry-run: nothing written")
        return ExitCode.OK
    write_measured_fixture(session, m)
    print(f"  checks passed; <fixture> written to {session.calibration.index.hand_dimensions_file}")
    return ExitCode.OK
