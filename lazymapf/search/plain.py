"""Constraint-free A* and LEA*: the same searches without the space-time labels.

Without constraints every vertex has at most one live label (:mod:`.spacetime`),
so a label is a vertex's best g so far, dominance is one comparison and the
successor rule is the roadmap's adjacency. These loops are what
:func:`~.astar.astar`, :func:`~.leastar.leastar` and :func:`~.lazysp.lazysp`
run when there are no constraints (single-arm planning, CBS/CBLS root
searches): they pop, evaluate and break ties exactly as the space-time loops
do (same keys, same order, same edges evaluated, same answer; the tests
compare the two), at a fraction of the per-neighbour cost. The only counter
that differs is ``queue_operations`` (LEA* queues each label's out-edges as
one run, below).
"""

from __future__ import annotations

import time
from heapq import heapify, heappop, heappush

import numpy as np

from ..result import SearchResult, Stats, Status
from .keys import TIE_RTOL, edge_entry
from .protocol import Deadline, EdgeValid, SearchGraph

INF = float("inf")


def plain_result(graph: SearchGraph, status: Status, stats: Stats, t0: float,
                 vertices: list[int], cost: float) -> SearchResult:
    """SearchResult of a plain search; stamps ``stats.time_s`` since ``t0``."""
    stats.time_s += time.perf_counter() - t0
    if status is not Status.SOLVED:
        return SearchResult(status=status, stats=stats)
    # One conversion of the rows (same array as stacking them one by one, 2x faster).
    configs = np.array([graph.config(v) for v in vertices], dtype=np.float64)
    return SearchResult(status=status, vertices=vertices, configs=configs, cost=float(cost),
                        stats=stats)


def astar_plain(graph: SearchGraph, valid: EdgeValid | None, eps: float, deadline: float | None,
                stats: Stats, wait_cost: float = 0.0,
                blocked: dict[int, set[int]] | None = None) -> tuple[Status, list[int], float]:
    """A* without constraints; returns (status, path, cost).

    ``valid`` is called as given, for every neighbour that is not closed, in
    the space-time loop's order (closed test, then ``valid``, then dominance).
    ``blocked`` (LazySP): v -> neighbours known invalid, instead of ``valid``.
    ``wait_cost`` only decides, as in the space-time loop, whether a closed
    vertex may be reached again more cheaply (with eps > 1): waits need
    constraints.
    """
    start, goal = graph.start, graph.goal
    n = graph.num_vertices
    h = graph.heuristic(goal, eps)
    adj = graph.neighbor_lists
    clock = Deadline(deadline)
    g = [INF] * n
    closed_g = [INF] * n  # g at which the vertex was expanded (inf: open)
    # Labels as in the space-time loop (vertex, parent label): a vertex reached
    # again more cheaply after its expansion (wait_cost, eps > 1) keeps the
    # path its first label had for the labels built on it.
    live = [-1] * n
    lab_vertex, lab_parent = [start], [-1]
    g[start] = 0.0
    live[start] = 0
    # (f, -g, vertex): the space-time loop's (f, -g, state key, label) with the
    # key equal to the vertex and at most one live entry per (vertex, g).
    heap = [(h[start], -0.0, start)]
    pushes = pops = expansions = 0
    status = Status.NO_SOLUTION
    rtol = TIE_RTOL
    while heap:
        if clock.expired():
            status = Status.TIMEOUT
            break
        fs, ng, v = heappop(heap)
        pops += 1
        gs = -ng
        if gs != g[v] or closed_g[v] <= gs:
            continue  # a cheaper label reached v since, or this one was expanded
        if v == goal:
            status = Status.SOLVED
            break
        closed_g[v] = gs
        expansions += 1
        src = live[v]
        tol = rtol * abs(fs)
        lo, hi = fs - tol, fs + tol
        ids, lens = adj(v)
        bad = blocked.get(v) if blocked is not None else None
        for x, w in zip(ids, lens):
            gn = gs + w
            cg = closed_g[x]
            if cg != INF and (not wait_cost or cg <= gn):
                continue
            if bad is not None:
                if x in bad:
                    continue
            elif valid is not None and not valid(v, x):
                continue
            if gn >= g[x]:
                continue  # dominated by x's label (ties: the first stays)
            g[x] = gn
            live[x] = len(lab_vertex)
            lab_vertex.append(x)
            lab_parent.append(src)
            f = gn + h[x]
            heappush(heap, (fs if lo <= f <= hi else f, -gn, x))
            pushes += 1
    stats.vertex_expansions += expansions
    stats.queue_operations += pushes + pops
    if status is not Status.SOLVED:
        return status, [], INF
    return status, _chain(live[goal], lab_vertex, lab_parent), g[goal]


def _chain(lid: int, lab_vertex: list[int], lab_parent: list[int]) -> list[int]:
    """Vertices from the start to label ``lid``."""
    path = []
    while lid != -1:
        path.append(lab_vertex[lid])
        lid = lab_parent[lid]
    path.reverse()
    return path


def leastar_plain(graph: SearchGraph, valid: EdgeValid, eps: float, deadline: float | None,
                  stats: Stats) -> tuple[Status, list[int], float]:
    """LEA* without constraints; returns (status, path, cost).

    The space-time loop pushes one queue entry per out-edge of an expanded
    label. Here a label's out-edges form one run, a heap ordered as the queue
    would pop them (all share the source's fields of the entry key,
    :func:`~.keys.edge_entry`), and only its first is queued; popping it queues
    the next. The pops come out in the same order, so the same edges are
    evaluated: runs popped in order and merged through a heap yield the order
    of the heap of all their entries. Edges already dominated when their label is
    expanded, or when the run reaches them, are left out, as the space-time
    loop leaves them out (dominance only grows, so they would be skipped at
    their pop anyway, and an entry popped past the stopping key stops the
    search as the next one does).
    """
    start, goal = graph.start, graph.goal
    n = graph.num_vertices
    h = graph.heuristic(goal, eps)
    clock = Deadline(deadline)
    g = [INF] * n
    live = [-1] * n  # vertex -> its live label
    lab_vertex = [start]  # label -> vertex, parent label, g
    lab_parent = [-1]
    lab_g = [0.0]
    g[start] = 0.0
    live[start] = 0
    heap: list[tuple] = []
    pushes = pops = expansions = 0
    rtol = TIE_RTOL
    neighbors = graph.neighbor_lists

    def expand(lid: int, v: int, gs: float, fs: float) -> None:
        """Queue the first of the out-edges of label ``lid`` (vertex v, key fs) in pop order."""
        nonlocal pushes, expansions
        expansions += 1
        tol = rtol * abs(fs)
        lo, hi = fs - tol, fs + tol
        ids, lens = neighbors(v)
        run: list[tuple] = []
        append = run.append
        for x, w in zip(ids, lens):
            gn = gs + w
            if gn < g[x]:
                f = gn + h[x]
                if lo <= f <= hi:
                    f = fs
                # Within one source, edge_entry's keys order by (f(e), [f(src) >= f(e)],
                # -g_new, target): the source's own fields are equal, and the flag
                # is a function of f(e), so (f(e), -g_new, target) orders the same.
                append((f, -gn, x))
        if run:
            # A heap, not a sorted list: most runs have only their first edge or
            # two popped before the search ends, and heapify is linear (the keys
            # are distinct, so the pops come out in the sorted order).
            heapify(run)
            e = heappop(run)
            cur = [lid, v, gs, fs, run, e]
            heappush(heap, run_head(cur, e))
            pushes += 1

    status, found = Status.NO_SOLUTION, -1
    best = INF  # key (f) of the best accepted goal label so far
    if start == goal:
        status, found = Status.SOLVED, 0
    else:
        expand(0, start, 0.0, h[start])
    while heap:
        if clock.expired():
            status = Status.TIMEOUT
            break
        item = heappop(heap)
        pops += 1
        fe = item[0]
        if best <= fe:
            break
        cur = item[-1]
        lid, v = cur[0], cur[1]
        if live[v] != lid:
            continue  # stale: a better label at the source since (its whole run)
        run = cur[4]
        _, ngn, x = cur[5]
        # The run's next edge that x's label does not dominate yet goes in the queue.
        while run:
            e = heappop(run)
            if g[e[2]] > -e[1]:
                cur[5] = e
                heappush(heap, run_head(cur, e))
                pushes += 1
                break
        gn = -ngn
        if g[x] <= gn:
            continue  # x already reached as cheaply: no evaluation needed
        if not valid(v, x):
            continue
        nid = len(lab_vertex)
        lab_vertex.append(x)
        lab_parent.append(lid)
        lab_g.append(gn)
        g[x] = gn
        live[x] = nid
        if x == goal:
            if fe < best:
                best, found, status = fe, nid, Status.SOLVED
            continue  # out-edges of an accepted goal have f >= f(goal): never useful
        expand(nid, x, gn, fe)
    stats.vertex_expansions += expansions
    stats.queue_operations += pushes + pops
    if status is not Status.SOLVED:
        return status, [], INF
    return status, _chain(found, lab_vertex, lab_parent), lab_g[found]


def run_head(cur: list, edge: tuple) -> tuple:
    """Queue entry of ``edge`` (f(e), -g_new, target key, ...) of the run
    ``cur`` (label, its state key, g, f, the run's other edges as a heap, this
    edge): the key :func:`~.keys.edge_entry` gives the edge, with the run as payload."""
    return edge_entry(edge[0], cur[3], cur[2], cur[1], -edge[1], edge[2], cur)
