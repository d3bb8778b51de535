"""``handle-app gui``: the application window. Qt is imported only when the window opens."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

TABS = ("calibration", "thresholds", "recording", "viewer")


def add_gui(subparsers: argparse._SubParsersAction) -> None:
    """Register ``gui``."""
    parser = subparsers.add_parser(
        "gui",
        help="open the application window",
        description="Open the application window: calibration, thresholds, recording and the "
        "processing and visualisation module as tabs sharing one session. Without --session the "
        "most recent session (or the bundled sample session) is opened.",
    )
    parser.add_argument("--session", type=Path, metavar="DIR", help="the session to open")
    parser.add_argument("--tab", choices=TABS, default="viewer", help="the tab to show (viewer)")
    parser.add_argument("--frame", type=int, metavar="N", help="the frame set to show")
    parser.add_argument(
        "--screenshot", type=Path, metavar="PNG", help="render the window once loaded, save it and exit"
    )
    parser.set_defaults(run=run_gui)


def display_available() -> bool:
    """A display to open a window on (X11 or Wayland)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run_gui(args: argparse.Namespace) -> int:
    """Run ``gui``."""
    from handle_app.core.errors import HandleError  # noqa: PLC0415

    if not display_available() and os.environ.get("QT_QPA_PLATFORM") is None:
        raise HandleError(
            "no display to open the window on (DISPLAY is not set); run it under X11 or xvfb-run"
        )
    from handle_app.gui.app import run  # noqa: PLC0415
    from handle_app.gui.placeholders import TabName  # noqa: PLC0415

    return run(session=args.session, tab=TabName(args.tab), frame=args.frame, screenshot=args.screenshot)
