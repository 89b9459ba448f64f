"""Walls: a joint value every path crosses, where a link always meets an obstacle.

On a real UR5 standing on a floor: its shoulder lift spans +-2 pi, and at the
values where the upper arm points into the floor no configuration is free,
so a start and a goal on either side of them have no path. The proof must
be right (every configuration at the wall collides under the evaluator) and
the planner must answer ``no_solution`` at once, naming it.
"""

from __future__ import annotations

import numpy as np
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.walls import find_wall
from lazymapf.world import World, make_obstacle, se3
from robots import load_robot

UP = np.array([0.0, -1.2, 1.0, -1.4, -1.57, 0.0])  # upper arm above the shoulder


@pytest.fixture(scope="module")
def floor_world():
    floor = make_obstacle("box", se3([0.0, 0.0, -0.025]), size=[3.0, 3.0, 0.05])
    return World([(load_robot("ur5"), se3([0.0, 0.0, 0.0]))], [floor])


def test_a_wall_between_two_turns_of_the_shoulder(floor_world):
    ev = Evaluator(floor_world, certified=False, cache=False)
    start, goal = UP.copy(), UP.copy()
    goal[1] += 2 * np.pi  # the same pose, the shoulder a whole turn on
    assert ev.config_valid(0, start) and ev.config_valid(0, goal)
    wall = find_wall(floor_world, 0, start, goal)
    assert wall is not None and wall.joint == 1 and start[1] < wall.value < goal[1]
    assert "upper_arm" in wall.link
    # The proof holds: every configuration sampled at the wall collides.
    rng = np.random.default_rng(0)
    robot = floor_world.arms[0].robot
    for _ in range(300):
        q = robot.sample_uniform(rng)
        q[1] = wall.value
        assert not ev.config_valid(0, q)


def test_a_wall_names_every_obstacle_it_rests_on():
    """Pointing at a box the upper arm is deeper in the box than in the floor: the proof
    uses both, and the message names both (it once named whichever came first)."""
    floor = make_obstacle("box", se3([0.0, 0.0, -0.025]), size=[3.0, 3.0, 0.05])
    box = make_obstacle("box", se3([0.45, 0.0, 0.25]), size=[0.3, 0.3, 0.5])
    world = World([(load_robot("ur5"), se3([0.0, 0.0, 0.0]))], [floor, box])
    goal = UP.copy()
    goal[1] += 2 * np.pi
    wall = find_wall(world, 0, UP, goal)
    assert wall is not None and wall.joint_name == "shoulder_lift_joint"
    assert wall.obstacle == "[[obstacles]] #1 (box) or [[obstacles]] #2 (box)", wall.obstacle


def test_no_wall_where_a_path_exists(floor_world):
    goal = UP.copy()
    goal[0] += 3.0  # a turn of the base joint only
    goal[3] -= 1.0
    assert find_wall(floor_world, 0, UP, goal) is None


def test_the_planner_answers_no_solution_at_once(floor_world, tmp_path, monkeypatch):
    import lazymapf

    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    goal = UP.copy()
    goal[1] += 2 * np.pi
    scene = tmp_path / "wall.toml"
    scene.write_text(
        '[[arms]]\nrobot = "ur5"\nbase = [0.0, 0.0, 0.0]\n'
        f"start = {UP.tolist()}\ngoal = {goal.tolist()}\n\n"
        '[[obstacles]]\ntype = "box"\nsize = [3.0, 3.0, 0.05]\nposition = [0.0, 0.0, -0.025]\n\n'
        "[roadmap]\nn = 200\n[planner]\nname = \"leastar\"\n", encoding="utf-8")
    plan = lazymapf.plan(scene, time_limit=60)
    # no_solution, not timeout: the proof decided, not the clock.
    assert plan.status.value == "no_solution"
    reason = plan.to_json(["ur5"])["reason"]
    assert "joint 2" in reason and "upper_arm" in reason
    # Named as the scene file has them: the joint by its URDF name, the floor by its table.
    assert "shoulder_lift_joint" in reason and "[[obstacles]] #1 (box)" in reason, reason


def test_rrtconnect_pauses_for_the_wall_test(floor_world):
    """After a suspected failure the fallback's RRT-Connect runs ``wall_after`` motion
    checks, then the wall test (a proof: no_solution with the wall named), and its
    trees grow on only without one; after a proved failure the test comes first."""
    from lazymapf.completion import Completion, solve_root
    from lazymapf.roadmap import QueryGraph, RoadmapParams, build_roadmap
    from lazymapf.search import leastar

    robot = floor_world.arms[0].robot
    roadmap = build_roadmap(robot, RoadmapParams.for_robot(robot, n=150))
    goal = UP.copy()
    goal[1] += 2 * np.pi
    proved = solve_root(QueryGraph(roadmap, [UP, goal]), Evaluator(floor_world), 0, leastar,
                        deadline=float("inf"), completion=Completion(suspect_after=None))
    assert proved.result.status.value == "no_solution" and "upper_arm" in proved.reason
    assert "rrt" not in proved.fallback
    for after in (0, 40):  # a budget of one vertex: suspected
        out = solve_root(QueryGraph(roadmap, [UP, goal]), Evaluator(floor_world), 0, leastar,
                         deadline=float("inf"), completion=Completion(suspect_after=1, wall_after=after))
        assert out.result.status.value == "no_solution"
        assert "joint 2" in out.reason and "upper_arm" in out.reason
        assert out.fallback["rrt"]["paused_after"] == after == out.fallback["rrt"]["motion_checks"]


def test_no_wall_test_when_rrtconnect_finds_the_path_first(floor_world, monkeypatch):
    from lazymapf import walls
    from lazymapf.completion import Completion, solve_root
    from lazymapf.roadmap import QueryGraph, RoadmapParams, build_roadmap
    from lazymapf.search import leastar

    calls = []
    monkeypatch.setattr(walls, "find_wall", lambda *a, **k: calls.append(a) or None)
    robot = floor_world.arms[0].robot
    roadmap = build_roadmap(robot, RoadmapParams.for_robot(robot, n=150))
    goal = UP + np.array([3.0, 0.0, 0.0, -1.0, 5.0, 5.0])  # beyond one edge of the radius
    assert np.abs(goal - UP).sum() > roadmap.radius
    # A budget of one vertex: the fallback runs whatever the roadmap offers.
    for after, tests in ((10_000, 0), (0, 1)):
        out = solve_root(QueryGraph(roadmap, [UP, goal]), Evaluator(floor_world), 0, leastar,
                         deadline=float("inf"),
                         completion=Completion(suspect_after=1, wall_after=after))
        assert out.result.solved and out.fallback["method"] == "rrtconnect"
        assert len(calls) == tests
