"""Write the hard cluttered scenes shipped in benchmarks/scenes/hard-*.

Where a roadmap built without obstacles most often fails to connect a query:
a shelf of narrow cubbies (four boards 0.23 m apart, dividers between the
arms) in front of the arms plus 12-14 random boxes between and above them, so
that many starts and goals sit in pockets. One arm (Panda, UR5, xArm7) and
three arms (Panda + UR5 + xArm7) on a line facing the shelf; five arms
(Panda, UR5, xArm7, Panda, UR5) in a ring work cell among 12 boxes. No ``[roadmap]`` or ``[planner]`` table: the scenes
run with the library's defaults. ``benchmarks/completion.py`` runs them.
Deterministic: rerunning rewrites the same files.

Queries whose answer is "no path at all" are screened out (:func:`swept_wall`):
the UR5's joints span +-2 pi, so a uniform start and goal often put its
shoulder on two sides of the angles at which the upper arm points into the
floor, which no continuous motion in joint space can cross (every planner
runs out of time on such a query; the first version of these sets had 13 of
them among 16 UR5 queries). The Panda and xArm7 sets pass the screen as drawn.

    .venv/bin/python benchmarks/make_hard_scenes.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lazymapf.evaluator import Evaluator
from lazymapf.scene import Scene, SceneError, parse_scene
from lazymapf.scenegen import (sample_queries, shelf_obstacles, workcell_bases, workcell_obstacles,
                               write_scenes)

HERE = Path(__file__).parent
LEVELS = (0.2, 0.43, 0.66, 0.89)
SETS = [  # name, robots, random boxes, queries, seed
    ("hard-1xpanda", ["panda"], 12, 8, 501),
    ("hard-1xur5", ["ur5"], 12, 6, 502),
    ("hard-1xxarm7", ["xarm7"], 12, 6, 503),
    ("hard-3xmixed", ["panda", "ur5", "xarm7"], 14, 6, 504),
    ("hard-5xmixed", ["panda", "ur5", "xarm7", "panda", "ur5"], 12, 4, 505),  # ring work cell
]


def hard_obstacles(rng: np.random.Generator, bases, boxes: int) -> list[dict]:
    """A cubby shelf on the +y side and ``boxes`` random boxes (workcell rules: clear of the bases)."""
    shelf = shelf_obstacles(bases, depth=0.35, levels=LEVELS)
    # workcell_obstacles' first entry is its own floor; the shelf brings one.
    return shelf + workcell_obstacles(rng, bases, boxes)[1:]


def swept_wall(scene: Scene, step: float = 0.05, completions: int = 64, run: float = 0.3,
               seed: int = 0) -> tuple[int, str] | None:
    """A joint value every path of some arm must pass and no configuration there seems free.

    For each arm and joint j, values t between the start's and the goal's
    q_j (``step`` apart; a path in joint space takes every one of them) are
    tried with ``completions`` random values of the other joints. A run of at
    least ``run`` rad of t where every one collides (with itself or the
    obstacles) is a wall: returns the arm and a description (e.g. "arm 1
    joint 2 at 0.10..0.40"). A screen for benchmark data, not a proof; it errs
    towards keeping a query.
    """
    ev = Evaluator(scene.world, cache=False)
    rng = np.random.default_rng(seed)
    for i, arm in enumerate(scene.world.arms):
        r = arm.robot
        s, g = scene.problem.starts[i], scene.problem.goals[i]
        for j in range(r.dof):
            lo, hi = sorted((float(s[j]), float(g[j])))
            wall: list[float] = []
            for t in np.arange(lo + step, hi, step):
                qs = r.sample_uniform(rng, completions)
                qs[:, j] = t
                if any(ev.config_valid(i, q) for q in qs):
                    wall = []
                    continue
                wall.append(float(t))
                if wall[-1] - wall[0] >= run:
                    return i, f"arm {i + 1} joint {j + 1} at {wall[0]:.2f}..{wall[-1]:.2f}"
    return None


def screened(robots, bases, obstacles, rng, queries: int, yaws) -> list[Scene]:
    """``queries`` scenes of :func:`sample_queries` without a :func:`swept_wall`: the
    start and goal of an arm with a wall are drawn again from ``rng`` (the other
    arms keep theirs) until the scene is valid and has none."""
    scenes = sample_queries(robots, bases, obstacles, rng, queries, yaws=yaws)
    kept = []
    for sc in scenes:
        found = swept_wall(sc)
        while found is not None:
            i = found[0]
            starts = [q.copy() for q in sc.problem.starts]
            goals = [q.copy() for q in sc.problem.goals]
            robot = sc.world.arms[i].robot
            starts[i], goals[i] = robot.sample_uniform(rng), robot.sample_uniform(rng)
            arms = [{"robot": name, "base": list(map(float, base)), "base_rpy": [0.0, 0.0, float(yaw)],
                     "start": q0.tolist(), "goal": q1.tolist()}
                    for name, base, yaw, q0, q1 in zip(robots, bases, yaws, starts, goals)]
            try:
                candidate = parse_scene({"arms": arms, "obstacles": obstacles})
            except SceneError:
                continue
            sc, found = candidate, swept_wall(candidate)
        kept.append(sc)
    return kept


def main(argv: list[str] | None = None) -> None:
    import argparse
    argparse.ArgumentParser(description="Rewrite the shipped hard-* scene sets under "
                            "benchmarks/scenes (deterministic: the same files).").parse_args(argv)
    for name, robots, boxes, queries, seed in SETS:
        rng = np.random.default_rng(seed)
        if len(robots) <= 3:
            bases = workcell_bases(len(robots), spacing=0.7, layout="line")
            obstacles = hard_obstacles(rng, bases, boxes)
            yaws = [np.pi / 2] * len(robots)
        else:
            # Five arms at one shelf leave almost no jointly free start-goal pairs: a ring
            # of arms facing outwards among the boxes instead.
            bases = workcell_bases(len(robots), spacing=0.7, layout="ring")
            obstacles = workcell_obstacles(rng, bases, boxes)
            yaws = [float(np.arctan2(b[1], b[0])) for b in bases]
        scenes = screened(robots, bases, obstacles, rng, queries, yaws)
        where = "at a cubby shelf" if len(robots) <= 3 else "in a ring work cell"
        header = (f"{name}: {' + '.join(robots)} {where} among {boxes} random boxes, one of "
                  f"{queries} queries; written by benchmarks/make_hard_scenes.py.")
        paths = write_scenes(scenes, HERE / "scenes" / name, "scene", header=header)
        print(f"{name}: {len(paths)} scenes, {len(obstacles)} obstacles")


if __name__ == "__main__":
    main()
