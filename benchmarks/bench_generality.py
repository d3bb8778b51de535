"""Generality: processing over rig variants, against issue 11's goals.

Run: ``.venv/bin/python benchmarks/bench_generality.py [--random N] [--frames F] [--workers W]``

Renders the issue's named cases (:func:`~handle_app.core.synth.variants.named_variants`:
the thesis set-up, another fixture, 1280x960 cameras, the hand at 430 mm and 880 mm)
and ``N`` random variants (:func:`~handle_app.core.synth.variants.random_variant` of
seeds ``--seed`` .. ``--seed + N - 1``), each a session of ``F`` frame sets of one of
the hand motions in turn, processes each with ``handle-app process``'s pipeline, and
prints per variant and in total the goal metrics of
:mod:`handle_app.core.synth.evaluation` (labelled share of the markers two cameras
see cleanly, wrong labels, labels of unseen markers, 3D marker error median and p95,
joint-centre and flexion-angle medians) overall and by depth band, with the goals.

Then the processing rate on a 640x480 and a 1280x960 variant (the session cycled to
``--rate-frames`` frame sets), beside the thesis-order baseline of
``bench_process.py``. Any variant is reproduced with ``handle-app synth --variant SEED``
(``--motion`` and ``--frames`` as printed); the named ones with the options printed.

Defaults (5 named + 12 random variants of 24 frame sets) take about 10 minutes on two
idle cores. Note ``uptime``'s load with every figure.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass, fields
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from bench_process import _image_paths, baseline_rate
from handle_app.core.errors import HandleError
from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.core.synth.evaluation import (
    DEPTH_BANDS,
    GOALS,
    Metrics,
    SessionEvaluation,
    evaluate_session,
    goal_failures,
)
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session
from handle_app.core.synth.variants import Variant, named_variants, random_variant
from long_session import long_session

MOTIONS = (Motion.TIP_TO_TIP, Motion.FINGER_FLEX, Motion.WRIST, Motion.OBJECT_ROTATION)
NAMED_OPTIONS = {
    "thesis": "",
    "fixture": "--fixture 22,26,38",
    "1280x960": "--resolution 1280x960",
    "430mm": "--distance 430",
    "880mm": "--distance 880",
}
"""How ``handle-app synth`` reproduces each named variant."""


@dataclass
class VariantRun:
    """One variant's session and its evaluation."""

    name: str
    variant: Variant
    motion: Motion
    fps: float
    evaluation: SessionEvaluation
    render_seconds: float
    process_seconds: float
    error: str = ""


def _fmt(value: float, digits: int = 2) -> str:
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def _pct(value: float) -> str:
    return "-" if math.isnan(value) else f"{100 * value:.1f}"


def _row(name: str, m: Metrics, extra: str = "") -> str:
    return (
        f"{name:<14} {m.eligible:>6} {_pct(m.labelled_share):>6} {_pct(m.wrong_share):>6} "
        f"{m.labelled_unseen:>6} {_fmt(m.marker_median):>6} {_fmt(m.marker_p95):>6} "
        f"{_fmt(m.joint_median):>6} {_fmt(m.flexion_median):>6} {extra}"
    )


HEADER = (
    f"{'variant':<14} {'elig.':>6} {'lab.%':>6} {'wrong%':>6} {'unseen':>6} {'med':>6} {'p95':>6} "
    f"{'joint':>6} {'flex':>6}"
)


def run_variant(
    name: str, variant: Variant, *, motion: Motion, frames: int, fps: float, workers: int, folder: Path
) -> VariantRun:
    """Render, process and evaluate one variant."""
    path = folder / name
    start = time.perf_counter()
    result = synthesize_session(
        path, SynthOptions(motion, frames, seed=0, fps=fps, workers=workers, variant=variant)
    )
    rendered = time.perf_counter()
    session = Session.open(path)
    error = ""
    try:
        process_session(session, ProcessingOptions(workers=workers))
    except HandleError as exc:
        error = str(exc)
    processed = time.perf_counter()
    evaluation = evaluate_session(session, result.truth)
    return VariantRun(name, variant, motion, fps, evaluation, rendered - start, processed - rendered, error)


def print_runs(runs: list[VariantRun]) -> SessionEvaluation:
    """The table per variant; returns everything pooled."""
    print(HEADER + "  base  render/process s  variant")
    total = SessionEvaluation()
    for run in runs:
        e = run.evaluation
        extra = f"{e.base_frames:>3}/{e.frame_sets:<3} {run.render_seconds:6.1f} {run.process_seconds:5.1f}  "
        print(_row(run.name, e.overall, extra + run.variant.summary()))
        if run.error:
            print(f"{'':<14} processing failed: {run.error}")
        total.add(e)
    return total


def print_totals(total: SessionEvaluation) -> None:
    """Totals overall and by band, and the goals they miss."""
    print()
    print(HEADER + "  (goals: lab. >= 95 %, wrong <= 1 %, unseen 0; accuracy per band)")
    print(_row("all", total.overall))
    for band in DEPTH_BANDS:
        goal = GOALS[band]
        limits = f"goals: med <= {goal.marker_median_mm:g}, p95 <= {goal.marker_p95_mm:g}, "
        limits += f"joint <= {goal.joint_median_mm:g}, flex <= {goal.flexion_median_deg:g}"
        print(_row(band, total.bands[band], limits))
    failures = goal_failures(total)
    print()
    print("goals met" if not failures else "goals missed:\n  " + "\n  ".join(failures))
    examples = total.overall.examples
    if examples:
        print("examples: " + "; ".join(examples[:4]))


def processing_rate(run: VariantRun, folder: Path, frames: int, workers: int) -> str:
    """Our rate and the thesis-order baseline's on ``run``'s session cycled to ``frames``."""
    long = long_session(folder / run.name, folder / f"{run.name}-rate", frames)
    paths = _image_paths(long)
    baseline = baseline_rate(long, paths)
    summary = process_session(long, ProcessingOptions(workers=workers, overwrite=True))
    ours = summary.frame_sets / summary.seconds
    w, h = run.variant.image_size
    return (
        f"{w}x{h} ({run.name}, {len(paths)} frame sets): handle-app process ({workers} workers) "
        f"{ours:.1f} frame sets/s, thesis-order baseline (1 thread) {baseline:.1f}/s, "
        f"{ours / baseline:.1f}x (goal >= 3x at 640x480); load {os.getloadavg()[0]:.2f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--random", type=int, default=12, metavar="N", help="random variants (12)")
    parser.add_argument("--seed", type=int, default=0, help="the first random variant's seed (0)")
    parser.add_argument("--frames", type=int, default=24, help="frame sets per variant (24)")
    parser.add_argument(
        "--fps", type=float, default=15.0, help="frame rate of the motions (15: 1.6 s of motion)"
    )
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--no-named", action="store_true", help="only the random variants")
    parser.add_argument(
        "--rate-frames", type=int, default=120, help="frame sets of the rate sessions (0: none)"
    )
    parser.add_argument(
        "--keep", type=Path, metavar="DIR", help="render into DIR (new) and keep the sessions"
    )
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"load average {os.getloadavg()[0]:.2f}; workers {args.workers}"
    )
    if "thesis_pairs" in {f.name for f in fields(ProcessingOptions)}:
        print("(processing offers thesis_pairs; this run uses its default)")
    cases: list[tuple[str, Variant]] = [] if args.no_named else list(named_variants().items())
    cases += [(f"v{s}", random_variant(s)) for s in range(args.seed, args.seed + args.random)]
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="handle-generality-") as tmp:
        folder = args.keep if args.keep is not None else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        runs = []
        for k, (name, variant) in enumerate(cases):
            motion = MOTIONS[k % len(MOTIONS)]
            fps = args.fps
            runs.append(
                run_variant(
                    name,
                    variant,
                    motion=motion,
                    frames=args.frames,
                    fps=fps,
                    workers=args.workers,
                    folder=folder,
                )
            )
            run = runs[-1]
            how = NAMED_OPTIONS.get(name, f"--variant {name[1:]}")
            how = (
                f"handle-app synth --motion {motion.value} --frames {args.frames} --fps {fps:g} {how}".strip()
            )
            print(
                f"  {name}: {how}; render {run.render_seconds:.1f} s, process {run.process_seconds:.1f} s; "
                f"load {os.getloadavg()[0]:.2f}",
                flush=True,
            )
        print()
        total = print_runs(runs)
        print_totals(total)
        print(f"\nrendering and processing took {time.perf_counter() - started:.0f} s")
        if args.rate_frames > 0:
            print()
            for size in ((640, 480), (1280, 960)):
                run_of_size = next((r for r in runs if r.variant.image_size == size and not r.error), None)
                if run_of_size is not None:
                    print(processing_rate(run_of_size, folder, args.rate_frames, args.workers), flush=True)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
