"""The contract between single-arm searches and their callers.

A search sees a graph through :class:`SearchGraph` and learns whether a motion
is collision free only through an :data:`EdgeValid` callback. Counting and
caching real evaluations is the caller's job (its evaluator); the helpers here
only keep one run from asking the same question twice.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

EdgeValid = Callable[[int, int], bool]
"""``valid(u, v)``: is the straight motion from vertex u to vertex v valid?"""


class SearchGraph(Protocol):
    """What the searches need from a graph (``QueryGraph`` satisfies it)."""

    @property
    def num_vertices(self) -> int: ...

    @property
    def start(self) -> int: ...

    @property
    def goal(self) -> int: ...

    def neighbors(self, v: int) -> tuple[np.ndarray, np.ndarray]:
        """Neighbour ids and the L1 lengths of the edges to them."""
        ...

    def neighbor_lists(self, v: int) -> tuple[list[int], list[float]]:
        """:meth:`neighbors` as Python lists (the searches' inner loops iterate them)."""
        ...

    def heuristic(self, goal: int, eps: float = 1.0) -> Sequence[float]:
        """``eps`` times a consistent lower bound on every vertex's way to ``goal``
        (indexed by vertex)."""
        ...

    def config(self, v: int) -> np.ndarray: ...


class EdgeMemo:
    """Per-run memo of ``valid`` so a search never asks about a motion twice.

    Keyed by the unordered pair: a straight motion is valid in both directions
    or in neither, and asking the reverse would be a second real check for an
    evaluator that does not cache.
    """

    __slots__ = ("_valid", "known")

    def __init__(self, valid: EdgeValid):
        self._valid = valid
        self.known: dict[tuple[int, int], bool] = {}

    def __call__(self, u: int, v: int) -> bool:
        key = (u, v) if u < v else (v, u)
        ok = self.known.get(key)
        if ok is None:
            ok = self.known[key] = bool(self._valid(u, v))
        return ok


class OutOfTime(Exception):
    """The planning deadline passed in the middle of an edge check sequence or a conflict check."""


def valid_until(deadline: float | None, valid: EdgeValid) -> EdgeValid:
    """``valid`` that raises :class:`OutOfTime` once ``deadline`` (perf_counter) has passed.

    The clock is read before every real question, so a search overshoots its
    limit by at most one motion check, however many edges one expansion
    evaluates (A* checks every neighbour of a vertex; a certified or fine check
    of 30 neighbours can take longer than a short time limit).
    """
    if deadline is None:
        return valid

    def checked(u: int, v: int) -> bool:
        if time.perf_counter() > deadline:
            raise OutOfTime
        return valid(u, v)
    return checked


class Deadline:
    """Cheap periodic wall-clock check: reads the clock once every 64 ticks.

    The first tick always reads it, so a deadline already in the past is
    noticed even by a search that would finish in a few iterations.
    """

    __slots__ = ("_at", "_n")

    def __init__(self, at: float | None):
        self._at = at
        self._n = 0

    def expired(self) -> bool:
        if self._at is None:
            return False
        n = self._n
        self._n = n + 1
        return (n & 63) == 0 and time.perf_counter() > self._at
