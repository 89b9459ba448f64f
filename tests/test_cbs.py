"""CBS and CBLS on real robots: conflict-free answers, waits, equal costs, limits."""

from __future__ import annotations

import time

import numpy as np
import pytest
from independent import assert_dense_valid, assert_plan_shape

from lazymapf.evaluator import Evaluator
from lazymapf.multi.conflicts import first_conflict
from lazymapf.planners import make_planner
from lazymapf.problem import Problem
from lazymapf.result import Status
from lazymapf.roadmap import Roadmap, RoadmapParams, get_roadmap
from lazymapf.scenegen import sample_queries, workcell_bases, workcell_obstacles
from lazymapf.settings import CBSSettings
from lazymapf.world import World, make_obstacle, se3


def pose(j0, j1=0.6, j3=-1.6):
    """A Panda configuration: base yaw j0, shoulder j1, elbow j3."""
    return np.array([j0, j1, 0.0, j3, 0.0, 2.2, 0.8])


@pytest.fixture(scope="module")
def roadmap(panda, tmp_path_factory):
    params = RoadmapParams.for_robot(panda, n=300)
    return get_roadmap(panda, params, cache_dir=tmp_path_factory.mktemp("roadmaps"), progress=False)


def facing_pair(panda, separation: float, yaw: float, table: bool = True) -> Problem:
    """Two facing Pandas sweep from one side to the other, through the space
    between them."""
    obstacles = [make_obstacle("box", se3([0.0, 0.0, -0.03]), size=[2.0, 1.0, 0.04])] if table else []
    world = World([(panda, se3([-separation / 2, 0, 0])),
                   (panda, se3([separation / 2, 0, 0], [0, 0, np.pi]))], obstacles)
    return Problem(world, [pose(yaw), pose(yaw)], [pose(-yaw), pose(-yaw)])


@pytest.fixture(scope="module")
def swap(panda):
    """The direct sweeps collide only when simultaneous: one arm has to wait."""
    return facing_pair(panda, 1.0, 1.3)


@pytest.fixture(scope="module")
def tight_swap(panda):
    """Closer together, each sweep also hits the other arm at its start and at its
    goal: no timing helps, one arm has to detour."""
    return facing_pair(panda, 0.8, 1.2, table=False)


def plan(name, problem, roadmap, eps=1.0, time_limit=30.0, **options):
    ev = Evaluator(problem.world)
    planner = make_planner(name, [roadmap] * problem.num_arms)
    result = planner.plan(problem, ev, CBSSettings(eps=eps, time_limit=time_limit, **options))
    return result, ev


def has_wait(path: np.ndarray) -> bool:
    """A repeated waypoint before the arm's final arrival."""
    last_move = max((k for k in range(len(path) - 1) if not np.array_equal(path[k], path[k + 1])), default=-1)
    return any(np.array_equal(path[k], path[k + 1]) for k in range(last_move))


def test_independent_paths_conflict(swap, roadmap):
    # Precondition that makes the next tests mean something: planned alone, the arms collide.
    alone = []
    for i in range(2):
        single = Problem(World([(swap.world.arms[i].robot, swap.world.arms[i].base)], swap.world.obstacles),
                         [swap.starts[i]], [swap.goals[i]])
        res, _ = plan("leastar", single, roadmap)
        assert res.solved
        alone.append(res.paths[0])
    assert first_conflict(Evaluator(swap.world), alone) is not None


@pytest.mark.parametrize("name", ["cbls", "cbs"])
def test_swap_is_solved_conflict_free_with_a_wait(name, swap, roadmap):
    result, ev = plan(name, swap, roadmap)
    assert_plan_shape(swap, result)
    assert_dense_valid(swap.world, result, ev.resolution)
    assert first_conflict(ev, result.paths) is None
    assert any(has_wait(p) for p in result.paths)
    assert result.stats.ct_nodes >= 2


def test_cbls_and_cbs_same_cost_at_eps_1(swap, roadmap):
    a, _ = plan("cbls", swap, roadmap)
    b, _ = plan("cbs", swap, roadmap)
    assert a.solved and b.solved
    assert a.extra["objective"] == pytest.approx(b.extra["objective"], rel=1e-9)
    assert a.stats.edge_evaluations <= b.stats.edge_evaluations


@pytest.mark.parametrize("name", ["cbls", "cbs"])
def test_tight_swap_needs_a_detour(name, tight_swap, roadmap):
    # Each direct sweep collides with the other arm at rest at either end:
    # waiting never helps, so an arm must leave the direct edge.
    ev = Evaluator(tight_swap.world)
    s, g = tight_swap.starts, tight_swap.goals
    for q in (s[1], g[1]):
        assert not ev.arms_apart(0, s[0], g[0], 1, q, q)
    result, ev = plan(name, tight_swap, roadmap, wait_cost=2.0)
    assert_plan_shape(tight_swap, result)
    assert_dense_valid(tight_swap.world, result, ev.resolution)
    direct = 2 * float(np.abs(g[0] - s[0]).sum())
    assert result.cost > direct + 1.0


def test_free_waits_keep_the_reported_cost_l1(swap, roadmap):
    result, _ = plan("cbls", swap, roadmap, wait_cost=0.5)
    waits = sum(int(np.array_equal(p[k], p[k + 1])) for p in result.paths for k in range(len(p) - 1)
                if not all(np.array_equal(p[j], p[-1]) for j in range(k, len(p))))
    assert waits > 0
    assert result.cost == pytest.approx(sum(float(np.abs(np.diff(p, axis=0)).sum()) for p in result.paths))
    assert result.extra["objective"] == pytest.approx(result.cost + 0.5 * waits)


@pytest.fixture(scope="module")
def workcells(panda):
    rng = np.random.default_rng(11)
    bases = workcell_bases(3, spacing=0.75)
    return sample_queries(["panda"] * 3, bases, workcell_obstacles(rng, bases, 4), rng, 3)


def test_three_arm_workcell_cbls_equals_cbs(workcells, roadmap):
    # The completion fallback only after a proof (fallback_after=None): its vertex budget
    # is reached sooner by A*, which expands every vertex LEA* checks motions out of
    # and more (lazymapf.completion), so with it the two may answer on different graphs.
    for scene in workcells:
        a, ev = plan("cbls", scene.problem, roadmap, eps=1.0, time_limit=60, fallback_after=None)
        b, _ = plan("cbs", scene.problem, roadmap, eps=1.0, time_limit=60, fallback_after=None)
        assert a.status == b.status
        if a.solved:
            assert a.extra["objective"] == pytest.approx(b.extra["objective"], rel=1e-9)
            assert_dense_valid(scene.world, a, ev.resolution)


def test_eps_bounds_cost(swap, roadmap):
    opt, _ = plan("cbls", swap, roadmap, eps=1.0)
    sub, ev = plan("cbls", swap, roadmap, eps=2.0)
    assert sub.solved
    assert sub.cost <= 2.0 * opt.cost + 1e-9
    assert_dense_valid(swap.world, sub, ev.resolution)


def test_focal_search_is_bounded_and_valid(swap, roadmap):
    opt, _ = plan("cbls", swap, roadmap, eps=1.0)
    res, ev = plan("cbls", swap, roadmap, eps=1.0, focal_w=1.5)
    assert res.solved and res.cost <= 1.5 * opt.cost + 1e-9
    assert_dense_valid(swap.world, res, ev.resolution)


def test_no_solution_on_the_roadmap(swap):
    # One vertex, and arm 0's hand is inside an obstacle there: every roadmap path of
    # arm 0 passes through it (start and goal are farther apart than the radius).
    tiny = Roadmap.from_edges(np.array([pose(0.0)]), np.zeros((0, 2)), meta={"radius": 0.5})
    ball = make_obstacle("sphere", se3([0.29, 0.0, 0.28]), radius=0.06)
    arm0, arm1 = swap.world.arms
    world = World([(arm0.robot, arm0.base), (arm1.robot, se3([1.0, 0, 0], [0, 0, np.pi]))],
                  swap.world.obstacles + [ball])
    problem = Problem(world, swap.starts, swap.goals)
    ev = Evaluator(world)
    assert all(ev.config_valid(i, q) for i in range(2) for q in (swap.starts[i], swap.goals[i]))
    t0 = time.perf_counter()
    result, _ = plan("cbls", problem, tiny, time_limit=5.0, fallback=False)
    assert result.status is Status.NO_SOLUTION
    assert result.extra["reason"].startswith("arm 1 (panda) start cannot attach")
    assert time.perf_counter() - t0 < 5.0
    # The completion fallback (on by default) goes past the roadmap.
    result, ev = plan("cbls", problem, tiny, time_limit=30.0)
    assert result.solved and [f["arm"] for f in result.extra["fallback"]] == [0, 1]
    assert_dense_valid(world, result, ev.resolution)


@pytest.mark.parametrize("name", ["cbls", "cbs"])
def test_impossible_time_limit_times_out_promptly(name, swap, roadmap):
    t0 = time.perf_counter()
    result, _ = plan(name, swap, roadmap, time_limit=1e-4)
    assert result.status is Status.TIMEOUT
    assert time.perf_counter() - t0 < 0.2 + 0.1
    # The reason names the arm whose first search the clock stopped.
    assert result.extra["reason"] == ("arm 1 (panda): the time limit ran out in its first search "
                                      "(0 of 2 arms had found a path)")


def test_ct_node_limit(swap, roadmap):
    # Without the prioritized fallback (tests/test_manyarms.py), the limit ends the search.
    ev = Evaluator(swap.world)
    result = make_planner("cbls", [roadmap, roadmap]).plan(
        swap, ev, CBSSettings(eps=1.0, time_limit=30, max_ct_nodes=1, prioritized=False))
    assert result.status is Status.TIMEOUT and result.stats.ct_nodes == 1


def test_shared_cache_means_no_edge_is_evaluated_twice(tight_swap, roadmap):
    result, ev = plan("cbls", tight_swap, roadmap, wait_cost=2.0)
    assert result.solved and result.stats.ct_nodes > 10
    # Every real evaluation is a distinct motion; re-asks across CT nodes are cache hits.
    assert result.stats.edge_evaluations == sum(len(ev.evaluated_motions(i)) for i in range(2))
    assert result.stats.cache_hits > result.stats.edge_evaluations
    assert result.stats.pair_cache_hits > 0


def test_deterministic(swap, roadmap):
    a, _ = plan("cbls", swap, roadmap)
    b, _ = plan("cbls", swap, roadmap)
    for p, q in zip(a.paths, b.paths):
        np.testing.assert_array_equal(p, q)
    assert a.stats.edge_evaluations == b.stats.edge_evaluations
