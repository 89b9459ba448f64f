"""A* with eager edge evaluation: the paper's single-arm baseline."""

from __future__ import annotations

import time
from heapq import heappop, heappush

from ..result import SearchResult, Stats, Status
from .keys import tie_band
from .plain import astar_plain, plain_result
from .protocol import Deadline, EdgeMemo, EdgeValid, SearchGraph
from .spacetime import NEVER, OPEN, Constraints, Labels


def astar(graph: SearchGraph, valid: EdgeValid, eps: float = 1.0,
          constraints: Constraints | None = None,
          deadline: float | None = None, wait_cost: float = 0.0) -> SearchResult:
    """A* from ``graph.start`` to ``graph.goal`` with h = ``graph.heuristic(goal, eps)``.

    Expanding a vertex evaluates every outgoing edge to a not-closed
    neighbour, as A* does when it generates successors. With ``constraints``
    it searches space-time labels (see :mod:`.spacetime`), each step waited
    costing ``wait_cost``. Without constraints it runs the label-free loop of
    :mod:`.plain` (same order, same edges, same answer).
    """
    t0 = time.perf_counter()
    stats = Stats()
    if not constraints:
        status, path, cost = astar_plain(graph, EdgeMemo(valid), eps, deadline, stats, wait_cost)
        return plain_result(graph, status, stats, t0, path, cost)
    status, goal, labels = astar_core(graph, EdgeMemo(valid), eps, constraints, deadline, stats,
                                      wait_cost)
    return labels.result(graph, status, stats, t0, goal)


def astar_core(graph: SearchGraph, valid: EdgeValid, eps: float,
               constraints: Constraints | None, deadline: float | None, stats: Stats,
               wait_cost: float = 0.0) -> tuple[Status, int, Labels]:
    """The A* loop; returns (status, goal label id, labels).

    ``valid`` is called as given (no memo here): LazySP reuses this loop with
    a free "not known to be invalid" predicate.
    """
    start, goal = graph.start, graph.goal
    labels = Labels.for_query(graph, constraints, wait_cost)
    st = labels.st
    n = st.n
    h = graph.heuristic(goal, eps)
    clock = Deadline(deadline)
    rec, status_of, closed_from = labels.rec, labels.status, labels.closed_from
    # Ties on f go to the larger g (deeper, closer to the goal), then the
    # smaller state key; LEA* orders its edges consistently (Proposition 3).
    # A successor's f is snapped to its source's within rounding (.keys).
    # With no acceptable arrival (SpaceTime.hopeless) there is nothing to evaluate.
    heap = [] if st.hopeless else [(h[start], -0.0, labels.key(0), 0)]
    pushes = pops = expansions = 0
    status, found = Status.NO_SOLUTION, -1
    while heap:
        if clock.expired():
            status = Status.TIMEOUT
            break
        fs, _, _, lid = heappop(heap)
        pops += 1
        if status_of[lid] != OPEN:
            continue  # expanded already, or dominated since it was queued
        if labels.accepts(lid):
            status, found = Status.SOLVED, lid
            break
        labels.close(lid)
        expansions += 1
        v, a, gs = rec[lid][:3]
        lo, hi = tie_band(fs)
        ids, lens = graph.neighbor_lists(v)
        for x, w, depart, a1, iv in st.successors(v, a, ids, lens):
            # The closed test is Labels.closed inlined: this is the innermost
            # loop. ``valid`` is memoised, so one call per move costs one check
            # per neighbour.
            gn = gs + w
            if (labels.closed(iv, a1, gn) if wait_cost else closed_from.get(iv, NEVER) <= a1) \
                    or not valid(v, x):
                continue
            nid = labels.add(iv, x, a1, gn, lid, depart)
            if nid >= 0:
                f = gn + h[x]
                heappush(heap, (fs if lo <= f <= hi else f, -gn, a1 * n + x, nid))
                pushes += 1
    stats.vertex_expansions += expansions
    stats.queue_operations += pushes + pops
    return status, found, labels
