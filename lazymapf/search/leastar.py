"""LEA*: lazy edge-based A* (Algorithm 2 of the paper)."""

from __future__ import annotations

import time
from heapq import heappop, heappush

from ..result import SearchResult, Stats, Status
from .keys import tie_band
from .plain import leastar_plain, plain_result, run_head
from .protocol import Deadline, EdgeMemo, EdgeValid, SearchGraph
from .spacetime import DEAD, NEVER, Constraints, Labels


def leastar(graph: SearchGraph, valid: EdgeValid, eps: float = 1.0,
            constraints: Constraints | None = None,
            deadline: float | None = None, wait_cost: float = 0.0) -> SearchResult:
    """LEA* from ``graph.start`` to ``graph.goal`` with h = eps * L1.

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
    wc = labels.wc
    rec = labels.rec
    waits, moves_out, horizon = st.waits, st.moves_out, st.horizon
    # v -> the neighbours whose moves from v take the general rule (a wait
    # constraint at the neighbour or a constraint on the edge), for the few
    # vertices with move constraints; every other vertex tests ``waits`` alone.
    special = {v: xs.union(waits) for v, xs in moves_out.items()}
    # From this arrival on only a move to the goal can still meet the deadline.
    latest = NEVER if st.arrive_by is None else st.arrive_by - 1

    def expand(lid: int, fs: float) -> None:
        """Queue the out-edges of label ``lid``, whose key is ``fs``, as one sorted run.

        One entry per run is in the queue at a time, its next edge in the
        order the queue would pop them (as in :func:`.plain.leastar_plain`):
        within one source :func:`.keys.edge_entry`'s keys order by (f(e), [f(src) >=
        f(e)], -g_new, target key, then the move's departure and interval).
        """
        nonlocal pushes, expansions
        expansions += 1
        v, a, gs = rec[lid][:3]
        lo, hi = tie_band(fs)
        ids, lens = graph.neighbors(v)
        run = []
        if a >= latest:
            moves = st.successors(v, a, ids.tolist(), lens.tolist())
        else:
            # SpaceTime.successors inlined for the moves no constraint touches
            # (no constraint on the edge, no wait at the neighbour): they leave
            # at once. The others go through the general rule, together (the
            # run is sorted, so the order they are generated in does not matter).
            sp = special.get(v, waits)
            sp_ids: list[int] = []
            sp_lens: list[float] = []
            a1 = a + 1 if a + 1 < horizon else horizon
            na1 = a1 * n
            for x, w in zip(ids.tolist(), lens.tolist()):
                if x in sp:
                    sp_ids.append(x)
                    sp_lens.append(w)
                    continue
                gn = gs + w
                fr = front.get(x)
                if fr:
                    for a0, g0, _ in fr:
                        if a0 <= a1 and g0 + wc * (a1 - a0) <= gn:
                            break  # dominated by a label of x (Labels.dominated)
                    else:
                        fr = None
                    if fr is not None:
                        continue
                f = gn + h[x]
                if lo <= f <= hi:
                    f = fs
                run.append((f, fs >= f, -gn, na1 + x, a, x))
            moves = st.successors(v, a, sp_ids, sp_lens) if sp_ids else ()
        for x, w, depart, a1, iv in moves:
            gn = gs + w
            # An edge that cannot improve on x's labels now never will with
            # this label: a dominating label at v queues fresh copies.
            if iv not in front or not labels.dominated(iv, a1, gn):
                f = gn + h[x]
                if lo <= f <= hi:
                    f = fs
                run.append((f, fs >= f, -gn, a1 * n + x, depart, iv))
        if run:
            run.sort()
            cur = [lid, labels.key(lid), gs, fs, run, 0]
            heappush(heap, run_head(cur, run[0]))
            pushes += 1

    status, found = Status.NO_SOLUTION, -1
    best = float("inf")  # key (f) of the best accepted goal label so far
    if labels.accepts(0):
        status, found = Status.SOLVED, 0
    elif not st.hopeless:  # else no label can be accepted: nothing to evaluate
        expand(0, h[graph.start])
    status_of = labels.status
    dominated = labels.dominated
    while heap:
        if clock.expired():
            status = Status.TIMEOUT
            break
        item = heappop(heap)
        pops += 1
        if best <= item[0]:
            break
        cur = item[-1]
        lid = cur[0]
        if status_of[lid] == DEAD:
            continue  # stale: a better label at the source was found since (the whole run)
        run = cur[4]
        k = cur[5]
        _, _, ngn, dst, depart, iv = run[k]
        # The run's next edge not dominated yet goes in the queue (dominance only
        # grows: the others would be skipped at their pop).
        for k in range(k + 1, len(run)):
            e = run[k]
            if e[5] not in front or not dominated(e[5], e[3] // n, -e[2]):
                cur[5] = k
                heappush(heap, run_head(cur, e))
                pushes += 1
                break
        gn = -ngn
        a1, x = divmod(dst, n)
        if dominated(iv, a1, gn):
            continue  # x already reached as early and as cheaply: no evaluation needed
        if not valid(rec[lid][0], x):
            continue
        nid = labels.add(iv, x, a1, gn, lid, depart)
        if labels.accepts(nid):
            # Keys, not g: A* stops on the goal's key, and the two must agree on
            # ties; a key is within TIE_RTOL of g here (h(goal) = 0).
            if item[0] < best:
                best, found, status = item[0], nid, Status.SOLVED
            continue  # out-edges of an accepted goal have f >= f(goal): never useful
        expand(nid, item[0])
    stats.vertex_expansions += expansions
    stats.queue_operations += pushes + pops
    return status, found, labels
