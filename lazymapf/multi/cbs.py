"""Conflict-based search over per-arm roadmaps (paper Algorithm 3).

Generic over the low-level search: with space-time A* it is CBS, with
space-time LEA* it is CBLS. Every low-level search of one query shares the
evaluator, so its motion cache makes an edge checked in one constraint-tree
node free in every other; arm-arm results are cached the same way.

Beyond the paper, ``focal_w`` switches on ECBS-style focal selection at the
high level: among open nodes whose cost is within ``focal_w`` times the best,
expand the one with the fewest conflicts. The cost stays within ``focal_w``
of the best the low level can find.
"""

from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..evaluator import Evaluator
from ..metric import path_length
from ..problem import Problem, PlannerSettings
from ..result import Plan, SearchResult, Stats, Status
from ..roadmap.graph import QueryGraph, Roadmap
from .conflicts import Conflict, all_conflicts, first_conflict, padded, padded_configs

Constraint = tuple[int, int, int]  # (u, v, t): may not move u -> v during step t
LowLevel = Callable[..., SearchResult]


@dataclass
class CTNode:
    constraints: tuple[frozenset, ...]
    results: tuple[SearchResult, ...]
    cost: float
    conflicts: int = 0

    def configs(self) -> list[np.ndarray]:
        return [r.configs for r in self.results]


class _Timeout(Exception):
    pass


class ConflictBasedSearch:
    """CBS / CBLS planner: one roadmap per arm (arms of one model share it)."""

    def __init__(self, name: str, low_level: LowLevel, roadmaps: list[Roadmap]):
        self.name = name
        self.low_level = low_level
        self.roadmaps = roadmaps

    def plan(self, problem: Problem, evaluator: Evaluator, settings: PlannerSettings) -> Plan:
        t0 = time.perf_counter()
        deadline = t0 + settings.time_limit
        before = evaluator.stats()
        stats = Stats()
        focal_w = settings.options.get("focal_w")
        graphs = [QueryGraph(rm, [s, g]) for rm, s, g in
                  zip(self.roadmaps, problem.starts, problem.goals)]
        valid = [self._validity(evaluator, i, g) for i, g in enumerate(graphs)]

        def solve(i: int, constraints: frozenset) -> SearchResult:
            res = self.low_level(graphs[i], valid[i], eps=settings.eps,
                                 constraints=constraints or None, deadline=deadline)
            stats.vertex_expansions += res.stats.vertex_expansions
            stats.queue_operations += res.stats.queue_operations
            if res.status is Status.TIMEOUT:
                raise _Timeout
            return res

        status, best = Status.NO_SOLUTION, None
        try:
            status, best = self._search(problem, evaluator, settings, solve, stats, focal_w, deadline)
        except _Timeout:
            status = Status.TIMEOUT
        elapsed = time.perf_counter() - t0
        after = evaluator.stats()
        stats.edge_evaluations = after.edge_evaluations - before.edge_evaluations
        stats.cache_hits = after.cache_hits - before.cache_hits
        stats.config_checks = after.config_checks - before.config_checks
        stats.pair_checks = after.pair_checks - before.pair_checks
        stats.pair_cache_hits = after.pair_cache_hits - before.pair_cache_hits
        stats.time_s = elapsed
        if best is None:
            return Plan(status, self.name, settings.eps, [], float("inf"), elapsed, stats)
        k = max(len(r.vertices) for r in best.results)
        paths = [padded_configs(r.configs, k) for r in best.results]
        cost = float(sum(path_length(p) for p in paths))
        extra = {"focal_w": focal_w} if focal_w else {}
        return Plan(Status.SOLVED, self.name, settings.eps, paths, cost, elapsed, stats, extra)

    @staticmethod
    def _validity(evaluator: Evaluator, i: int, graph: QueryGraph) -> Callable[[int, int], bool]:
        config = graph.config

        def valid(u: int, v: int) -> bool:
            return evaluator.motion_valid(i, config(u), config(v))
        return valid

    def _search(self, problem, evaluator, settings, solve, stats, focal_w, deadline):
        n = problem.num_arms
        empty = frozenset()
        root_results = []
        for i in range(n):
            res = solve(i, empty)
            if not res.solved:
                return Status.NO_SOLUTION, None
            root_results.append(res)
        root = CTNode(tuple([empty] * n), tuple(root_results), sum(r.cost for r in root_results))
        tie = itertools.count()
        if focal_w:
            root.conflicts = len(all_conflicts(evaluator, root.configs()))
        open_list: list[tuple[float, int, CTNode]] = [(root.cost, next(tie), root)]
        max_nodes = settings.max_ct_nodes
        while open_list:
            if time.perf_counter() > deadline:
                raise _Timeout
            node = self._pop(open_list, focal_w)
            stats.ct_nodes += 1
            conflict = first_conflict(evaluator, node.configs())
            if conflict is None:
                return Status.SOLVED, node
            if max_nodes is not None and stats.ct_nodes >= max_nodes:
                return Status.TIMEOUT, None
            for arm in (conflict.i, conflict.k):
                child = self._child(node, arm, conflict, solve)
                if child is None:
                    continue
                if focal_w:
                    child.conflicts = len(all_conflicts(evaluator, child.configs()))
                heapq.heappush(open_list, (child.cost, next(tie), child))
        return Status.NO_SOLUTION, None

    @staticmethod
    def _pop(open_list, focal_w) -> CTNode:
        if not focal_w:
            return heapq.heappop(open_list)[2]
        bound = open_list[0][0] * focal_w + 1e-9
        # Focal list: the nodes within the bound, fewest conflicts first.
        best = min((e for e in open_list if e[0] <= bound), key=lambda e: (e[2].conflicts, e[0], e[1]))
        open_list.remove(best)
        heapq.heapify(open_list)
        return best[2]

    @staticmethod
    def _child(node: CTNode, arm: int, conflict: Conflict, solve) -> CTNode | None:
        res = node.results[arm]
        horizon_len = conflict.t + 2
        verts = padded(res.vertices, horizon_len)
        constraint: Constraint = (verts[conflict.t], verts[conflict.t + 1], conflict.t)
        constraints = list(node.constraints)
        constraints[arm] = node.constraints[arm] | {constraint}
        new = solve(arm, constraints[arm])
        if not new.solved:
            return None
        results = list(node.results)
        results[arm] = new
        cost = node.cost - res.cost + new.cost
        return CTNode(tuple(constraints), tuple(results), cost)
