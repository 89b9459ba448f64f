"""LazySP (Dellin & Srinivasa, 2016) with the forward edge selector."""

from __future__ import annotations

import time

from ..result import SearchResult, Stats, Status
from .astar import astar_core
from .protocol import Deadline, EdgeValid, SearchGraph
from .spacetime import Labels


def lazysp(graph: SearchGraph, valid: EdgeValid, eps: float = 1.0,
           deadline: float | None = None) -> SearchResult:
    """LazySP: shortest path on the lazy graph, then evaluate it front to back.

    Each round runs A* (h = eps * L1, no evaluation) on the graph minus the
    edges known to be invalid, then evaluates the path's unknown edges in
    order until one fails (next round) or all pass (the answer).
    """
    t0 = time.perf_counter()
    stats = Stats()
    clock = Deadline(deadline)
    known: dict[tuple[int, int], bool] = {}  # unordered pair -> validity
    # Only for reporting a failed run: no labels to read a path from.
    empty = Labels.for_query(graph)

    def not_known_invalid(u: int, v: int) -> bool:
        return known.get((u, v) if u < v else (v, u), True)

    while True:
        if clock.expired():
            return empty.result(graph, Status.TIMEOUT, stats, t0, -1)
        status, goal, labels = astar_core(graph, not_known_invalid, eps, None, deadline, stats)
        if status is not Status.SOLVED:
            return labels.result(graph, status, stats, t0, -1)
        path = labels.path(goal)  # plain search: one vertex per step, no waits
        all_valid = True
        for u, v in zip(path, path[1:]):
            key = (u, v) if u < v else (v, u)
            if key in known:
                continue
            ok = known[key] = bool(valid(u, v))
            if not ok:
                all_valid = False
                break
        if all_valid:
            return labels.result(graph, Status.SOLVED, stats, t0, goal)
