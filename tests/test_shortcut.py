"""Coordinated shortcutting on real robots: valid, never longer, coordinated, deterministic."""

from __future__ import annotations

import time

import numpy as np
import pytest
from independent import dense_contacts

from lazymapf.evaluator import Evaluator
from lazymapf.metric import path_length
from lazymapf.planners import make_planner
from lazymapf.problem import Problem
from lazymapf.scenegen import sample_queries, workcell_bases, workcell_obstacles
from lazymapf.shortcut import ShortcutSettings, Shortcutter, plan_cost, shortcut
from lazymapf.world import World, make_obstacle, se3


def pose(j0, j1=0.6, j3=-1.6):
    """A Panda configuration: base yaw j0, shoulder j1, elbow j3."""
    return np.array([j0, j1, 0.0, j3, 0.0, 2.2, 0.8])


@pytest.fixture(scope="module")
def swap(panda):
    """Two facing Pandas 1 m apart sweep through the space between them: the
    direct sweeps collide only when simultaneous."""
    table = make_obstacle("box", se3([0.0, 0.0, -0.03]), size=[2.0, 1.0, 0.04])
    world = World([(panda, se3([-0.5, 0, 0])), (panda, se3([0.5, 0, 0], [0, 0, np.pi]))], [table])
    return Problem(world, [pose(1.3), pose(1.3)], [pose(-1.3), pose(-1.3)])


@pytest.fixture(scope="module")
def workcell(panda):
    rng = np.random.default_rng(11)
    bases = workcell_bases(3, spacing=0.75)
    return sample_queries(["panda"] * 3, bases, workcell_obstacles(rng, bases, 4), rng, 1)[0]


def solve(name, problem, roadmap=None, certified=True, seed=0):
    ev = Evaluator(problem.world, certified=certified)
    planner = make_planner(name, [roadmap] * problem.num_arms if roadmap else None)
    plan = planner.plan(problem, ev, planner.settings_type(time_limit=60.0, seed=seed))
    assert plan.solved, plan.status
    return plan, ev


def assert_good_shortcut(problem: Problem, raw: list[np.ndarray], result, resolution: float):
    """Independently clean at resolution/4, same start and goal, never longer, one K."""
    paths = result.paths
    assert len({len(p) for p in paths}) == 1
    for i, (p, q) in enumerate(zip(paths, raw)):
        np.testing.assert_array_equal(p[0], problem.starts[i])
        np.testing.assert_array_equal(p[-1], problem.goals[i])
        np.testing.assert_array_equal(q[0], problem.starts[i])
        robot = problem.world.arms[i].robot
        assert np.all(p >= robot.lower - 1e-12) and np.all(p <= robot.upper + 1e-12)
    assert result.cost == pytest.approx(sum(path_length(p) for p in paths))
    assert result.raw_cost == pytest.approx(plan_cost(raw))
    assert result.cost <= result.raw_cost
    contacts = dense_contacts(problem.world, paths, resolution, factor=4)
    assert not contacts, contacts[:3]


def test_cbls_plan_on_three_arm_workcell(workcell, panda_roadmap):
    plan, ev = solve("cbls", workcell.problem, panda_roadmap)
    raw = [p.copy() for p in plan.paths]
    result = shortcut(plan.paths, ev, seed=0, time_budget=60.0)
    assert_good_shortcut(workcell.problem, raw, result, ev.resolution)
    # the raw plan is left as the planner returned it
    for p, q in zip(plan.paths, raw):
        np.testing.assert_array_equal(p, q)
    assert result.shortcuts > 0 and result.cost < 0.95 * result.raw_cost
    assert result.stats.edge_evaluations + result.stats.pair_checks > 0


def test_cbls_swap_keeps_the_wait_that_makes_it_valid(swap, panda_roadmap):
    plan, ev = solve("cbls", swap, panda_roadmap)
    raw = [p.copy() for p in plan.paths]
    result = shortcut(plan.paths, ev, seed=3, time_budget=60.0)
    assert_good_shortcut(swap, raw, result, ev.resolution)
    # both arms straight at once is impossible here: the direct sweeps collide
    lower = sum(float(np.abs(g - s).sum()) for s, g in zip(swap.starts, swap.goals))
    assert result.cost >= lower - 1e-9


def test_rrtconnect_plan_is_shortened_too(swap):
    plan, ev = solve("rrtconnect", swap, seed=1)
    raw = [p.copy() for p in plan.paths]
    result = shortcut(plan.paths, ev, seed=0, time_budget=60.0)
    assert_good_shortcut(swap, raw, result, ev.resolution)
    assert result.cost < result.raw_cost


def test_same_seed_same_answer(workcell, panda_roadmap):
    plan, _ = solve("cbls", workcell.problem, panda_roadmap, certified=False)
    runs = []
    for _ in range(2):
        ev = Evaluator(workcell.world, certified=False)  # a fresh cache each time
        runs.append(shortcut(plan.paths, ev, seed=7, time_budget=60.0))
    assert runs[0].shortcuts == runs[1].shortcuts and runs[0].attempts == runs[1].attempts
    for p, q in zip(runs[0].paths, runs[1].paths):
        np.testing.assert_array_equal(p, q)


def test_deadline_in_the_past_returns_the_input(workcell, panda_roadmap):
    plan, ev = solve("cbls", workcell.problem, panda_roadmap, certified=False)
    result = shortcut(plan.paths, ev, deadline=time.perf_counter() - 1.0)
    assert result.stopped == "deadline"
    assert result.shortcuts == 0
    for p, q in zip(result.paths, plan.paths):
        np.testing.assert_array_equal(p, q)


def test_nothing_to_do_for_a_straight_plan(swap):
    ev = Evaluator(swap.world, certified=False)
    straight = [np.array([pose(1.3), pose(1.3)]), np.array([pose(1.3), pose(-1.3)])]
    result = shortcut(straight, ev)
    assert result.shortcuts == 0 and result.cost == result.raw_cost
    for p, q in zip(result.paths, straight):
        np.testing.assert_array_equal(p, q)


# ---------------------------------------------------------------- one arm against another's motion
@pytest.fixture(scope="module")
def waiting_detour(swap):
    """Arm 1 sweeps over steps 0-2 while arm 0 waits at its start; then arm 0
    detours (via an upright pose) to its goal. Valid, and arm 0's path is
    longer than its straight line."""
    ev = Evaluator(swap.world, certified=True)
    s0, g0, s1, g1 = swap.starts[0], swap.goals[0], swap.starts[1], swap.goals[1]
    via = pose(0.0, -0.3, -1.2)
    a = np.array([s0, s0, s0, via, g0])
    b = np.array([s1, 0.5 * (s1 + g1), g1, g1, g1])
    for k in range(4):  # the constructed plan is valid
        assert ev.motion_valid(0, a[k], a[k + 1]) and ev.motion_valid(1, b[k], b[k + 1])
        assert ev.arms_apart(0, a[k], a[k + 1], 1, b[k], b[k + 1])
    return [a, b], ev


def _shortcutter(paths, ev):
    return Shortcutter(paths, ev, deadline=time.perf_counter() + 60.0,
                       rng=np.random.default_rng(0), settings=ShortcutSettings())


def test_one_arm_cut_that_hits_the_other_arm_is_refused(waiting_detour):
    paths, ev = waiting_detour
    sc = _shortcutter(paths, ev)
    # arm 0 straight and evenly over the whole plan: it sweeps while arm 1 does
    assert not sc.try_arms([0], 0.0, 4.0, progress=False)
    assert sc.shortcuts == 0
    for p, q in zip(sc.paths, paths):
        np.testing.assert_array_equal(p, q)
    # refused because of arm 1's simultaneous motion, not because of self or obstacles
    line = paths[0][0] + np.linspace(0, 1, 5)[:, None] * (paths[0][-1] - paths[0][0])
    assert all(ev.motion_valid(0, line[k], line[k + 1]) for k in range(4))
    assert not all(ev.arms_apart(0, line[k], line[k + 1], 1, paths[1][k], paths[1][k + 1])
                   for k in range(4))
    # and both arms straight together is the colliding simultaneous sweep
    assert not sc.try_composite(0.0, 4.0)


def test_one_arm_cut_that_keeps_its_wait_is_taken(waiting_detour, swap):
    paths, ev = waiting_detour
    sc = _shortcutter(paths, ev)
    assert sc.try_arms([0], 0.0, 4.0, progress=True)
    a, b = sc.paths
    np.testing.assert_array_equal(b, paths[1])  # the other arm keeps its motion
    np.testing.assert_array_equal(a[:3], paths[0][:3])  # arm 0 still waits for arm 1
    assert path_length(a) == pytest.approx(float(np.abs(a[-1] - a[0]).sum()))
    assert not dense_contacts(swap.world, sc.paths, ev.resolution, factor=4)


def test_public_function_finds_the_coordinated_cut(waiting_detour, swap):
    paths, ev = waiting_detour
    result = shortcut(paths, ev, seed=0, time_budget=60.0)
    a = result.paths[0]
    assert path_length(a) == pytest.approx(float(np.abs(a[-1] - a[0]).sum()))
    assert not dense_contacts(swap.world, result.paths, ev.resolution, factor=4)


def test_rejects_mismatched_input(swap):
    ev = Evaluator(swap.world, certified=False)
    with pytest.raises(ValueError):
        shortcut([np.zeros((3, 7))], ev)
    with pytest.raises(ValueError):
        shortcut([np.zeros((3, 7)), np.zeros((2, 7))], ev)


# ---------------------------------------------------------------- the greedy pass and its pieces
def test_ranked_windows_are_minimal_and_gain_what_they_say(workcell, panda_roadmap):
    plan, ev = solve("cbls", workcell.problem, panda_roadmap, certified=False)
    sc = _shortcutter(plan.paths, ev)
    ranked = sc.ranked()
    assert ranked, "a raw roadmap plan has windows to straighten"
    gains = [c[0] for c in ranked]
    assert gains == sorted(gains, reverse=True)

    def gain(kind, i, j, a, b):
        return sc.window_candidate(kind, i, j, a, b, progress=False)[3]

    K = len(sc.paths[0])
    assert {c[1] for c in ranked} == {0, 1, 2}, "composite, one-arm and one-joint windows"
    for g, kind, i, j, a, b in ranked:
        assert 0 <= a < b <= K - 1 and (kind == 0 or b - a >= 2)
        assert (j >= 0) == (kind == 2) and (i >= 0) == (kind > 0)
        # the gain is the candidate's own, computed without building it
        assert g == pytest.approx(gain(kind, i, j, a, b), rel=1e-9, abs=1e-9)
        # minimal: moving an end inwards loses gain
        for a2, b2 in ((a + 1, b), (a, b - 1)):
            if b2 - a2 >= (1 if kind == 0 else 2):
                assert gain(kind, i, j, a2, b2) < g - 1e-12
        if kind == 2:  # one joint straight: the arm's other joints keep their motions
            P = sc.window_candidate(kind, i, j, a, b, progress=True)[0]
            others = [c for c in range(P[i].shape[1]) if c != j]
            np.testing.assert_array_equal(P[i][:, others], sc.paths[i][:, others])
            assert not np.array_equal(P[i][:, j], sc.paths[i][:, j])
    # ranking changed nothing
    for p, q in zip(sc.paths, plan.paths):
        np.testing.assert_array_equal(p, q)


def test_straight_plan_ranks_nothing(swap):
    ev = Evaluator(swap.world, certified=False)
    straight = [np.linspace(swap.starts[i], swap.goals[i], 4) for i in range(2)]
    assert _shortcutter(straight, ev).ranked() == []


def test_runs_along_one_line_match_same_direction():
    from lazymapf.metric import same_direction
    from lazymapf.shortcut import _along

    rng = np.random.default_rng(5)
    base = rng.normal(size=(1, 6))
    for _ in range(200):
        n = int(rng.integers(2, 8))
        # a mix of steps along one line (scaled, some reversed), zero steps and others
        kind = rng.integers(0, 4, size=n)
        steps = np.where(kind[:, None] == 0, base * rng.uniform(0.1, 3.0, size=(n, 1)),
                         np.where(kind[:, None] == 1, -base, np.where(kind[:, None] == 2, 0.0,
                                                                      rng.normal(size=(n, 6)))))
        expect = [same_direction(steps[s], steps[s + 1]) for s in range(n - 1)]
        assert _along(steps).tolist() == expect


def test_shortcut_budget_is_the_smaller_bound():
    from lazymapf.postprocess import shortcut_budget
    from lazymapf.settings import SHORTCUT_FLOOR_S, PlannerSettings

    s = PlannerSettings(time_limit=10.0, shortcut_share=0.25)
    assert s.shortcut_search_ratio == 2.0
    assert shortcut_budget(s, 0.8) == pytest.approx(1.6)  # twice as long as the search took
    assert shortcut_budget(s, 7.0) == pytest.approx(2.5)  # the share of the limit
    assert shortcut_budget(s, 0.2) == pytest.approx(0.4)
    assert shortcut_budget(s, 0.01) == pytest.approx(SHORTCUT_FLOOR_S)  # a fast search: the floor
    assert shortcut_budget(s.replace(time_limit=0.4), 0.01) == pytest.approx(0.1)  # within the share
    assert shortcut_budget(s.replace(shortcut_search_ratio=1.0), 0.8) == pytest.approx(0.8)
    assert shortcut_budget(s.replace(shortcut_search_ratio=1000.0), 0.01) == pytest.approx(2.5)
    with pytest.raises(Exception):
        PlannerSettings(shortcut_search_ratio=0.0)


def test_sampled_refusals_are_real_collisions(workcell, panda_roadmap):
    """The coarse samples that refuse a candidate before any certificate find only real
    contacts (the independent dense check agrees), and none on a valid plan."""
    plan, ev = solve("cbls", workcell.problem, panda_roadmap, certified=True)
    sc = Shortcutter(plan.paths, ev, deadline=time.perf_counter() + 600.0,
                     rng=np.random.default_rng(0), settings=ShortcutSettings())
    n = sc.n

    def stepwise(lo, hi):
        return ([(i, s, s + 1) for i in range(n) for s in range(hi - lo)],
                [(i, j, s, s + 1) for i, j in sc.pairs for s in range(hi - lo)])

    K = len(sc.paths[0])
    assert not sc._collides_somewhere(sc.paths, 0, *stepwise(0, K - 1))
    refused = 0
    for _, kind, i, j, a, b in sc.ranked()[:40]:
        if refused == 3:
            break
        P, lo, hi, _ = sc.window_candidate(kind, i, j, a, b, progress=False)
        if sc._collides_somewhere(P, lo, *stepwise(lo, hi)):
            refused += 1
            window = [p[lo:hi + 1] for p in P]
            assert dense_contacts(workcell.world, window, ev.resolution, factor=4)
    assert refused > 0  # the big straight cuts of a work cell hit something


def test_windows_along_one_line_share_its_samples(workcell, panda_roadmap):
    """An arm's straight line over a window is one motion for the coarse tier: once one
    arm's window over some steps is refused on it, the window of all arms over the
    same steps is refused with no new sample, and a refusal is a real contact."""
    plan, ev = solve("cbls", workcell.problem, panda_roadmap, certified=True)
    sc = _shortcutter(plan.paths, ev)
    refused = [(i, a, b) for _, kind, i, _, a, b in sc.ranked() if kind == 1
               and not sc._lines_free(1, i, a, b)]
    assert refused, "some arm's straight line over a window hits something in a work cell"
    for i, a, b in refused[:5]:
        first = next(x for x in range(i + 1) if not sc._lines_free(1, x, a, b))
        before = ev.stats().config_checks
        assert not sc._lines_free(0, -1, a, b)
        assert ev.stats().config_checks == before and sc.blame == (first,)
        # every arm straight over those steps: the independent dense check finds a contact
        line = [np.stack([p[a], p[b]]) for p in sc.paths]
        assert dense_contacts(workcell.world, line, ev.resolution, factor=4)


# ---------------------------------------------------------------- deferred certification
def _all_certified(world, paths) -> bool:
    """Every step of the plan certified by a fresh certified evaluator: each arm's
    motion and each arm pair's simultaneous motions."""
    ev = Evaluator(world, certified=True)
    n, K = len(paths), len(paths[0])
    return all(ev.motion_valid(i, paths[i][k], paths[i][k + 1]) for i in range(n)
               for k in range(K - 1)) and all(
        ev.arms_apart(i, paths[i][k], paths[i][k + 1], j, paths[j][k], paths[j][k + 1])
        for i in range(n) for j in range(i + 1, n) for k in range(K - 1))


def test_deferred_certification_certifies_the_answer(workcell, panda_roadmap):
    """Candidates are kept on their samples; the plan returned is certified step by
    step by an evaluator that saw none of it, and it is as short as with a
    certificate per kept cut."""
    plan, _ = solve("cbls", workcell.problem, panda_roadmap, certified=True)
    results = {}
    for defer in (True, False):
        ev = Evaluator(workcell.world, certified=True)
        results[defer] = shortcut(plan.paths, ev, seed=3, settings=ShortcutSettings(defer=defer))
        assert_good_shortcut(workcell.problem, plan.paths, results[defer], ev.resolution)
        assert results[defer].shortcuts > 0
        assert _all_certified(workcell.world, results[defer].paths)
    assert results[True].cost <= 1.02 * results[False].cost


def test_refuted_certification_is_remembered(workcell, panda_roadmap):
    """A plan whose motions have no certificate is refuted by ``certify`` and the
    evaluator refuses those motions from then on, screened or not; the input
    needs no certificate, and a checkpoint backs off to it."""
    plan, ev = solve("cbls", workcell.problem, panda_roadmap, certified=True)
    sc = _shortcutter(plan.paths, ev)
    assert sc.defer and sc.certify() == "ok"
    # every arm straight from start to goal in one step: in this work cell that collides
    straight = [np.stack([p[0], p[-1]]) for p in plan.paths]
    assert dense_contacts(workcell.world, straight, ev.resolution, factor=4)
    sc._set_plan(straight)
    assert sc.certify() == "refuted" and sc.refuted == 1
    with ev.screening():
        assert not sc._valid(straight, 0, 1)
    assert not sc._valid(straight, 0, 1)
    # a checkpoint backs off to the latest plan kept before it that certifies: here the input
    sc._set_plan(straight)
    assert sc.checkpoint()
    assert sc.refuted == 2 and sc.history == []
    for p, q in zip(sc.paths, plan.paths):
        np.testing.assert_array_equal(p, q)
