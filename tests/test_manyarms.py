"""CBLS for many arms: high-level variants, conflict tables and the prioritized fallback.

Six Pandas in a ring 0.75 m apart on tiny roadmaps (a few seconds per plan);
every answer of every variant is re-checked densely by lazymapf.validate.
"""

from __future__ import annotations

import numpy as np
import pytest
from independent import assert_dense_valid, assert_plan_shape

from lazymapf.evaluator import Evaluator
from lazymapf.multi.cbs import HIGH_LEVELS
from lazymapf.multi.conflicts import ConflictTable, PairMemo, all_conflicts
from lazymapf.multi.prioritized import arm_constraints, prioritized
from lazymapf.planners import make_planner
from lazymapf.problem import Problem
from lazymapf.roadmap import RoadmapParams, get_roadmap
from lazymapf.roadmap.graph import QueryGraph
from lazymapf.scenegen import (
    _arm_yaw,
    sample_queries_sequential,
    workcell_bases,
    workcell_obstacles,
)
from lazymapf.search import SEARCHES, ConstraintSet
from lazymapf.search.spacetime import FOREVER
from lazymapf.settings import CBSSettings
from lazymapf.world import World, make_obstacle, se3


def pose(j0, j1=0.6, j3=-1.6):
    return np.array([j0, j1, 0.0, j3, 0.0, 2.2, 0.8])


@pytest.fixture(scope="module")
def roadmap(panda, tmp_path_factory):
    params = RoadmapParams.for_robot(panda, n=300)
    return get_roadmap(panda, params, cache_dir=tmp_path_factory.mktemp("roadmaps"), progress=False)


@pytest.fixture(scope="module")
def six_ring(panda):
    """Queries of six Pandas in a ring (bases 0.75 m apart, as the shipped ring cells)."""
    rng = np.random.default_rng(7)
    bases = workcell_bases(6, spacing=0.75, layout="ring")
    scenes = sample_queries_sequential(["panda"] * 6, bases, workcell_obstacles(rng, bases, 2), rng,
                                       2, yaws=[_arm_yaw(b) for b in bases])
    return [s.problem for s in scenes]


@pytest.fixture(scope="module")
def tight_swap(panda):
    """Two facing Pandas 0.8 m apart whose direct sweeps hit each other at rest:
    one arm must detour, so the constraint tree has more than one node."""
    world = World([(panda, se3([-0.4, 0, 0])), (panda, se3([0.4, 0, 0], [0, 0, np.pi]))])
    return Problem(world, [pose(1.2), pose(1.2)], [pose(-1.2), pose(-1.2)])


@pytest.fixture(scope="module")
def swap(panda):
    """Two facing Pandas 1 m apart whose direct sweeps collide only when
    simultaneous: one arm has to wait (prioritized planning finds that)."""
    world = World([(panda, se3([-0.5, 0, 0])), (panda, se3([0.5, 0, 0], [0, 0, np.pi]))],
                  [make_obstacle("box", se3([0.0, 0.0, -0.03]), size=[2.0, 1.0, 0.04])])
    return Problem(world, [pose(1.3), pose(1.3)], [pose(-1.3), pose(-1.3)])


@pytest.fixture(scope="module")
def three_cells(panda):
    rng = np.random.default_rng(11)
    bases = workcell_bases(3, spacing=0.75)
    scenes = sample_queries_sequential(["panda"] * 3, bases, workcell_obstacles(rng, bases, 4), rng,
                                       2)
    return [s.problem for s in scenes]


def plan(name, problem, roadmap, eps=1.0, time_limit=60.0, max_ct_nodes=None, **options):
    ev = Evaluator(problem.world)
    planner = make_planner(name, [roadmap] * problem.num_arms)
    result = planner.plan(problem, ev, CBSSettings(eps=eps, time_limit=time_limit,
                                                   max_ct_nodes=max_ct_nodes, **options))
    return result, ev


VARIANTS = {
    **{mode: {"high_level": mode, "prioritized": False} for mode in HIGH_LEVELS},
    "bypass+focal": {"high_level": "bypass", "focal_w": 1.3, "prioritized": False},
    # The fallback at once: prioritized planning from the root's conflicts.
    "prioritized": {"prioritized": True, "prioritized_ct_nodes": 1},
}


def test_every_variant_answers_six_arms_validly(six_ring, roadmap):
    # The dense re-check of six arms is the slow part: each distinct answer once,
    # at a coarse planner resolution (re-checked at a quarter of it).
    checked: list[list[np.ndarray]] = []
    solved = {v: 0 for v in VARIANTS}
    for problem in six_ring:
        for variant, options in VARIANTS.items():
            ev = Evaluator(problem.world, resolution=0.1)
            result = make_planner("cbls", [roadmap] * 6).plan(
                problem, ev, CBSSettings(eps=2.0, time_limit=60.0, **options))
            if not result.solved:
                continue
            solved[variant] += 1
            assert_plan_shape(problem, result)
            want = "prioritized" if variant == "prioritized" else "cbls"
            assert result.extra["method"] == want
            if any(len(p) == len(result.paths) and all(np.array_equal(a, b) for a, b in
                                                       zip(p, result.paths)) for p in checked):
                continue
            checked.append(result.paths)
            assert_dense_valid(problem.world, result, ev.resolution)
    assert all(solved.values()), solved  # every variant had answers to re-check


@pytest.mark.parametrize("mode", [m for m in HIGH_LEVELS if m != "plain"])
def test_eps1_cost_equals_plain_cbls(mode, three_cells, swap, tight_swap, roadmap):
    # Bounded-suboptimal options off: every high level finds the plain search's
    # optimum (plain CBLS equals CBS: tests/test_cbs.py).
    # tight_swap takes ~21 000 CT nodes (about 26 s on an idle core): the limit is
    # generous so that a loaded machine cannot time out one run and not the other.
    for problem in [three_cells[0], swap, tight_swap]:
        a, ev = plan("cbls", problem, roadmap, high_level=mode, prioritized=False,
                     composite_after=1.0, time_limit=600.0)
        b, _ = plan("cbls", problem, roadmap, high_level="plain", prioritized=False,
                    composite_after=1.0, time_limit=600.0)
        assert a.status == b.status
        if a.solved:
            assert a.extra["method"] == "cbls"
            assert a.extra["objective"] == pytest.approx(b.extra["objective"], rel=1e-9)


def test_fallback_answers_when_the_tree_is_cut_off(swap, roadmap):
    cut, _ = plan("cbls", swap, roadmap, max_ct_nodes=1, prioritized=False)
    assert cut.status.value == "timeout" and cut.stats.ct_nodes == 1
    result, ev = plan("cbls", swap, roadmap, max_ct_nodes=1)
    assert_plan_shape(swap, result)
    assert_dense_valid(swap.world, result, ev.resolution)
    assert result.extra["method"] == "prioritized"
    assert "max_ct_nodes = 1" in result.extra["prioritized_trigger"]
    assert sorted(result.extra["priority_order"]) == [0, 1]


def test_soft_bound_fallback_reports_its_trigger(swap, roadmap):
    result, ev = plan("cbls", swap, roadmap, prioritized_ct_nodes=1)
    assert result.solved and result.extra["method"] == "prioritized"
    assert "prioritized_ct_nodes = 1" in result.extra["prioritized_trigger"]
    assert_dense_valid(swap.world, result, ev.resolution)


def test_failed_fallback_leaves_the_search_to_cbs(tight_swap, roadmap):
    # Prioritized planning cannot solve the tight swap (the first arm's direct sweep
    # hits the other at its start, in either order); CBS goes on and finds the detour.
    result, ev = plan("cbls", tight_swap, roadmap, prioritized_ct_nodes=1, wait_cost=2.0)
    assert result.solved and result.extra["method"] == "cbls"
    assert_dense_valid(tight_swap.world, result, ev.resolution)


def test_failed_fallback_says_which_arms_stopped_it(tight_swap, roadmap):
    # Every order fails on the tight swap (above): the record names the arm each order
    # stopped on, and a plan cut off after it says what the turn tried.
    ev = Evaluator(tight_swap.world)
    record: dict = {}
    found = prioritized(2, _solver(tight_swap, roadmap, ev), PairMemo(ev), [0, 1],
                        budget_end=float("inf"), record=record)
    assert found is None
    assert record["orders_tried"] == 2 and record["searches"] >= 2
    assert sorted(a for a, _ in record["failed_arms"]) == [0, 1]
    assert sum(c for _, c in record["failed_arms"]) == 2
    result, _ = plan("cbls", tight_swap, roadmap, max_ct_nodes=1, wait_cost=2.0)
    assert not result.solved
    assert result.extra["prioritized"]["failed_arms"] == record["failed_arms"]
    assert "prioritized planning tried 2 priority orders" in result.extra["reason"]
    assert "arm 1 (panda) 1 time" in result.extra["reason"]


def _solver(problem, roadmap, ev):
    return _graph_solver(problem, roadmap, ev)[0]


def test_conflict_table_update_equals_rebuild(six_ring, roadmap):
    problem = six_ring[0]
    ev = Evaluator(problem.world)
    solve = _solver(problem, roadmap, ev)
    memo = PairMemo(ev)
    results = [solve(i, ConstraintSet()) for i in range(6)]
    table = ConflictTable.build(memo, results)
    # The table agrees with the plain conflict check of the padded paths.
    plain = all_conflicts(ev, [r.configs for r in results])
    assert table.count == len(plain) > 0
    assert table.first() == plain[0]
    # Replan one conflicted arm around its first conflict; the update equals a rebuild.
    c = table.first()
    vi = results[c.i].vertices
    t = min(c.t, len(vi) - 2)
    results[c.i] = solve(c.i, ConstraintSet(frozenset({(vi[t], vi[t + 1], t)})))
    assert results[c.i].solved
    updated = table.updated(memo, results, [c.i])
    rebuilt = ConflictTable.build(PairMemo(ev), results)
    assert updated.pairs == rebuilt.pairs and updated.count == rebuilt.count
    assert memo.hits > 0


def test_prioritized_paths_are_conflict_free(six_ring, roadmap):
    problem = six_ring[1]
    ev = Evaluator(problem.world)
    solve = _solver(problem, roadmap, ev)
    found = prioritized(6, solve, PairMemo(ev), list(range(6)), budget_end=float("inf"))
    assert found is not None and sorted(found.order) == list(range(6))
    assert all_conflicts(ev, [r.configs for r in found.results]) == []
    for r, cs in zip(found.results, found.constraints):
        assert r.solved


def _graph_solver(problem, roadmap, ev):
    """(solve, around, graphs): each arm's space-time LEA* on its query graph, the
    graphs' neighbourhoods (prioritized planning's ``around``) and the graphs."""
    graphs = [QueryGraph(roadmap, [s, g]) for s, g in zip(problem.starts, problem.goals)]
    valid = [g.edge_validity(ev, i) for i, g in enumerate(graphs)]

    def solve(i, cs):
        return SEARCHES["leastar"](graphs[i], valid[i], eps=1.0, constraints=cs or None,
                                   wait_cost=1.0)

    def around(i, v):
        ids, lens = graphs[i].neighbors(v)
        return ids, lens, np.stack([graphs[i].config(y) for y in ids.tolist()])
    return solve, around, graphs


def test_detours_forbid_only_collisions_and_save_searches(six_ring, roadmap):
    # With the detours of recurring collisions checked too, prioritized planning
    # finds the same order and every arm the same optimum for it, in fewer searches.
    problem = six_ring[1]
    without = prioritized(6, _solver(problem, roadmap, Evaluator(problem.world)),
                          PairMemo(Evaluator(problem.world)), list(range(6)), budget_end=float("inf"))
    ev = Evaluator(problem.world)
    solve, around, graphs = _graph_solver(problem, roadmap, ev)
    found = prioritized(6, solve, PairMemo(ev), list(range(6)), budget_end=float("inf"),
                        around=around)
    assert found is not None and found.order == without.order
    assert all_conflicts(ev, [r.configs for r in found.results]) == []
    assert [r.cost for r in found.results] == pytest.approx([r.cost for r in without.results],
                                                            rel=1e-12)
    assert found.searches < without.searches
    # Every constraint any search of an order is given forbids a motion (or a wait)
    # that collides with an arm before it in that order: checked afresh.
    from lazymapf.multi import prioritized as pp
    ev = Evaluator(problem.world)
    solve, around, graphs = _graph_solver(problem, roadmap, ev)
    asked = []

    def recording(i, cs):
        asked.append((i, cs))
        return solve(i, cs)
    order = list(range(6))
    results, *_ = pp.plan_in_order(6, order, recording, PairMemo(ev), float("inf"), around=around)
    fresh = Evaluator(problem.world)
    checked = set()
    for arm, cs in asked:
        for c in cs:
            u, v, t0 = c[:3]
            qu, qv = graphs[arm].config(u), graphs[arm].config(v)
            hit = False
            for h in order[:order.index(arm)]:
                r = results[h]
                lh = len(r.vertices) - 1
                if len(c) == 4:
                    if t0 != lh:
                        continue
                    q0 = q1 = r.configs[lh]
                else:
                    q0, q1 = r.configs[min(t0, lh)], r.configs[min(t0 + 1, lh)]
                hit = hit or not fresh.arms_apart(arm, qu, qv, h, q0, q1)
            assert hit, (arm, c)
            checked.add((arm, c))
    assert len(checked) > 10


def test_constraint_for_an_arm_at_rest_is_open_ended(panda, roadmap):
    # Arm 1 sits at its goal from step 0 on, across arm 0's direct sweep:
    # the collision is with an arm at rest, so the motion is forbidden for good.
    world = World([(panda, se3([-0.4, 0, 0])), (panda, se3([0.4, 0, 0], [0, 0, np.pi]))],
                  [make_obstacle("box", se3([0.0, 2.0, 0.0]), size=[0.1, 0.1, 0.1])])
    problem = Problem(world, [pose(1.2), pose(0.0)], [pose(-1.2), pose(0.0)])
    ev = Evaluator(world)
    graphs = [QueryGraph(roadmap, [s, g]) for s, g in zip(problem.starts, problem.goals)]
    from lazymapf.result import SearchResult, Status
    direct = SearchResult(Status.SOLVED, [graphs[0].start, graphs[0].goal],
                          np.stack([problem.starts[0], problem.goals[0]]), 1.0)
    sitter = SearchResult(Status.SOLVED, [graphs[1].start], problem.starts[1][None, :], 0.0)
    assert not ev.arms_apart(0, problem.starts[0], problem.goals[0], 1, pose(0.0), pose(0.0))
    out = arm_constraints(PairMemo(ev), 0, direct, [(1, sitter)])
    assert (graphs[0].start, graphs[0].goal, 0, FOREVER) in out


def test_constraints_look_ahead_while_the_other_arm_is_in_the_way(panda, roadmap):
    # Arm 1 stays three steps across arm 0's direct sweep, then folds away: the
    # collision at step 0 forbids the sweep at steps 1 and 2 too, each checked to
    # collide, and not at step 3 if the fold clears it.
    world = World([(panda, se3([-0.4, 0, 0])), (panda, se3([0.4, 0, 0], [0, 0, np.pi]))],
                  [make_obstacle("box", se3([0.0, 2.0, 0.0]), size=[0.1, 0.1, 0.1])])
    away = np.array([0.0, -1.7, 0.0, -3.0, 0.0, 1.6, 0.8])
    problem = Problem(world, [pose(1.2), pose(0.0)], [pose(-1.2), away])
    ev = Evaluator(world)
    graphs = [QueryGraph(roadmap, [s, g]) for s, g in zip(problem.starts, problem.goals)]
    from lazymapf.result import SearchResult, Status
    direct = SearchResult(Status.SOLVED, [graphs[0].start, graphs[0].goal],
                          np.stack([problem.starts[0], problem.goals[0]]), 1.0)
    s1, g1 = graphs[1].start, graphs[1].goal
    stays = SearchResult(Status.SOLVED, [s1, s1, s1, s1, g1],
                         np.stack([pose(0.0)] * 4 + [away]), 1.0)
    out = arm_constraints(PairMemo(ev), 0, direct, [(1, stays)])
    u, v = graphs[0].start, graphs[0].goal
    assert {(u, v, 0), (u, v, 1), (u, v, 2)} <= out
    # Every constraint forbids a motion (or, once arm 0 is at its goal, a wait there)
    # that collides with arm 1 at that step: checked afresh.
    fresh = Evaluator(world)
    config = {u: problem.starts[0], v: problem.goals[0]}
    for a, b, *steps in out:
        t = steps[0]
        q1 = (stays.configs[t], stays.configs[t + 1]) if t < 4 else (away, away)
        assert not fresh.arms_apart(0, config[a], config[b], 1, *q1), (a, b, *steps)
    folds_clear = fresh.arms_apart(0, config[u], config[v], 1, pose(0.0), away)
    assert ((u, v, 3) in out) is not folds_clear


def test_time_bound_interrupts_the_tree_for_the_fallback(swap, roadmap):
    # prioritized_after ~ 0: the fallback's turn comes at once, even inside a node.
    result, ev = plan("cbls", swap, roadmap, prioritized_after=1e-9)
    assert result.solved and result.extra["method"] == "prioritized"
    assert "prioritized_after" in result.extra["prioritized_trigger"]
    assert_dense_valid(swap.world, result, ev.resolution)


def test_search_cap_doubles_until_an_order_succeeds(swap, roadmap):
    # Whichever arm goes second needs a second search (its direct sweep hits the
    # first arm's), so a cap of one search fails every order once: the cap of
    # the arm that failed doubles and orders tried before are tried again.
    ev = Evaluator(swap.world)
    solve = _solver(swap, roadmap, ev)
    found = prioritized(2, solve, PairMemo(ev), [0, 1], budget_end=float("inf"), max_searches=1)
    assert found is not None and found.orders_tried > 1
    assert all_conflicts(ev, [r.configs for r in found.results]) == []
    # Without the doubling the two orders fail on the cap and nothing is found.
    from lazymapf.multi import prioritized as pp
    first = pp.plan_in_order(2, [0, 1], solve, PairMemo(ev), float("inf"), caps=[1, 1])
    second = pp.plan_in_order(2, [1, 0], solve, PairMemo(ev), float("inf"), caps=[1, 1])
    assert first[3] is not None and first[4] and second[3] is not None and second[4]


def test_many_arms_try_prioritized_planning_after_the_root(six_ring, roadmap):
    # Six arms >= prioritized_from_arms: a conflict at the root hands over at once;
    # with the many-arm trigger off, the 50-node bound is far away.
    problem = six_ring[0]
    early, ev = plan("cbls", problem, roadmap, eps=2.0, prioritized_from_arms=6)
    assert early.solved and early.extra["method"] == "prioritized"
    assert early.stats.ct_nodes == 1
    assert "prioritized_from_arms = 6" in early.extra["prioritized_trigger"]
    assert_dense_valid(problem.world, early, ev.resolution)
    late, _ = plan("cbls", problem, roadmap, eps=2.0, prioritized_from_arms=0)
    assert late.solved and "prioritized_from_arms" not in late.extra.get("prioritized_trigger", "")
    assert late.stats.ct_nodes > 1
