"""The f values A* and LEA* order by, rounded the same way in both.

With an L1 heuristic every edge that heads straight for the goal (each
coordinate moves toward it) keeps f = g + h exactly in real arithmetic, but
``g + w + h[x]`` and ``g + h[v]`` are rounded differently in floating point: the
successor's f comes out an ulp above or *below* its source's. Below breaks the
monotone keys both searches rely on (LEA* would evaluate an edge out of a vertex
A* never expands, against Proposition 3), and a spurious ulp either way turns a
tie into an order that depends on the path's rounding. So a successor's f
within a relative :data:`TIE_RTOL` of its source's f *is* its source's f:
exactly equal, in both searches, whatever the rounding.
"""

from __future__ import annotations

TIE_RTOL = 1e-9
"""Relative f difference treated as a tie: far above the rounding of g and h
(sums of a path's and a configuration's L1 terms, ~1e-14 relative), far below
any cost difference that matters (a plan's cost moves by at most this fraction)."""


def tie_band(f_src: float) -> tuple[float, float]:
    """(lo, hi): a successor of a state with key ``f_src`` whose raw f lies in
    [lo, hi] gets key ``f_src`` (the searches inline the test: innermost loop)."""
    tol = TIE_RTOL * abs(f_src)
    return f_src - tol, f_src + tol


def edge_entry(f_e: float, f_src: float, g_src: float, src: int, g_new: float, dst: int,
               payload: object) -> tuple:
    """Queue entry for the edge from state key ``src`` to state key ``dst``, ordered
    by f(e) and then A*'s tie-breaking.

    Equal f(e) is common with an L1 heuristic (every edge that heads straight
    for the goal keeps f), and the order within a tie decides which edges get
    evaluated. The order mirrors A* (ties to larger g, then smaller key) so that
    LEA* never evaluates an edge of a vertex A* would not expand (Prop. 3):

    - edges whose source has a smaller f stand for A*'s already generated open
      vertices: they go first, ordered like A*'s open list, by the target's
      (-g, key);
    - edges that keep (or, with eps > 1, lower) the source's f continue A*'s
      expansion from the source: ordered by the source's A* key (f, -g, key),
      then the target's (-g, key).

    ``payload`` rides along at the end. It is never compared: no two entries
    share source and target state with equal g, so the keys differ before it.
    Within one source the entries order by (f(e), [f_src >= f(e)], -g_new, dst):
    the searches queue a source's out-edges as one run popped in that order (a heap).
    """
    if f_src < f_e:
        return (f_e, 0, -g_new, dst, -g_src, src, payload)
    return (f_e, 1, f_src, -g_src, src, -g_new, dst, payload)
