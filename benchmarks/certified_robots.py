"""Certified against sampled motion checks, per robot, in one run.

For each robot: one tabletop (``lazymapf.scenegen.tabletop_obstacles``, 8
boxes), 60 random motions from valid configurations, each as long (L1) as a
typical edge of that robot's default roadmap (half its connection radius).
Both checks answer every motion twice, alternating which goes first; the
table gives milliseconds per motion, their ratio, and how many motions each
calls free (certified never calls free what sampling calls colliding).

    .venv/bin/python benchmarks/certified_robots.py [--robots panda,ur5] [--motions 60]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from lazymapf.evaluator import Evaluator
from lazymapf.roadmap.params import DEFAULT_N, RoadmapParams
from lazymapf.scenegen import tabletop_obstacles
from lazymapf.world import World, make_obstacle, se3
from robots import load_robot


def motions(robot, ev: Evaluator, rng: np.random.Generator, count: int, length: float):
    out = []
    while len(out) < count:
        q0 = robot.sample_uniform(rng)
        if not ev.config_valid(0, q0):
            continue
        d = rng.normal(size=robot.dof)
        q1 = np.clip(q0 + d * length / np.abs(d).sum(), robot.lower, robot.upper)
        out.append((q0, q1))
    return out


def measure(name: str, count: int, seed: int = 0) -> dict:
    robot = load_robot(name)
    rng = np.random.default_rng(seed)
    obstacles = [make_obstacle(o["type"], se3(o["position"], o["rpy"]), size=o["size"])
                 for o in tabletop_obstacles(rng, 8)]
    world = World([(robot, se3([0.0, 0.0, 0.0]))], obstacles)
    evs = {c: Evaluator(world, certified=c, cache=False) for c in (False, True)}
    length = 0.5 * RoadmapParams.for_robot(robot, DEFAULT_N).radius
    batch = motions(robot, evs[False], rng, count, length)
    seconds = {False: 0.0, True: 0.0}
    free = {}
    for rep in range(2):
        for c in ((False, True) if rep == 0 else (True, False)):
            t = time.perf_counter()
            free[c] = [evs[c].motion_valid(0, a, b) for a, b in batch]
            seconds[c] += time.perf_counter() - t
    assert not any(f and not s for f, s in zip(free[True], free[False]))
    ms = {c: 1e3 * seconds[c] / (2 * count) for c in seconds}
    return {"robot": name, "length": length, "sampled_ms": ms[False], "certified_ms": ms[True],
            "ratio": ms[True] / ms[False], "free_sampled": sum(free[False]),
            "free_certified": sum(free[True]), "motions": count}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="panda,ur5,xarm7,iiwa14")
    ap.add_argument("--motions", type=int, default=60)
    args = ap.parse_args()
    print("| robot | motion L1 | sampled ms | certified ms | certified/sampled | free (sampled / certified) |")
    print("|---|---|---|---|---|---|")
    for name in args.robots.split(","):
        r = measure(name, args.motions)
        print(f"| {r['robot']} | {r['length']:.2f} | {r['sampled_ms']:.2f} | {r['certified_ms']:.2f} | "
              f"{r['ratio']:.2f}x | {r['free_sampled']} / {r['free_certified']} of {r['motions']} |",
              flush=True)


if __name__ == "__main__":
    main()
