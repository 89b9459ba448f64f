"""LEA*: lazy edge-based A* (Algorithm 2 of the paper)."""

from __future__ import annotations

import time
from heapq import heappop, heappush

from ..result import SearchResult, Stats, Status
from .protocol import Deadline, EdgeMemo, EdgeValid, SearchGraph, tree_result
from .spacetime import Constraints, SpaceTime


def leastar(graph: SearchGraph, valid: EdgeValid, eps: float = 1.0,
            constraints: Constraints | None = None,
            deadline: float | None = None) -> SearchResult:
    """LEA* from ``graph.start`` to ``graph.goal`` with h = eps * L1.

    The queue holds edges keyed by f(e) = g(v0) + w(e) + h(v1); an edge is
    evaluated only when popped, and the search stops once g(goal) <= f(top).
    With ``constraints`` it searches the (vertex, time) space of
    :mod:`.spacetime`; waits cost 0 and need no evaluation.

    ``stats.vertex_expansions`` counts the times a state's out-edges were
    queued (each improvement of its g).
    """
    t0 = time.perf_counter()
    stats = Stats()
    valid = EdgeMemo(valid)
    start, goal = graph.start, graph.goal
    st = SpaceTime(graph.num_vertices, goal, constraints)
    n = st.n
    h = graph.heuristic(goal, eps).tolist()
    clock = Deadline(deadline)
    inf = float("inf")
    g: dict[int, float] = {start: 0.0}
    parent: dict[int, int] = {start: -1}
    heap: list[tuple] = []
    pushes = pops = expansions = 0

    def expand(s: int) -> None:
        nonlocal pushes, expansions
        expansions += 1
        gs = g[s]
        ids, lens = graph.neighbors(s % n)
        v, _, succ = st.successors(s, ids.tolist(), lens.tolist())
        fs = gs + h[v]
        for x, s1, w in succ:
            gn = gs + w
            # An edge that cannot improve g(v1) now never will with this g(v0):
            # a better g(v0) queues a fresh copy.
            if gn < g.get(s1, inf):
                heappush(heap, _entry(gn + h[x], fs, gs, s, gn, s1))
                pushes += 1

    status, found = Status.NO_SOLUTION, -1
    best = inf  # g of the best accepted goal state so far
    if st.accepts(start):
        status, found, heap = Status.SOLVED, start, []
    else:
        expand(start)
    while heap:
        if clock.expired():
            status = Status.TIMEOUT
            break
        item = heappop(heap)
        pops += 1
        if best <= item[0]:
            break
        s, s1, gs, gn = _payload(item)
        if g[s] < gs:
            continue  # stale: g(v0) improved since this entry was keyed
        if gn >= g.get(s1, inf):
            continue  # v1 already reached as cheaply: no evaluation needed
        v, x = s % n, s1 % n
        if x != v and not valid(v, x):
            continue
        g[s1] = gn
        parent[s1] = s
        if st.accepts(s1):
            if gn < best:
                best, found, status = gn, s1, Status.SOLVED
            continue  # out-edges of an accepted goal have f >= g(goal): never useful
        expand(s1)
    stats.vertex_expansions += expansions
    stats.queue_operations += pushes + pops
    return tree_result(graph, status, stats, t0, found, g, parent)


def _entry(f_e: float, f_src: float, g_src: float, src: int, g_new: float, dst: int) -> tuple:
    """Queue entry for edge src -> dst, ordered by f(e) and then A*'s tie-breaking.

    Equal f(e) is common with an L1 heuristic (every edge that heads straight
    for the goal keeps f), and the order within a tie decides which edges get
    evaluated. The order mirrors A* (ties to larger g, then smaller id) so that
    LEA* never evaluates an edge of a vertex A* would not expand (Prop. 3):

    - edges whose source has a smaller f stand for A*'s already generated open
      vertices: they go first, ordered like A*'s open list, by the target's
      (-g, id);
    - edges that keep (or, with eps > 1, lower) the source's f continue A*'s
      expansion from the source: ordered by the source's A* key (f, -g, id),
      then the target's (-g, id).
    """
    if f_src < f_e:
        return (f_e, 0, -g_new, dst, -g_src, src)
    return (f_e, 1, f_src, -g_src, src, -g_new, dst)


def _payload(item: tuple) -> tuple[int, int, float, float]:
    """(src, dst, g_src, g_new) of a queue entry built by :func:`_entry`."""
    if item[1]:
        return item[4], item[6], -item[3], -item[5]
    return item[5], item[3], -item[4], -item[2]
