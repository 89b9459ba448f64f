"""OMPL RRT-Connect in a box of joint space, with the caller's validity callbacks.

One function, :func:`rrt_connect`, owns every OMPL object of a query. It knows
nothing of arms or worlds: the caller passes the box, the endpoints and two
callbacks (``state_valid(q)``, ``motion_valid(q0, q1)``), so the same glue
serves one arm's joint space (the completion fallback, :mod:`lazymapf.completion`)
and the composite space of all arms (the RRT-Connect baseline).

Determinism: ``ompl.util.RNG.setSeed`` is called with :func:`ompl_seed` of the
caller's seed before any OMPL object exists. The deadline is OMPL's
termination condition, and after it every callback answers "invalid" so that
RRT-Connect's inner connect loop cannot overrun it by more than one check.

A search can also *pause* after a number of motion checks (a count of work,
not a time): the caller's ``on_pause()`` then decides whether the same trees
grow on until the deadline (the completion fallback runs its wall test there,
:mod:`lazymapf.completion`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

StateValid = Callable[[np.ndarray], bool]
MotionValid = Callable[[np.ndarray, np.ndarray], bool]


def ompl_seed(seed: int) -> int:
    """Map any integer seed to OMPL's valid range (positive, 31 bits; 0 is refused by OMPL)."""
    return 1 + int(seed) % (2**31 - 1)


@dataclass
class RRTResult:
    """``states``: the path's states (K, dim) from start to goal, or None without an
    exact solution; ``raw``: the unsimplified path (the same array without
    simplification); ``info``: OMPL's status, tree size, range, motion checks."""

    states: np.ndarray | None
    raw: np.ndarray | None
    info: dict = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        return self.states is not None


def rrt_connect(lower: np.ndarray, upper: np.ndarray, start: np.ndarray, goal: np.ndarray,
                state_valid: StateValid, motion_valid: MotionValid, *, seed: int = 0,
                deadline: float, simplify: bool = False, max_extension: float | None = None,
                pause_after: int | Sequence[int] | None = None,
                on_pause: Callable[[], bool] | None = None) -> RRTResult:
    """RRT-Connect from ``start`` to ``goal`` in the box [lower, upper] until ``deadline``
    (a ``time.perf_counter`` value).

    Every state OMPL keeps passed ``state_valid`` and every tree edge (so every
    segment of the answer) passed ``motion_valid``. ``simplify`` runs OMPL's
    ``PathSimplifier`` in the time left; the simplified path keeps the exact
    endpoints or is discarded (``info["simplified"]`` says which). ``max_extension``:
    RRT-Connect's maximum extension (Euclidean), by default OMPL's (20 % of
    the space's extent). ``pause_after``: stop after that many motion checks
    without a path and call ``on_pause()``: True grows the same trees on until
    the deadline (or the next count, for several increasing counts), False
    returns unsolved (``info["paused"]`` is True then).
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    dim = int(lower.shape[0])
    # Before any SpaceInformation, sampler or planner draws its seed.
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(ompl_seed(seed))

    clock = time.perf_counter
    expired = [False]
    checks = [0]
    # The check counts at which the search pauses; budget[0]: the next (None: no more).
    pauses = [pause_after] if isinstance(pause_after, int) else list(pause_after or [])
    budget = [pauses.pop(0) if pauses else None]

    def past_deadline() -> bool:
        if not expired[0] and clock() >= deadline:
            expired[0] = True
        return expired[0] or (budget[0] is not None and checks[0] >= budget[0])

    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for j in range(dim):
        bounds.setLow(j, float(lower[j]))
        bounds.setHigh(j, float(upper[j]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    def state_ok(s) -> bool:
        if past_deadline():
            return False
        return bool(state_valid(np.array(s[0:dim], dtype=float)))

    class _Motion(ob.MotionValidator):
        """Straight motions through the caller's check."""

        def checkMotion(self, s1, s2) -> bool:
            if past_deadline():
                return False
            checks[0] += 1
            return bool(motion_valid(np.array(s1[0:dim], dtype=float), np.array(s2[0:dim], dtype=float)))

    si.setStateValidityChecker(state_ok)
    motion = _Motion(si)  # referenced here for as long as si lives
    si.setMotionValidator(motion)
    si.setup()

    s_start = si.allocState()
    s_start[0:dim] = [float(x) for x in start]
    s_goal = si.allocState()
    s_goal[0:dim] = [float(x) for x in goal]
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(s_start, s_goal, 0.0)

    planner = og.RRTConnect(si)
    if max_extension is not None:
        planner.setRange(float(max_extension))
    planner.setProblemDefinition(pdef)
    planner.setup()

    status = planner.solve(ob.PlannerTerminationCondition(past_deadline))
    info: dict = {}

    def exact() -> bool:
        return bool(pdef.hasExactSolution()) and not bool(pdef.hasApproximateSolution())

    while budget[0] is not None and not exact() and not expired[0]:
        # Paused by the check count: the motion that hit it was answered "invalid"
        # unchecked, which only keeps an edge out of a tree.
        info["paused_after"] = checks[0]
        budget[0] = pauses.pop(0) if pauses else None
        if on_pause is not None and on_pause():
            status = planner.solve(ob.PlannerTerminationCondition(past_deadline))
        else:
            info["paused"] = True
            break
    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    info.update({"tree_vertices": int(pd.numVertices()), "range": float(planner.getRange()),
                 "ompl_status": str(status.asString())})
    if not exact():
        info["motion_checks"] = checks[0]
        return RRTResult(None, None, info)

    path = pdef.getSolutionPath()
    raw = _states(path, dim)
    states = raw
    if simplify:
        if past_deadline():
            info["simplified"] = False
        else:
            og.PathSimplifier(si).simplify(path, ob.PlannerTerminationCondition(past_deadline), True)
            states = _states(path, dim)
            if not (np.array_equal(states[0], start) and np.array_equal(states[-1], goal)):
                states = raw
                info["simplified"] = False
            else:
                info["simplified"] = True
                info["simplify_cut_by_deadline"] = bool(expired[0])
    info["motion_checks"] = checks[0]
    return RRTResult(states, raw, info)


def _states(path, dim: int) -> np.ndarray:
    return np.array([s[0:dim] for s in path.getStates()], dtype=float).reshape(-1, dim)
