"""A planning problem and the base every planner is built on.

:class:`Planner` is the template (OMPL's ``Planner::solve``): its
:meth:`~Planner.plan` checks that the planner can take the problem, lets it
set up outside the clock, starts the clock and the deadline, calls the
planner's :meth:`~Planner._solve` (its search, nothing else), stops the
clock, adds the evaluator's work done in between to the planner's own
counters and assembles the :class:`~lazymapf.result.Plan`, solved or not.
So every planner is timed and counted alike: ``Plan.time_s`` is the query's
planning time only, ``Plan.stats`` the query's work only.

Deferred certification (the ``deferred_certification`` setting of the roadmap
planners, with a certified evaluator): the search runs on the evaluator's
sampled screening (:meth:`~lazymapf.evaluator.Evaluator.screening`, samples
``screen_factor`` resolutions apart), then every motion of the answer and
every arm pair at every step is certified. A motion or pair that fails its
certificate is a collision in the evaluator's caches from then on, and the
search runs again, until an answer certifies (or the deadline passes). A
sampled collision is a certified collision, at any spacing, so the screened
search never loses a certified-free motion: each round's answer costs at most
the certified optimum (eps = 1), and the one returned is certified, so it is
optimal under certified checks, as the eagerly certified search's answer is.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .evaluator import Evaluator
from .metric import path_length
from .result import Plan, Stats, Status
from .settings import PlannerSettings
from .world import World

if TYPE_CHECKING:
    from .roadmap.graph import Roadmap


class PlannerError(ValueError):
    """A planner name, or a planner/problem combination, that cannot work."""


@dataclass
class Problem:
    """Start and goal configurations for every arm of a world."""

    world: World
    starts: list[np.ndarray]
    goals: list[np.ndarray]

    @property
    def num_arms(self) -> int:
        return self.world.num_arms


@dataclass
class Outcome:
    """What a planner's search returns to :meth:`Planner.plan`.

    ``paths``: one (K, dof_i) array per arm, every arm with the same K (empty
    unless solved); ``stats``: the search's own counters (expansions, CT
    nodes...; the evaluator's are added by the base); ``extra``: planner
    specific entries for ``Plan.extra``.
    """

    status: Status
    paths: list[np.ndarray] = field(default_factory=list)
    stats: Stats = field(default_factory=Stats)
    extra: dict = field(default_factory=dict)


class Planner:
    """Base of every planner: owns the clock, the deadline, the counters and the Plan.

    A planner sets the class attributes and implements :meth:`_solve`:

    ``name``
        its registry name (``lazymapf.planners`` entry point);
    ``settings_type``
        the :class:`~lazymapf.settings.PlannerSettings` subclass it takes;
    ``needs_roadmaps``
        it plans on one roadmap per arm, given to the constructor;
    ``max_arms``
        the most arms it plans (None: any number);
    ``takes_external_conflicts``
        its constructor takes ``external_conflicts``, motions to avoid that
        are found outside its problem (moving obstacles, :mod:`lazymapf.replan`).
    """

    name: ClassVar[str] = ""
    settings_type: ClassVar[type[PlannerSettings]] = PlannerSettings
    needs_roadmaps: ClassVar[bool] = False
    max_arms: ClassVar[int | None] = None
    takes_external_conflicts: ClassVar[bool] = False

    def __init__(self, roadmaps: Sequence[Roadmap] | None = None):
        if self.needs_roadmaps and not roadmaps:
            raise PlannerError(f"planner {self.name!r} plans on roadmaps: give one per arm")
        self.roadmaps = list(roadmaps or [])

    # ------------------------------------------------------------ the template
    def plan(self, problem: Problem, evaluator: Evaluator,
             settings: PlannerSettings | None = None) -> Plan:
        """Plan ``problem`` with ``evaluator``; ``settings`` default to ``settings_type()``."""
        settings = self.settings_type() if settings is None else settings
        if not isinstance(settings, self.settings_type):
            raise PlannerError(f"planner {self.name!r} takes {self.settings_type.__name__}, "
                               f"got {type(settings).__name__}")
        self.check(problem)
        self._setup(problem, evaluator, settings)
        t0 = time.perf_counter()
        before = evaluator.stats()
        if evaluator.certified and getattr(settings, "deferred_certification", False):
            out = self._solve_deferred(problem, evaluator, settings, t0 + settings.time_limit)
        else:
            out = self._solve(problem, evaluator, settings, t0 + settings.time_limit)
        elapsed = time.perf_counter() - t0
        stats = out.stats
        stats.add(evaluator.stats().minus(before))
        stats.time_s = elapsed
        eps = float(getattr(settings, "eps", 1.0))
        if out.status is not Status.SOLVED:
            plan = Plan(out.status, self.name, eps, [], float("inf"), elapsed, stats, out.extra)
        else:
            if len({len(p) for p in out.paths}) != 1 or len(out.paths) != problem.num_arms:
                raise RuntimeError(f"{self.name}: a solved plan needs one path per arm, all of "
                                   f"one length (bug)")
            cost = float(sum(path_length(p) for p in out.paths))
            plan = Plan(Status.SOLVED, self.name, eps, list(out.paths), cost, elapsed, stats,
                        out.extra)
            self._verify(plan, problem, evaluator)
        plan.resolution = evaluator.resolution
        plan.certified = evaluator.certified
        return plan

    @classmethod
    def check_arms(cls, num_arms: int) -> None:
        """Raise :class:`PlannerError` if this planner cannot plan ``num_arms`` arms."""
        if cls.max_arms is not None and num_arms > cls.max_arms:
            raise PlannerError(f"planner {cls.name!r} plans at most {cls.max_arms} arm"
                               f"{'s' if cls.max_arms > 1 else ''}; the problem has {num_arms}")

    def check(self, problem: Problem) -> None:
        """Raise :class:`PlannerError` unless this planner can take ``problem``."""
        n = problem.num_arms
        self.check_arms(n)
        if len(problem.starts) != n or len(problem.goals) != n:
            raise PlannerError(f"the problem has {n} arms but {len(problem.starts)} starts and "
                               f"{len(problem.goals)} goals")
        if self.needs_roadmaps:
            if len(self.roadmaps) != n:
                raise PlannerError(f"planner {self.name!r} needs one roadmap per arm: {n} arms, "
                                   f"{len(self.roadmaps)} roadmaps")
            for i, (rm, arm) in enumerate(zip(self.roadmaps, problem.world.arms)):
                if rm.dof != arm.robot.dof:
                    raise PlannerError(f"roadmap {i} has {rm.dof} joints, arm {i} "
                                       f"({arm.robot.name}) has {arm.robot.dof}")

    def _solve_deferred(self, problem: Problem, evaluator: Evaluator, settings: PlannerSettings,
                        deadline: float) -> Outcome:
        """:meth:`_solve` on screened answers until its answer certifies (module doc)."""
        stats = Stats()
        rounds = 0
        factor = screen_factor(problem.num_arms, getattr(settings, "screen_factor", None))
        while True:
            rounds += 1
            with evaluator.screening(evaluator.resolution * factor):
                out = self._solve(problem, evaluator, settings, deadline)
            stats.add(out.stats)
            out.stats = stats
            out.extra["certification_rounds"] = rounds
            if out.status is not Status.SOLVED:
                if out.status is Status.TIMEOUT and rounds > 1 and "reason" in out.extra:
                    # The reason speaks of this round's search; the rounds before it took time too.
                    k = rounds - 1
                    out.extra["reason"] += (f" (certification round {rounds}, after {k} screened "
                                            + ("answer failed its certificate)" if k == 1 else
                                               f"answers failed their certificates)"))
                return out
            certified = certify_answer(evaluator, out.paths, deadline)
            if certified:
                return out
            if certified is None:
                return Outcome(Status.TIMEOUT, stats=stats,
                               extra={**out.extra, "reason": "the time limit ran out while "
                                                             "certifying an answer"})

    # ------------------------------------------------------------ what planners implement
    def _setup(self, problem: Problem, evaluator: Evaluator, settings: PlannerSettings) -> None:
        """Work before the clock starts (building the checkers the search will use)."""

    def _solve(self, problem: Problem, evaluator: Evaluator, settings: PlannerSettings,
               deadline: float) -> Outcome:
        """The search: stop by ``deadline`` (a ``time.perf_counter()`` value)."""
        raise NotImplementedError

    def _verify(self, plan: Plan, problem: Problem, evaluator: Evaluator) -> None:
        """Check a solved plan after the clock stopped (not counted in its stats)."""


COARSE_SCREEN_FACTOR = 4.0
COARSE_SCREEN_MAX_ARMS = 3


def screen_factor(num_arms: int, setting: float | None = None) -> float:
    """The screen's step of a deferred search, in resolutions: ``setting`` if given, else
    :data:`COARSE_SCREEN_FACTOR` for up to :data:`COARSE_SCREEN_MAX_ARMS` arms and 1 beyond.

    A coarse screen checks a third of the samples, but lets more colliding motions
    through to fail their certificate, and a failed certificate costs a round of the
    whole search. With 1-3 arms rounds are cheap and the coarse screen wins (LEA* on
    Panda tabletops 0.66x instead of 1.08x the plain check's time, CBLS on 3-Panda cells
    0.77x instead of 0.93x); from 4 arms on answers have many motions to fail and a
    round of the constraint tree or of prioritized planning costs seconds: on 29
    held-out 4-10 arm cells the coarse screen took 10 plans to a second round instead of 3,
    and as long in all (benchmarks/README.md, issue 18).
    """
    if setting is not None:
        return float(setting)
    return COARSE_SCREEN_FACTOR if num_arms <= COARSE_SCREEN_MAX_ARMS else 1.0


def certify_answer(evaluator: Evaluator, paths: Sequence[np.ndarray],
                   deadline: float | None = None) -> bool | None:
    """Certify a screened answer: every arm's motions, then every arm pair at every step.

    ``paths``: one (K, dof_i) array per arm, all of one K (the plan semantics).
    True when all certify; False at the first that does not (the evaluator
    remembers it as a collision); None when ``deadline`` passed first.
    Certified answers come from the evaluator's caches at no cost.
    """
    from .multi.conflicts import first_conflict
    from .search.protocol import OutOfTime

    for i, path in enumerate(paths):
        for q0, q1 in zip(path[:-1], path[1:]):
            if deadline is not None and time.perf_counter() > deadline:
                return None
            # A wait needs no motion check: its configuration ends the motion before it
            # (or is the start, checked with the problem).
            if np.array_equal(q0, q1):
                continue
            if not evaluator.motion_valid(i, q0, q1):
                return False
    if len(paths) < 2:
        return True
    try:
        return first_conflict(evaluator, list(paths), deadline) is None
    except OutOfTime:
        return None
