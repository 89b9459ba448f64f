"""What happens to a solved plan after planning: shortcutting, then timing.

Every planner's solved plan passes through :func:`finish_plan` in the
facade, in this order:

1. **shortcutting** (:mod:`lazymapf.shortcut`; the ``shortcut`` setting,
   on by default; off returns the planner's raw path, as the paper reports
   it) under the evaluator that planned, within :func:`shortcut_budget`
   after the planning time: no more than twice what the planning took
   (``shortcut_search_ratio``, default 2) or 0.25 s, whichever
   is longer, and no more than ``shortcut_share`` of the time limit (default
   0.25: 3.75 s of the default 15 s), stopping sooner when it stops improving.
   The biggest cuts come first, so a short bound costs little length; but
   when the bound ends it, the answer depends on how fast the machine is
   (a large ``shortcut_search_ratio`` leaves the share only, and an answer
   that depends on the seed alone unless the share runs out);
2. **timing** (:mod:`lazymapf.trajectory`): the time-optimal trajectory of
   the returned path under the arms' velocity and acceleration limits.

``Plan.time_s`` and ``Plan.stats`` stay the planner's (what the paper's
tables compare); the plan carries ``raw_cost`` (the planner's own path's
cost), ``shortcut`` (what shortcutting did and took) and ``trajectory``.
An unsolved plan is returned unchanged.
"""

from __future__ import annotations

import dataclasses

from .evaluator import Evaluator
from .result import Plan
from .settings import SHORTCUT_FLOOR_S, PlannerSettings
from .shortcut import ShortcutSettings, shortcut
from .trajectory import DEFAULT_SAMPLE_PERIOD, time_parameterize
from .world import World

__all__ = ["finish_plan", "shortcut_budget"]


def shortcut_budget(settings: PlannerSettings, planning_s: float) -> float:
    """Seconds shortcutting may take after a plan that took ``planning_s`` to find:
    ``shortcut_search_ratio`` times that, at least
    :data:`~lazymapf.settings.SHORTCUT_FLOOR_S`, at most
    ``shortcut_share`` of the time limit.

    A plan found in 0.5 s gets 1 s at the default ratio, one found in 10 ms 0.25 s
    (the biggest cuts come first; benchmarks/README.md, issue 16, has what that
    reaches on the work cells, and issue 18, session 8, why the ratio is 2).
    """
    return min(settings.shortcut_share * settings.time_limit,
               max(SHORTCUT_FLOOR_S, settings.shortcut_search_ratio * planning_s))


def finish_plan(plan: Plan, world: World, evaluator: Evaluator, settings: PlannerSettings, *,
                sample_period: float = DEFAULT_SAMPLE_PERIOD,
                shortcut_settings: ShortcutSettings | None = None) -> Plan:
    """The plan shortcut (unless ``settings.shortcut`` is False) and timed; unsolved: unchanged.

    ``evaluator`` is the one that planned: every motion shortcutting makes is
    checked by it.
    """
    if not plan.solved:
        return plan
    paths, cost, info = plan.paths, plan.cost, None
    if settings.shortcut:
        res = shortcut(plan.paths, evaluator, time_budget=shortcut_budget(settings, plan.time_s),
                       seed=settings.seed, settings=shortcut_settings)
        paths, cost, info = res.paths, res.cost, res.as_dict()
        del info["raw_cost"], info["shortcut_cost"]  # the plan's raw_cost and cost
    traj = time_parameterize(world, paths, resolution=evaluator.resolution,
                             velocity_scale=settings.velocity_scale,
                             acceleration_scale=settings.acceleration_scale,
                             sample_period=sample_period)
    return dataclasses.replace(plan, paths=paths, cost=cost, raw_cost=plan.cost, shortcut=info,
                               trajectory=traj)
