"""Arm-arm conflicts between single-arm paths (paper Section VI).

Paths are padded by waiting at their goals; at every time step and for
every pair of arms, the two motions of that step are checked against each
other on one common grid. A wait is a motion like any other, so a vertex
conflict is the special case of two waits. Pairs of arms that can never touch
(:meth:`Evaluator.arms_can_touch`: their reach spheres do not meet) are
skipped entirely.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..evaluator import Evaluator
from ..search.protocol import OutOfTime


def _check(deadline: float | None) -> None:
    if deadline is not None and time.perf_counter() > deadline:
        raise OutOfTime


@dataclass(frozen=True)
class Conflict:
    """Arms ``i`` and ``k`` collide while taking their step ``t`` -> ``t + 1``."""

    t: int
    i: int
    k: int


def padded(vertices: list[int], length: int) -> list[int]:
    """A vertex sequence padded by waiting at its last vertex."""
    return list(vertices) + [vertices[-1]] * (length - len(vertices))


def padded_configs(configs: np.ndarray, length: int) -> np.ndarray:
    if len(configs) >= length:
        return configs
    return np.vstack([configs, np.repeat(configs[-1:], length - len(configs), axis=0)])


def horizon(paths: list[np.ndarray]) -> int:
    """Number of waypoints once every path is padded to the longest."""
    return max(len(p) for p in paths)


def step_conflicts(evaluator: Evaluator, paths: list[np.ndarray], t: int,
                   deadline: float | None = None) -> list[Conflict]:
    """All pairs of arms that collide during step t (t -> t+1; the last step is a wait).

    The deadline is checked before every pair: many arms make many pairs.
    """
    out = []
    for i, k in combinations(range(len(paths)), 2):
        if not evaluator.arms_can_touch(i, k):
            continue
        _check(deadline)
        pi, pk = paths[i], paths[k]
        a0, a1 = pi[min(t, len(pi) - 1)], pi[min(t + 1, len(pi) - 1)]
        b0, b1 = pk[min(t, len(pk) - 1)], pk[min(t + 1, len(pk) - 1)]
        if not evaluator.arms_apart(i, a0, a1, k, b0, b1):
            out.append(Conflict(t, i, k))
    return out


def first_conflict(evaluator: Evaluator, paths: list[np.ndarray],
                   deadline: float | None = None) -> Conflict | None:
    """The earliest conflict in time (pairs in index order within a step), or None.

    Raises OutOfTime once ``deadline`` (a perf_counter value) has passed.
    """
    steps = horizon(paths)
    for t in range(max(steps - 1, 1)):
        _check(deadline)
        found = step_conflicts(evaluator, paths, t, deadline)
        if found:
            return found[0]
    return None


def all_conflicts(evaluator: Evaluator, paths: list[np.ndarray],
                  deadline: float | None = None) -> list[Conflict]:
    """Every conflicting (step, pair), earliest first (OutOfTime past ``deadline``)."""
    out: list[Conflict] = []
    for t in range(max(horizon(paths) - 1, 1)):
        _check(deadline)
        out.extend(step_conflicts(evaluator, paths, t, deadline))
    return out


class PairMemo:
    """Arm-arm motion checks of one CBS query, keyed by integer vertex ids.

    The high level asks the same (arm, u, v, arm, u', v') questions over and
    over (every CT node re-checks paths its parent already checked); keying on
    query-graph vertex ids instead of configuration bytes keeps a lookup one
    tuple hash. Within one query a vertex id names one configuration, so the
    key is exact. Misses go to ``evaluator.arms_apart`` (with its own cache and
    counters); ``hits`` counts the answers given here.
    """

    __slots__ = ("evaluator", "hits", "known")

    def __init__(self, evaluator: Evaluator):
        self.evaluator = evaluator
        self.known: dict[tuple[int, int, int, int, int, int], bool] = {}
        self.hits = 0


def pair_conflict_steps(memo: PairMemo, ri, rk, i: int, k: int,
                        deadline: float | None = None) -> list[int]:
    """Every step t at which arms i < k, following the paths of search results
    ``ri`` and ``rk`` (each padded by waiting at its end), collide.

    Steps run to the later arrival, and one more: both arms waiting at their
    goals (every later step is that same wait).
    """
    _check(deadline)
    if not memo.evaluator.arms_can_touch(i, k):
        return []
    steps = max(len(ri.vertices), len(rk.vertices))
    return [t for t in range(steps) if not _pair_step_apart(memo, ri, rk, i, k, t)]


class ConflictTable:
    """Every conflict of one CT node's paths, per arm pair (steps, earliest first).

    A child differs from its parent in the paths of one or two arms, so it
    copies the parent's table and rechecks only the pairs involving those arms:
    n - 1 pairs per replanned arm instead of all n (n - 1) / 2.
    """

    __slots__ = ("count", "pairs")

    def __init__(self, pairs: dict[tuple[int, int], list[int]]):
        self.pairs = pairs
        self.count = sum(len(s) for s in pairs.values())

    @classmethod
    def build(cls, memo: PairMemo, paths: list, deadline: float | None = None) -> ConflictTable:
        """The table of search results ``paths`` (one per arm)."""
        n = len(paths)
        return cls({(i, k): s for i, k in combinations(range(n), 2)
                    if (s := pair_conflict_steps(memo, paths[i], paths[k], i, k, deadline))})

    def updated(self, memo: PairMemo, paths: list, changed,
                deadline: float | None = None) -> ConflictTable:
        """The table after the arms in ``changed`` took the paths in ``paths``."""
        changed = set(changed)
        pairs = {p: s for p, s in self.pairs.items() if p[0] not in changed and p[1] not in changed}
        n = len(paths)
        for a in changed:
            for b in range(n):
                if b == a or (b in changed and b < a):
                    continue  # a pair of two changed arms is checked once
                i, k = (a, b) if a < b else (b, a)
                s = pair_conflict_steps(memo, paths[i], paths[k], i, k, deadline)
                if s:
                    pairs[(i, k)] = s
        return ConflictTable(pairs)

    def first(self) -> Conflict | None:
        """The earliest conflict (pairs in index order within a step), as :func:`first_conflict`."""
        if not self.pairs:
            return None
        t, (i, k) = min((s[0], p) for p, s in self.pairs.items())
        return Conflict(t, i, k)

    def arm_count(self, arm: int) -> int:
        """Conflicts that involve ``arm``."""
        return sum(len(s) for p, s in self.pairs.items() if arm in p)


def _pair_step_apart(memo: PairMemo, ri, rk, i: int, k: int, t: int) -> bool:
    """Are arms i < k apart during step t of their padded paths?"""
    li, lk = len(ri.vertices) - 1, len(rk.vertices) - 1
    ti0, ti1 = (t, t + 1) if t < li else (li, li)
    tk0, tk1 = (t, t + 1) if t < lk else (lk, lk)
    return steps_apart(memo, i, ri, ti0, ti1, k, rk, tk0, tk1)


def steps_apart(memo: PairMemo, i: int, ri, ti0: int, ti1: int, k: int, rk, tk0: int,
                tk1: int) -> bool:
    """Are arms i < k apart while i moves from entry ti0 to ti1 of its search result
    ``ri`` and k from tk0 to tk1 of ``rk`` (one time step)? Memoised on vertex ids."""
    vi, vk = ri.vertices, rk.vertices
    key = (i, vi[ti0], vi[ti1], k, vk[tk0], vk[tk1])
    ok = memo.known.get(key)
    if ok is None:
        qi, qk = ri.configs, rk.configs
        ok = memo.known[key] = memo.evaluator.arms_apart(i, qi[ti0], qi[ti1], k, qk[tk0], qk[tk1])
    else:
        memo.hits += 1
    return ok


class FirstConflict:
    """The earliest conflict of one CT node's paths, found lazily and inherited.

    Per arm pair it keeps what is known: steps ``[0, upto)`` checked, and the
    earliest conflicting step among them (-1: none). Finding the node's first
    conflict scans time forwards over the pairs, as :func:`first_conflict`
    does, so it checks no step after that conflict, and returns the same one;
    a child inherits the knowledge of every pair whose two arms kept their
    paths, so only the replanned arms' pairs are looked at again.
    """

    __slots__ = ("known",)

    def __init__(self, known: dict[tuple[int, int], tuple[int, int]] | None = None):
        self.known = known if known is not None else {}

    def child(self, replanned) -> FirstConflict:
        """What a child whose arms ``replanned`` have new paths inherits."""
        if not replanned:
            return FirstConflict(dict(self.known))
        r = set(replanned)
        return FirstConflict({p: s for p, s in self.known.items() if p[0] not in r and p[1] not in r})

    def find(self, memo: PairMemo, results, deadline: float | None = None) -> Conflict | None:
        """The earliest conflict (pairs in index order within a step), or None."""
        n = len(results)
        ends = [len(r.vertices) - 1 for r in results]
        known = self.known
        pairs = [p for p in combinations(range(n), 2) if memo.evaluator.arms_can_touch(*p)]
        # A pair's last distinct step is both arms waiting at their goals.
        last = {p: max(ends[p[0]], ends[p[1]]) for p in pairs}
        horizon = max(last.values(), default=0)
        for t in range(horizon + 1):
            _check(deadline)
            for p in pairs:
                if t > last[p]:
                    continue
                upto, first = known.get(p, (0, -1))
                if first >= 0:
                    if first == t:
                        return Conflict(t, *p)
                    continue  # its conflict is later than t
                if t < upto:
                    continue  # checked: apart
                if _pair_step_apart(memo, results[p[0]], results[p[1]], p[0], p[1], t):
                    known[p] = (t + 1, -1)
                else:
                    known[p] = (t + 1, t)
                    return Conflict(t, *p)
        return None
