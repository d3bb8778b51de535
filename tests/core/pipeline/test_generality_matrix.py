"""Issue 11's goals on a matrix of rig variants: the whole pipeline, against exact truth.

Each case renders a short session of one variant (:mod:`handle_app.core.synth.variants`),
processes it as ``handle-app process`` does and checks the goal metrics of
:mod:`handle_app.core.synth.evaluation`: of the markers two cameras see cleanly at
least 95 % labelled, at most 1 % of labels wrong, none labelled that fewer than two
cameras show; 3D marker error median <= 0.5 mm and p95 <= 1.5 mm at 400-700 mm
(``FAR_FACTOR`` times that at ~1000 mm); joint-centre and flexion medians <= 2 mm and 2
degrees (``FAR_MODEL_FACTOR`` times at ~1000 mm).

Kept cheap (a few frame sets each). The cases today's processing does not meet are
marked ``xfail(strict=False)`` with the cause; the lead tightens them as the processing
work of issue 11 lands.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import pytest

from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.core.synth.evaluation import SessionEvaluation, evaluate_session, goal_failures
from handle_app.core.synth.glove import Fixture
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session
from handle_app.core.synth.variants import (
    Background,
    LightingKind,
    Orientation,
    Variant,
    named_variants,
    random_variant,
    with_markers,
    with_resolution,
)

FRAMES = 6
FPS = 10.0

NAMED = named_variants()
THESIS = NAMED["thesis"]
SCALENE_MOUNTED = Fixture.triangle(18.0, 34.0, 28.0, turn_deg=8.0, tilt_deg=-6.0)

CASES: dict[str, tuple[Variant, Motion]] = {
    "thesis": (THESIS, Motion.TIP_TO_TIP),
    "fixture": (NAMED["fixture"], Motion.FINGER_FLEX),
    "fixture-measured": (
        replace(NAMED["fixture"], name="fixture-measured", measured_fixture=True),
        Motion.TIP_TO_TIP,
    ),
    "fixture-mounted": (replace(THESIS, name="fixture-mounted", fixture=SCALENE_MOUNTED), Motion.TIP_TO_TIP),
    "markers-8-18": (replace(with_markers(THESIS, 8.0, 18.0), name="markers-8-18"), Motion.FINGER_FLEX),
    "1280x720": (
        replace(with_resolution(THESIS, (1280, 720)), name="1280x720", distance=700.0),
        Motion.TIP_TO_TIP,
    ),
    "1280x960": (NAMED["1280x960"], Motion.FINGER_FLEX),
    "430mm": (NAMED["430mm"], Motion.TIP_TO_TIP),
    "1000mm": (replace(THESIS, name="1000mm", distance=1000.0), Motion.TIP_TO_TIP),
    "horizontal": (
        replace(THESIS, name="horizontal", orientation=Orientation.HORIZONTAL),
        Motion.FINGER_FLEX,
    ),
    "textured-wall": (
        replace(THESIS, name="textured-wall", background=Background.TEXTURED),
        Motion.TIP_TO_TIP,
    ),
    "warm-grey-wall": (
        replace(THESIS, name="warm-grey-wall", lighting=LightingKind.WARM, background=Background.GREY),
        Motion.FINGER_FLEX,
    ),
    "dark-bright-object": (
        replace(
            THESIS, name="dark-bright-object", lighting=LightingKind.DARK, background=Background.BRIGHT_OBJECT
        ),
        Motion.FINGER_FLEX,
    ),
    "random-3": (random_variant(3), Motion.TIP_TO_TIP),
    "random-7": (random_variant(7), Motion.FINGER_FLEX),
}

WALL = (
    "a wall behind the hand (not the black cloth) biases the wrist markers' 3D positions "
    "(segmentation or centroids assume a dark surround; not yet diagnosed)"
)
XFAIL: dict[tuple[str, str], str] = {
    ("1280x720", "accuracy"): "labels meet the goals; the 3D accuracy goal is missed (not yet diagnosed)",
    ("textured-wall", "accuracy"): WALL + ": w3 about 6 mm off, 3D median about 0.7 mm (0.28 on black)",
    ("warm-grey-wall", "accuracy"): WALL,
    ("random-3", "labels"): (
        "accuracy meets the goals; 17 % labelled: the fixture sits at the images' bottom edge and w3 is "
        "seen cleanly by no camera (cut by camera 2's border, one region with w2 in camera 1 and with w1 "
        "in camera 3), so its point is 5.4 mm off, the measured triangle does not match and 5 of 6 frame "
        "sets have no base frame (segmentation: a region cut by the border, or of two markers, is taken "
        "for one marker's centroid; h-labels, session 4)"
    ),
}
"""(case, goal) pairs today's processing misses, and why (main at the end of the third session;
every other case must meet its goals)."""


@dataclass
class Processed:
    """One case's evaluation and the first problems processing reported."""

    name: str
    evaluation: SessionEvaluation
    problems: list[str]

    def expect_failure(self, request: pytest.FixtureRequest, goal: str) -> None:
        """Mark the ``goal`` test xfail where today's processing does not meet it for this case."""
        reason = XFAIL.get((self.name, goal))
        if reason is not None:
            request.applymarker(pytest.mark.xfail(strict=False, reason=reason))


@pytest.fixture(scope="module", params=list(CASES))
def processed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Processed:
    variant, motion = CASES[request.param]
    path: Path = tmp_path_factory.mktemp("generality") / request.param
    result = synthesize_session(path, SynthOptions(motion, FRAMES, fps=FPS, workers=1, variant=variant))
    session = Session.open(path)
    summary = process_session(session, ProcessingOptions(workers=2))
    return Processed(request.param, evaluate_session(session, result.truth), summary.problems[:2])


def test_the_variant_shows_the_hand(processed: Processed) -> None:
    """The rendering itself: most markers are seen cleanly by two cameras."""
    assert processed.evaluation.overall.eligible >= 0.7 * 23 * FRAMES


def test_labels_meet_the_goals(processed: Processed, request: pytest.FixtureRequest) -> None:
    processed.expect_failure(request, "labels")
    evaluation = processed.evaluation
    failures = [f for f in goal_failures(evaluation) if f.startswith("all:")]
    assert failures == [], "; ".join(failures + evaluation.overall.examples[:3] + processed.problems)


def test_accuracy_meets_the_goals(processed: Processed, request: pytest.FixtureRequest) -> None:
    processed.expect_failure(request, "accuracy")
    evaluation = processed.evaluation
    assert evaluation.overall.marker_errors, "no marker was labelled; " + "; ".join(processed.problems)
    failures = [f for f in goal_failures(evaluation) if not f.startswith("all:")]
    assert failures == [], "; ".join(failures)
