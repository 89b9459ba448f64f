"""A planning problem and the interface every planner implements."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .evaluator import Evaluator
from .result import Plan
from .world import World


@dataclass
class Problem:
    """Start and goal configurations for every arm of a world."""

    world: World
    starts: list[np.ndarray]
    goals: list[np.ndarray]

    @property
    def num_arms(self) -> int:
        return self.world.num_arms


@dataclass
class PlannerSettings:
    """What every planner is told. ``options`` holds planner-specific switches."""

    eps: float = 1.0
    time_limit: float = 15.0
    seed: int = 0
    max_ct_nodes: int | None = None
    options: dict = field(default_factory=dict)


@runtime_checkable
class Planner(Protocol):
    """Plans a Problem with the shared evaluator; ``Plan.time_s`` is query time only."""

    name: str

    def plan(self, problem: Problem, evaluator: Evaluator, settings: PlannerSettings) -> Plan: ...
