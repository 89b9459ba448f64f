"""A* with eager edge evaluation: the paper's single-arm baseline."""

from __future__ import annotations

import time
from heapq import heappop, heappush

from ..result import SearchResult, Stats, Status
from .protocol import Deadline, EdgeMemo, EdgeValid, SearchGraph, tree_result
from .spacetime import Constraints, SpaceTime


def astar(graph: SearchGraph, valid: EdgeValid, eps: float = 1.0,
          constraints: Constraints | None = None,
          deadline: float | None = None) -> SearchResult:
    """A* from ``graph.start`` to ``graph.goal`` with h = eps * L1.

    Expanding a vertex evaluates every outgoing edge to a not-closed
    neighbour, as A* does when it generates successors. With ``constraints``
    it searches the (vertex, time) space of :mod:`.spacetime`.
    """
    t0 = time.perf_counter()
    stats = Stats()
    status, goal_state, g, parent = astar_core(graph, EdgeMemo(valid), eps, constraints,
                                               deadline, stats)
    return tree_result(graph, status, stats, t0, goal_state, g, parent)


def astar_core(graph: SearchGraph, valid: EdgeValid, eps: float,
               constraints: Constraints | None, deadline: float | None, stats: Stats
               ) -> tuple[Status, int, dict[int, float], dict[int, int]]:
    """The A* loop; returns (status, goal state, g, parent) over space-time states.

    ``valid`` is called as given (no memo here): LazySP reuses this loop with
    a free "not known to be invalid" predicate.
    """
    start, goal = graph.start, graph.goal
    st = SpaceTime(graph.num_vertices, goal, constraints)
    h = graph.heuristic(goal, eps).tolist()
    clock = Deadline(deadline)
    g: dict[int, float] = {start: 0.0}
    parent: dict[int, int] = {start: -1}
    closed: set[int] = set()
    # Ties on f go to the larger g (deeper, closer to the goal), then the
    # smaller state id; LEA* orders its edges consistently (Proposition 3).
    heap = [(h[start], -0.0, start)]
    pushes = pops = expansions = 0
    status, found = Status.NO_SOLUTION, -1
    while heap:
        if clock.expired():
            status = Status.TIMEOUT
            break
        _, neg_g, s = heappop(heap)
        pops += 1
        if s in closed or -neg_g > g[s]:
            continue  # stale entry
        if st.accepts(s):
            status, found = Status.SOLVED, s
            break
        closed.add(s)
        expansions += 1
        gs = g[s]
        ids, lens = graph.neighbors(s % st.n)
        v, _, succ = st.successors(s, ids.tolist(), lens.tolist())
        for x, s1, w in succ:
            if s1 in closed or (x != v and not valid(v, x)):
                continue
            gn = gs + w
            if gn < g.get(s1, float("inf")):
                g[s1] = gn
                parent[s1] = s
                heappush(heap, (gn + h[x], -gn, s1))
                pushes += 1
    stats.vertex_expansions += expansions
    stats.queue_operations += pushes + pops
    return status, found, g, parent
