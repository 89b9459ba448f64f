"""Test helpers written independently of the planners' own checks.

The independent collision checker lives in :mod:`lazymapf.validate` (one
combined Pinocchio model of all placed arms plus the static obstacles, every
pair listed explicitly, plain computeCollisions: no broadphase, no
evaluator). Plans are re-checked with it at a quarter of the planner's
resolution.
"""

from __future__ import annotations

import numpy as np
import pytest

from lazymapf.metric import path_length
from lazymapf.problem import Problem
from lazymapf.validate import Contact, PairwiseChecker, dense_contacts, segment_fractions
from lazymapf.world import World

__all__ = ["Contact", "PairwiseChecker", "assert_dense_valid", "assert_plan_shape",
           "dense_contacts"]


def assert_dense_valid(world: World, plan, resolution: float) -> int:
    """Every configuration on every segment, sampled at resolution/4, is free. Returns #checks."""
    contacts = dense_contacts(world, plan.paths, resolution, factor=4)
    assert not contacts, (f"{len(contacts)} contact samples; first: segment {contacts[0].step} "
                          f"at t={contacts[0].fraction:.4f} between {contacts[0].pair}")
    composite = np.concatenate(plan.paths, axis=1)
    return sum(len(segment_fractions(composite[k], composite[k + 1], resolution / 4))
               for k in range(len(composite) - 1))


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
