"""The (vertex, time) state space that A* and LEA* search, with CBS constraints.

A state is encoded as one int ``t * n + v`` (n = number of graph vertices).
Time collapses at the horizon ``H = T + 1`` where T is the latest constraint
time: past T no constraint can bite, so (v, t > T) is the same state as (v, H)
and waiting there is pointless. Without constraints H = 0, every state is its
vertex id and the space-time search *is* the plain search, at the cost of a
few integer operations per generated successor.

Constraints are triples ``(u, v, t)``: the arm may not move from u to v during
step t (t -> t+1); ``(v, v, t)`` forbids waiting at v during step t. Arriving
at the goal at time t ends the arm's plan (it waits there forever after), so
that arrival is accepted only if no goal-wait constraint has time >= t.

A* (:mod:`.astar`) and LEA* (:mod:`.leastar`) take ``constraints=`` and run on
this model; this module holds the model and the space-time entry points.
"""

from __future__ import annotations

from collections.abc import Collection

from ..result import SearchResult
from .protocol import EdgeValid, SearchGraph

Constraint = tuple[int, int, int]
Constraints = Collection[Constraint]


class SpaceTime:
    """State encoding, successor rules and goal test for one constrained query."""

    __slots__ = ("n", "goal", "horizon", "goal_from", "cons")

    def __init__(self, num_vertices: int, goal: int, constraints: Constraints | None = None):
        cons = frozenset(constraints) if constraints else frozenset()
        self.n = num_vertices
        self.goal = goal
        self.cons = cons
        self.horizon = max((c[2] for c in cons), default=-1) + 1
        # Earliest arrival time at the goal after which the arm may wait forever.
        self.goal_from = max((t for u, v, t in cons if u == v == goal), default=-1) + 1

    def state(self, v: int, t: int) -> int:
        return min(t, self.horizon) * self.n + v

    def accepts(self, state: int) -> bool:
        """Is ``state`` an acceptable end of the plan (goal, late enough)?"""
        return state % self.n == self.goal and state // self.n >= self.goal_from

    def successors(self, state: int, ids: list[int], lens: list[float]
                   ) -> tuple[int, int, list[tuple[int, int, float]]]:
        """Allowed moves out of ``state`` as (target vertex, target state, length).

        ``ids``/``lens`` are the vertex's graph neighbours. A wait, if allowed
        and useful (before the horizon), comes last with target = the vertex
        itself and length 0. Returns also the state's vertex and time.
        """
        n = self.n
        t, v = divmod(state, n)
        H = self.horizon
        if H == 0:
            # Plain search: states are vertices, nothing constrained.
            return v, 0, list(zip(ids, ids, lens))
        t1 = t + 1 if t < H else H
        base = t1 * n
        cons = self.cons
        out = [(x, base + x, w) for x, w in zip(ids, lens) if (v, x, t) not in cons]
        if t < H and (v, v, t) not in cons:
            out.append((v, base + v, 0.0))
        return v, t, out


def spacetime_astar(graph: SearchGraph, valid: EdgeValid, constraints: Constraints,
                    eps: float = 1.0, deadline: float | None = None) -> SearchResult:
    """A* on the (vertex, time) space honouring ``constraints`` (see module doc)."""
    from .astar import astar

    return astar(graph, valid, eps=eps, constraints=constraints, deadline=deadline)


def spacetime_leastar(graph: SearchGraph, valid: EdgeValid, constraints: Constraints,
                      eps: float = 1.0, deadline: float | None = None) -> SearchResult:
    """LEA* on the (vertex, time) space honouring ``constraints`` (see module doc)."""
    from .leastar import leastar

    return leastar(graph, valid, eps=eps, constraints=constraints, deadline=deadline)
