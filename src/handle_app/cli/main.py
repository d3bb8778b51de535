"""``handle-app``: one entry point, a subcommand for everything that runs headless.

Every error reaches the user as one line on stderr and a non-zero exit code
(:class:`ExitCode`); ``--debug`` shows the traceback too.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

from handle_app import __version__
from handle_app.cli import (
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

# Subcommands whose implementation is not in this build yet: name -> help.
PLANNED: dict[str, str] = {}


def _planned(name: str) -> None:
    raise HandleError(f"'{PROG} {name}' is not part of this build yet")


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
    synth_command.add_synth(subparsers)
    calibration_commands.add_calibration_commands(subparsers)
    gui_command.add_gui(subparsers)
    record_command.add_record(subparsers)
    for name, help_text in PLANNED.items():
        planned = subparsers.add_parser(name, help=f"{help_text} (not in this build yet)")
        planned.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
        planned.set_defaults(run=lambda _args, _name=name: _planned(_name))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``handle-app`` with ``argv``; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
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
    try:
        return int(args.run(args) or ExitCode.OK)
    except HandleError as error:
        if args.debug:
            traceback.print_exc()
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return ExitCode.ERROR
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return ExitCode.INTERRUPTED
    except Exception as error:
        if args.debug:
            traceback.print_exc()
        print(
            f"{PROG}: internal error: {type(error).__name__}: {error} "
            f"(run with --debug for the traceback and report it)",
            file=sys.stderr,
        )
        return ExitCode.INTERNAL
