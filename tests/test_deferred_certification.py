"""Deferred certification: roadmap planners search on sampled screening and
certify only their answer. Its answers are certified (an independent eager
certified evaluator and the dense re-check agree) and, at eps = 1, cost what
the eagerly certified search's answers cost, on real robots; a coarse
resolution makes screening pass motions the certificate rejects, so the
search-again loop is exercised too."""

from __future__ import annotations

import numpy as np
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.planners import make_planner
from lazymapf.problem import Problem, certify_answer
from lazymapf.roadmap import RoadmapParams, get_roadmap
from lazymapf.settings import CBSSettings, SearchSettings
from lazymapf.validate import dense_contacts
from lazymapf.world import World, make_obstacle, se3
from robots import load_robot


@pytest.fixture(scope="module")
def roadmaps(tmp_path_factory):
    cache = tmp_path_factory.mktemp("roadmaps")
    out = {}
    for name in ("panda", "iiwa14"):
        robot = load_robot(name)
        out[name] = (robot, get_roadmap(robot, RoadmapParams.for_robot(robot, n=300),
                                        cache_dir=cache, progress=False))
    return out


def boxes(rng, k):
    """k random boxes around the base, none closer than 0.4 m to it (in the plane)."""
    out = []
    while len(out) < k:
        p = rng.uniform([-0.7, -0.7, 0.1], [0.7, 0.7, 0.9])
        if np.hypot(p[0], p[1]) > 0.4:
            out.append(make_obstacle("box", se3(p, rng.uniform(-np.pi, np.pi, 3)),
                                     size=rng.uniform([0.03, 0.03, 0.03], [0.25, 0.25, 0.25])))
    return out


def free_config(ev, robot, rng):
    for _ in range(1000):
        q = rng.uniform(robot.lower, robot.upper)
        if ev.config_valid(0, q):
            return q
    raise AssertionError("no free configuration in 1000 draws")


def assert_certified(world, plan, resolution):
    """Every motion and every arm pair of the plan certified by a fresh eager evaluator,
    and no contact under the dense re-check."""
    fresh = Evaluator(world, resolution=resolution, certified=True)
    assert certify_answer(fresh, plan.paths) is True
    assert fresh.counters.certifications == 0  # nothing screened: every check was eager
    assert dense_contacts(world, plan.paths, resolution) == []


def single_arm_cases(roadmaps):
    cases = []
    for name, seed in (("panda", 1), ("panda", 2), ("iiwa14", 3), ("iiwa14", 4)):
        robot, roadmap = roadmaps[name]
        rng = np.random.default_rng(seed)
        world = World([(robot, se3([0, 0, 0]))], boxes(rng, 8))
        ev = Evaluator(world)
        for _ in range(2):
            cases.append((world, roadmap, free_config(ev, robot, rng), free_config(ev, robot, rng)))
    return cases


@pytest.mark.parametrize("resolution", [0.05, 0.2])
@pytest.mark.parametrize("planner", ["leastar", "astar", "lazysp"])
def test_single_arm_deferred_answers_are_certified_and_as_cheap(roadmaps, planner, resolution):
    rounds = []
    for world, roadmap, start, goal in single_arm_cases(roadmaps):
        problem = Problem(world, [start], [goal])
        plans = {}
        for deferred in (False, True):
            settings = SearchSettings(resolution=resolution, fallback="off", time_limit=60.0,
                                      deferred_certification=deferred)
            ev = Evaluator(world, resolution=resolution, certified=True)
            plans[deferred] = make_planner(planner, [roadmap]).plan(problem, ev, settings)
        eager, deferred = plans[False], plans[True]
        assert eager.status == deferred.status
        assert eager.stats.certifications == 0
        if not deferred.solved:
            continue
        assert deferred.cost == pytest.approx(eager.cost, rel=1e-9, abs=1e-12)
        assert_certified(world, deferred, resolution)
        # Both tiers are counted: the certificates are real evaluations too.
        assert deferred.stats.certifications > 0
        assert deferred.stats.edge_evaluations >= deferred.stats.certifications
        rounds.append(deferred.extra["certification_rounds"])
    assert rounds, "no case was solved"
    if resolution > 0.1:
        # Coarse samples miss contacts the certificate finds: the answer of some
        # screened search failed its certificate and the search ran again.
        assert max(rounds) > 1, rounds


@pytest.mark.parametrize("resolution", [0.05, 0.2])
@pytest.mark.parametrize("planner", ["cbls", "cbs"])
def test_multi_arm_deferred_answers_are_certified_and_as_cheap(roadmaps, planner, resolution):
    panda, roadmap = roadmaps["panda"]
    # Two facing Pandas swap sides over a table and around a post: the direct
    # sweeps collide when simultaneous, so the answer has arm-pair constraints.
    world = World([(panda, se3([-0.5, 0, 0])), (panda, se3([0.5, 0, 0], [0, 0, np.pi]))],
                  [make_obstacle("box", se3([0.0, 0.0, -0.03]), size=[2.0, 1.0, 0.04]),
                   make_obstacle("box", se3([0.0, 0.45, 0.2]), size=[0.08, 0.08, 0.8])])
    a = np.array([1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8])
    b = np.array([-1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8])
    problem = Problem(world, [a, a], [b, b])
    plans = {}
    for deferred in (False, True):
        # Optimal CBS: no focal bound, no prioritized fallback, no graph growth.
        settings = CBSSettings(resolution=resolution, fallback="off", prioritized=False,
                               time_limit=120.0, deferred_certification=deferred)
        ev = Evaluator(world, resolution=resolution, certified=True)
        plans[deferred] = make_planner(planner, [roadmap, roadmap]).plan(problem, ev, settings)
    eager, deferred = plans[False], plans[True]
    assert eager.solved and deferred.solved, (eager.status, deferred.status)
    assert deferred.extra["objective"] == pytest.approx(eager.extra["objective"], rel=1e-9)
    assert_certified(world, deferred, resolution)
    assert deferred.stats.certifications > 0 and deferred.stats.pair_certifications > 0
    assert deferred.stats.pair_checks >= deferred.stats.pair_certifications


def test_screening_records_sampled_collisions_as_certified(roadmaps):
    """A motion screening finds in collision is a collision for the certified
    check too (no second evaluation); a screened free motion is certified once
    asked outside the context, and counted in both tiers."""
    robot, _ = roadmaps["panda"]
    world = World([(robot, se3([0, 0, 0]))],
                  [make_obstacle("box", se3([0.5, 0.0, 0.5]), size=[0.2, 0.6, 1.0])])
    ev = Evaluator(world, certified=True)
    q0 = np.array([-1.2, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8])
    through = np.array([1.2, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8])  # sweeps through the box
    away = np.array([-1.6, 0.2, 0.1, -1.9, 0.0, 2.1, 0.7])
    with ev.screening():
        assert not ev.motion_valid(0, q0, through)
        assert ev.motion_valid(0, q0, away)
    assert ev.counters.edge_evaluations == 2 and ev.counters.certifications == 0
    assert not ev.motion_valid(0, q0, through)  # from the cache
    assert ev.counters.edge_evaluations == 2
    assert ev.motion_valid(0, q0, away)  # certified now
    assert ev.counters.edge_evaluations == 3 and ev.counters.certifications == 1
    assert Evaluator(world, certified=True).motion_valid(0, q0, away)


def test_prepared_certificates_give_the_same_answers(roadmaps):
    """``prepare(certificates=True)`` builds the certificates a search would
    build on first use (arms and prepared pairs), and nothing else changes: the
    same answers and counts as an evaluator that builds them when asked."""
    panda, _ = roadmaps["panda"]
    world = World([(panda, se3([-0.5, 0, 0])), (panda, se3([0.5, 0, 0], [0, 0, np.pi]))],
                  [make_obstacle("box", se3([0.0, 0.45, 0.2]), size=[0.08, 0.08, 0.8])])
    rng = np.random.default_rng(7)
    draw, lazy, built = (Evaluator(world, certified=True) for _ in range(3))
    lazy.prepare(pairs=True)
    built.prepare(pairs=True, certificates=True)
    checkers = list(built._motions.values())
    assert len(checkers) == 3  # two arms and their pair
    assert all("exact" in c.__dict__ for c in checkers)
    assert not any("exact" in c.__dict__ for c in lazy._motions.values())
    for _ in range(20):
        q = [free_config(draw, panda, rng) for _ in range(2)]
        step = rng.uniform(-0.6, 0.6, size=(2, 7))
        assert lazy.motion_valid(0, q[0], q[0] + step[0]) == built.motion_valid(0, q[0], q[0] + step[0])
        assert (lazy.arms_apart(0, q[0], q[0] + step[0], 1, q[1], q[1] + step[1])
                == built.arms_apart(0, q[0], q[0] + step[0], 1, q[1], q[1] + step[1]))
    a, b = lazy.stats(), built.stats()
    assert (a.edge_evaluations, a.pair_checks, a.config_checks) == (b.edge_evaluations, b.pair_checks,
                                                                    b.config_checks)


def test_after_the_fallback_a_failed_certificate_costs_a_search_not_a_round(roadmaps):
    """Once the completion fallback has grown its graph, a root search certifies its own
    answer (lazymapf.completion: ``certified_path``): where the coarse screen lets
    through motions whose certificates fail (rounds > 1 above, fallback off), the
    plan needs one round, and its answer is certified all the same. The fallback
    runs at once here (``fallback_after = 1``)."""
    resolution, rounds = 0.2, {}
    for world, roadmap, start, goal in single_arm_cases(roadmaps):
        problem = Problem(world, [start], [goal])
        for fallback in ("off", "rrtconnect"):
            ev = Evaluator(world, resolution=resolution, certified=True)
            settings = SearchSettings(resolution=resolution, fallback=fallback, time_limit=60.0,
                                      fallback_after=1)
            plan = make_planner("leastar", [roadmap]).plan(problem, ev, settings)
            if plan.solved and (fallback == "off" or "fallback" in plan.extra):
                rounds.setdefault(fallback, []).append(plan.extra["certification_rounds"])
                if fallback != "off":
                    assert_certified(world, plan, resolution)
    assert max(rounds["off"]) > 1
    assert set(rounds["rrtconnect"]) == {1}


@pytest.mark.parametrize("planner", ["leastar", "lazysp"])
def test_the_screen_step_changes_the_work_not_the_answer(roadmaps, planner):
    """``screen_factor`` 1, the default and 16 (a screen of a few samples per motion):
    at eps = 1 the same cost, every answer certified; the coarser the screen, the more
    often it lets a colliding motion through to its certificate (rounds), never a
    different optimum."""
    rounds = {}
    for world, roadmap, start, goal in single_arm_cases(roadmaps):
        problem = Problem(world, [start], [goal])
        costs = {}
        for factor in (1.0, None, 16.0):  # None: the default, 4 for one arm
            settings = SearchSettings(fallback="off", time_limit=60.0, screen_factor=factor)
            plan = make_planner(planner, [roadmap]).plan(problem, Evaluator(world, certified=True),
                                                         settings)
            costs[factor] = plan.cost
            if plan.solved:
                assert_certified(world, plan, settings.resolution)
                rounds.setdefault(factor, []).append(plan.extra["certification_rounds"])
        assert len(set(np.isfinite(list(costs.values())))) == 1
        assert max(costs.values()) == pytest.approx(min(costs.values()), rel=1e-9, abs=1e-12)
    assert rounds and max(rounds[16.0]) >= max(rounds[1.0])


def test_screening_samples_at_its_spacing(roadmaps):
    """A screened motion is checked at the screen's samples (its count of configurations
    is the coarse grid's), then certified on its own terms outside the context."""
    from lazymapf.interpolation import motion_samples

    robot, _ = roadmaps["panda"]
    world = World([(robot, se3([0, 0, 0]))], [])
    q0 = np.array([-1.2, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8])
    q1 = np.array([-0.2, 0.1, 0.3, -1.5, 0.2, 1.8, 0.5])
    for spacing in (0.05, 0.2, 0.8):
        ev = Evaluator(world, certified=True)
        with ev.screening(spacing):
            assert ev.motion_valid(0, q0, q1)
        assert ev.counters.config_checks == len(motion_samples(q0, q1, spacing))
        assert ev.motion_valid(0, q0, q1) and ev.counters.certifications == 1
    with pytest.raises(ValueError, match="spacing"):
        with Evaluator(world, certified=True).screening(0.0):
            pass
    with pytest.raises(Exception, match="screen_factor"):
        SearchSettings(screen_factor=0.5)


def test_the_default_screen_is_coarse_for_few_arms_only():
    from lazymapf.problem import COARSE_SCREEN_FACTOR, COARSE_SCREEN_MAX_ARMS, screen_factor

    assert [screen_factor(n) for n in (1, COARSE_SCREEN_MAX_ARMS)] == [COARSE_SCREEN_FACTOR] * 2
    assert screen_factor(COARSE_SCREEN_MAX_ARMS + 1) == 1.0
    assert screen_factor(8, 2.5) == screen_factor(1, 2.5) == 2.5
