"""``handle-app record``: record three cameras (V4L2, synthetic or a replayed session) headless."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from handle_app.core.capture.source import FrameSource
from handle_app.core.session import CalibrationSet

SOURCES = "v4l2, synthetic or replay:SESSION"


def add_record(subparsers: argparse._SubParsersAction) -> None:
    """Register ``record``."""
    parser = subparsers.add_parser(
        "record",
        help="record three cameras into a new session",
        description="Record cameras 1-3 into a new session folder (root.xml, calibration files, "
        "cam_N/data.xml and JPEG frames, recording.xml with drops and rates). Prints per camera the "
        "frames, the drops and the achieved rate. Sources: v4l2 (three PS Eye cameras), synthetic "
        "(the synthetic rig playing a pre-rendered loop of a motion) or replay:SESSION.",
    )
    parser.add_argument("--list", action="store_true", help="list the cameras present and exit")
    parser.add_argument("--source", default="v4l2", metavar="SOURCE", help=f"{SOURCES} (v4l2)")
    parser.add_argument(
        "--devices", metavar="PATHS", help="cameras 1,2,3 as /dev/video0,/dev/video1,/dev/video2 (v4l2)"
    )
    parser.add_argument(
        "--motion", default="tip-to-tip", metavar="NAME", help="synthetic motion (tip-to-tip)"
    )
    parser.add_argument("--loop-frames", type=int, default=60, metavar="N", help="synthetic loop length (60)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic motion (0)")
    parser.add_argument("--seconds", type=float, default=None, metavar="S", help="how long (10; replay: all)")
    parser.add_argument("--output", type=Path, metavar="DIR", help="new session folder (must not exist)")
    parser.add_argument(
        "--calibration",
        type=Path,
        metavar="DIR",
        help="calibration files to copy (calibration_data/thesis_rig; synthetic: the synthetic rig; "
        "replay: the session's)",
    )
    parser.add_argument("--jpeg-quality", type=int, default=90, metavar="Q", help="(90)")
    parser.add_argument(
        "--control", action="append", default=[], metavar="NAME=VALUE", help="a camera control (v4l2)"
    )
    parser.set_defaults(run=run_record)


def _controls(items: list[str]) -> dict[str, int]:
    from handle_app.core.errors import CaptureError  # noqa: PLC0415

    controls = {}
    for item in items:
        name, _, value = item.partition("=")
        try:
            controls[name.strip()] = int(value)
        except ValueError:
            raise CaptureError(f"--control {item}: give NAME=INTEGER, e.g. gain=20") from None
    return controls


def run_list() -> int:
    """Print the cameras present."""
    from handle_app.core.capture.v4l2 import list_cameras  # noqa: PLC0415

    cameras = list_cameras()
    if not cameras:
        print("no cameras found (/dev/video* is empty); plug the cameras in or use --source synthetic")
        return 1
    for camera in cameras:
        print(camera)
    return 0


def _sources(args: argparse.Namespace) -> tuple[dict[int, FrameSource], CalibrationSet, str]:
    from handle_app.core.capture.calibration import load_recording_calibration  # noqa: PLC0415
    from handle_app.core.errors import CaptureError  # noqa: PLC0415

    source = args.source
    if source == "v4l2":
        from handle_app.core.capture.v4l2 import V4L2Camera, list_cameras, parse_device_list  # noqa: PLC0415

        if args.devices:
            paths = parse_device_list(args.devices)
        else:
            found = list_cameras()
            paths = [c.path for c in found if c.yuyv and c.problem is None]
            if not found:
                raise CaptureError("no camera found (/dev/video* is empty); plug the three cameras in")
        if len(paths) != 3:
            listing = ", ".join(paths) or "none"
            raise CaptureError(
                f"three cameras are needed, found {len(paths)} ({listing}); give --devices A,B,C"
            )
        controls = _controls(args.control)
        sources: dict[int, FrameSource] = {
            c: V4L2Camera(p, controls=controls) for c, p in zip((1, 2, 3), paths, strict=True)
        }
        return sources, load_recording_calibration(args.calibration), f"V4L2 cameras {', '.join(paths)}"
    if source == "synthetic":
        from handle_app.core.capture.synthetic import (  # noqa: PLC0415
            default_cache_dir,
            prerender_loop,
            synthetic_cameras,
        )
        from handle_app.core.synth.rig import thesis_rig  # noqa: PLC0415
        from handle_app.core.synth.synthesize import synthetic_calibration  # noqa: PLC0415

        print(f"preparing a {args.loop_frames}-frame loop of '{args.motion}' (cached)", file=sys.stderr)
        loop = prerender_loop(
            args.motion,
            args.loop_frames,
            seed=args.seed,
            cache_dir=default_cache_dir(),
            workers=os.cpu_count() or 1,
        )
        calibration = (
            load_recording_calibration(args.calibration)
            if args.calibration
            else synthetic_calibration(thesis_rig())
        )
        return dict(synthetic_cameras(loop)), calibration, f"synthetic {loop.label} loop"
    if source.startswith("replay:"):
        from handle_app.core.capture.replay import replay_cameras  # noqa: PLC0415
        from handle_app.core.session import Session  # noqa: PLC0415

        session = Session.open(Path(source.removeprefix("replay:")))
        calibration = (
            load_recording_calibration(args.calibration) if args.calibration else session.calibration
        )
        return dict(replay_cameras(session)), calibration, f"replay of {session.path}"
    raise CaptureError(f"--source {source}: use {SOURCES}")


def run_record(args: argparse.Namespace) -> int:
    """Run ``record``."""
    if args.list:
        return run_list()
    from handle_app.core.capture.recorder import Recorder, RecorderOptions  # noqa: PLC0415
    from handle_app.core.errors import CaptureError  # noqa: PLC0415
    from handle_app.core.synth.synthesize import check_output_folder  # noqa: PLC0415

    if args.output is None:
        raise CaptureError("--output DIR is needed: the new session folder")
    check_output_folder(args.output)  # before any camera is touched
    if args.seconds is not None and not args.seconds > 0:
        raise CaptureError(f"--seconds must be positive, is {args.seconds}")
    sources, calibration, what = _sources(args)
    seconds = (
        args.seconds if args.seconds is not None else (None if args.source.startswith("replay:") else 10.0)
    )
    interactive = sys.stderr.isatty()
    options = RecorderOptions(jpeg_quality=args.jpeg_quality)
    interrupted = False
    with Recorder(sources, options=options) as recorder:
        recorder.start_session(args.output, calibration, description=f"recorded from {what}")
        started = time.monotonic()
        try:
            while recorder.fault is None and not recorder.sources_ended:
                elapsed = time.monotonic() - started
                if seconds is not None and elapsed >= seconds:
                    break
                recorder.wait(min(0.5, seconds - elapsed) if seconds is not None else 0.5)
                if interactive:
                    live = recorder.stats()
                    rates = " ".join(f"{c.measured_fps:5.1f}" for c in live.cameras.values())
                    sys.stderr.write(
                        f"\rrecording {live.seconds:6.1f} s  fps {rates}  dropped {live.dropped}  "
                        f"discarded {live.discarded}  queue {live.encode_queue.depth:3d}"
                    )
        except KeyboardInterrupt:
            interrupted = True
        if interactive:
            sys.stderr.write("\n")
        report = recorder.stop_session()
    print(
        f"{report.session}: {report.frame_sets} frame sets in {report.seconds:.1f} s, "
        f"{report.complete} complete"
    )
    for camera_id, stats in sorted(report.cameras.items()):
        print(
            f"camera {camera_id} ({stats.device}): {stats.written} frames written, {stats.dropped} dropped "
            f"({stats.dropped_sequence} by sequence, {stats.dropped_timestamp} by timestamp), "
            f"{stats.discarded} discarded, {stats.measured_fps:.2f} fps"
        )
    if report.fault:
        raise CaptureError(report.fault)
    if interrupted:
        raise KeyboardInterrupt
    return 0 if report.ok and report.complete == report.frame_sets else 1
