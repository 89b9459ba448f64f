"""Test helpers written independently of the planners' own checks.

An independent collision checker: one combined Pinocchio model of all placed
arms plus the obstacles, every pair listed explicitly, checked with plain
computeCollisions (no broadphase, no evaluator). Plans are re-checked with it
at a quarter of the planner's resolution.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from lazymapf.metric import path_length
from lazymapf.problem import Problem
from lazymapf.world import World


class PairwiseChecker:
    """Composite collision check of every arm, obstacle and arm pair, pair by pair."""

    def __init__(self, world: World):
        model, geom = pin.Model(), pin.GeometryModel()
        for arm in world.arms:
            model, geom = pin.appendModel(model, arm.model, geom, arm.collision, 0, pin.SE3.Identity())
        obstacle_names = []
        for k, ob in enumerate(world.obstacles):
            name = f"independent_obstacle{k}"
            geom.addGeometryObject(pin.GeometryObject(name, 0, 0, ob.placement, ob.shape))
            obstacle_names.append(name)
        ids = {g.name: i for i, g in enumerate(geom.geometryObjects)}
        pairs = set()
        for arm in world.arms:
            pairs |= {(ids[a], ids[b]) for a, b in arm.self_pairs}
            for g in arm.collision.geometryObjects:
                if g.parentJoint == 0:  # fixed to the world: it cannot move into anything
                    continue
                pairs |= {(ids[g.name], ids[o]) for o in obstacle_names}
        arms = world.arms
        for i in range(len(arms)):
            for k in range(i + 1, len(arms)):
                for ga in arms[i].collision.geometryObjects:
                    for gb in arms[k].collision.geometryObjects:
                        pairs.add((ids[ga.name], ids[gb.name]))
        for a, b in sorted(pairs):
            geom.addCollisionPair(pin.CollisionPair(a, b))
        self.model, self.geom = model, geom
        self.data, self.gdata = model.createData(), geom.createData()
        self.num_pairs = len(pairs)

    def free(self, q: np.ndarray) -> bool:
        return not pin.computeCollisions(self.model, self.data, self.geom, self.gdata,
                                         np.asarray(q, float), True)


def assert_dense_valid(world: World, plan, resolution: float) -> int:
    """Every configuration on every segment, sampled at resolution/4, is free. Returns #checks."""
    checker = PairwiseChecker(world)
    composite = np.concatenate(plan.paths, axis=1)
    step = resolution / 4.0
    n_checked = 0
    for k in range(len(composite) - 1):
        a, b = composite[k], composite[k + 1]
        n = max(1, math.ceil(np.abs(b - a).max() / step))
        for t in np.linspace(0.0, 1.0, n + 1):
            q = a + t * (b - a)
            n_checked += 1
            assert checker.free(q), f"segment {k} collides at t={t:.4f}"
    return n_checked


def assert_plan_shape(problem: Problem, plan) -> None:
    assert plan.solved, plan.status
    k = len(plan.paths[0])
    assert k >= 2
    for i, p in enumerate(plan.paths):
        assert p.shape == (k, problem.world.arms[i].dof)
        np.testing.assert_array_equal(p[0], problem.starts[i])
        np.testing.assert_array_equal(p[-1], problem.goals[i])
        robot = problem.world.arms[i].robot
        assert np.all(p >= robot.lower - 1e-9) and np.all(p <= robot.upper + 1e-9)
    assert plan.cost == pytest.approx(sum(path_length(p) for p in plan.paths))
