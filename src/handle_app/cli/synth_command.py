"""``handle-app synth``: render a synthetic session with exact ground truth."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from handle_app.cli.arguments import jpeg_quality, non_negative_number, positive_int, positive_number
from handle_app.cli.new_folder import removed_on_failure
from handle_app.cli.progress import ProgressBar
from handle_app.core.errors import SynthError
from handle_app.core.hand.anatomy import Handedness
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.sensor import JPEG_QUALITY, NOISE_SIGMA
from handle_app.core.synth.variants import (
    FIXTURE_SHAPES,
    RESOLUTIONS,
    Background,
    LightingKind,
    Orientation,
    Variant,
    parse_fixture,
    random_variant,
    scaled_hand,
    with_markers,
    with_resolution,
)

NO_GLOVE_MOTIONS = frozenset({Motion.ROD, Motion.CHECKERBOARD, Motion.COLOR_PLATES})
"""Motions that render no glove: their glove-marker counts would read as nothing seen."""


def add_synth(subparsers: argparse._SubParsersAction) -> None:
    """Register ``synth``."""
    parser = subparsers.add_parser(
        "synth",
        help="render a synthetic session with ground truth",
        description="Render MOTION through three calibrated cameras (by default the thesis's) and write "
        "a session in the session format, with ground_truth.json beside its files. Motions: "
        + ", ".join(m.value for m in Motion)
        + ". --variant SEED draws another rig, glove, hand and scene from SEED; the options after it "
        "change one thing of the variant (or of the thesis set-up).",
    )
    parser.add_argument("output", type=Path, metavar="OUT_DIR", help="new session folder (must not exist)")
    parser.add_argument("--motion", required=True, metavar="NAME", help="the motion to render")
    parser.add_argument(
        "--frames", type=positive_int, required=True, metavar="N", help="frame sets to render"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the motion and the noise (0)")
    parser.add_argument(
        "--noise",
        type=non_negative_number,
        default=NOISE_SIGMA,
        metavar="SIGMA",
        help=f"sensor noise ({NOISE_SIGMA:g})",
    )
    parser.add_argument("--fps", type=positive_number, default=60.0, help="frame rate (60)")
    parser.add_argument(
        "--jpeg-quality", type=jpeg_quality, default=JPEG_QUALITY, help=f"1 to 100 ({JPEG_QUALITY})"
    )
    parser.add_argument("--workers", type=int, default=None, help="rendering processes (one per core)")
    variant = parser.add_argument_group("rig variety")
    variant.add_argument("--variant", type=int, metavar="SEED", help="a random variant of everything below")
    variant.add_argument(
        "--resolution",
        metavar="WxH",
        help="camera image size: " + ", ".join(f"{w}x{h}" for w, h in RESOLUTIONS) + " (K scaled)",
    )
    variant.add_argument(
        "--fixture",
        metavar="SPEC",
        help=f"the wrist fixture: {', '.join(FIXTURE_SHAPES)}, or RADIAL,ULNAR,HEIGHT[,TURN,TILT] "
        "(mm, degrees)",
    )
    variant.add_argument("--markers", metavar="FINGER,WRIST", help="glove marker diameters in mm (6,15)")
    variant.add_argument("--hand-scale", type=float, metavar="S", help="the thesis hand scaled by S")
    variant.add_argument("--distance", type=float, metavar="MM", help="camera 2 to the middle of the hand")
    variant.add_argument("--orientation", choices=[o.value for o in Orientation], help="how the hand is held")
    variant.add_argument("--lighting", choices=[k.value for k in LightingKind], help="the lighting")
    variant.add_argument("--background", choices=[b.value for b in Background], help="the background")
    variant.add_argument(
        "--measured-fixture",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write the fixture as <fixture> into hand_dimensions.xml",
    )
    variant.add_argument(
        "--hand", choices=[h.value for h in Handedness], help="the hand wearing the glove (right)"
    )
    variant.add_argument(
        "--declare-hand",
        action="store_true",
        help="write which hand it is as <hand> into hand_dimensions.xml (else processing tells it)",
    )
    parser.set_defaults(run=run_synth)


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise SynthError(f"--resolution '{text}': give WIDTHxHEIGHT, e.g. 1280x960") from None
    return width, height


def variant_from_args(args: argparse.Namespace) -> Variant:
    """The variant the command line asks for."""
    variant = random_variant(args.variant) if args.variant is not None else Variant.thesis()
    if args.resolution is not None:
        variant = with_resolution(variant, _size(args.resolution))
    if args.fixture is not None:
        variant = replace(variant, fixture=parse_fixture(args.fixture, args.seed))
    markers = variant.hand.markers
    if args.hand_scale is not None:
        assert markers is not None
        variant = replace(
            variant,
            hand=scaled_hand(args.hand_scale, markers=(markers.finger_diameter, markers.wrist_diameter)),
        )
    if args.markers is not None:
        try:
            finger, wrist = (float(v) for v in args.markers.split(","))
        except ValueError:
            raise SynthError(f"--markers '{args.markers}': give FINGER,WRIST in mm, e.g. 6,15") from None
        variant = with_markers(variant, finger, wrist)
    if args.distance is not None:
        if not 200.0 <= args.distance <= 2000.0:
            raise SynthError(f"--distance {args.distance:g}: give 200 to 2000 mm")
        variant = replace(variant, distance=args.distance)
    if args.orientation is not None:
        variant = replace(variant, orientation=Orientation(args.orientation))
    if args.lighting is not None:
        variant = replace(variant, lighting=LightingKind(args.lighting))
    if args.background is not None:
        variant = replace(variant, background=Background(args.background))
    if args.measured_fixture is not None:
        variant = replace(variant, measured_fixture=args.measured_fixture)
    if args.hand is not None:
        variant = replace(variant, handedness=Handedness(args.hand))
    if args.declare_hand:
        variant = replace(variant, declared_hand=True)
    if not variant.is_thesis and variant.name == "thesis":
        variant = replace(variant, name="custom")
    return variant


def run_synth(args: argparse.Namespace) -> int:
    """Run ``synth``."""
    from handle_app.core.session import Session  # noqa: PLC0415
    from handle_app.core.synth.synthesize import SynthOptions, synthesize_session  # noqa: PLC0415

    options = SynthOptions(
        motion=Motion.parse(args.motion),
        frames=args.frames,
        seed=args.seed,
        noise_sigma=args.noise,
        fps=args.fps,
        jpeg_quality=args.jpeg_quality,
        workers=args.workers,
        variant=variant_from_args(args),
    )
    Session.check_new_folder(args.output)  # before the folder is made (and removed on failure)
    bar = ProgressBar(f"rendering {options.motion.value}")
    with removed_on_failure(args.output):
        try:
            result = synthesize_session(args.output, options, progress=bar)
        finally:
            seconds = bar.close()
    visible = ", ".join(f"camera {c}: {n}" for c, n in sorted(result.visible_markers.items()))
    glove = options.motion not in NO_GLOVE_MOTIONS
    print(
        f"{args.output}: {options.frames} frame sets of '{options.motion.value}' in {seconds:.1f} s "
        f"({options.frames / seconds:.1f} frame sets/s)"
        + (f"; visible glove markers {visible}" if glove else " (no glove in this motion)")
    )
    if not options.variant.is_thesis:
        print(f"variant {options.variant.name}: {options.variant.summary()}")
    return 0
