"""The planner registry: the ``lazymapf.planners`` entry points.

Every planner, lazymapf's own roadmap planners (cbls, cbs, leastar, astar,
lazysp) and the baselines (rrtconnect), registers in ``pyproject.toml``
under ``[project.entry-points."lazymapf.planners"]`` as a
:class:`~lazymapf.problem.Planner` subclass; lazymapf never imports the
baselines package itself (baselines -> lazymapf, never back). Scene
validation, benchmark suites, the command line and replanning all ask this
registry, so a planner another package registers is known everywhere.

A planner class declares what it needs (``needs_roadmaps``, ``max_arms``) and
what it takes (``settings_type``), so a misuse fails before any work is done.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache
from importlib.metadata import EntryPoint, entry_points
from typing import ClassVar

from .completion import Completion, completion_extra, solve_root
from .evaluator import Evaluator
from .multi.cbs import ConflictBasedSearch, ExternalConflicts
from .problem import Outcome, Planner, PlannerError, Problem
from .result import SearchResult
from .roadmap.graph import QueryGraph, Roadmap, prepare_heuristic
from .search import astar, lazysp, leastar
from .settings import SearchSettings

ENTRY_POINT_GROUP = "lazymapf.planners"

__all__ = ["ENTRY_POINT_GROUP", "CBLS", "CBS", "AStar", "LEAStar", "LazySP", "PlannerError",
           "SingleArmPlanner", "make_planner", "needs_roadmap", "planner_class", "planner_names"]


class SingleArmPlanner(Planner):
    """One roadmap search for a one-arm problem; subclasses name the search."""

    settings_type = SearchSettings
    needs_roadmaps = True
    max_arms = 1
    search: ClassVar[Callable[..., SearchResult]]

    def _setup(self, problem: Problem, evaluator: Evaluator, settings: SearchSettings) -> None:
        prepare_heuristic(self.roadmaps, settings.heuristic)

    def _solve(self, problem: Problem, evaluator: Evaluator, settings: SearchSettings,
               deadline: float) -> Outcome:
        graph = QueryGraph(self.roadmaps[0], [problem.starts[0], problem.goals[0]],
                           heuristic=settings.heuristic)
        out = solve_root(graph, evaluator, 0, type(self).search, eps=settings.eps,
                         deadline=deadline, seed=settings.seed,
                         completion=Completion.from_settings(settings))
        res = out.result
        return Outcome(res.status, [res.configs] if res.solved else [], res.stats,
                       completion_extra([out]))


class AStar(SingleArmPlanner):
    """A* on the lazily evaluated roadmap (every edge checked when expanded)."""

    name = "astar"
    search = staticmethod(astar)


class LazySP(SingleArmPlanner):
    """LazySP: shortest path first, then check its edges."""

    name = "lazysp"
    search = staticmethod(lazysp)


class LEAStar(SingleArmPlanner):
    """LEA* (paper Algorithm 2): lazy edge evaluation inside A*."""

    name = "leastar"
    search = staticmethod(leastar)


class CBS(ConflictBasedSearch):
    """CBS with a space-time A* low level."""

    name = "cbs"

    def __init__(self, roadmaps: Sequence[Roadmap] | None = None,
                 external_conflicts: ExternalConflicts | None = None):
        super().__init__("cbs", astar, list(roadmaps or []), external_conflicts)


class CBLS(ConflictBasedSearch):
    """CBLS (paper Algorithm 3): CBS with a space-time LEA* low level."""

    name = "cbls"

    def __init__(self, roadmaps: Sequence[Roadmap] | None = None,
                 external_conflicts: ExternalConflicts | None = None):
        super().__init__("cbls", leastar, list(roadmaps or []), external_conflicts)


@lru_cache(maxsize=1)
def _registered() -> dict[str, EntryPoint]:
    # Read once per process: the installed metadata does not change under it.
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def planner_names() -> tuple[str, ...]:
    """Every registered planner name."""
    return tuple(sorted(_registered()))


def planner_class(name: str) -> type[Planner]:
    """The planner class registered as ``name``; :class:`PlannerError` if there is none."""
    ep = _registered().get(name)
    if ep is None:
        raise PlannerError(f"unknown planner {name!r}; known: {', '.join(planner_names())}")
    cls = ep.load()
    if not (isinstance(cls, type) and issubclass(cls, Planner)):
        raise PlannerError(f"planner {name!r} ({ep.value}) is not a lazymapf.problem.Planner")
    return cls


def needs_roadmap(name: str) -> bool:
    """Does planner ``name`` plan on per-robot roadmaps?"""
    return planner_class(name).needs_roadmaps


def make_planner(name: str, roadmaps: Sequence[Roadmap] | None = None, *,
                 external_conflicts: ExternalConflicts | None = None) -> Planner:
    """A planner by name; roadmap planners take one roadmap per arm.

    ``external_conflicts`` (replanning among moving obstacles, see
    :mod:`lazymapf.replan`) needs a planner that takes them
    (``Planner.takes_external_conflicts``).
    """
    cls = planner_class(name)
    kwargs = {}
    if external_conflicts is not None:
        if not cls.takes_external_conflicts:
            able = [n for n in planner_names() if planner_class(n).takes_external_conflicts]
            raise PlannerError(f"planner {name!r} cannot plan around moving obstacles; "
                               f"use {' or '.join(able)}")
        kwargs["external_conflicts"] = external_conflicts
    if cls.needs_roadmaps:
        if not roadmaps:
            raise PlannerError(f"planner {name!r} plans on roadmaps: give one per arm")
        return cls(list(roadmaps), **kwargs)
    return cls(**kwargs)
