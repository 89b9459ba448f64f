"""Every robot the docs list loads from a scene file and is planned, correctly.

Each name of :func:`robots.known_robots` (the list the scene-file docs give)
goes through the user's path: a TOML scene with two arms of that robot, the
``lazymapf plan`` command with its defaults (CBLS, certified checks) on a small
roadmap, and the JSON it writes, re-checked by the independent dense checker.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from lazymapf.cli import main
from lazymapf.evaluator import Evaluator
from lazymapf.roadmap import RoadmapParams, get_roadmap
from lazymapf.scene import load_scene
from lazymapf.validate import dense_contacts
from lazymapf.world import World, se3
from robots import known_robots, load_robot

N = 120  # vertices: small, but enough for a connected component to plan in


def _query(robot, rm) -> tuple[np.ndarray, np.ndarray]:
    """A start and a goal a few roadmap edges apart that the default (certified) checks
    accept: the test is about loading and planning every robot, so the query is one
    that has a solution on this small roadmap (UR3/UR10 forearm hulls, for one, cover
    the wrist in ~30 % of their configurations, and certified checks use the hulls)."""
    ev = Evaluator(World([(robot, se3([0.0, 0.0, 0.0]))]), certified=True)
    for s in range(rm.num_vertices):
        if not ev.config_valid(0, rm.vertices[s]):
            continue
        depth, frontier = {s: 0}, [s]
        while frontier and max(depth.values()) < 6:
            nxt = []
            for u in frontier:
                for v in rm.neighbors(u)[0].tolist():
                    if v not in depth and ev.motion_valid(0, rm.vertices[u], rm.vertices[v]):
                        depth[v] = depth[u] + 1
                        nxt.append(v)
            frontier = nxt
        goal = max(depth, key=depth.get)
        if depth[goal] >= 3:
            return rm.vertices[s], rm.vertices[goal]
    raise AssertionError(f"no certified-connected query on the {robot.name} roadmap")


def _toml_list(q) -> str:
    return "[" + ", ".join(repr(float(x)) for x in q) + "]"


@pytest.mark.parametrize("name", known_robots())
def test_every_listed_robot_is_planned_from_a_scene_file(name, tmp_path, monkeypatch):
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    robot = load_robot(name)
    rm = get_roadmap(robot, RoadmapParams.for_robot(robot, n=N), progress=False)
    start, goal = _query(robot, rm)
    # Two arms of the robot, 3 m apart and facing each other: every arm of a scene is
    # placed under its own name prefix, which is where duplicate frame names used to fail.
    arms = "".join(
        f'[[arms]]\nrobot = "{name}"\nbase = [{x}, 0.0, 0.0]\nbase_rpy = [0.0, 0.0, {yaw}]\n'
        f"start = {_toml_list(start)}\ngoal = {_toml_list(goal)}\n\n"
        for x, yaw in ((0.0, 0.0), (3.0, np.pi)))
    scene_path = tmp_path / "scene.toml"
    scene_path.write_text(arms + f"[roadmap]\nn = {N}\n")
    out = tmp_path / "plan.json"
    # A generous limit: the test is about loading and planning every robot, and a UR10's
    # certified edges (meshes' own distances where its hulls touch) are slow on a busy machine.
    assert main(["plan", str(scene_path), "--json", str(out), "-q", "--time-limit", "120"]) == 0
    result = json.loads(out.read_text())
    assert result["status"] == "solved" and [a["robot"] for a in result["arms"]] == [name] * 2
    paths = [np.array(a["path"]) for a in result["arms"]]
    assert all(p.shape[1] == robot.dof for p in paths)
    np.testing.assert_allclose(paths[0][0], start)
    np.testing.assert_allclose(paths[0][-1], goal)
    scene = load_scene(scene_path)
    assert not dense_contacts(scene.world, paths, 0.05, factor=4)


def test_ur3_is_a_ur3():
    """example-robot-data 5.0 maps the name "ur3" to its UR5 model; ours is the UR3."""
    ur3, ur5 = load_robot("ur3"), load_robot("ur5")
    assert Path(ur3.urdf_path).name == "ur3_robot.urdf"
    assert ur3.identity != ur5.identity
    # The UR3 reaches about 0.5 m, the UR5 about 0.85 m: compare the wrist-3 link at zero.
    def reach(robot):
        import pinocchio as pin

        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, np.zeros(robot.dof))
        return np.linalg.norm(data.oMf[robot.model.getFrameId("wrist_3_link")].translation)
    assert reach(ur3) < 0.6 < reach(ur5)


def test_duplicate_frame_names_are_made_unique():
    """z1's URDF names a fixed joint and a link alike; the link keeps its name."""
    import pinocchio as pin

    z1 = load_robot("z1")
    names = [f.name for f in z1.model.frames]
    assert len(names) == len(set(names))
    assert z1.model.frames[z1.model.getFrameId("gripperStator")].type == pin.FrameType.BODY
