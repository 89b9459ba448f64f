"""LEA*: lazy edge-based A* (Algorithm 2 of the paper)."""

from __future__ import annotations

import time
from heapq import heapify, heappop, heappush

from ..result import SearchResult, Stats, Status
from .keys import TIE_RTOL
from .plain import leastar_plain, plain_result, run_head
from .protocol import Deadline, EdgeMemo, EdgeValid, SearchGraph
from .spacetime import DEAD, Constraints, Labels


def leastar(graph: SearchGraph, valid: EdgeValid, eps: float = 1.0,
            constraints: Constraints | None = None,
            deadline: float | None = None, wait_cost: float = 0.0) -> SearchResult:
    """LEA* from ``graph.start`` to ``graph.goal`` with h = ``graph.heuristic(goal, eps)``.

    The queue holds edges keyed by f(e) = g(v0) + w(e) + h(v1) (snapped to the
    source's f within rounding, as A* snaps its keys: :mod:`.keys`); an edge is
    evaluated only when popped, and the search stops once f(goal) <= f(top).
    With ``constraints`` it searches space-time labels (see :mod:`.spacetime`):
    an edge entry is (label, neighbour, departure time); waits cost 0 and need
    no evaluation (each step waited costs ``wait_cost`` in the search).

    ``stats.vertex_expansions`` counts the times a label's out-edges were queued.
    Without constraints it runs the label-free loop of :mod:`.plain` (same
    order, same edges, same answer).
    """
    t0 = time.perf_counter()
    stats = Stats()
    valid = EdgeMemo(valid)
    if not constraints:
        status, path, cost = leastar_plain(graph, valid, eps, deadline, stats)
        return plain_result(graph, status, stats, t0, path, cost)
    status, found, labels = leastar_core(graph, valid, eps, constraints, deadline, stats, wait_cost)
    return labels.result(graph, status, stats, t0, found)


def leastar_core(graph: SearchGraph, valid: EdgeValid, eps: float,
                 constraints: Constraints | None, deadline: float | None, stats: Stats,
                 wait_cost: float = 0.0) -> tuple[Status, int, Labels]:
    """The space-time LEA* loop; returns (status, goal label id, labels).

    ``valid`` is called as given (the caller memoises it).
    """
    goal = graph.goal
    labels = Labels.for_query(graph, constraints, wait_cost)
    st = labels.st
    n = st.n
    h = graph.heuristic(goal, eps)
    clock = Deadline(deadline)
    heap: list[tuple] = []
    pushes = pops = expansions = 0
    front = labels.front
    rec = labels.rec
    dominated = labels.dominated
    neighbors = graph.neighbor_lists
    successors = st.successors
    waits, horizon, rtol = st.waits, st.horizon, TIE_RTOL
    # v -> the neighbours whose moves from v take the general rule (a wait
    # constraint at the neighbour or a constraint on the edge), for the few
    # vertices with move constraints; every other vertex tests ``waits`` alone.
    special = {v: xs.union(waits) for v, xs in st.moves_out.items()}
    # From this arrival on only a move to the goal can still meet the deadline.
    latest = st.accept_by - 1
    # Labels.accepts for a new label at x arrived at a1: x == goal, goal_from <= a1 <= accept_by.
    goal_from, accept_by = st.goal_from, st.accept_by

    def expand(lid: int, v: int, a: int, gs: float, fs: float) -> None:
        """Queue the out-edges of label ``lid`` (at ``v``, arrived at ``a``, cost
        ``gs``), whose key is ``fs``, as one run.

        One entry per run is in the queue at a time, its next edge in the
        order the queue would pop them (as in :func:`.plain.leastar_plain`):
        within one source :func:`.keys.edge_entry`'s keys order by (f(e), [f(src) >=
        f(e)], -g_new, target key); the flag is a function of f(e) there, so a run
        entry is (f(e), -g_new, target key, departure, interval id).
        """
        nonlocal pushes, expansions
        expansions += 1
        tol = rtol * abs(fs)  # keys.tie_band, inline
        lo, hi = fs - tol, fs + tol
        ids, lens = neighbors(v)
        run: list[tuple] = []
        append = run.append
        if a >= latest:
            moves = successors(v, a, ids, lens)
        else:
            # SpaceTime.successors inlined for the moves no constraint touches
            # (no constraint on the edge, no wait at the neighbour): they leave
            # at once. The others go through the general rule, together (the
            # run is a heap, so the order they are generated in does not matter).
            sp = special.get(v, waits)
            sp_ids: list[int] = []
            sp_lens: list[float] = []
            a1 = a + 1 if a + 1 < horizon else horizon
            na1 = a1 * n
            for x, w in zip(ids, lens):
                if x in sp:
                    sp_ids.append(x)
                    sp_lens.append(w)
                    continue
                gn = gs + w
                # Few neighbours have a label yet (~7 %), and nearly all of those
                # dominate this move (the label's own parent among them).
                if x in front and dominated(x, a1, gn):
                    continue
                f = gn + h[x]
                if lo <= f <= hi:
                    f = fs
                append((f, -gn, na1 + x, a, x))
            moves = successors(v, a, sp_ids, sp_lens) if sp_ids else ()
        for x, w, depart, a1, iv in moves:
            gn = gs + w
            # An edge that cannot improve on x's labels now never will with
            # this label: a dominating label at v queues fresh copies.
            if iv not in front or not dominated(iv, a1, gn):
                f = gn + h[x]
                if lo <= f <= hi:
                    f = fs
                append((f, -gn, a1 * n + x, depart, iv))
        if run:
            # A heap, not a sorted list: most runs have only their first edge or
            # two popped before the search ends, and heapify is linear.
            heapify(run)
            e = heappop(run)
            cur = [lid, a * n + v, gs, fs, run, e]
            heappush(heap, run_head(cur, e))
            pushes += 1

    status, found = Status.NO_SOLUTION, -1
    best = float("inf")  # key (f) of the best accepted goal label so far
    if labels.accepts(0):
        status, found = Status.SOLVED, 0
    elif not st.hopeless:  # else no label can be accepted: nothing to evaluate
        expand(0, graph.start, 0, 0.0, h[graph.start])
    status_of = labels.status
    add = labels.add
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
        lid = cur[0]
        if status_of[lid] == DEAD:
            continue  # stale: a better label at the source was found since (the whole run)
        run = cur[4]
        _, ngn, dst, depart, iv = cur[5]
        # The run's next edge not dominated yet goes in the queue (dominance only
        # grows: the others would be skipped at their pop).
        while run:
            e = heappop(run)
            if e[4] not in front or not dominated(e[4], e[2] // n, -e[1]):
                cur[5] = e
                heappush(heap, run_head(cur, e))
                pushes += 1
                break
        gn = -ngn
        a1, x = divmod(dst, n)
        if iv in front and dominated(iv, a1, gn):
            continue  # x already reached as early and as cheaply: no evaluation needed
        if not valid(rec[lid][0], x):
            continue
        nid = add(iv, x, a1, gn, lid, depart)
        if x == goal and goal_from <= a1 <= accept_by:  # labels.accepts(nid)
            # Keys, not g: A* stops on the goal's key, and the two must agree on
            # ties; a key is within TIE_RTOL of g here (h(goal) = 0).
            if fe < best:
                best, found, status = fe, nid, Status.SOLVED
            continue  # out-edges of an accepted goal have f >= f(goal): never useful
        expand(nid, x, a1, gn, fe)
    stats.vertex_expansions += expansions
    stats.queue_operations += pushes + pops
    return status, found, labels
