"""Planner registry: names of DESIGN.md to planner objects.

Roadmap planners (cbls, cbs, leastar, astar, lazysp) live in lazymapf;
others (rrtconnect) register through the ``lazymapf.planners`` entry-point
group, so lazymapf never imports the baselines package.
"""

from __future__ import annotations

import time
from importlib.metadata import entry_points

from .evaluator import Evaluator
from .metric import path_length
from .multi.cbs import ConflictBasedSearch
from .problem import Planner, PlannerSettings, Problem
from .result import Plan
from .roadmap.graph import QueryGraph, Roadmap
from .search import SEARCHES

ROADMAP_PLANNERS = ("cbls", "cbs", "leastar", "astar", "lazysp")
LOW_LEVEL = {"cbls": "leastar", "cbs": "astar"}


class PlannerError(ValueError):
    """A planner name or planner/scene combination that cannot work."""


class SingleArmPlanner:
    """One roadmap search (A*, LazySP or LEA*) for a one-arm problem."""

    def __init__(self, name: str, roadmap: Roadmap):
        self.name = name
        self.search = SEARCHES[name]
        self.roadmap = roadmap

    def plan(self, problem: Problem, evaluator: Evaluator, settings: PlannerSettings) -> Plan:
        if problem.num_arms != 1:
            raise PlannerError(f"planner {self.name!r} plans one arm; the scene has "
                               f"{problem.num_arms} (use cbls or cbs)")
        t0 = time.perf_counter()
        before = evaluator.stats()
        graph = QueryGraph(self.roadmap, [problem.starts[0], problem.goals[0]])
        res = self.search(graph, graph.edge_validity(evaluator, 0), eps=settings.eps,
                          deadline=t0 + settings.time_limit)
        elapsed = time.perf_counter() - t0
        stats = res.stats
        stats.add(evaluator.stats().minus(before))
        stats.time_s = elapsed
        paths = [res.configs] if res.solved else []
        cost = path_length(res.configs) if res.solved else float("inf")
        return Plan(res.status, self.name, settings.eps, paths, cost, elapsed, stats)


def planner_names() -> tuple[str, ...]:
    extra = tuple(ep.name for ep in entry_points(group="lazymapf.planners"))
    return ROADMAP_PLANNERS + tuple(n for n in extra if n not in ROADMAP_PLANNERS)


def needs_roadmap(name: str) -> bool:
    return name in ROADMAP_PLANNERS


def make_planner(name: str, roadmaps: list[Roadmap] | None = None) -> Planner:
    """A planner by name; roadmap planners need one roadmap per arm."""
    if name in LOW_LEVEL:
        return ConflictBasedSearch(name, SEARCHES[LOW_LEVEL[name]], list(roadmaps or []))
    if name in SEARCHES:
        if not roadmaps:
            raise PlannerError(f"planner {name!r} needs a roadmap")
        return SingleArmPlanner(name, roadmaps[0])
    for ep in entry_points(group="lazymapf.planners"):
        if ep.name == name:
            return ep.load()()
    raise PlannerError(f"unknown planner {name!r}; known: {', '.join(planner_names())}")
