"""Exact minimum-cost one-to-one assignment of a few left blobs to a few right blobs.

A stereo pair's blobs of one colour and kind (at most a handful: four finger markers,
three wrist markers, perhaps a spurious region) are matched by the matching of least
total cost, where

    cost = sum of the chosen candidates' costs
         + ``unmatched_cost`` for every blob left without a partner
         + ``crossing_cost`` for every two chosen matches on one row whose order
           differs between the images (the ordering constraint)

The candidate graph is split into connected components and each component solved
exactly by depth-first search with a bound. A component so large that the search
would pass ``MAX_SEARCH_NODES`` (never with the glove's few markers a colour) is
solved greedily instead, cheapest candidate first, each blob used once; the result
says so.

A chosen match is *ambiguous* when the best assignment that does without it costs no
more than ``ambiguity_margin`` above the best one: two explanations of the images
are then equally good, and the match is left out rather than guessed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

MAX_SEARCH_NODES = 200_000


@dataclass(frozen=True)
class Candidate:
    """One possible correspondence.

    Attributes:
        left, right: blob indices in the left and right lists.
        cost: its own cost (epipolar and third-view residuals), >= 0.
    """

    left: int
    right: int
    cost: float


@dataclass(frozen=True)
class AssignmentOptions:
    """Costs of the assignment (see the module docstring).

    Attributes:
        unmatched_cost: per blob without a partner; above half the largest candidate
            cost, so that every candidate that can be used is.
        crossing_cost: per pair of chosen matches violating the ordering constraint.
        ambiguity_margin: a match whose best alternative costs no more than this
            extra is ambiguous and left out.
    """

    unmatched_cost: float = 1.5
    crossing_cost: float = 0.25
    ambiguity_margin: float = 0.1


@dataclass(frozen=True)
class Assignment:
    """The solved assignment.

    Attributes:
        matches: the chosen candidates (unambiguous ones).
        ambiguous: chosen candidates left out as ambiguous.
        cost: total cost of the best assignment (ambiguous matches included).
        exact: False where a component was solved greedily.
    """

    matches: list[Candidate] = field(default_factory=list)
    ambiguous: list[Candidate] = field(default_factory=list)
    cost: float = 0.0
    exact: bool = True


def _components(candidates: Sequence[Candidate]) -> list[list[Candidate]]:
    """Connected components of the bipartite candidate graph, as candidate lists."""
    parent: dict[tuple[str, int], tuple[str, int]] = {}

    def find(node: tuple[str, int]) -> tuple[str, int]:
        parent.setdefault(node, node)
        while parent[node] != node:
            parent[node] = parent[parent[node]]
            node = parent[node]
        return node

    for c in candidates:
        a, b = find(("l", c.left)), find(("r", c.right))
        if a != b:
            parent[a] = b
    groups: dict[tuple[str, int], list[Candidate]] = {}
    for c in candidates:
        groups.setdefault(find(("l", c.left)), []).append(c)
    return list(groups.values())


class _Search:
    """Depth-first search over one component's partial matchings."""

    def __init__(
        self,
        candidates: list[Candidate],
        crosses: dict[tuple[Candidate, Candidate], bool],
        options: AssignmentOptions,
    ) -> None:
        self.lefts = sorted({c.left for c in candidates})
        self.n_right = len({c.right for c in candidates})
        self.by_left = {
            i: sorted((c for c in candidates if c.left == i), key=lambda c: c.cost) for i in self.lefts
        }
        self.crosses = crosses
        self.options = options
        self.nodes = 0
        self.best_cost = np.inf
        self.best: list[Candidate] = []
        self.forbidden: Candidate | None = None

    def run(self, forbidden: Candidate | None = None) -> tuple[float, list[Candidate]] | None:
        """The least cost and its matches, or None when the node budget ran out."""
        self.forbidden = forbidden
        self.best_cost = np.inf
        self.best = []
        self.nodes = 0
        try:
            self._visit(0, [], set(), 0.0)
        except _BudgetExceededError:
            return None
        return self.best_cost, self.best

    def _visit(self, k: int, chosen: list[Candidate], used: set[int], cost: float) -> None:
        self.nodes += 1
        if self.nodes > MAX_SEARCH_NODES:
            raise _BudgetExceededError
        if cost >= self.best_cost:
            return
        if k == len(self.lefts):
            total = cost + self.options.unmatched_cost * (self.n_right - len(used))
            if total < self.best_cost:
                self.best_cost, self.best = total, list(chosen)
            return
        for c in self.by_left[self.lefts[k]]:
            if c.right in used or c == self.forbidden:
                continue
            extra = c.cost + self.options.crossing_cost * sum(self.crosses.get((m, c), False) for m in chosen)
            chosen.append(c)
            used.add(c.right)
            self._visit(k + 1, chosen, used, cost + extra)
            used.discard(c.right)
            chosen.pop()
        self._visit(k + 1, chosen, used, cost + self.options.unmatched_cost)


class _BudgetExceededError(Exception):
    pass


def _greedy(candidates: list[Candidate]) -> list[Candidate]:
    chosen: list[Candidate] = []
    used_left: set[int] = set()
    used_right: set[int] = set()
    for c in sorted(candidates, key=lambda c: c.cost):
        if c.left not in used_left and c.right not in used_right:
            chosen.append(c)
            used_left.add(c.left)
            used_right.add(c.right)
    return chosen


def single_outcome(cost: float, options: AssignmentOptions) -> tuple[float, bool, bool]:
    """A component of one candidate of cost ``cost`` solved in closed form:
    ``(component cost, matched, ambiguous)``.

    What :class:`_Search` finds for it, without building the search: the candidate
    costs ``c``, leaving both blobs unmatched ``2 * unmatched_cost``; the search tries
    the candidate first and keeps it unless leaving it is cheaper (ties keep it); a
    kept match is ambiguous when leaving it costs at most ``ambiguity_margin`` more.
    """
    unmatched = options.unmatched_cost
    best_cost, best = math.inf, False
    if cost < best_cost:  # the search's first leaf: the candidate taken
        best_cost, best = cost, True
    if unmatched < best_cost and 2.0 * unmatched < best_cost:  # its second: both blobs left
        return 2.0 * unmatched, False, False
    if not best:
        return best_cost, False, False
    if 2.0 * unmatched <= best_cost + options.ambiguity_margin:  # the best without it
        return best_cost, False, True
    return best_cost, True, False


def _solve_single(
    candidate: Candidate, options: AssignmentOptions
) -> tuple[float, list[Candidate], list[Candidate]]:
    """:func:`single_outcome` of a one-candidate component: (cost, matches, ambiguous)."""
    cost, matched, ambiguous = single_outcome(candidate.cost, options)
    return cost, [candidate] if matched else [], [candidate] if ambiguous else []


def solve_assignment(
    candidates: Sequence[Candidate],
    *,
    crossing: dict[tuple[Candidate, Candidate], bool] | None = None,
    options: AssignmentOptions | None = None,
) -> Assignment:
    """The minimum-cost one-to-one assignment of ``candidates`` (module docstring).

    Args:
        candidates: the possible correspondences; a blob may appear in several.
        crossing: ``(a, b) -> True`` where matches ``a`` and ``b`` together violate
            the ordering constraint (both orders of the key should be given).
        options: the costs.

    Returns:
        The chosen matches, the ambiguous ones left out, and whether it was exact.
    """
    options = options or AssignmentOptions()
    crossing = crossing or {}
    result = Assignment()
    matches: list[Candidate] = []
    ambiguous: list[Candidate] = []
    total = 0.0
    exact = True
    lefts, rights = {c.left for c in candidates}, {c.right for c in candidates}
    if len(lefts) == len(candidates) and len(rights) == len(candidates):
        # no two candidates share a blob: every one is a component of its own
        components = [[c] for c in candidates]
    else:
        components = _components(candidates)
    for component in components:
        if len(component) == 1:  # the usual case: a blob with a single partner
            single_cost, single_matches, single_ambiguous = _solve_single(component[0], options)
            total += single_cost
            matches.extend(single_matches)
            ambiguous.extend(single_ambiguous)
            continue
        search = _Search(component, crossing, options)
        solved = search.run()
        if solved is None:
            exact = False
            matches.extend(_greedy(component))
            continue
        best_cost, best = solved
        total += best_cost
        for match in best:
            alternative = search.run(forbidden=match)
            if alternative is None or alternative[0] <= best_cost + options.ambiguity_margin:
                ambiguous.append(match)
            else:
                matches.append(match)
    result = Assignment(matches=matches, ambiguous=ambiguous, cost=total, exact=exact)
    return result
