"""The exact assignment against brute force over every one-to-one matching."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from handle_app.core.stereo.assignment import AssignmentOptions, Candidate, solve_assignment


def brute_force(candidates: list[Candidate], n_right: int, options: AssignmentOptions) -> float:
    """Least cost over all subsets of candidates that use every blob at most once."""
    lefts = {c.left for c in candidates}
    rights = {c.right for c in candidates}
    best = np.inf
    for k in range(len(candidates) + 1):
        for subset in itertools.combinations(candidates, k):
            if len({c.left for c in subset}) < k or len({c.right for c in subset}) < k:
                continue
            cost = sum(c.cost for c in subset) + options.unmatched_cost * (len(lefts) + len(rights) - 2 * k)
            best = min(best, cost)
    return best


@pytest.mark.parametrize("seed", range(12))
def test_assignment_is_the_least_cost_matching(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_left, n_right = rng.integers(1, 5, 2)
    candidates = [
        Candidate(i, j, float(rng.uniform(0, 2)))
        for i in range(n_left)
        for j in range(n_right)
        if rng.uniform() < 0.7
    ]
    options = AssignmentOptions(ambiguity_margin=0.0)
    result = solve_assignment(candidates, options=options)
    assert result.exact
    assert result.cost == pytest.approx(brute_force(candidates, int(n_right), options))
    chosen = result.matches + result.ambiguous
    assert len({c.left for c in chosen}) == len(chosen) == len({c.right for c in chosen})


def test_equal_alternatives_are_ambiguous() -> None:
    candidates = [Candidate(0, 0, 0.5), Candidate(0, 1, 0.52)]
    result = solve_assignment(candidates)
    assert result.matches == []
    assert result.ambiguous == [Candidate(0, 0, 0.5)]
    clear = solve_assignment([Candidate(0, 0, 0.1), Candidate(0, 1, 1.0)])
    assert clear.matches == [Candidate(0, 0, 0.1)]


def test_crossing_matches_cost_extra() -> None:
    straight = [Candidate(0, 0, 0.5), Candidate(1, 1, 0.5)]
    crossed = [Candidate(0, 1, 0.5), Candidate(1, 0, 0.5)]
    crossing = {(crossed[0], crossed[1]): True, (crossed[1], crossed[0]): True}
    result = solve_assignment(straight + crossed, crossing=crossing)
    assert sorted(result.matches, key=lambda c: c.left) == straight


def test_no_candidates_give_no_matches() -> None:
    result = solve_assignment([])
    assert result.matches == [] and result.ambiguous == [] and result.exact
