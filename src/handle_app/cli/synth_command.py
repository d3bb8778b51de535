"""``handle-app synth``: render a synthetic session with exact ground truth."""

from __future__ import annotations

import argparse
from pathlib import Path

from handle_app.cli.progress import ProgressBar
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.sensor import JPEG_QUALITY, NOISE_SIGMA


def add_synth(subparsers: argparse._SubParsersAction) -> None:
    """Register ``synth``."""
    parser = subparsers.add_parser(
        "synth",
        help="render a synthetic session with ground truth",
        description="Render MOTION through the thesis's three calibrated cameras and write a "
        "session in the session format, with ground_truth.json beside its files. Motions: "
        + ", ".join(m.value for m in Motion)
        + ".",
    )
    parser.add_argument("output", type=Path, metavar="OUT_DIR", help="new session folder (must not exist)")
    parser.add_argument("--motion", required=True, metavar="NAME", help="the motion to render")
    parser.add_argument("--frames", type=int, required=True, metavar="N", help="frame sets to render")
    parser.add_argument("--seed", type=int, default=0, help="seed of the motion and the noise (0)")
    parser.add_argument(
        "--noise", type=float, default=NOISE_SIGMA, metavar="SIGMA", help=f"sensor noise ({NOISE_SIGMA:g})"
    )
    parser.add_argument("--fps", type=float, default=60.0, help="frame rate (60)")
    parser.add_argument("--jpeg-quality", type=int, default=JPEG_QUALITY, help=f"({JPEG_QUALITY})")
    parser.add_argument("--workers", type=int, default=None, help="rendering processes (one per core)")
    parser.set_defaults(run=run_synth)


def run_synth(args: argparse.Namespace) -> int:
    """Run ``synth``."""
    from handle_app.core.synth.synthesize import SynthOptions, synthesize_session  # noqa: PLC0415

    options = SynthOptions(
        motion=Motion.parse(args.motion),
        frames=args.frames,
        seed=args.seed,
        noise_sigma=args.noise,
        fps=args.fps,
        jpeg_quality=args.jpeg_quality,
        workers=args.workers,
    )
    bar = ProgressBar(f"rendering {options.motion.value}")
    result = synthesize_session(args.output, options, progress=bar)
    seconds = bar.close()
    visible = ", ".join(f"camera {c}: {n}" for c, n in sorted(result.visible_markers.items()))
    print(
        f"{args.output}: {options.frames} frame sets of '{options.motion.value}' in {seconds:.1f} s "
        f"({options.frames / seconds:.1f} frame sets/s); visible markers {visible}"
    )
    return 0
