"""The live hand while recording: three synthetic cameras at 60 fps into a session, and the hand
reconstructed from the newest frame set (``core.pipeline.live_hand``) at the same time.

Run: ``.venv/bin/python benchmarks/bench_live_hand.py [--seconds 60] [--loop-frames 60]``.
Prints the live hand's rate (results per second, goal >= 30), its latency (capture to
result), the share of complete hands, the frame sets skipped (latest-wins), and the
recorder's counters per camera (goal: 0 dropped, 0 discarded), with the CPU the recording
process used. The loop is rendered once and cached (``~/.cache/handle-app/synthetic``).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path

from handle_app.core.capture.recorder import Recorder, RecorderOptions
from handle_app.core.capture.source import Frame
from handle_app.core.capture.synthetic import default_cache_dir, prerender_loop, synthetic_cameras
from handle_app.core.pipeline.live_hand import LiveHand
from handle_app.core.synth.rig import thesis_rig
from handle_app.core.synth.synthesize import synthetic_calibration


def _cpu_seconds() -> float:
    times = os.times()
    return times.user + times.system


def main() -> None:
    """Record ``--seconds`` with the live hand running and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--loop-frames", type=int, default=60)
    parser.add_argument("--motion", default="tip-to-tip")
    args = parser.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load {os.getloadavg()[0]:.2f}"
    )
    loop = prerender_loop(
        args.motion, args.loop_frames, cache_dir=default_cache_dir(), workers=os.cpu_count() or 1
    )
    calibration = synthetic_calibration(thesis_rig())
    rates: list[float] = []
    complete = results = 0
    with tempfile.TemporaryDirectory() as tmp:
        recorder = Recorder(synthetic_cameras(loop), options=RecorderOptions())
        with recorder:
            recorder.start_session(Path(tmp) / "bench_session", calibration)

            def source(after: int, timeout: float) -> tuple[int, Mapping[int, Frame]] | None:
                return recorder.latest_frame_set(after=after, timeout=timeout)

            with LiveHand(calibration, source) as live:
                while not live.stats().running and live.stats().error is None:
                    time.sleep(0.05)
                processed0 = live.stats().processed
                cpu0, wall0 = _cpu_seconds(), time.monotonic()
                last = None
                while time.monotonic() - wall0 < args.seconds and recorder.fault is None:
                    time.sleep(0.5)
                    stats = live.stats()
                    rates.append(stats.rate)
                    if stats.error:
                        break
                    latest = live.latest()
                    if latest is not None and latest is not last:
                        results += 1
                        complete += latest.configuration.model_complete
                        last = latest
                wall = time.monotonic() - wall0
                final = live.stats()
                cpu = _cpu_seconds() - cpu0
            report = recorder.stop_session()
    processed = final.processed - processed0
    print(f"load after: {os.getloadavg()[0]:.2f}")
    print(
        f"live hand: {processed} frame sets in {wall:.1f} s = {processed / wall:.1f} per s "
        f"(median of the 2 s rate {statistics.median(rates) if rates else 0:.1f}, lowest "
        f"{min(rates[4:] or rates or [0]):.1f}); latency {final.latency * 1e3:.0f} ms; "
        f"skipped {final.skipped}; failed {final.failed}; error {final.error}"
    )
    print(f"complete hands in the results sampled: {complete} of {results}")
    print(f"recorded {report.seconds:.1f} s: {report.frame_sets} frame sets, {report.complete} complete")
    for camera_id, cam in sorted(report.cameras.items()):
        print(f"camera {camera_id}: captured {cam.frames}, dropped {cam.dropped}, discarded {cam.discarded}")
    print(f"CPU: {cpu / wall:.2f} cores in the recording process (the live hand's worker not counted)")


if __name__ == "__main__":
    main()
