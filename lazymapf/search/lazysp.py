"""LazySP (Dellin & Srinivasa, 2016) with the forward edge selector."""

from __future__ import annotations

import time

from ..result import SearchResult, Stats, Status
from .plain import astar_plain, plain_result
from .protocol import Deadline, EdgeValid, SearchGraph


def lazysp(graph: SearchGraph, valid: EdgeValid, eps: float = 1.0,
           deadline: float | None = None) -> SearchResult:
    """LazySP: shortest path on the lazy graph, then evaluate it front to back.

    Each round runs A* (h = ``graph.heuristic(goal, eps)``, no evaluation) on the graph minus the
    edges known to be invalid, then evaluates the path's unknown edges in
    order until one fails (next round) or all pass (the answer). The rounds
    share the graph's adjacency lists (``neighbor_lists``).
    """
    t0 = time.perf_counter()
    stats = Stats()
    clock = Deadline(deadline)
    known: dict[tuple[int, int], bool] = {}  # unordered pair -> validity
    blocked: dict[int, set[int]] = {}  # vertex -> neighbours known invalid (both directions)
    while True:
        if clock.expired():
            return plain_result(graph, Status.TIMEOUT, stats, t0, [], float("inf"))
        status, path, cost = astar_plain(graph, None, eps, deadline, stats, blocked=blocked)
        if status is not Status.SOLVED:
            return plain_result(graph, status, stats, t0, [], float("inf"))
        all_valid = True
        for u, v in zip(path, path[1:]):
            key = (u, v) if u < v else (v, u)
            if key in known:
                continue
            ok = known[key] = bool(valid(u, v))
            if not ok:
                blocked.setdefault(u, set()).add(v)
                blocked.setdefault(v, set()).add(u)
                all_valid = False
                break
        if all_valid:
            return plain_result(graph, Status.SOLVED, stats, t0, path, cost)
