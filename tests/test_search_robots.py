"""The single-arm searches on real robots: same optimum, Proposition 3, valid paths."""

from __future__ import annotations

import numpy as np
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.planners import make_planner
from lazymapf.roadmap import RoadmapParams, get_roadmap
from lazymapf.scenegen import sample_queries, tabletop_obstacles
from lazymapf.settings import SearchSettings
from lazymapf.validate import dense_contacts
from robots import load_robot

ROBOTS = ["iiwa14", "panda"]


@pytest.fixture(scope="module", params=ROBOTS)
def tabletop(request, tmp_path_factory):
    robot = load_robot(request.param)
    roadmap = get_roadmap(robot, RoadmapParams.for_robot(robot, n=400),
                          cache_dir=tmp_path_factory.mktemp("rm"), progress=False)
    rng = np.random.default_rng(8)
    scenes = sample_queries([request.param], [[0.0, 0.0, 0.0]], tabletop_obstacles(rng, 8), rng, 8)
    return roadmap, scenes


def plan(name, roadmap, scene, eps=1.0, certified=False, heuristic="roadmap"):
    ev = Evaluator(scene.world, certified=certified)
    # The searches are compared on the roadmap: the completion fallback only after a
    # proof, since A* reaches its vertex budget (fallback_after) before LEA* does.
    settings = SearchSettings(eps=eps, fallback_after=None, heuristic=heuristic)
    return make_planner(name, [roadmap]).plan(scene.problem, ev, settings), ev


def test_all_searches_find_the_same_optimum(tabletop):
    roadmap, scenes = tabletop
    solved = 0
    for scene in scenes:
        costs = {n: plan(n, roadmap, scene)[0] for n in ("astar", "lazysp", "leastar")}
        statuses = {p.status for p in costs.values()}
        assert len(statuses) == 1
        if costs["astar"].solved:
            solved += 1
            ref = costs["astar"].cost
            assert all(p.cost == pytest.approx(ref, rel=1e-9) for p in costs.values())
            inflated, _ = plan("leastar", roadmap, scene, eps=2.0)
            assert ref - 1e-9 <= inflated.cost <= 2.0 * ref + 1e-9
    assert solved >= len(scenes) // 2


@pytest.mark.parametrize("eps", [1.0, 2.0])
def test_leastar_evaluates_a_subset_of_astar(tabletop, eps):
    """Proposition 3 on real queries: every motion LEA* checks, A* checks too."""
    roadmap, scenes = tabletop
    for scene in scenes:
        a, ev_a = plan("astar", roadmap, scene, eps)
        b, ev_b = plan("leastar", roadmap, scene, eps)
        assert a.status == b.status
        lea, ast = ev_b.evaluated_motions(0), ev_a.evaluated_motions(0)
        if eps == 1.0:
            assert lea <= ast
        assert len(lea) <= len(ast)
        assert b.stats.edge_evaluations == len(lea) and a.stats.edge_evaluations == len(ast)


def test_roadmap_heuristic_keeps_the_optimum_and_evaluates_less(tabletop):
    """The lazy roadmap distance is admissible and consistent: every search finds the
    optimum the L1 heuristic finds, and, better informed, A* and LEA* evaluate no
    more motions on any query (fewer in all)."""
    roadmap, scenes = tabletop
    totals = {"roadmap": 0, "l1": 0}
    for scene in scenes:
        for name in ("astar", "leastar", "lazysp"):
            runs = {h: plan(name, roadmap, scene, heuristic=h)[0] for h in ("roadmap", "l1")}
            assert runs["roadmap"].status == runs["l1"].status
            if runs["l1"].solved:
                assert runs["roadmap"].cost == pytest.approx(runs["l1"].cost, rel=1e-9)
            if name != "lazysp":
                assert runs["roadmap"].stats.edge_evaluations <= runs["l1"].stats.edge_evaluations
            if name == "leastar":
                for h, r in runs.items():
                    totals[h] += r.stats.edge_evaluations
    assert totals["roadmap"] < totals["l1"]


def test_certified_paths_pass_the_dense_urdf_recheck(tabletop):
    roadmap, scenes = tabletop
    checked = 0
    for scene in scenes[:4]:
        res, ev = plan("leastar", roadmap, scene, certified=True)
        if res.solved:
            checked += 1
            assert dense_contacts(scene.world, res.paths, ev.resolution) == []
    assert checked >= 2
