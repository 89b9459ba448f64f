"""The evaluator's memo of configuration verdicts changes no answer, only the work.

A motion's endpoints are configurations other motions share (a roadmap vertex
ends every edge at it): the evaluator keeps their verdicts, refuses a motion
whose endpoint is known to collide without a check and checks only the other
samples of one whose endpoints are known free. Compared here with the same
evaluator with the memo off: the same verdicts, the same evaluated edges and
answers of the searches, fewer configurations checked.
"""

from __future__ import annotations

import numpy as np
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.interpolation import motion_samples
from lazymapf.planners import make_planner
from lazymapf.problem import Problem
from lazymapf.settings import SearchSettings
from lazymapf.world import World, make_obstacle, se3
from test_deferred_certification import boxes, roadmaps, single_arm_cases  # noqa: F401 (a fixture)


def memo_off(ev: Evaluator) -> Evaluator:
    """``ev`` with the configuration memo of each of its checkers off (the checks before it)."""
    for checker in ev._collision.values():
        checker.known = None
    return ev


def test_endpoint_verdicts_are_reused(roadmaps):
    """A known colliding endpoint refuses a motion without a check; known free
    endpoints are not checked again; the verdicts are those of the memo-free check."""
    robot, _ = roadmaps["panda"]
    world = World([(robot, se3([0, 0, 0]))],
                  [make_obstacle("box", se3([0.55, 0.0, 0.35]), size=[0.1, 0.6, 0.7])])
    # Multiples of 1/64: every sample's arithmetic is exact, so a motion's far
    # endpoint is the configuration it heads for, to the bit.
    q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.75])
    q1 = np.array([0.5, -0.25, 0.125, -1.75, 0.25, 1.25, 0.5])
    q2 = np.array([0.0, 0.5, 0.0, -0.75, 0.0, 1.25, 0.75])  # reaches into the box
    memo, plain = Evaluator(world), memo_off(Evaluator(world))
    assert plain.config_valid(0, q1) and not plain.config_valid(0, q2)
    n01 = len(motion_samples(q0, q1, memo.resolution))

    def checks(ev, fn, *args):
        before = ev.counters.config_checks
        return fn(*args), ev.counters.config_checks - before

    # motion, its verdict, configurations checked with the memo (after the ones before)
    expect = [((0, q0, q1), True, n01),        # all samples new
              ((0, q1, q0), True, n01 - 2),    # both endpoints known free
              ((0, q0, q2), False, 1),         # far endpoint first: collides
              ((0, q1, q2), False, 0),         # its endpoint is known to collide
              ((0, q2, q1), False, 0)]
    for args, free, count in expect:
        assert checks(memo, memo.samples_free, *args) == (free, count)
        assert checks(plain, plain.samples_free, *args)[0] == free
    assert checks(memo, memo.config_valid, 0, q2) == (False, 0)
    assert checks(memo, memo.config_valid, 0, q0) == (True, 0)
    assert checks(plain, plain.config_valid, 0, q0) == (True, 1)
    memo.clear_cache()
    assert checks(memo, memo.config_valid, 0, q2) == (False, 1)


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("name", ["panda", "iiwa14"])
def test_roadmap_motions_get_the_memo_free_verdicts(roadmaps, name, threads):
    """Every edge of a 300-vertex roadmap among boxes, in both directions, at the
    resolution and at a screen's coarser spacing, in a shuffled order: the verdict
    of each is the memo-free check's, and fewer configurations are checked."""
    robot, roadmap = roadmaps[name]
    rng = np.random.default_rng(31)
    world = World([(robot, se3([0, 0, 0]))], boxes(rng, 8))
    memo = Evaluator(world, threads=threads)
    plain = memo_off(Evaluator(world, threads=threads))
    edges = roadmap.edge_list()
    edges = np.concatenate([edges, edges[:, ::-1]])[rng.permutation(2 * len(edges))][:3000]
    verdicts = {True: 0, False: 0}
    for k, (u, v) in enumerate(edges):
        spacing = None if k % 2 else 4 * memo.resolution
        q0, q1 = roadmap.vertices[u], roadmap.vertices[v]
        ok = memo.samples_free(0, q0, q1, spacing)
        assert ok == plain.samples_free(0, q0, q1, spacing), (u, v, spacing)
        verdicts[ok] += 1
    assert min(verdicts.values()) > 100  # both answers common among these boxes
    assert memo.counters.config_checks < 0.9 * plain.counters.config_checks


@pytest.mark.parametrize("certified", [True, False])
@pytest.mark.parametrize("planner", ["leastar", "astar", "lazysp"])
def test_searches_evaluate_the_same_edges_with_the_memo(roadmaps, planner, certified):
    """Real Panda and iiwa14 queries among boxes (deferred certification when
    certified): with and without the memo the same answer, the same evaluated
    edges, the same counts but for the configurations checked (fewer)."""
    saved = 0
    for world, roadmap, start, goal in single_arm_cases(roadmaps):
        problem = Problem(world, [start], [goal])
        settings = SearchSettings(certified=certified, fallback="off", time_limit=60.0)
        plans, evs = [], []
        for ev in (Evaluator(world, certified=certified),
                   memo_off(Evaluator(world, certified=certified))):
            plans.append(make_planner(planner, [roadmap]).plan(problem, ev, settings))
            evs.append(ev)
        a, b = plans
        assert a.status == b.status and a.cost == b.cost
        if a.solved:
            assert all(np.array_equal(p, r) for p, r in zip(a.paths, b.paths))
        assert evs[0].evaluated_motions() == evs[1].evaluated_motions()
        for field in ("edge_evaluations", "cache_hits", "vertex_expansions", "queue_operations",
                      "certifications"):
            assert getattr(a.stats, field) == getattr(b.stats, field), field
        assert a.stats.config_checks <= b.stats.config_checks
        saved += b.stats.config_checks - a.stats.config_checks
    assert saved > 0
