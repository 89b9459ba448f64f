"""The facade: plan a scene in one call, or many queries on one world.

``lazymapf.plan("scene.toml")`` does what ``lazymapf plan scene.toml`` does,
with the same defaults (certified motion checks, the scene's ``[planner]``
and ``[roadmap]`` tables, then the project's defaults). A :class:`Session`
is the same set-up kept for many queries on one world (OMPL's
``SimpleSetup``): the roadmaps (one per robot model and roadmap size, from
the on-disk cache) and the evaluators (one per resolution and checking
mode, so the motion cache carries over from one query to the next) are
built once; each :meth:`Session.plan` gives new starts and goals, another
planner or other settings.

Settings are the keyword arguments of :func:`plan` and :meth:`Session.plan`
(the fields of the planner's :mod:`lazymapf.settings` class); a setting the
chosen planner does not take is an error (:class:`SettingsError`).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from robots import Robot

from .evaluator import Evaluator
from .planners import make_planner, planner_class
from .postprocess import finish_plan
from .problem import Planner, PlannerError, Problem
from .result import Plan
from .roadmap import RoadmapParams, get_roadmap
from .roadmap.graph import Roadmap
from .scene import PLANNER_EXTRA_KEYS, Scene, check_endpoints, load_scene
from .settings import ROADMAP_KEYS, PlannerSettings, SearchSettings, SettingsError, resolve_settings

DEFAULT_PLANNER = "cbls"

__all__ = ["DEFAULT_PLANNER", "Session", "plan"]


class Session:
    """Many planning queries on one scene's world, with roadmaps and evaluators kept.

    ``scene``: a :class:`~lazymapf.scene.Scene` (validated when it was
    loaded) or the path of a scene file (loaded here, its starts and goals
    checked at each query's resolution; starts and goals given to
    :meth:`plan` are checked likewise). ``cache_dir``: the roadmap cache (default: $LAZYMAPF_CACHE,
    see :func:`~lazymapf.roadmap.default_cache_dir`); ``progress``: show
    roadmap-building progress. ``roadmaps``: one roadmap per arm to plan on
    in every query instead of the cached ones (the ``n`` and ``seed``
    settings then pick nothing). ``untrusted``: a scene file from elsewhere may
    refer only to files in its folder and the robot packages
    (:func:`~lazymapf.scene.load_scene`).
    """

    def __init__(self, scene: Scene | str | os.PathLike, *,
                 cache_dir: str | os.PathLike | None = None, progress: bool = False,
                 roadmaps: Sequence[Roadmap] | None = None, untrusted: bool = False):
        loaded = isinstance(scene, Scene)
        if not loaded and not isinstance(scene, (str, os.PathLike)):
            raise TypeError(f"scene: a Scene or the path of a scene file, got {type(scene).__name__}")
        self.scene = scene if loaded else load_scene(scene, check=False, untrusted=untrusted)
        self.cache_dir = cache_dir
        self.progress = progress
        self.given_roadmaps = list(roadmaps) if roadmaps is not None else None
        if self.given_roadmaps is not None and len(self.given_roadmaps) != self.problem.num_arms:
            raise PlannerError(f"roadmaps: {len(self.given_roadmaps)} given for "
                               f"{self.problem.num_arms} arms")
        self._roadmaps: dict[tuple[str, RoadmapParams], Roadmap] = {}
        self._evaluators: dict[tuple[float, bool], Evaluator] = {}
        # Resolutions the scene's own starts and goals are known to be free at.
        self._checked: set[float] | None = None if loaded else set()

    @property
    def world(self):
        return self.scene.world

    @property
    def problem(self) -> Problem:
        """The scene's own query."""
        return self.scene.problem

    # ------------------------------------------------------------ settings
    def settings(self, planner: str | None = None, overrides: Mapping[str, Any] | None = None,
                 label: Callable[[str], str] = str) -> tuple[str, PlannerSettings]:
        """The planner's name and its settings: ``overrides``, then the scene's tables, then defaults.

        ``planner`` None is the scene's ``[planner] name``, else ``cbls``.
        ``label`` names a setting in error messages (the command line passes
        its flag names). Raises :class:`PlannerError` for an unknown planner or
        one that cannot take this scene, :class:`SettingsError` for a bad or
        inapplicable setting.
        """
        table = self.scene.planner
        scene_name = table.get("name", DEFAULT_PLANNER)
        name = planner or scene_name
        cls = planner_class(name)
        cls.check_arms(self.problem.num_arms)  # before any roadmap is loaded
        roadmap = self.scene.roadmap
        fallbacks = {k: roadmap[k] for k in ROADMAP_KEYS if k in roadmap}
        try:
            settings = resolve_settings(
                cls.settings_type, name,
                {k: v for k, v in table.items() if k not in PLANNER_EXTRA_KEYS},
                overrides, fallbacks=fallbacks, label=label, scene_applies=name == scene_name)
        except SettingsError as exc:
            if self.scene.path is not None and str(exc).startswith("["):
                raise SettingsError(f"{self.scene.path}: {exc}") from None
            raise
        return name, settings

    # ------------------------------------------------------------ what a query needs
    def roadmap_params(self, settings: SearchSettings) -> list[tuple[Robot, RoadmapParams]]:
        """Per arm, its robot and roadmap parameters: ``settings.n`` and ``.seed``, the
        scene's ``[roadmap]`` m_dist, radius and max_count, else the robot's defaults."""
        extra = {k: self.scene.roadmap[k] for k in ("m_dist", "radius", "max_count")
                 if k in self.scene.roadmap}
        return [(arm.robot, RoadmapParams.for_robot(arm.robot, n=settings.n, seed=settings.seed,
                                                    **extra))
                for arm in self.world.arms]

    def roadmaps(self, settings: SearchSettings) -> list[Roadmap]:
        """One roadmap per arm (arms of one robot model share it), loaded or built once."""
        if self.given_roadmaps is not None:
            return self.given_roadmaps
        out = []
        for robot, params in self.roadmap_params(settings):
            key = (robot.identity, params)
            if key not in self._roadmaps:
                self._roadmaps[key] = get_roadmap(robot, params, cache_dir=self.cache_dir,
                                                  progress=self.progress)
            out.append(self._roadmaps[key])
        return out

    def evaluator(self, settings: PlannerSettings) -> Evaluator:
        """The evaluator of this resolution and checking mode, kept across queries."""
        key = (settings.resolution, settings.certified)
        if key not in self._evaluators:
            self._evaluators[key] = Evaluator(self.world, resolution=settings.resolution,
                                              certified=settings.certified)
        return self._evaluators[key]

    def planner(self, name: str, settings: PlannerSettings, **kwargs: Any) -> Planner:
        """Planner ``name`` set up for this world (its roadmaps, if it plans on roadmaps)."""
        cls = planner_class(name)
        return make_planner(name, self.roadmaps(settings) if cls.needs_roadmaps else None,
                            **kwargs)

    def query(self, starts: Sequence[np.ndarray] | None = None,
              goals: Sequence[np.ndarray] | None = None) -> Problem:
        """The scene's query with ``starts`` and/or ``goals`` replaced (one per arm)."""
        if starts is None and goals is None:
            return self.problem
        p = self.problem
        new = [[np.asarray(q, dtype=float) for q in qs] if qs is not None else list(default)
               for qs, default in ((starts, p.starts), (goals, p.goals))]
        for label, qs in zip(("starts", "goals"), new):
            if len(qs) != p.num_arms:
                raise PlannerError(f"{label}: {len(qs)} configurations for {p.num_arms} arms")
            for i, (q, arm) in enumerate(zip(qs, self.world.arms)):
                if q.shape != (arm.robot.dof,):
                    raise PlannerError(f"{label}[{i}]: {q.size} values, {arm.robot.name} has "
                                       f"{arm.robot.dof} joints")
        return Problem(self.world, new[0], new[1])

    # ------------------------------------------------------------ planning
    def plan(self, planner: str | None = None, settings: PlannerSettings | None = None, *,
             starts: Sequence[np.ndarray] | None = None, goals: Sequence[np.ndarray] | None = None,
             **overrides: Any) -> Plan:
        """Plan one query; the scene's own unless ``starts`` / ``goals`` are given.

        Give either ``settings`` (a complete settings object of the planner's
        type; the scene's tables are not read) or keyword ``overrides``
        merged over the scene's ``[planner]`` table.
        """
        if settings is None:
            planner, settings = self.settings(planner, overrides)
        else:
            planner = planner or self.scene.planner.get("name", DEFAULT_PLANNER)
            if overrides:
                settings = settings.replace(**overrides)
        problem = self.query(starts, goals)
        self._check_endpoints(problem, settings.resolution)
        evaluator = self.evaluator(settings)
        plan = self.planner(planner, settings).plan(problem, evaluator, settings)
        # A solved plan is shortcut (unless settings.shortcut is off), then timed.
        return finish_plan(plan, self.world, evaluator, settings)

    def _check_endpoints(self, problem: Problem, resolution: float) -> None:
        """Starts and goals free at this resolution (a given Scene's own were checked when loaded)."""
        own = problem is self.problem
        if own and (self._checked is None or resolution in self._checked):
            return
        check_endpoints(dataclasses.replace(self.scene, problem=problem), resolution)
        if own:
            self._checked.add(resolution)


def plan(scene: Scene | str | os.PathLike, planner: str | None = None, *,
         untrusted: bool = False, progress: bool = False, **settings: Any) -> Plan:
    """Plan a scene (a :class:`~lazymapf.scene.Scene` or a scene file) in one call.

    ``planner`` None is the scene's ``[planner] name``, else ``cbls``; keyword
    ``settings`` are those of the planner's settings class and override the
    scene's ``[planner]`` table. Defaults are the command line's.
    ``untrusted``: confine the files a scene file refers to (``lazymapf plan
    --untrusted``); ``progress``: report roadmap building on stderr, as the
    command line does.
    """
    return Session(scene, untrusted=untrusted, progress=progress).plan(planner, **settings)

