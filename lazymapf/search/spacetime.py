"""Space-time search with CBS constraints, as safe intervals and label dominance.

Constraints are triples ``(u, v, t)``: the arm may not move from u to v during
step t (t -> t+1); ``(v, v, t)`` forbids waiting at v during step t (being at
v at both t and t+1). Ranges ``(u, v, t0, t1)`` forbid the same over steps
t0..t1, with ``t1 = FOREVER`` for every step from t0 on (CBS uses those for
conflicts with an arm that has reached its goal). A :class:`ConstraintSet`
may also carry ``arrive_by``: the arm must be at its goal for good by then.
Waits cost 0 and need no evaluation. Arriving at the goal at time a ends the
arm's plan (it waits there forever after), so that arrival is accepted only
if no goal-wait constraint has time >= a (and a <= arrive_by). With
``arrive_by`` a move that arrives at a vertex other than the goal at
``arrive_by`` or later is never generated: no move from there reaches the
goal in time, and its edge would be evaluated for a dead end.

Instead of expanding every (vertex, time) state, which with free waits copies
every state with f < C* once per time step up to the latest constraint, the
searches keep *labels* (v, a, g): at v, arrived at time a, cost g. The wait
constraints of v cut time into safe intervals; within one interval the arm
can wait freely, so a label dominates every label at v in the same interval
that arrives no earlier at no lower cost. From a label, the arm may wait at v
until the next wait constraint tw of v and leave at any step in [a, tw] not
forbidden for that edge; of the arrivals this allows at a neighbour u only the
earliest one per safe interval of u is worth keeping (the rest are dominated),
see :meth:`SpaceTime.successors`.

Times collapse at the horizon ``H = T + 1`` (T the latest constraint time): past
T no constraint can bite, so every arrival >= H is stored as H and the search
there is the plain one, one label per vertex. Without constraints H = 0, each
vertex has at most one live label and A* and LEA* behave exactly as the plain
searches.

A* (:mod:`.astar`) and LEA* (:mod:`.leastar`) share :class:`SpaceTime` (the
constraint model and successor rule) and :class:`Labels` (label storage,
dominance and path reconstruction).
"""

from __future__ import annotations

import time
from bisect import bisect_left
from collections.abc import Collection, Iterator
from dataclasses import dataclass

import numpy as np

from ..result import SearchResult, Stats, Status
from .protocol import SearchGraph

Constraint = tuple[int, ...]
"""(u, v, t) or (u, v, t0, t1): no move u -> v (wait if u == v) during those steps."""
Constraints = Collection[Constraint]

Move = tuple[int, float, int, int, int]
"""(neighbour, edge length, departure time, arrival time collapsed at the
horizon, id of the arrival's safe interval at the neighbour)."""

OPEN, CLOSED, DEAD = 0, 1, 2
"""Label states: DEAD labels were dominated before being expanded (A*) or after
(LEA*: their queued out-edges are then stale); CLOSED ones were expanded by A*."""

NEVER = 1 << 62  # later than any arrival time
FOREVER = NEVER  # end of an open constraint range


@dataclass(frozen=True)
class ConstraintSet:
    """One arm's constraints: forbidden moves and waits, and an arrival deadline."""

    items: frozenset = frozenset()
    arrive_by: int | None = None

    def __iter__(self) -> Iterator[Constraint]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def __contains__(self, c: object) -> bool:
        return c in self.items

    def __bool__(self) -> bool:
        return bool(self.items) or self.arrive_by is not None

    def with_constraint(self, c: Constraint) -> ConstraintSet:
        return ConstraintSet(self.items | {c}, self.arrive_by)

    def with_deadline(self, t: int) -> ConstraintSet:
        """Also require arrival at the goal, for good, by time ``t``."""
        by = t if self.arrive_by is None else min(self.arrive_by, t)
        return ConstraintSet(self.items, by)


class SpaceTime:
    """The constraints of one query, indexed for the successor rule and goal test."""

    __slots__ = (
        "accept_by",
        "arrive_by",
        "blocked_forever",
        "goal",
        "goal_from",
        "hopeless",
        "horizon",
        "moves",
        "moves_out",
        "n",
        "wait_cost",
        "waits",
    )

    def __init__(self, num_vertices: int, goal: int, constraints: Constraints | None = None,
                 wait_cost: float = 0.0):
        self.n = num_vertices
        self.goal = goal
        # Charged per step waited before the goal. Zero is the plan semantics;
        # a positive value breaks the ties between otherwise equal timings.
        self.wait_cost = float(wait_cost)
        ranges = [(c[0], c[1], c[2], c[2]) if len(c) == 3 else tuple(c) for c in constraints or ()]
        self.arrive_by: int | None = getattr(constraints, "arrive_by", None)
        # Past the latest finite time (and the start of every open range) the
        # constraints no longer change with time: that is where time collapses.
        latest = max((t1 if t1 < FOREVER else t0 for _, _, t0, t1 in ranges), default=-1)
        if self.arrive_by is not None:
            latest = max(latest, self.arrive_by)
        H = self.horizon = latest + 1
        waits: dict[int, set[int]] = {}
        moves: dict[tuple[int, int], set[int]] = {}
        forever: set[tuple[int, int]] = set()
        for u, v, t0, t1 in ranges:
            # Below the horizon every forbidden step is explicit; an open range
            # also forbids the step for good beyond it.
            times = range(t0, min(t1, H - 1) + 1)
            if u == v:
                waits.setdefault(u, set()).update(times)
            else:
                moves.setdefault((u, v), set()).update(times)
            if t1 >= FOREVER:
                forever.add((u, v))
        # Sorted wait-constraint times per vertex: they bound its safe intervals.
        self.waits = {v: sorted(ts) for v, ts in waits.items()}
        self.moves = moves
        # u -> the neighbours x with a constraint on u -> x (timed or forever): the
        # only moves out of u that need the general rule (_moves_to) below the horizon.
        moves_out: dict[int, set[int]] = {}
        for u, x in (*moves, *forever):
            if u != x:
                moves_out.setdefault(u, set()).add(x)
        self.moves_out = moves_out
        self.blocked_forever = forever
        gw = self.waits.get(goal)
        # Earliest arrival time at the goal after which the arm may wait forever.
        self.goal_from = NEVER if (goal, goal) in forever else (gw[-1] + 1 if gw else 0)
        # Latest arrival at the goal that ends the plan: an arrival a is accepted when
        # goal_from <= a <= accept_by (Labels.accepts, and LEA*'s loop inline).
        self.accept_by = NEVER if self.arrive_by is None else self.arrive_by
        # No arrival can end the plan: the goal may never be waited at for good, or
        # only after the deadline (CBS gives an arm at its goal both a goal wait and
        # an arrival deadline on different branches; a node can inherit both).
        self.hopeless = self.goal_from == NEVER or self.goal_from > self.accept_by

    def interval(self, v: int, a: int) -> int:
        """Id of v's safe interval containing time a.

        Two times of v are in the same interval iff no wait constraint of v
        lies in between, i.e. iff as many wait times precede each of them.
        """
        w = self.waits.get(v)
        return v if w is None else bisect_left(w, a) * self.n + v

    def successors(self, v: int, a: int, ids: list[int], lens: list[float]) -> list[Move]:
        """Moves worth trying from a label at ``v`` arrived at ``a``, grouped by
        neighbour; ``ids``/``lens`` are v's graph neighbours.

        One flat tuple per move keeps the plain search's inner loop as cheap
        as it was (one tuple per neighbour).
        """
        H = self.horizon
        if a >= H:
            if self.arrive_by is not None:
                return []  # too late to be at the goal by the deadline
            # Past every constraint: leave at once, exactly as the plain search.
            if v in self.moves_out and self.blocked_forever:
                pairs = [(x, w) for x, w in zip(ids, lens) if (v, x) not in self.blocked_forever]
                ids, lens = [x for x, _ in pairs], [w for _, w in pairs]
            if not self.waits:
                return [(x, w, a, H, x) for x, w in zip(ids, lens)]
            iv = self.interval
            return [(x, w, a, H, iv(x, H)) for x, w in zip(ids, lens)]
        wv = self.waits.get(v)
        i = bisect_left(wv, a) if wv else 0
        # Latest time the arm can still leave v (it may not wait through tw).
        last = wv[i] if wv and i < len(wv) else H
        out: list[Move] = []
        waits = self.waits
        # Most moves meet no constraint: none on the edge v -> x, no wait at
        # x. They leave at once (what _moves_to would find) at the cost of two
        # set tests instead of a call, or, past the arrival deadline (a move
        # must end at the goal by arrive_by, elsewhere by arrive_by - 1, to
        # reach the goal in time), not at all. Of a vertex with move constraints
        # only the constrained edges take the general rule: such a vertex has
        # ~30 neighbours in a CBS query and usually one or two constrained edges.
        cons = self.moves_out.get(v, ())
        by = self.arrive_by
        in_time = by is None or a <= by - 2
        arrival = a + 1 if a + 1 < H else H
        goal = self.goal if by is not None and a == by - 1 else -1
        for x, w in zip(ids, lens):
            if x not in waits and x not in cons:
                if in_time or x == goal:
                    out.append((x, w, a, arrival, x))
            else:
                self._moves_to(out, v, x, w, a, last)
        return out

    def _moves_to(self, out: list[Move], v: int, x: int, w: float, a: int, last: int) -> None:
        """Append the moves v -> x leaving in [a, last] whose arrivals are not dominated.

        An arrival at x is dominated by an earlier one (same cost) unless a
        wait constraint of x lies between them, so keep the earliest allowed
        departure and, per later wait constraint tc of x, the earliest allowed
        departure arriving after tc.
        """
        H, n = self.horizon, self.n
        blocked = self.moves.get((v, x), ())
        t = a
        while t in blocked:
            t += 1
        if t > last or (t >= H and (v, x) in self.blocked_forever):
            return
        if self.arrive_by is not None:
            # Arrivals after the deadline can never end at the goal in time, nor
            # arrivals at another vertex at the deadline.
            last = min(last, self.arrive_by - (1 if x == self.goal else 2))
            if t > last:
                return
        wc = self.wait_cost
        wx = self.waits.get(x)
        if not wx:
            out.append((x, w + wc * (t - a), t, min(t + 1, H), x))
            return
        # Arrival t + 1 lies in x's interval k (k wait times before it).
        k = bisect_left(wx, t + 1)
        out.append((x, w + wc * (t - a), t, min(t + 1, H), k * n + x))
        for tc in wx[k:]:
            if tc <= t:
                continue  # the previous departure already arrives after tc
            t = tc
            while t in blocked:
                t += 1
            if t > last or (t >= H and (v, x) in self.blocked_forever):
                break
            k = bisect_left(wx, t + 1, k)
            out.append((x, w + wc * (t - a), t, min(t + 1, H), k * n + x))


class Labels:
    """The labels of one search run, with per-safe-interval Pareto fronts.

    Labels are ids into ``rec`` (vertex, arrival, g, parent, departure,
    interval id); label 0 is the start at time 0. A label's ``key``
    (arrival * n + vertex) is the old state id: the searches break ties on it
    exactly as the plain searches break them on vertex ids.
    """

    __slots__ = ("closed_from", "closed_labels", "front", "n", "rec", "st", "status", "wc")

    @classmethod
    def for_query(cls, graph: SearchGraph, constraints: Constraints | None = None,
                  wait_cost: float = 0.0) -> Labels:
        """Empty labels for a search from ``graph.start`` to ``graph.goal``."""
        return cls(SpaceTime(graph.num_vertices, graph.goal, constraints, wait_cost), graph.start)

    def __init__(self, st: SpaceTime, start: int):
        self.st = st
        self.n = st.n
        iv = st.interval(start, 0)
        self.rec: list[tuple[int, int, float, int, int, int]] = [(start, 0, 0.0, -1, 0, iv)]
        self.status = [OPEN]
        # Interval id -> (arrival, g, id) of its live labels, none dominating another.
        self.front: dict[int, list[tuple[int, float, int]]] = {iv: [(0, 0.0, 0)]}
        # Interval id -> earliest arrival of a label A* expanded there.
        self.closed_from: dict[int, int] = {}
        # With a wait cost, arrival alone no longer orders labels: keep (a, g).
        self.wc = st.wait_cost
        self.closed_labels: dict[int, list[tuple[int, float]]] = {}

    def key(self, lid: int) -> int:
        r = self.rec[lid]
        return r[1] * self.n + r[0]

    def accepts(self, lid: int) -> bool:
        """Is label ``lid`` an acceptable end of the plan (goal, late enough)?"""
        r = self.rec[lid]
        st = self.st
        return r[0] == st.goal and st.goal_from <= r[1] <= st.accept_by

    def dominated(self, iv: int, a: int, g: float) -> bool:
        """Does a live label in interval ``iv`` arrive no later than a at no higher cost?"""
        fr = self.front.get(iv)
        if fr:
            wc = self.wc
            for a0, g0, _ in fr:
                if a0 <= a and g0 + wc * (a - a0) <= g:
                    return True
        return False

    def close(self, lid: int) -> None:
        """Mark ``lid`` expanded by A*."""
        self.status[lid] = CLOSED
        _, a, g, _, _, iv = self.rec[lid]
        if a < self.closed_from.get(iv, NEVER):
            self.closed_from[iv] = a
        if self.wc:
            self.closed_labels.setdefault(iv, []).append((a, g))

    def closed(self, iv: int, a: int, g: float) -> bool:
        """Has A* closed arrival ``a`` at cost ``g`` in interval ``iv``?

        Without a wait cost it has once it expanded a label of that interval
        that arrived no later: with a consistent heuristic that label is also
        no more expensive than any label still to come there. With one, an
        expanded label must arrive no later and cost no more once the wait in
        between is paid.
        """
        if not self.wc:
            return self.closed_from.get(iv, NEVER) <= a
        wc = self.wc
        return any(a0 <= a and g0 + wc * (a - a0) <= g for a0, g0 in self.closed_labels.get(iv, ()))

    def add(self, iv: int, x: int, a: int, g: float, parent: int, depart: int) -> int:
        """Record the label (x, a, g) in interval ``iv``, reached from ``parent``
        leaving at ``depart``.

        Returns its id, or -1 if an existing label dominates it. Open labels
        it dominates become DEAD (their queue entries are then skipped).
        """
        lid = len(self.rec)
        fr = self.front.get(iv)
        if fr is None:
            self.front[iv] = [(a, g, lid)]
        else:
            keep = []
            wc = self.wc
            for e in fr:
                a0, g0, i = e
                if a0 <= a and g0 + wc * (a - a0) <= g:
                    return -1
                if a <= a0 and g + wc * (a0 - a) <= g0:
                    if self.status[i] == OPEN:
                        self.status[i] = DEAD
                else:
                    keep.append(e)
            keep.append((a, g, lid))
            self.front[iv] = keep
        self.rec.append((x, a, g, parent, depart, iv))
        self.status.append(OPEN)
        return lid

    def path(self, lid: int) -> list[int]:
        """Vertices from the start to label ``lid``, one per time step (waits explicit)."""
        chain = []
        while lid != -1:
            chain.append(self.rec[lid])
            lid = chain[-1][3]
        chain.reverse()
        out = [chain[0][0]]
        for x, _, _, _, depart, _ in chain[1:]:
            # Wait until the departure; the arm is at out[-1] at time len(out) - 1.
            # (Past the horizon departures are stored collapsed: then no wait.)
            out.extend([out[-1]] * (depart - len(out) + 1))
            out.append(x)
        return out

    def result(self, graph: SearchGraph, status: Status, stats: Stats, t0: float,
               lid: int) -> SearchResult:
        """SearchResult for label ``lid``; stamps ``stats.time_s`` since ``t0``."""
        stats.time_s += time.perf_counter() - t0
        if status is not Status.SOLVED:
            return SearchResult(status=status, stats=stats)
        vertices = self.path(lid)
        # One conversion of the rows (same array as stacking them one by one, 2x faster).
        configs = np.array([graph.config(v) for v in vertices], dtype=np.float64)
        return SearchResult(status=status, vertices=vertices, configs=configs,
                            cost=float(self.rec[lid][2]), stats=stats)

