"""Completion among several arms: the fallback's path clear of the other arms at rest,
and the composite RRT-Connect turn, whose answer is certified like any other."""

from __future__ import annotations

import numpy as np
import pytest
from independent import assert_dense_valid, assert_plan_shape

from lazymapf.completion import Completion, composite_rrtconnect, solve_root
from lazymapf.evaluator import Evaluator
from lazymapf.multi.conflicts import first_conflict
from lazymapf.planners import make_planner
from lazymapf.problem import Problem, certify_answer
from lazymapf.roadmap import QueryGraph, Roadmap
from lazymapf.search import leastar
from lazymapf.settings import CBSSettings
from lazymapf.world import World, make_obstacle, se3


def pose(j0, j1=0.6, j3=-1.6):
    """A Panda configuration: base yaw j0, shoulder j1, elbow j3."""
    return np.array([j0, j1, 0.0, j3, 0.0, 2.2, 0.8])


@pytest.fixture(scope="module")
def tight_swap(panda):
    """Two facing Pandas 0.8 m apart swap sides: each direct sweep hits the other arm
    at its start and at its goal."""
    world = World([(panda, se3([-0.4, 0, 0])), (panda, se3([0.4, 0, 0], [0, 0, np.pi]))], [])
    problem = Problem(world, [pose(1.2), pose(1.2)], [pose(-1.2), pose(-1.2)])
    ev = Evaluator(world)
    s, g = problem.starts, problem.goals
    assert not any(ev.arms_apart(0, s[0], g[0], 1, q, q) for q in (s[1], g[1]))
    return problem


def test_fallback_path_is_clear_of_the_other_arm_at_rest(tight_swap):
    # A one-vertex roadmap whose vertex puts arm 0's hand in a ball behind it: every
    # roadmap path of arm 0 (start and goal farther apart than the radius) passes it.
    tiny = Roadmap.from_edges(np.array([pose(2.8)]), np.zeros((0, 2)), meta={"radius": 0.5})
    ball = make_obstacle("sphere", se3([-1.1, 0.2, 0.28]), radius=0.06)
    p = Problem(World([(a.robot, a.base) for a in tight_swap.world.arms], [ball]),
                tight_swap.starts, tight_swap.goals)
    ev = Evaluator(p.world, certified=True)
    assert not ev.config_valid(0, tiny.vertices[0])
    rest = [(1, p.starts[1]), (1, p.goals[1])]
    graph = QueryGraph(tiny, [p.starts[0], p.goals[0]])
    before = ev.stats()
    out = solve_root(graph, ev, 0, leastar, deadline=float("inf"), completion=Completion(), resting=rest)
    assert out.result.solved and out.fallback["trigger"] == "proved"
    assert out.fallback["clear_of_resting"] is True
    # Clear by the sampled check (a preference of the fallback's, not its answer): no
    # certificate, no pre-filter question, of the arm against the resting arm.
    spent = ev.stats().minus(before)
    assert spent.pair_checks == spent.pair_filtered == 0
    configs = out.result.configs
    for a, b in zip(configs[:-1], configs[1:]):
        assert ev.motion_valid(0, a, b)
        for k, r in rest:
            assert ev.arms_apart(0, a, b, k, r, r)


def test_composite_rrtconnect_hands_over_a_certified_answer(tight_swap):
    p = tight_swap
    ev = Evaluator(p.world, certified=True)
    info: dict = {}
    with ev.screening():
        paths = composite_rrtconnect(ev, p.starts, p.goals, seed=0, until=float("inf"), info=info)
    assert paths is not None and info["motion_checks"] >= 1
    assert len({len(q) for q in paths}) == 1
    # The arms' and the pairs' checkers only: no composite checker (seconds to build
    # for ten arms) was made.
    assert ev._composite_scope not in ev._collision
    for i, q in enumerate(paths):
        assert np.array_equal(q[0], p.starts[i]) and np.array_equal(q[-1], p.goals[i])
    # Certified already: certifying the answer as the deferred path does finds every
    # motion and pair in the caches, nothing left to evaluate.
    before = ev.stats()
    assert certify_answer(ev, paths)
    after = ev.stats()
    assert after.edge_evaluations == before.edge_evaluations
    assert after.pair_checks == before.pair_checks
    assert first_conflict(Evaluator(p.world, certified=True), paths) is None


def test_composite_motion_checks_stop_at_the_deadline(tight_swap, monkeypatch):
    # Each certified arm motion takes a (fake) second: once the turn's end has passed,
    # a composite motion is refused between two checks, not checked to its end.
    import time

    p = tight_swap
    ev = Evaluator(p.world, certified=True)
    now = [0.0]
    monkeypatch.setattr(time, "perf_counter", lambda: now[0])
    checked = []
    motion_valid = ev.motion_valid

    def slow(i, q0, q1):
        checked.append(i)
        now[0] += 1.0
        return motion_valid(i, q0, q1)

    monkeypatch.setattr(ev, "motion_valid", slow)
    pairs = ev.counters.pair_checks
    info: dict = {}
    assert composite_rrtconnect(ev, p.starts, p.goals, seed=0, until=0.5, info=info) is None
    assert checked == [0] and ev.counters.pair_checks == pairs


def plan(problem, roadmap, time_limit=60.0, **options):
    ev = Evaluator(problem.world, certified=True)
    planner = make_planner("cbls", [roadmap] * problem.num_arms)
    return planner.plan(problem, ev, CBSSettings(time_limit=time_limit, **options)), ev


def test_the_composite_turn_answers_when_cbs_has_not(tight_swap, panda_roadmap):
    # The turn at once (a tiny share of the limit) and no prioritized turn before it:
    # the root has a conflict, so the composite turn comes after the first CT node.
    res, ev = plan(tight_swap, panda_roadmap, composite_after=1e-6, prioritized=False)
    assert res.extra["method"] == "composite rrtconnect", res.extra
    assert "composite_trigger" in res.extra and res.extra["composite"]["motion_checks"] >= 1
    assert_plan_shape(tight_swap, res)
    assert_dense_valid(tight_swap.world, res, ev.resolution)
    assert res.certified
    # Never without the fallback, nor with composite_after = 1 (CBS alone may not
    # finish in the short limit here; it must not hand over to the composite turn).
    for options in ({"fallback": False, "composite_after": 1e-6}, {"composite_after": 1.0}):
        res, _ = plan(tight_swap, panda_roadmap, prioritized=False, time_limit=2.0, **options)
        assert "composite_trigger" not in res.extra and res.extra.get("method") != "composite rrtconnect"


def beside_third(tight_swap, yaw: float, start: float, goal: float) -> Problem:
    """tight_swap with a third Panda beside the pair, facing ``yaw``, which swings its
    base joint from ``start`` to ``goal``."""
    arms = [(a.robot, a.base) for a in tight_swap.world.arms]
    world = World(arms + [(arms[0][0], se3([0.0, 0.75, 0], [0, 0, yaw]))], [])
    return Problem(world, list(tight_swap.starts) + [pose(start)],
                   list(tight_swap.goals) + [pose(goal)])


def test_composite_rrtconnect_moves_only_the_given_arms(tight_swap):
    p = beside_third(tight_swap, np.pi / 2, 0.4, -0.4)
    ev = Evaluator(p.world, certified=True)
    assert all(ev.arms_can_touch(i, 2) for i in (0, 1))
    rest = p.starts[2]
    info: dict = {}
    paths = composite_rrtconnect(ev, p.starts, p.goals[:2] + [rest], seed=0, until=float("inf"),
                                 info=info, moving=[0, 1])
    assert paths is not None and len(paths) == 3 and len({len(q) for q in paths}) == 1
    # The third arm rests: one configuration on every step, an obstacle to the others.
    assert (paths[2] == rest).all()
    for i in (0, 1):
        assert np.array_equal(paths[i][0], p.starts[i]) and np.array_equal(paths[i][-1], p.goals[i])
    assert certify_answer(ev, paths)
    assert first_conflict(Evaluator(p.world, certified=True), paths) is None
    # A bound on the composite motion checks: None after them, and why.
    info = {}
    assert composite_rrtconnect(Evaluator(p.world, certified=True), p.starts, p.goals[:2] + [rest],
                                seed=0, until=float("inf"), info=info, moving=[0, 1],
                                max_checks=1) is None
    assert info["paused"] and info["motion_checks"] == 1
    # An arm that does not move must rest where it starts.
    with pytest.raises(ValueError, match="arm 2 does not move"):
        composite_rrtconnect(ev, p.starts, p.goals, seed=0, until=float("inf"), info={},
                             moving=[0, 1])
    # A composite end in collision: None at once, and why.
    info = {}
    facing = beside_third(tight_swap, -np.pi / 2, 0.4, 0.4)  # arm 2's hand where arm 1's goal is
    ev = Evaluator(facing.world, certified=True)
    assert composite_rrtconnect(ev, facing.starts, facing.goals[:2] + [facing.starts[2]], seed=0,
                                until=float("inf"), info=info, moving=[0, 1]) is None
    assert info == {"in_collision": "goal"}


@pytest.mark.parametrize("yaw, start, goal, failed_arms, order", [
    (np.pi / 2, 0.4, -0.4, [[1, 2], [0, 1]], "blockers first"),
    # Arm 2's start is in the way of arm 1's goal: it moves first, out of the way.
    (-np.pi / 2, 0.4, 1.8, [[1, 2], [0, 1]], "blockers last"),
    # One arm stopped every order: it moves alone, the two others after it.
    (np.pi / 2, 0.4, -0.4, [[1, 2]], "blockers first"),
])
def test_the_staged_turn_answers_when_prioritized_planning_fails(tight_swap, panda_roadmap,
                                                                  monkeypatch, yaw, start, goal,
                                                                  failed_arms, order):
    # Prioritized planning that fails at once, stopped by arms 0 and 1 (as the real
    # one does on the first problem, in 19 orders) or by arm 1 alone: the staged turn
    # moves them alone, the others resting, and plans the others with them resting
    # before or after.
    import lazymapf.multi.cbs as cbs

    def failed(n, *args, record, **kwargs):
        record.update(orders_tried=1, searches=2, failed_arms=failed_arms)
        return None

    monkeypatch.setattr(cbs, "prioritized", failed)
    p = beside_third(tight_swap, yaw, start, goal)
    res, ev = plan(p, panda_roadmap, prioritized_from_arms=3, composite_after=1.0)
    assert res.extra["method"] == "staged", res.extra
    staged = res.extra["staged"]
    blockers = sorted(a for a, _ in failed_arms)
    others = [i for i in range(3) if i not in blockers]
    assert staged["arms"] == blockers and staged["order"] == order
    assert_plan_shape(p, res)
    assert_dense_valid(p.world, res, ev.resolution)
    assert res.certified
    # The stages: a step at which the blockers are at their goals (first) or starts (last)
    # and the others rest at their starts before it (first) or at their goals after it.
    paths, first = res.paths, order == "blockers first"
    ends = p.goals if first else p.starts
    rests = p.starts if first else p.goals
    still = [all(np.array_equal(paths[i][k], rests[i]) for i in others)
             for k in range(len(paths[0]))]
    assert any(all(np.array_equal(paths[i][k], ends[i]) for i in blockers)
               and all(still[:k + 1] if first else still[k:]) for k in range(len(still)))
    # With the completion fallback off there is no staged turn.
    res, _ = plan(p, panda_roadmap, time_limit=2.0, prioritized_from_arms=3, composite_after=1.0,
                  fallback=False)
    assert res.extra.get("method") != "staged" and "staged" not in res.extra


def test_the_staged_turn_probes_both_orders_before_it_spends_its_time(tight_swap, panda_roadmap,
                                                                       monkeypatch):
    # The blockers' search with the others at their starts never ends (as if it were
    # hard); the other order's is easy. The first round's short probes find the easy
    # one, instead of spending the turn on the hard one.
    import lazymapf.multi.cbs as cbs

    def failed(n, *args, record, **kwargs):
        record.update(orders_tried=1, searches=2, failed_arms=[[1, 2], [0, 1]])
        return None

    p = beside_third(tight_swap, np.pi / 2, 0.4, -0.4)
    real = cbs.composite_rrtconnect
    calls = []

    def hard_first(evaluator, starts, goals, *, info, max_checks=None, **kwargs):
        first = np.array_equal(starts[2], p.starts[2])
        calls.append((first, max_checks))
        if first:
            info.update(motion_checks=max_checks or 10**6, paused=max_checks is not None)
            return None
        return real(evaluator, starts, goals, info=info, max_checks=max_checks, **kwargs)

    monkeypatch.setattr(cbs, "prioritized", failed)
    monkeypatch.setattr(cbs, "composite_rrtconnect", hard_first)
    res, ev = plan(p, panda_roadmap, time_limit=30.0, prioritized_from_arms=3, composite_after=1.0)
    assert res.extra["method"] == "staged", res.extra
    assert res.extra["staged"]["order"] == "blockers last"
    assert calls == [(True, cbs.STAGED_PROBE), (False, cbs.STAGED_PROBE)]
    assert_plan_shape(p, res)
    assert_dense_valid(p.world, res, ev.resolution)
