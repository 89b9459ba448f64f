"""RRT-Connect in the composite joint space of all arms (OMPL), as a baseline.

The planner searches the product of every arm's joint box with OMPL's
RRT-Connect. It asks the shared :class:`~lazymapf.evaluator.Evaluator` every
collision question, so it is judged by the same rule as every other planner:

* a composite state is valid when ``evaluator.composite_config_valid`` says so
  (each arm's self-collision and obstacles, and every arm pair);
* a motion is valid when ``evaluator.composite_motion_valid`` says so: the
  straight line in the composite space, swept at the evaluator's resolution
  in the max-norm, which bounds every arm's step. Each motion check is one
  edge evaluation in the evaluator's counters.

Output follows the plan semantics (docs/concepts.rst): ``paths[i]`` holds arm i's configuration at every
state of the composite solution path, so all arms share K waypoints (all arms
move together along each composite segment); ``cost`` is the sum over arms of
the L1 length.

Settings (:class:`RRTConnectSettings`, beside the common ones):

``simplify`` (bool, default False)
    Run OMPL's ``PathSimplifier.simplify`` (shortcutting, vertex reduction,
    B-spline smoothing) within what is left of the time limit. The simplified
    path is the answer (``paths``, ``cost``); the unsimplified RRT-Connect
    path's cost is ``extra["raw_cost"]`` and its waypoint count
    ``extra["raw_waypoints"]``. Off by default, as in the paper.
``range`` (float, optional)
    RRT-Connect's maximum extension length (Euclidean, in the composite
    space). By default OMPL's choice: 20 % of the space's maximum extent.

The OMPL set-up (state space, validity callbacks, termination, simplification)
is :func:`lazymapf.rrt.rrt_connect`, shared with the completion fallback; this
module gives it the box of all arms' joint limits and the evaluator's
composite checks.

Determinism: ``ompl.util.RNG.setSeed`` is called with a value derived from
``settings.seed`` (:func:`lazymapf.rrt.ompl_seed`) before any OMPL object exists, so one seed gives one path
(OMPL reseeds its seed generator on every call, so several queries in one
process each get their own seed's sequence). The termination condition is
checked against the query's deadline; after the deadline every collision
callback answers "invalid" so that RRT-Connect's inner connect loop cannot
overrun it by more than one check. A solution found before the deadline is
therefore unaffected, and runs that finish are reproducible.

Timing and counters come from :class:`lazymapf.problem.Planner`:
``Plan.time_s`` is the wall time of the query (OMPL set-up, search, optional
simplification, path extraction). After that, every composite segment of the
answer is re-checked once with the evaluator as a guard; the guard is not
counted in ``time_s`` or ``stats`` (its count is in
``extra["guard_edge_evaluations"]``), and a failing guard raises
``RuntimeError`` because it would be a bug. RRT-Connect has no heuristic:
its Plan's ``eps`` is 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lazymapf.evaluator import Evaluator
from lazymapf.metric import path_length
from lazymapf.problem import Outcome, Planner, Problem
from lazymapf.result import Plan, Stats, Status
from lazymapf.rrt import rrt_connect
from lazymapf.settings import PlannerSettings, boolean, optional, positive, setting

__all__ = ["RRTConnectPlanner", "RRTConnectSettings"]


@dataclass(frozen=True)
class RRTConnectSettings(PlannerSettings):
    """RRT-Connect: OMPL's path simplification and the extension range (see the module doc)."""

    simplify: bool = setting(False, boolean, "simplify the path with OMPL's PathSimplifier")
    range: float | None = setting(None, optional(positive),
                                  "maximum extension length (none: OMPL's, 20% of the space's extent)")


class RRTConnectPlanner(Planner):
    """OMPL RRT-Connect over the composite configuration space (any number of arms >= 1)."""

    name = "rrtconnect"
    settings_type = RRTConnectSettings

    def _setup(self, problem: Problem, evaluator: Evaluator, settings: RRTConnectSettings) -> None:
        evaluator.prepare(composite=True)

    def _solve(self, problem: Problem, evaluator: Evaluator, settings: RRTConnectSettings,
               deadline: float) -> Outcome:
        world = problem.world
        dofs = world.dofs
        dim = int(sum(dofs))
        start = np.concatenate([np.asarray(q, dtype=float).reshape(-1) for q in problem.starts])
        goal = np.concatenate([np.asarray(q, dtype=float).reshape(-1) for q in problem.goals])
        if start.shape != (dim,) or goal.shape != (dim,):
            raise ValueError(f"starts/goals do not match the world's arms (dofs {dofs})")
        lower = np.concatenate([a.robot.lower for a in world.arms]).astype(float)
        upper = np.concatenate([a.robot.upper for a in world.arms]).astype(float)

        for label, q in (("start", start), ("goal", goal)):
            if np.any(q < lower - 1e-9) or np.any(q > upper + 1e-9):
                return Outcome(Status.NO_SOLUTION, extra={"reason": f"{label} outside the joint limits"})
            if not evaluator.composite_config_valid(q):
                return Outcome(Status.NO_SOLUTION, extra={"reason": f"{label} in collision"})

        if np.array_equal(start, goal):
            return Outcome(Status.SOLVED, [p[None, :] for p in world.split(start)],
                           extra={"raw_cost": 0.0} if settings.simplify else {})

        # The box of all arms' joint limits, the evaluator's composite checks (one edge
        # evaluation per motion check).
        out = rrt_connect(lower, upper, start, goal, evaluator.composite_config_valid,
                          evaluator.composite_motion_valid, seed=settings.seed, deadline=deadline,
                          simplify=settings.simplify, max_extension=settings.range)
        info = out.info
        stats = Stats(vertex_expansions=int(info.pop("tree_vertices", 0)))
        if not out.solved:
            return Outcome(Status.TIMEOUT, stats=stats, extra=info)
        states = out.states
        # The endpoints are the query's exactly (OMPL copies them bit for bit).
        if not (np.array_equal(states[0], start) and np.array_equal(states[-1], goal)):
            raise RuntimeError("rrtconnect: OMPL's path does not run from the start to the goal")
        if settings.simplify:
            info["raw_cost"] = float(path_length(out.raw))
            info["raw_waypoints"] = len(out.raw)
        paths = [np.ascontiguousarray(p) for p in np.split(states, np.cumsum(dofs)[:-1], axis=1)]
        return Outcome(Status.SOLVED, paths, stats, info)

    def _verify(self, plan: Plan, problem: Problem, evaluator: Evaluator) -> None:
        """Re-check every composite segment once (a failure is a bug, not an answer)."""
        states = np.hstack(plan.paths)
        guard_before = evaluator.counters.edge_evaluations
        for k in range(len(states) - 1):
            if not evaluator.composite_motion_valid(states[k], states[k + 1]):
                raise RuntimeError(f"rrtconnect: segment {k} of OMPL's solution fails the "
                                   "evaluator's motion check (bug)")
        plan.extra["guard_edge_evaluations"] = evaluator.counters.edge_evaluations - guard_before

