"""Prioritized planning: the arms one after another, earlier arms as moving obstacles.

CBS's fallback for crowded cells (Silver 2005; Erdmann and Lozano-Perez 1987):
in a priority order, each arm is planned with the same space-time low level
as CBS, and the paths of the arms before it are moving obstacles. The low
level knows moving obstacles only as constraints, so an arm's search is
repeated with the motions its path collides on added as constraints until
its path is clear of every earlier arm:

- a collision at step t with an arm h that is still moving forbids that
  motion at step t: ``(u, v, t)``, and at each of the next
  :data:`LOOK_AHEAD` steps at which it collides with h too (checked: a search
  told only t waits a step and meets h again, one more search per step);
- a collision with an arm h that already sits at its goal (from step T_h on)
  forbids the motion for good from T_h: ``(u, v, T_h, FOREVER)``, since h
  sits there for ever;
- a collision while the arm itself waits at its goal is a goal-wait
  constraint ``(g, g, t)``: the arm arrives only after t;
- a collision on a move u -> v with an arm h at a step where an earlier
  path of the same arm collided with h on a move out of u (into v) also
  checks against h at that step the :data:`DETOURS` shortest other moves out
  of u (into v): the moves u -> y (y -> v), y a neighbour, ranked by the edge
  length plus the L1 distance from y to v (from u to y); those that collide
  are forbidden as above. Told only about u -> v, the next search takes the
  move beside it, which in a crowded cell collides with h as well: on rings
  of six to eight arms most constraints of an arm's later searches were such
  neighbours, one search each.

Every such constraint forbids exactly motions that collide (checked with
``evaluator.arms_apart`` on the common grid, as every CBS conflict), so the
arm's search stays complete and optimal for its order. An order can still
fail (an earlier arm blocks a later one for good); then the arm that failed
moves to the front and the next order is tried, and after an order repeats,
seeded random orders, until the time budget ends. The answer is
conflict-free but not optimal: CBS reports it as ``method = "prioritized"``.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..result import SearchResult, Status
from ..search.spacetime import FOREVER, ConstraintSet
from .conflicts import PairMemo, pair_conflict_steps, steps_apart

# Steps after a collision at which the same motion is checked against the same arm again
# (and forbidden where it collides too).
LOOK_AHEAD = 4
# Detours checked per side of a colliding move (module doc).
DETOURS = 6

Solve = Callable[[int, ConstraintSet], SearchResult]
External = Callable[[int, SearchResult], set]
"""Constraints from outside the arms (moving obstacles) that a path breaks."""
Around = Callable[[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""``around(arm, v)``: the neighbours of vertex v in arm's graph, their edge
lengths and configurations (the detours of a colliding move come from there)."""


@dataclass
class PrioritizedResult:
    """A conflict-free set of paths (``results[i]`` for arm i) and how it was found."""

    results: list[SearchResult]
    order: list[int]
    orders_tried: int
    searches: int
    constraints: list[ConstraintSet] = field(default_factory=list)


def _apart(memo: PairMemo, arm: int, res: SearchResult, own: tuple[int, int],
           h: int, rh: SearchResult, other: tuple[int, int]) -> bool:
    """:func:`~.conflicts.steps_apart` of arm ``arm``'s steps ``own`` of ``res`` and arm
    h's steps ``other`` of ``rh``, the pair put in index order as it takes them."""
    if arm < h:
        return steps_apart(memo, arm, res, *own, h, rh, *other)
    return steps_apart(memo, h, rh, *other, arm, res, *own)


def _move_apart(memo: PairMemo, arm: int, u: int, v: int, qu: np.ndarray, qv: np.ndarray,
                h: int, rh: SearchResult, t: int) -> bool:
    """Is arm ``arm``'s move u -> v (at qu, qv) during step t apart from arm h on
    its path ``rh`` (padded by waiting at its end)?"""
    move = SearchResult(Status.SOLVED, [u, v], np.stack([qu, qv]))
    lh = len(rh.vertices) - 1
    return _apart(memo, arm, move, (0, 1), h, rh, (t, t + 1) if t < lh else (lh, lh))


def _detours(around: Around, arm: int, v: int, other: int,
             q_other: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """The :data:`DETOURS` neighbours y of v but ``other`` with the shortest
    edge v - y plus L1 distance from y to ``q_other`` (ties: graph order)."""
    ids, lens, configs = around(arm, v)
    score = lens + np.abs(configs - q_other).sum(axis=1)
    picked = [k for k in np.argsort(score, kind="stable").tolist() if ids[k] != other]
    return [(int(ids[k]), configs[k]) for k in picked[:DETOURS]]


def arm_constraints(memo: PairMemo, arm: int, res: SearchResult,
                    higher: Sequence[tuple[int, SearchResult]],
                    around: Around | None = None,
                    met: dict[tuple[int, int], set[tuple[int, int]]] | None = None,
                    ) -> set[tuple[int, ...]]:
    """The constraints that forbid the motions of ``res`` (arm ``arm``'s path)
    colliding with the fixed paths of the arms in ``higher`` (see module doc).

    With ``around`` and ``met`` (the earlier paths' colliding moves, by arm h
    and step, every step from h's arrival on counted as that arrival): the
    colliding detours of a recurring collision too (module doc); ``met`` gets
    this path's colliding moves."""
    out: set[tuple[int, ...]] = set()
    vj = res.vertices
    lj = len(vj) - 1
    fresh: list[tuple[tuple[int, int], tuple[int, int]]] = []
    for h, rh in higher:
        i, k = (arm, h) if arm < h else (h, arm)
        ri, rk = (res, rh) if arm < h else (rh, res)
        lh = len(rh.vertices) - 1
        for t in pair_conflict_steps(memo, ri, rk, i, k):
            u, v = (vj[t], vj[t + 1]) if t < lj else (vj[lj], vj[lj])
            before = () if met is None else met.get((h, min(t, lh)), ())
            if met is not None:
                fresh.append(((h, min(t, lh)), (u, v)))
            if around is not None and u != v and before:
                qu, qv = res.configs[t], res.configs[t + 1]
                if any(a == u for a, _ in before):
                    for y, qy in _detours(around, arm, u, v, qv):
                        if not _move_apart(memo, arm, u, y, qu, qy, h, rh, t):
                            out.add((u, y, lh, FOREVER) if t >= lh else (u, y, t))
                if any(b == v for _, b in before):
                    for y, qy in _detours(around, arm, v, u, qu):
                        if not _move_apart(memo, arm, y, v, qy, qv, h, rh, t):
                            out.add((y, v, lh, FOREVER) if t >= lh else (y, v, t))
            if t >= lh:
                out.add((u, v, lh, FOREVER))
                continue
            out.add((u, v, t))
            # Forbidden at t only, the motion is tried again a step later, and, while
            # h is still in the way, collides again: one more search per step.
            own = (min(t, lj), min(t + 1, lj))
            for s in range(t + 1, min(t + 1 + LOOK_AHEAD, lh)):
                if not _apart(memo, arm, res, own, h, rh, (s, s + 1)):
                    out.add((u, v, s))
    for key, move in fresh:
        met.setdefault(key, set()).add(move)
    return out


def plan_in_order(n: int, order: Sequence[int], solve: Solve, memo: PairMemo,
                  budget_end: float, external: External | None = None,
                  caps: Sequence[int] | None = None, around: Around | None = None,
                  ) -> tuple[list[SearchResult | None], list[ConstraintSet], int, int | None, bool]:
    """Plan the arms in ``order``; returns (results, constraints, searches,
    failed arm or None, whether that arm failed on its cap).

    Stops (with the arm it was planning as the failed one) once
    ``budget_end`` (a perf_counter time) has passed, or once arm a has been
    searched ``caps[a]`` times without a clear path. The cap is there because
    the earlier arms are known to the search only as the motions its paths
    collided on: an arm they block for good (most often one at rest on its
    way) finds a neighbouring motion that collides as well, hundreds of
    times, each search adding a few constraints. ``external`` adds the
    constraints of moving obstacles, as CBS's ``external_conflicts`` do;
    ``around`` the arms' graphs, for the detours of colliding moves (module doc).
    """
    results: list[SearchResult | None] = [None] * n
    constraints = [ConstraintSet() for _ in range(n)]
    searches = 0
    done: list[tuple[int, SearchResult]] = []
    for arm in order:
        cs = ConstraintSet()
        tries = 0
        met: dict = {}  # (earlier arm, step) -> this arm's colliding moves so far
        while True:
            if time.perf_counter() > budget_end:
                return results, constraints, searches, arm, False
            if caps is not None and tries >= caps[arm]:
                return results, constraints, searches, arm, True
            res = solve(arm, cs)
            searches += 1
            tries += 1
            if not res.solved:
                return results, constraints, searches, arm, False
            new = arm_constraints(memo, arm, res, done, around, met)
            if external is not None:
                new |= external(arm, res) - cs.items
            if not new:
                break
            # The path takes each of these motions, so none is in cs yet: cs grows.
            cs = ConstraintSet(cs.items | new)
        results[arm] = res
        constraints[arm] = cs
        done.append((arm, res))
    return results, constraints, searches, None, False


def prioritized(n: int, solve: Solve, memo: PairMemo, first_order: Sequence[int],
                budget_end: float, seed: int = 0,
                external: External | None = None,
                max_searches: int | None = None,
                around: Around | None = None,
                record: dict | None = None) -> PrioritizedResult | None:
    """Try priority orders, starting with ``first_order``, until one succeeds or
    ``budget_end`` passes (see module doc for the order rule).

    ``max_searches``: how often one arm is searched in one order before the
    order is given up (None: no bound). An arm that fails on that cap goes
    first in the next order, and its cap doubles (orders tried before may be
    tried again), so arms that block each other in every order get the
    searches they need in the end. Searches are memoised on (arm,
    constraints): an order that keeps the first arms of the one before
    replans them for free. ``around``: as :func:`plan_in_order`.

    ``record`` (filled as the orders go, so that it holds when the caller's
    clock interrupts a search): ``orders_tried``, ``searches`` (in the orders
    that ended) and
    ``failed_arms``, ``[arm, orders it failed]`` pairs, most failures first:
    the arms that no order got through (on no path or on its search cap).
    """
    rng = random.Random(seed)
    known: dict[tuple[int, ConstraintSet], SearchResult] = {}
    raw_solve = solve

    def solve(arm: int, cs: ConstraintSet) -> SearchResult:
        res = known.get((arm, cs))
        if res is None:
            res = known[(arm, cs)] = raw_solve(arm, cs)
        return res

    caps = None if max_searches is None else [max_searches] * n
    order = list(first_order)
    tried: set[tuple[int, ...]] = set()
    orders = searches = 0
    failures: dict[int, int] = {}
    while time.perf_counter() <= budget_end:
        tried.add(tuple(order))
        orders += 1
        if record is not None:
            record["orders_tried"] = orders
        results, constraints, s, failed, capped = plan_in_order(n, order, solve, memo, budget_end,
                                                                external, caps, around)
        searches += s
        if record is not None:
            record["searches"] = searches
        if failed is None:
            return PrioritizedResult(list(results), order, orders, searches, constraints)
        if record is not None and time.perf_counter() <= budget_end:  # not stopped by the clock
            failures[failed] = failures.get(failed, 0) + 1
            record["failed_arms"] = sorted(([a, c] for a, c in failures.items()),
                                           key=lambda ac: (-ac[1], ac[0]))
        if capped:
            caps[failed] *= 2
            tried.clear()  # with a larger cap an order tried before may succeed
        order = [failed] + [a for a in order if a != failed]
        while tuple(order) in tried and len(tried) < math.factorial(n):
            rng.shuffle(order)
        if tuple(order) in tried:
            return None  # every order failed
    return None
