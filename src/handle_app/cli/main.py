"""``handle-app``: one entry point, a subcommand for everything that runs headless.

Every error reaches the user as one line on stderr and a non-zero exit code
(:class:`ExitCode`); ``--debug`` shows the traceback too. An error of the system
(a permission, a full disk, a missing folder: ``OSError``) is the user's environment,
not a bug: exit 2 with the file named. SIGTERM ends a run as Ctrl-C does (staged
results removed, workers stopped; exit 130 for both). A reader that closes the pipe
(``handle-app ... | head``) ends the run quietly with 141, as a Unix tool killed by
SIGPIPE does.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import traceback
from collections.abc import Sequence
from types import FrameType

from handle_app import __version__
from handle_app.cli import (
    batch_command,
    calibration_commands,
    fixture_command,
    gui_command,
    record_command,
    session_commands,
    synth_command,
)
from handle_app.cli.exit_codes import ExitCode
from handle_app.core.errors import HandleError

PROG = "handle-app"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Hand pose reconstruction with three cameras and a glove of coloured markers.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    session_commands.add_check(subparsers)
    session_commands.add_process(subparsers)
    session_commands.add_export(subparsers)
    fixture_command.add_measure_fixture(subparsers)
    batch_command.add_batch(subparsers)
    synth_command.add_synth(subparsers)
    calibration_commands.add_calibration_commands(subparsers)
    gui_command.add_gui(subparsers)
    record_command.add_record(subparsers)
    return parser


def _terminate(_signal: int, _frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def _quiet_broken_pipe() -> int:
    """The reader closed stdout: point it at /dev/null so the interpreter's last flush
    does not fail again, and end as SIGPIPE would."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
    return ExitCode.BROKEN_PIPE


def _environment_error(error: OSError) -> str:
    names = " -> ".join(str(f) for f in (error.filename, error.filename2) if f is not None)
    reason = error.strerror or str(error)
    return f"{names}: {reason}" if names else reason


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``handle-app`` with ``argv``; return the exit code."""
    try:
        return _main(argv)
    except BrokenPipeError:
        return _quiet_broken_pipe()


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # --help, --version, or a usage error argparse printed
        return exit_.code if isinstance(exit_.code, int) else ExitCode.ERROR
    if (
        not getattr(args, "run", None)
        and argv is None
        and len(sys.argv) == 1
        and gui_command.display_available()
    ):
        args = parser.parse_args(["gui"])  # plain `handle-app` on a desktop opens the window
    if not getattr(args, "run", None):
        parser.print_help()
        return ExitCode.ERROR
    previous = signal.getsignal(signal.SIGTERM)
    # the window's Qt event loop runs no Python to raise in: `gui` keeps the default
    terminate = (
        args.command != "gui"
        and previous is signal.SIG_DFL
        and threading.current_thread() is threading.main_thread()
    )
    if terminate:
        signal.signal(signal.SIGTERM, _terminate)
    try:
        return _run(args)
    finally:
        if terminate:
            signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    try:
        code = int(args.run(args) or ExitCode.OK)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return code
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except HandleError as error:
        if args.debug:
            traceback.print_exc()
        print(f"{PROG}: error: {error}", file=sys.stderr)
        for note in getattr(error, "__notes__", ()):  # what the command did before it stopped
            print(f"{PROG}: note: {note}", file=sys.stderr)
        return ExitCode.ERROR
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return ExitCode.INTERRUPTED
    except OSError as error:
        if args.debug:
            traceback.print_exc()
        print(f"{PROG}: error: {_environment_error(error)}", file=sys.stderr)
        return ExitCode.ERROR
    except Exception as error:
        if args.debug:
            traceback.print_exc()
        print(
            f"{PROG}: internal error: {type(error).__name__}: {error} "
            f"(run with --debug for the traceback and report it)",
            file=sys.stderr,
        )
        return ExitCode.INTERNAL
