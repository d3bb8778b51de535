"""The stereo stage's batched shortcuts against the general code they stand in for."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from handle_app.core.errors import ProcessingError
from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.stereo import assignment as sa
from handle_app.core.stereo.assignment import AssignmentOptions, Candidate, solve_assignment
from handle_app.core.stereo.merge import _merge_options, mergeable
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.stereo.reconstruct import check_detections
from handle_app.core.stereo.rig import StereoRig
from helpers.stereo_scenes import synth_stereo_rig

OPTION_SETS = [
    AssignmentOptions(),
    AssignmentOptions(unmatched_cost=0.4, ambiguity_margin=0.0),
    AssignmentOptions(unmatched_cost=2.0, crossing_cost=1.0, ambiguity_margin=1.0),
]


@pytest.fixture(scope="module")
def rig() -> StereoRig:
    return synth_stereo_rig()


def _search_everything(
    candidates: list[Candidate], crossing: dict[tuple[Candidate, Candidate], bool], options: AssignmentOptions
) -> tuple[list[Candidate], list[Candidate], float]:
    """solve_assignment as it was before the one-candidate shortcut: the search for every component."""
    matches: list[Candidate] = []
    ambiguous: list[Candidate] = []
    total = 0.0
    for component in sa._components(candidates):
        search = sa._Search(component, crossing, options)
        solved = search.run()
        assert solved is not None
        best_cost, best = solved
        total += best_cost
        for match in best:
            alternative = search.run(forbidden=match)
            (
                ambiguous
                if alternative is None or alternative[0] <= best_cost + options.ambiguity_margin
                else matches
            ).append(match)
    return matches, ambiguous, total


@pytest.mark.parametrize("options", OPTION_SETS)
def test_one_candidate_components_solve_as_the_search_does(options: AssignmentOptions) -> None:
    costs = [0.0, 1e-9, 0.5, 1.4, 1.5, 1.6, 2.9, 3.0, 3.05, 3.1, 10.0, np.inf]
    costs += [float(c) for c in np.random.default_rng(1).uniform(0.0, 5.0, 200)]
    for cost in costs:
        candidate = Candidate(0, 0, cost)
        expected = _search_everything([candidate], {}, options)
        got = solve_assignment([candidate], options=options)
        assert (got.matches, got.ambiguous, got.cost) == expected, cost


@pytest.mark.parametrize("options", OPTION_SETS)
def test_mixed_components_solve_as_the_search_does(options: AssignmentOptions) -> None:
    rng = np.random.default_rng(2)
    for _ in range(150):
        n_left, n_right = rng.integers(1, 6, 2)
        pairs = [(i, j) for i in range(n_left) for j in range(n_right) if rng.random() < 0.35]
        candidates = [Candidate(int(i), int(j), float(rng.uniform(0.0, 3.0))) for i, j in pairs]
        crossing = {(a, b): True for a, b in itertools.permutations(candidates, 2) if rng.random() < 0.1}
        got = solve_assignment(candidates, crossing=crossing, options=options)
        matches, ambiguous, total = _search_everything(candidates, crossing, options)
        assert sorted(got.matches, key=str) == sorted(matches, key=str)
        assert sorted(got.ambiguous, key=str) == sorted(ambiguous, key=str)
        assert got.cost == pytest.approx(total, abs=1e-12)


def _random_points(rng: np.random.Generator, n: int) -> list[MarkerPoint]:
    colors = ("red", "blue")
    out = []
    for _ in range(n):
        blobs = {1: int(rng.integers(3))} if rng.random() < 0.5 else {}
        if rng.random() < 0.7:
            blobs[2] = int(rng.integers(3))
        out.append(
            MarkerPoint(
                position=rng.normal([0.0, 0.0, 600.0], 6.0, 3),
                color=colors[int(rng.integers(2))],
                kind=MarkerKind.WRIST if rng.random() < 0.2 else MarkerKind.FINGER,
                pairs=frozenset({1}),
                blobs=blobs,
            )
        )
    return out


def test_merge_options_are_the_mergeable_pairs() -> None:
    rng = np.random.default_rng(3)
    thresholds = (6.0, 3.0, 7.0)
    for _ in range(60):
        first, second = (
            _random_points(rng, int(rng.integers(0, 9))),
            _random_points(rng, int(rng.integers(0, 9))),
        )
        expected = [
            (float(np.linalg.norm(a.position - b.position)), i, j)
            for i, a in enumerate(first)
            for j, b in enumerate(second)
            if mergeable(a, b, thresholds)
        ]
        assert _merge_options(first, second, thresholds) == expected


def _blob(x: float, y: float, color: str = "red") -> Blob:
    return Blob(np.array([x, y]), 30.0, 1.0, color)


def test_valid_detections_pass(rig: StereoRig) -> None:
    detections = {
        c: CameraDetections(c, {"red": [_blob(10.0, 20.0), _blob(-0.5, 479.5)], "blue": []})
        for c in (1, 2, 3)
    }
    check_detections(detections, rig)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (Blob(np.array([1.0, 2.0, 3.0]), 30.0, 1.0, "red"), "red blob 2: centroid"),
        (Blob(np.array([np.inf, 2.0]), 30.0, 1.0, "red"), "red blob 2: centroid"),
        (Blob(np.array([700.0, 2.0]), 30.0, 1.0, "red"), "red blob 2: centroid"),
        (Blob(np.array([1.0, 2.0]), 30.0, 1.0, "blue"), "red blob 2 says it is blue"),
        (Blob(np.array([1.0, 2.0]), 30.0, 1.0, "red", kind="finger"), "red blob 2: kind"),  # type: ignore[arg-type]
    ],
)
def test_one_bad_blob_among_good_ones_is_named(rig: StereoRig, bad: Blob, message: str) -> None:
    detections = {
        1: CameraDetections(1, {"blue": [_blob(5.0, 5.0, "blue")]}),
        2: CameraDetections(2, {"red": [_blob(1.0, 1.0), _blob(2.0, 2.0), bad, _blob(3.0, 3.0)]}),
    }
    with pytest.raises(ProcessingError, match=f"camera 2, {message}"):
        check_detections(detections, rig)


@pytest.mark.parametrize("camera", [1, 2, 3])
def test_pixels_are_the_projections(rig: StereoRig, camera: int) -> None:
    points = np.random.default_rng(camera).normal([0.0, 0.0, 600.0], [150.0, 100.0, 80.0], (40, 3))
    view = rig.view(camera)
    np.testing.assert_array_equal(view.pixels(points), view.project(points)[0])
    assert view.pixels(np.zeros((0, 3))).shape == (0, 2)
