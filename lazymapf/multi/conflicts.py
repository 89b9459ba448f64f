"""Arm-arm conflicts between single-arm paths (paper Section VI).

Paths are padded by waiting at their goals; at every time step and for
every pair of arms, the two motions of that step are checked against each
other on one common grid. A wait is a motion like any other, so a vertex
conflict is the special case of two waits.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..evaluator import Evaluator


@dataclass(frozen=True)
class Conflict:
    """Arms ``i`` and ``k`` collide while taking their step ``t`` -> ``t + 1``."""

    t: int
    i: int
    k: int


def padded(vertices: list[int], length: int) -> list[int]:
    """A vertex sequence padded by waiting at its last vertex."""
    return list(vertices) + [vertices[-1]] * (length - len(vertices))


def padded_configs(configs: np.ndarray, length: int) -> np.ndarray:
    if len(configs) >= length:
        return configs
    return np.vstack([configs, np.repeat(configs[-1:], length - len(configs), axis=0)])


def horizon(paths: list[np.ndarray]) -> int:
    """Number of waypoints once every path is padded to the longest."""
    return max(len(p) for p in paths)


def step_conflicts(evaluator: Evaluator, paths: list[np.ndarray], t: int) -> list[Conflict]:
    """All pairs of arms that collide during step t (t -> t+1; the last step is a wait)."""
    out = []
    for i, k in combinations(range(len(paths)), 2):
        pi, pk = paths[i], paths[k]
        a0, a1 = pi[min(t, len(pi) - 1)], pi[min(t + 1, len(pi) - 1)]
        b0, b1 = pk[min(t, len(pk) - 1)], pk[min(t + 1, len(pk) - 1)]
        if not evaluator.arms_apart(i, a0, a1, k, b0, b1):
            out.append(Conflict(t, i, k))
    return out


def first_conflict(evaluator: Evaluator, paths: list[np.ndarray]) -> Conflict | None:
    """The earliest conflict in time (pairs in index order within a step), or None."""
    steps = horizon(paths)
    for t in range(max(steps - 1, 1)):
        found = step_conflicts(evaluator, paths, t)
        if found:
            return found[0]
    return None


def all_conflicts(evaluator: Evaluator, paths: list[np.ndarray]) -> list[Conflict]:
    """Every conflicting (step, pair), earliest first."""
    out: list[Conflict] = []
    for t in range(max(horizon(paths) - 1, 1)):
        out.extend(step_conflicts(evaluator, paths, t))
    return out
