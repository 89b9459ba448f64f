"""Shared fixtures: small worlds on real robots."""

from __future__ import annotations

import numpy as np
import pytest

from lazymapf.world import World, make_obstacle, se3
from robots import load_robot


def random_boxes(rng: np.random.Generator, count: int, low=(-0.7, -0.7, 0.0), high=(0.7, 0.7, 0.9)):
    """Boxes scattered around an arm at the origin (sizes 5-25 cm)."""
    return [make_obstacle("box", se3(rng.uniform(low, high), rng.uniform(-np.pi, np.pi, 3)),
                          size=rng.uniform(0.05, 0.25, 3)) for _ in range(count)]


@pytest.fixture(scope="session")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="session")
def two_panda_world(panda):
    return World([(panda, se3([0.0, 0.0, 0.0])), (panda, se3([0.75, 0.0, 0.0], [0, 0, np.pi]))],
                 [make_obstacle("box", se3([0.375, 0.4, 0.3]), size=[0.1, 0.1, 0.6])])
