"""``handle-app batch``: process many sessions, on this machine or a Dask cluster."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from handle_app.cli.exit_codes import ExitCode
from handle_app.cli.session_commands import stereo_parameters
from handle_app.core.errors import BatchError
from handle_app.core.progress import format_duration

if TYPE_CHECKING:
    from handle_app.core.batch.batch import BatchProgress

ENGINES = ("processes", "dask")


def add_batch(subparsers: argparse._SubParsersAction) -> None:
    """Register ``batch``."""
    parser = subparsers.add_parser(
        "batch",
        help="process many sessions (folders of sessions), locally or on a Dask cluster",
        description="Find the sessions in SESSIONS_OR_FOLDERS and process each as 'handle-app "
        "process' does (same pipeline, same settings, the same output bytes). Sessions whose "
        "results are complete and newer than their files are skipped, so a stopped batch "
        "resumes where it stopped; a session is replaced only by a complete run of it; a "
        "session that fails is reported and the batch goes on. Without --scheduler the work "
        "runs on this machine; with it, on that Dask cluster, whose workers must see the "
        "sessions at the same paths (a shared file system). Exit 0 when every session is "
        "complete or up to date, 1 when some were degraded, failed, left or not run.",
    )
    parser.add_argument("paths", nargs="+", type=Path, metavar="SESSIONS_OR_FOLDERS")
    parser.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://head:8786"
    )
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default=None,
        help="where to run without --scheduler: 'processes' (one local pool, the default: "
        "faster on one machine) or 'dask' (a local Dask cluster)",
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: one per core)"
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="replace stale or partial results (current ones are skipped)"
    )
    parser.add_argument(
        "--thesis-pairs",
        action="store_true",
        help="reconstruct from pairs (1,2) and (2,3) only, as 'process --thesis-pairs' does",
    )
    parser.add_argument("--redo", action="store_true", help="process every session again, current ones too")
    parser.add_argument(
        "--report",
        type=Path,
        default=None,
        metavar="PATH",
        help="also write the report here (CSV, or JSON for .json)",
    )
    parser.set_defaults(run=run_batch_command)


class BatchProgressLine:
    """``batch: sessions 3/20, frame sets 1234/5000, 98.1/s, ETA 0:38`` redrawn on a terminal."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        self.interactive = self.stream.isatty()
        self._last = 0.0

    def __call__(self, progress: BatchProgress) -> None:
        now = time.perf_counter()
        if not self.interactive or now - self._last < 0.2:
            return
        self._last = now
        eta = progress.eta_seconds
        eta_text = "" if eta is None else f", ETA {format_duration(eta)}"
        self.stream.write(
            f"\rbatch: sessions {progress.sessions_done}/{progress.sessions_total}, frame sets "
            f"{progress.frame_sets_done}/{progress.frame_sets_total}, {progress.rate:.1f}/s{eta_text}   "
        )
        self.stream.flush()

    def close(self) -> None:
        if self.interactive and self._last:
            self.stream.write("\n")
            self.stream.flush()


def run_batch_command(args: argparse.Namespace) -> int:
    """Run ``batch``: plan, process, print the report (and write it with --report)."""
    if args.workers is not None and args.workers < 1:
        raise BatchError(f"--workers {args.workers}: give at least 1")
    from handle_app.core.batch.batch import BatchEngine, BatchOptions, run_batch  # noqa: PLC0415  (heavy)
    from handle_app.core.pipeline.runner import ProcessingOptions  # noqa: PLC0415
    from handle_app.core.session.xmlio import check_write_target  # noqa: PLC0415

    if args.scheduler is not None and args.engine == BatchEngine.PROCESSES.value:
        raise BatchError("--scheduler runs the batch on Dask; leave out --engine processes")
    if args.report is not None:
        check_write_target(args.report)  # before the work, not after it
    options = BatchOptions(
        processing=ProcessingOptions(
            workers=args.workers,
            overwrite=args.overwrite,
            stereo=stereo_parameters(args),
        ),
        engine=BatchEngine(args.engine) if args.engine else BatchEngine.PROCESSES,
        scheduler=args.scheduler,
        redo=args.redo,
    )
    line = BatchProgressLine()
    try:
        report = run_batch(args.paths, options, progress=line, announce=lambda text: print(text, flush=True))
    finally:
        line.close()
    print(report.table())
    print(report.summary())
    if args.report is not None:
        report.write(args.report)
        print(f"report: {args.report}")
    return ExitCode.PROBLEMS if report.finished_with_problems else ExitCode.OK
