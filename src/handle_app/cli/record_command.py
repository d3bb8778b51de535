"""``handle-app record``: record three cameras (V4L2, synthetic or a replayed session) headless."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from handle_app.cli.arguments import jpeg_quality, positive_int, positive_seconds
from handle_app.cli.exit_codes import ExitCode
from handle_app.cli.new_folder import removed_on_failure
from handle_app.core.capture.faults import CameraFault
from handle_app.core.capture.source import FPS, HEIGHT, WIDTH, FrameSource
from handle_app.core.session import CalibrationSet
from handle_app.core.session.root import CAMERA_IDS

SOURCES = "v4l2, synthetic or replay:SESSION"
POLL_SECONDS = 0.1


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
    parser.add_argument(
        "--list",
        action="store_true",
        help="list the cameras present (by-path name, USB bus, driver, formats, rates) and exit",
    )
    parser.add_argument(
        "--repair",
        type=Path,
        metavar="SESSION",
        help="after a power cut mid-recording: cut each torn cam_N/data.xml back to its last whole frame",
    )
    parser.add_argument("--source", default="v4l2", metavar="SOURCE", help=f"{SOURCES} (v4l2)")
    parser.add_argument(
        "--devices",
        metavar="PATHS",
        help="cameras 1,2,3 as /dev/v4l/by-path/... names (stable) or /dev/videoN (v4l2; default: the "
        "mapping saved with the calibration)",
    )
    parser.add_argument(
        "--save-mapping",
        action="store_true",
        help="save --devices as the calibration's camera mapping (by-path names) before recording",
    )
    parser.add_argument(
        "--simulate",
        metavar="FAULTS",
        default="",
        help="synthetic cameras misbehave: comma-separated stall=CAM@START+SECONDS, drift=CAM:PPM, "
        "jitter=MS, fps=CAM:RATE, drop=CAM@START+FRAMES, unplug=CAM@START",
    )
    parser.add_argument(
        "--motion", default="tip-to-tip", metavar="NAME", help="synthetic motion (tip-to-tip)"
    )
    parser.add_argument(
        "--loop-frames", type=positive_int, default=60, metavar="N", help="synthetic loop length (60)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic motion (0)")
    parser.add_argument(
        "--seconds", type=positive_seconds, default=None, metavar="S", help="how long (10; replay: all)"
    )
    parser.add_argument("--output", type=Path, metavar="DIR", help="new session folder (must not exist)")
    parser.add_argument(
        "--calibration",
        type=Path,
        metavar="DIR",
        help="calibration files to copy (calibration_data/thesis_rig; synthetic: the synthetic rig; "
        "replay: the session's)",
    )
    parser.add_argument("--jpeg-quality", type=jpeg_quality, default=90, metavar="Q", help="1 to 100 (90)")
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


def run_list(calibration: Path | None = None) -> int:
    """Print the cameras present, their identity and rates, USB buses they overload, the mapping."""
    from handle_app.core.capture.calibration import DEFAULT_CALIBRATION  # noqa: PLC0415
    from handle_app.core.capture.camera_mapping import read_camera_mapping  # noqa: PLC0415
    from handle_app.core.capture.identity import bus_warnings  # noqa: PLC0415
    from handle_app.core.capture.v4l2 import list_cameras  # noqa: PLC0415

    cameras = list_cameras()
    if not cameras:
        print("no cameras found (/dev/video* is empty); plug the cameras in or use --source synthetic")
        return ExitCode.PROBLEMS
    for camera in cameras:
        print(camera)
    usable = [c for c in cameras if c.usable]
    for warning in bus_warnings(
        dict(enumerate((c.usb for c in usable), 1)), width=WIDTH, height=HEIGHT, fps=FPS
    ):
        print(f"warning: {warning}")
    folder = calibration or DEFAULT_CALIBRATION
    mapping = read_camera_mapping(folder) if folder.is_dir() else None
    if mapping is not None:
        print(f"camera mapping saved with {folder}:")
        for camera_id, device in sorted(mapping.devices.items()):
            print(f"  camera {camera_id}: {device}")
    return ExitCode.OK if len(usable) >= 3 else ExitCode.PROBLEMS


def run_repair(path: Path) -> int:
    """Repair the frame lists of a session whose recording was cut off."""
    from handle_app.core.capture.frame_index import repair_frame_list  # noqa: PLC0415
    from handle_app.core.errors import SessionError  # noqa: PLC0415
    from handle_app.core.session import Session  # noqa: PLC0415
    from handle_app.core.session.lock import session_lock  # noqa: PLC0415
    from handle_app.core.session.root import read_session_description  # noqa: PLC0415

    if not (path / "root.xml").is_file():
        raise SessionError(f"{path}: no root.xml; not a session folder")
    with session_lock(path, doing="repaired"):  # processing reads the frame lists
        for camera in read_session_description(path / "root.xml").cameras:
            kept = repair_frame_list(path / camera.data)
            print(f"{path / camera.data}: {kept} frames listed")
    Session.open(path)
    return ExitCode.OK


def _v4l2_devices(args: argparse.Namespace) -> list[str]:
    """The devices of cameras 1, 2, 3: --devices, the saved mapping, or three found (warned)."""
    from handle_app.core.capture.calibration import DEFAULT_CALIBRATION  # noqa: PLC0415
    from handle_app.core.capture.camera_mapping import (  # noqa: PLC0415
        CameraMapping,
        read_camera_mapping,
        save_camera_mapping,
    )
    from handle_app.core.capture.identity import by_path_names  # noqa: PLC0415
    from handle_app.core.capture.v4l2 import list_cameras, parse_device_list  # noqa: PLC0415
    from handle_app.core.errors import CaptureError  # noqa: PLC0415

    folder = args.calibration or DEFAULT_CALIBRATION
    if args.devices:
        paths = parse_device_list(args.devices)
        if len(paths) != 3:
            listing = ", ".join(paths) or "none"
            raise CaptureError(
                f"three cameras are needed, found {len(paths)} ({listing}); give --devices A,B,C"
            )
        if args.save_mapping:
            names = by_path_names()
            chosen = CameraMapping({c: names.get(p, p) for c, p in zip(CAMERA_IDS, paths, strict=True)})
            print(f"camera mapping saved in {save_camera_mapping(folder, chosen)}", file=sys.stderr)
        return paths
    if args.save_mapping:
        raise CaptureError("--save-mapping saves --devices; give --devices A,B,C with it")
    mapping = read_camera_mapping(folder) if folder.is_dir() else None
    if mapping is not None:
        mapping.resolved()  # every mapped camera plugged in, or which is not
        return [mapping.devices[c] for c in CAMERA_IDS]
    found = list_cameras()
    usable = sorted((c for c in found if c.usable), key=lambda c: c.name)
    if len(usable) != 3:
        listing = "; ".join(str(c).splitlines()[0] for c in found) or "/dev/video* is empty"
        raise CaptureError(
            f"three cameras are needed and no camera mapping is saved with {folder}; found {len(usable)} "
            f"usable ({listing}); give --devices A,B,C (handle-app record --list) and --save-mapping"
        )
    print(
        f"warning: no camera mapping is saved with {folder}; cameras 1, 2, 3 are "
        f"{', '.join(c.name for c in usable)} (by USB port); check the views and save the mapping "
        "with --devices A,B,C --save-mapping",
        file=sys.stderr,
    )
    return [c.name for c in usable]


def _sources(args: argparse.Namespace) -> tuple[dict[int, FrameSource], CalibrationSet, str]:
    from handle_app.core.capture.calibration import load_recording_calibration  # noqa: PLC0415
    from handle_app.core.errors import CaptureError  # noqa: PLC0415

    source = args.source
    if args.simulate and source != "synthetic":
        raise CaptureError("--simulate makes the synthetic cameras misbehave; use it with --source synthetic")
    if source == "v4l2":
        from handle_app.core.capture.identity import bus_warnings, usb_location  # noqa: PLC0415
        from handle_app.core.capture.v4l2 import V4L2Camera  # noqa: PLC0415

        calibration = load_recording_calibration(args.calibration)
        paths = _v4l2_devices(args)
        locations = {c: usb_location(p) for c, p in zip(CAMERA_IDS, paths, strict=True)}
        for warning in bus_warnings(locations, width=WIDTH, height=HEIGHT, fps=FPS):
            print(f"warning: {warning}", file=sys.stderr)
        controls = _controls(args.control)
        sources: dict[int, FrameSource] = {
            c: V4L2Camera(p, controls=controls) for c, p in zip(CAMERA_IDS, paths, strict=True)
        }
        return sources, calibration, f"V4L2 cameras {', '.join(paths)}"
    if source == "synthetic":
        from handle_app.core.capture.simulate import parse_faults  # noqa: PLC0415
        from handle_app.core.capture.synthetic import (  # noqa: PLC0415
            default_cache_dir,
            prerender_loop,
            synthetic_cameras,
        )
        from handle_app.core.synth.rig import thesis_rig  # noqa: PLC0415
        from handle_app.core.synth.synthesize import synthetic_calibration  # noqa: PLC0415

        faults = parse_faults(args.simulate)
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
        what = f"synthetic {loop.label} loop" + (f" with faults {args.simulate}" if args.simulate else "")
        return dict(synthetic_cameras(loop, faults=faults)), calibration, what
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
        return run_list(args.calibration)
    if args.repair is not None:
        return run_repair(args.repair)
    from handle_app.core.capture.recorder import Recorder, RecorderOptions  # noqa: PLC0415
    from handle_app.core.capture.synthetic import count_faults_from  # noqa: PLC0415
    from handle_app.core.errors import CaptureError  # noqa: PLC0415
    from handle_app.core.session import Session  # noqa: PLC0415

    if args.output is None:
        raise CaptureError("--output DIR is needed: the new session folder")
    Session.check_new_folder(args.output)  # before any camera is touched
    sources, calibration, what = _sources(args)
    seconds = (
        args.seconds if args.seconds is not None else (None if args.source.startswith("replay:") else 10.0)
    )
    interactive = sys.stderr.isatty()
    options = RecorderOptions(jpeg_quality=args.jpeg_quality)
    interrupted = False
    shown: dict[int, bool] = {}  # fault number -> shown as ended
    recorded: list[int] = []  # frame sets written, known once the recording stops
    with removed_on_failure(args.output, keep=lambda: bool(recorded) and recorded[0] > 0):
        with Recorder(sources, options=options) as recorder:
            recorder.start_session(args.output, calibration, description=f"recorded from {what}")
            started = time.monotonic()
            count_faults_from(sources, recorder.session_start)
            try:
                while recorder.fault is None and not recorder.sources_ended:
                    elapsed = time.monotonic() - started
                    if seconds is not None and elapsed >= seconds:
                        break
                    time.sleep(min(POLL_SECONDS, seconds - elapsed) if seconds is not None else POLL_SECONDS)
                    live = recorder.stats()
                    _show_faults(live.faults, shown, interactive)
                    if interactive:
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
            recorded.append(report.frame_sets)
        if report.fault and not report.frame_sets:
            raise CaptureError(report.fault)  # nothing recorded: the folder is removed
    _show_faults(report.faults, shown, False)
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
    if report.faults:
        print(f"{len(report.faults)} camera fault(s), also in {report.session}/recording.xml:")
        for fault in report.faults:
            print(f"  {fault}")
    if report.fault:
        print(f"handle-app: recording stopped: {report.fault}", file=sys.stderr)
    if interrupted:
        raise KeyboardInterrupt
    return ExitCode.OK if report.ok and report.complete == report.frame_sets else ExitCode.PROBLEMS


def _show_faults(faults: tuple[CameraFault, ...], shown: dict[int, bool], interactive: bool) -> None:
    """Print each fault when it begins and again when it ends (on stderr, at once)."""
    for number, fault in enumerate(faults):
        if number in shown and (shown[number] or fault.ongoing):
            continue
        prefix = "\n" if interactive else ""
        if number not in shown:
            sys.stderr.write(f"{prefix}fault: {fault}\n")
        elif not fault.ongoing:
            sys.stderr.write(
                f"{prefix}fault ended: camera {fault.camera} {fault.kind.value} from {fault.offset:.2f} s "
                f"lasted {fault.duration:.2f} s\n"
            )
        shown[number] = not fault.ongoing
        sys.stderr.flush()
