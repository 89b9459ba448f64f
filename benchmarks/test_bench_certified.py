"""Certified vs plain (sampled at 0.05 rad) motion checks: microseconds per edge.

Roadmap-like edges (L1 length ~2.5) for one arm among 8 random boxes, and
arm-arm checks for two facing arms. The plain check runs on the URDF collision
geometry; the certified one on its conservative model (Panda: convex hulls of
the meshes; iiwa14: its cylinders and spheres).

Run: ``.venv/bin/python -m pytest benchmarks/test_bench_certified.py --benchmark-enable``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.scenegen import random_boxes
from lazymapf.world import World, se3
from robots import load_robot

ROBOTS = ["panda", "iiwa14"]
MODES = ["plain", "certified"]


def _edges(robot, rng, n=512, l1=2.5):
    qs = robot.sample_uniform(rng, n)
    steps = rng.normal(size=qs.shape)
    steps *= l1 / np.abs(steps).sum(axis=1, keepdims=True)
    return qs, np.clip(qs + steps, robot.lower, robot.upper)


def _record(benchmark, ev, results):
    c = ev.counters
    benchmark.extra_info["configs_per_edge"] = c.config_checks / max(c.edge_evaluations + c.pair_checks, 1)
    benchmark.extra_info["free_fraction"] = float(np.mean(results)) if results else None


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", ROBOTS)
def test_edge_check(benchmark, name, mode):
    robot = load_robot(name)
    rng = np.random.default_rng(0)
    world = World([(robot, se3([0.0, 0.0, 0.0]))], random_boxes(rng, 8))
    ev = Evaluator(world, cache=False, certified=mode == "certified")
    cycle = itertools.cycle(zip(*_edges(robot, np.random.default_rng(1))))
    results = []

    def check():
        q0, q1 = next(cycle)
        results.append(ev.motion_valid(0, q0, q1))
    benchmark(check)
    _record(benchmark, ev, results)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", ROBOTS)
def test_arm_arm_check(benchmark, name, mode):
    robot = load_robot(name)
    world = World([(robot, se3([0.0, 0.0, 0.0])), (robot, se3([0.9, 0.0, 0.0], [0, 0, np.pi]))])
    ev = Evaluator(world, cache=False, certified=mode == "certified")
    rng = np.random.default_rng(2)
    a0, a1 = _edges(robot, rng)
    b0, b1 = _edges(robot, rng)
    cycle = itertools.cycle(zip(a0, a1, b0, b1))
    results = []

    def check():
        qa0, qa1, qb0, qb1 = next(cycle)
        results.append(ev.arms_apart(0, qa0, qa1, 1, qb0, qb1))
    benchmark(check)
    _record(benchmark, ev, results)
