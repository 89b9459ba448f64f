"""Completion: queries the roadmap alone cannot solve, fast failures with reasons,
and a roadmap cache that queries never change."""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np
import pytest
from independent import assert_dense_valid, assert_plan_shape

from lazymapf.cli import main
from lazymapf.completion import DEFAULT_SUSPECT_AFTER, Completion, solve_root
from lazymapf.evaluator import Evaluator
from lazymapf.planners import make_planner
from lazymapf.result import Plan, Status
from lazymapf.roadmap import QueryGraph, RoadmapParams, cache_path, get_roadmap
from lazymapf.scene import load_scene
from lazymapf.search import astar, leastar
from lazymapf.settings import CBSSettings, SearchSettings, SettingsError

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("roadmaps")


@pytest.fixture(scope="module")
def roadmap(panda, cache_dir):
    return get_roadmap(panda, RoadmapParams.for_robot(panda, n=300), cache_dir=cache_dir, progress=False)


@pytest.fixture(scope="module")
def pocket():
    return load_scene(DATA / "shelf_pocket.toml")


@pytest.fixture(scope="module")
def enclosed_scene():
    return load_scene(DATA / "enclosed_goal.toml")


def plan(name, scene, roadmap, time_limit=30.0, **options):
    ev = Evaluator(scene.world, certified=True)
    planner = make_planner(name, [roadmap] * scene.problem.num_arms)
    return planner.plan(scene.problem, ev, planner.settings_type(time_limit=time_limit, **options)), ev


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_pocket_goal_is_beyond_the_roadmap(pocket, roadmap):
    p, _ = plan("leastar", pocket, roadmap, fallback=False)
    assert p.status is Status.NO_SOLUTION
    assert p.extra["reason"].startswith("arm 1 (panda) goal cannot attach to the roadmap")
    assert "fallback is off" in p.extra["reason"]


@pytest.mark.parametrize("name", ["leastar", "cbls", "astar"])
def test_pocket_goal_solved_through_the_fallback(pocket, roadmap, name):
    p, ev = plan(name, pocket, roadmap)
    assert p.solved, p.extra.get("reason")
    assert p.extra["fallback"][0]["method"] == "rrtconnect"
    assert p.extra["fallback"][0]["trigger"] == "proved"
    assert_plan_shape(pocket.problem, p)
    assert_dense_valid(pocket.world, p, ev.resolution)


def test_pocket_goal_solved_by_densification(pocket, roadmap):
    p, ev = plan("leastar", pocket, roadmap, fallback="densify")
    assert p.solved, p.extra.get("reason")
    assert p.extra["fallback"][0]["vertices_added"] > 0
    assert_dense_valid(pocket.world, p, ev.resolution)


def test_enclosed_goal_fails_at_once_with_a_reason(enclosed_scene, roadmap):
    for name in ("leastar", "cbls"):
        p, _ = plan(name, enclosed_scene, roadmap, time_limit=60.0)
        # Not a timeout: decided by the cheap tests, not by spending the limit.
        assert p.status is Status.NO_SOLUTION
        assert p.extra["reason"].startswith("arm 1 (panda) goal is enclosed")
        # The attaching edges plus at most 2 * 7 axis and 32 random escape motions.
        g = QueryGraph(roadmap, [enclosed_scene.problem.starts[0], enclosed_scene.problem.goals[0]])
        attaching = len(g.attachment(g.start)[0]) + len(g.attachment(g.goal)[0])
        assert p.stats.edge_evaluations <= attaching + 2 * 7 + 32


def test_cache_file_unchanged_by_fallback_queries(panda, pocket, roadmap, cache_dir):
    path = cache_path(panda, RoadmapParams.for_robot(panda, n=300), cache_dir)
    before = sha256(path)
    arrays = [a.copy() for a in (roadmap.vertices, roadmap.indptr, roadmap.indices, roadmap.lengths)]
    for _ in range(2):
        p, _ = plan("cbls", pocket, roadmap)
        assert p.solved and p.extra["fallback"]
    again = get_roadmap(panda, RoadmapParams.for_robot(panda, n=300), cache_dir=cache_dir, progress=False)
    assert sha256(path) == before
    for a, b in zip(arrays, (again.vertices, again.indptr, again.indices, again.lengths)):
        assert np.array_equal(a, b)
    for a, b in zip(arrays, (roadmap.vertices, roadmap.indptr, roadmap.indices, roadmap.lengths)):
        assert np.array_equal(a, b)


def test_cli_json_carries_the_reason(enclosed_scene, tmp_path, monkeypatch):
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "out.json"
    code = main(["plan", str(DATA / "enclosed_goal.toml"), "--n", "150", "--json", str(out), "-q"])
    assert code == 1
    payload = json.loads(out.read_text())
    assert payload["status"] == "no_solution"
    assert "goal is enclosed" in payload["reason"] and payload["reason"].startswith("arm 1")


def test_augment_adds_vertices_to_the_query_graph_only(roadmap):
    start, goal = roadmap.vertices[3] + 0.01, roadmap.vertices[40] + 0.01
    g = QueryGraph(roadmap, [start, goal])
    n0, h0 = g.num_vertices, g.heuristic(g.goal)
    mid = (start + goal) / 2
    ids = g.augment(np.stack([mid, mid + 0.02]), [(g.start, -1), (-1, -2), (-2, g.goal)])
    assert ids == [n0, n0 + 1] and g.num_vertices == n0 + 2
    assert np.array_equal(g.config(ids[1]), mid + 0.02)
    # Links and radius neighbours, stored both ways.
    for v in range(g.num_vertices):
        for u in g.neighbors(v)[0].tolist():
            assert v in g.neighbors(u)[0].tolist()
    assert ids[0] in g.neighbors(g.start)[0].tolist() and g.goal in g.neighbors(ids[1])[0].tolist()
    assert len(g.heuristic(g.goal)) == g.num_vertices and len(h0) == n0
    assert roadmap.num_vertices == 300 and g.all_configs.shape[0] == g.num_vertices


def test_solve_root_suspects_after_its_budget(pocket, roadmap):
    """A root search stopped by its budget of expanded vertices runs the fallback, and
    the answer is found on the grown graph."""
    ev = Evaluator(pocket.world)
    p = pocket.problem
    # The pocket goal does not attach, which is known before any search:
    g = QueryGraph(roadmap, [p.starts[0], p.goals[0]])
    out = solve_root(g, ev, 0, leastar, deadline=float("inf"), completion=Completion(suspect_after=1))
    assert out.result.solved and out.fallback["trigger"] == "proved"
    assert g.num_vertices > roadmap.num_vertices + 2
    # A query whose search needs more than one expanded vertex: suspected at once.
    free = QueryGraph(roadmap, [p.starts[0], roadmap.vertices[0] + 1e-3])
    out = solve_root(free, Evaluator(pocket.world), 0, leastar, deadline=float("inf"),
                     completion=Completion(suspect_after=1))
    assert out.fallback["trigger"] == "suspected" and out.result.solved
    assert free.num_vertices > roadmap.num_vertices + 2


def test_suspicion_is_a_count_of_work_not_a_time(pocket, roadmap):
    """The fallback runs after exactly ``suspect_after`` expanded vertices, whatever the
    clock says: with the budget the roadmap search needs, the answer and the
    evaluations are those of the plain search; one vertex less runs the fallback."""
    p = pocket.problem

    def plain_search(goal):
        """The plain search and the vertices it checks motions out of."""
        g = QueryGraph(roadmap, [p.starts[0], goal])
        check, sources = g.edge_validity(Evaluator(pocket.world), 0), set()
        return leastar(g, lambda u, v: sources.add(u) or check(u, v)), sources

    # The first roadmap vertex the roadmap connects to the start, beyond a few steps.
    for v in range(0, roadmap.num_vertices, 7):
        goal = roadmap.vertices[v] + 1e-3
        res, sources = plain_search(goal)
        if res.solved and len(sources) > 3:
            break
    assert res.solved and len(sources) > 3

    def root(budget):
        ev = Evaluator(pocket.world)
        g = QueryGraph(roadmap, [p.starts[0], goal])
        return solve_root(g, ev, 0, leastar, deadline=float("inf"),
                          completion=Completion(suspect_after=budget)), ev

    plain, ev = root(None)
    assert not plain.fallback and plain.result.cost == res.cost
    lo, hi = 0, len(sources)  # no fallback with as many vertices as the search checks from
    assert not root(hi)[0].fallback
    while hi - lo > 1:  # the smallest budget without the fallback
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if root(mid)[0].fallback else (lo, mid)
    assert hi > 1
    at, ev_at = root(hi)
    assert at.result.cost == plain.result.cost
    assert ev_at.counters.edge_evaluations == ev.counters.edge_evaluations
    below, _ = root(hi - 1)
    assert below.fallback["trigger"] == "suspected" and below.result.solved


def test_a_deadline_inside_the_root_search_is_a_timeout_with_a_reason(pocket, roadmap):
    """The clock stopping a root search gives an outcome (not an exception) naming the arm."""
    p = pocket.problem
    g = QueryGraph(roadmap, [p.starts[0], roadmap.vertices[0] + 1e-3])
    out = solve_root(g, Evaluator(pocket.world), 0, leastar, deadline=time.perf_counter() - 1.0)
    assert out.result.status is Status.TIMEOUT
    assert out.reason == "arm 1 (panda): the time limit ran out in its first search"
    # The single-arm planners report it as it is.
    res, _ = plan("leastar", pocket, roadmap, time_limit=1e-6)
    assert res.status is Status.TIMEOUT and res.extra["reason"].startswith("arm 1 (panda)")


def test_fallback_setting_is_checked():
    assert Completion.from_settings(SearchSettings()).method == "rrtconnect"
    assert Completion.from_settings(CBSSettings(fallback=False)).method == "off"
    assert Completion.from_settings(SearchSettings(fallback=True)).method == "rrtconnect"
    assert Completion.from_settings(SearchSettings(fallback="densify")).method == "densify"
    with pytest.raises(SettingsError, match="fallback must be true, false or one of"):
        SearchSettings(fallback="magic")
    with pytest.raises(ValueError, match="suspect_after"):
        Completion(suspect_after=0)
    assert Completion.from_settings(SearchSettings(fallback_after=7)).suspect_after == 7
    assert Completion.from_settings(CBSSettings(fallback_after=None)).suspect_after is None
    assert Completion.from_settings(CBSSettings()).suspect_after == DEFAULT_SUSPECT_AFTER
    with pytest.raises(SettingsError, match="fallback_after must be an integer >= 1"):
        SearchSettings(fallback_after=0)


def test_sampled_path_is_the_answer_when_the_search_cannot_finish(pocket, roadmap):
    """When the search on the grown graph cannot finish within its budget, the arm's
    answer is RRT-Connect's path through the new vertices, and it is collision free;
    with the budget it needs, the search improves on that path."""
    ev = Evaluator(pocket.world, certified=True)
    p = pocket.problem
    g = QueryGraph(roadmap, [p.starts[0], p.goals[0]])
    # One expanded vertex: A* (which evaluates every edge of the vertices it
    # expands) cannot finish on the grown graph.
    out = solve_root(g, ev, 0, astar, deadline=time.perf_counter() + 60.0,
                     completion=Completion(suspect_after=1))
    assert out.result.solved and out.fallback["answer"] == "sampled path"
    full = solve_root(QueryGraph(roadmap, [p.starts[0], p.goals[0]]), Evaluator(pocket.world), 0,
                      astar, deadline=time.perf_counter() + 60.0)
    assert full.result.solved and "answer" not in full.fallback
    assert full.result.cost < out.result.cost
    vs = out.result.vertices
    assert vs[0] == g.start and vs[-1] == g.goal and all(v >= roadmap.num_vertices for v in vs[1:-1])
    assert np.array_equal(out.result.configs[0], p.starts[0])
    assert np.array_equal(out.result.configs[-1], p.goals[0])
    assert_dense_valid(pocket.world, Plan(Status.SOLVED, "leastar", 1.0, [out.result.configs], 0.0, 0.0),
                       ev.resolution)


@pytest.mark.parametrize("how", ["flag", "scene"])
def test_fallback_off_from_the_cli_and_the_scene(how, tmp_path, monkeypatch):
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    scene = tmp_path / "pocket.toml"
    text = (DATA / "shelf_pocket.toml").read_text()
    scene.write_text(text + ("\n[planner]\nfallback = false\n" if how == "scene" else ""))
    out = tmp_path / "out.json"
    argv = ["plan", str(scene), "--planner", "leastar", "--n", "300", "--json", str(out), "-q"]
    assert main(argv + (["--fallback", "off"] if how == "flag" else [])) == 1
    payload = json.loads(out.read_text())
    assert payload["status"] == "no_solution" and payload["reason"].endswith("fallback is off")
    # The default (fallback on) solves it.
    if how == "flag":
        assert main(argv) == 0
        assert json.loads(out.read_text())["fallback"][0]["method"] == "rrtconnect"


def test_a_graph_exhausted_after_the_fallback_failed_gets_the_fallback_again(panda, monkeypatch):
    """A suspected search whose fallback finds nothing in its share of time goes on on
    the graph; where that graph is exhausted (which proves nothing of the arm's space)
    RRT-Connect runs again, on new trees, with the time left: not a no_solution."""
    import lazymapf.completion as completion
    from lazymapf.roadmap import Roadmap
    from lazymapf.world import World, make_obstacle, se3

    q0 = np.array([-0.75, 0.3, 0, -1.8, 0, 2.0, 0.8])
    q1, mid = q0.copy(), q0.copy()
    q1[0], mid[0] = 0.75, 0.0
    hand = World([(panda, se3([0, 0, 0]))], []).arms[0].frame_pose(mid, "panda_hand").translation
    world = World([(panda, se3([0, 0, 0]))], [make_obstacle("sphere", se3(hand), radius=0.08)])
    ev = Evaluator(world)
    # A chain of roadmap vertices along the base joint, through the ball at its middle.
    step = np.zeros(7)
    step[0] = 0.05
    chain = np.array([q0 + step, q0 + 2 * step, q1 - 2 * step, q1 - step])
    rm = Roadmap.from_edges(chain, np.array([[0, 1], [1, 2], [2, 3]]), meta={"radius": 0.12})
    assert not Evaluator(world).motion_valid(0, chain[1], chain[2])
    seeds = []
    real = completion._rrt_augment

    def first_fails(graph, evaluator, arm, seed, until, info, *args, **kwargs):
        seeds.append(seed)
        if len(seeds) == 1:  # as if its share of time ran out
            info["rrt"] = {"tree_vertices": 0, "motion_checks": 0}
            return None
        return real(graph, evaluator, arm, seed, until, info, *args, **kwargs)

    monkeypatch.setattr(completion, "_rrt_augment", first_fails)
    out = solve_root(QueryGraph(rm, [q0, q1]), ev, 0, leastar, deadline=time.perf_counter() + 30,
                     completion=Completion(suspect_after=1))
    assert out.fallback["trigger"] == "suspected"
    assert out.result.solved and seeds == [0, 1], (out.result.status, out.reason, seeds)
