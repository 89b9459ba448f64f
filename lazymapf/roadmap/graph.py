"""Roadmap arrays (CSR adjacency) and query graphs that attach a start and a goal."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from heapq import heapify, heappop, heappush
from typing import TYPE_CHECKING

import numpy as np

from ..metric import l1_to

if TYPE_CHECKING:
    from ..evaluator import Evaluator


HEURISTICS = ("roadmap", "l1")
DEFAULT_HEURISTIC = "roadmap"
_NO_EDGES = (np.zeros(0, dtype=np.int64), np.zeros(0))


@dataclass(eq=False)
class Roadmap:
    """An undirected roadmap as numpy arrays.

    ``vertices`` (N, dof); neighbours of vertex v are
    ``indices[indptr[v]:indptr[v+1]]`` with L1 lengths ``lengths[...]``. Every
    undirected edge is stored in both directions.
    """

    vertices: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    lengths: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def num_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def num_edges(self) -> int:
        """Undirected edge count."""
        return int(self.indices.shape[0] // 2)

    @property
    def dof(self) -> int:
        return int(self.vertices.shape[1])

    @property
    def radius(self) -> float:
        return float(self.meta.get("radius", np.inf))

    def neighbors(self, v: int) -> tuple[np.ndarray, np.ndarray]:
        a, b = self.indptr[v], self.indptr[v + 1]
        return self.indices[a:b], self.lengths[a:b]

    @cached_property
    def _columns(self) -> np.ndarray:
        return np.ascontiguousarray(self.vertices.T)

    def l1_to(self, q: np.ndarray) -> np.ndarray:
        """L1 distance from every vertex to ``q``: :func:`~lazymapf.metric.l1_to` of the
        vertices, to the bit.

        Up to 7 joints it sums contiguous columns, left to right, as numpy sums
        a row of fewer than 8 terms (tests/test_roadmap.py checks the bits):
        4x faster on a 10 000-vertex roadmap, where a query graph scans the
        roadmap for its start and goal.
        """
        q = np.asarray(q, dtype=np.float64)
        if self.dof >= 8 or self.dof == 0:
            return l1_to(self.vertices, q)
        cols = self._columns
        d = np.abs(cols[0] - q[0])
        for j in range(1, self.dof):
            d += np.abs(cols[j] - q[j])
        return d

    def distances(self, seeds: dict[int, float]) -> np.ndarray:
        """Shortest-path length (sum of edge lengths) from the nearest seed to every
        vertex, a seed ``v: d`` starting at ``d``; ``inf`` where no seed leads.

        One compiled Dijkstra (:func:`scipy.sparse.csgraph.dijkstra`) from a
        source appended as an extra row whose edges go to the seeds.
        """
        csr_matrix, dijkstra = self.prepare_distances()
        n, nnz, k = self.num_vertices, int(self.indptr[-1]), len(seeds)
        indices, data, indptr = self._dijkstra_arrays(k)
        indices[nnz:nnz + k] = list(seeds)
        data[nnz:nnz + k] = list(seeds.values())
        indptr[n + 1] = nnz + k
        graph = csr_matrix((data[:nnz + k], indices[:nnz + k], indptr), shape=(n + 1, n + 1),
                           copy=False)
        return dijkstra(graph, directed=True, indices=n)[:n]

    def prepare_distances(self) -> tuple:
        """Ready :meth:`distances`: its arrays, and scipy's graph module, whose import
        (~0.3 s) a plan pays here, in a planner's set-up before the clock, not in its
        first search; a process that never asks for distances never imports it."""
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra
        self._dijkstra_arrays(0)
        return csr_matrix, dijkstra

    def _dijkstra_arrays(self, room: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The CSR arrays with an empty last row and ``room`` free slots after the
        roadmap's entries (int32, as the compiled search takes them: no copy per call)."""
        arrays = self.__dict__.get("_dijkstra")
        nnz = int(self.indptr[-1])
        if arrays is None or len(arrays[0]) < nnz + room:
            cap = nnz + max(room, 64)
            indices = np.zeros(cap, dtype=np.int32)
            indices[:nnz] = self.indices
            data = np.zeros(cap)
            data[:nnz] = self.lengths
            indptr = np.append(self.indptr, nnz).astype(np.int32)
            arrays = self.__dict__["_dijkstra"] = (indices, data, indptr)
        return arrays

    @staticmethod
    def from_edges(vertices: np.ndarray, edges: np.ndarray, meta: dict | None = None) -> Roadmap:
        """Build the CSR arrays from an (E, 2) array of undirected edges (u < v)."""
        vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        n = vertices.shape[0]
        edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        src = np.concatenate([edges[:, 0], edges[:, 1]])
        dst = np.concatenate([edges[:, 1], edges[:, 0]])
        order = np.lexsort((dst, src))
        src, dst = src[order], dst[order]
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.add.at(indptr, src + 1, 1)
        indptr = np.cumsum(indptr)
        lengths = np.abs(vertices[src] - vertices[dst]).sum(axis=1)
        return Roadmap(vertices, indptr, dst.astype(np.int32), lengths, dict(meta or {}))

    def edge_list(self) -> np.ndarray:
        """(E, 2) array of undirected edges with u < v."""
        src = np.repeat(np.arange(self.num_vertices), np.diff(self.indptr))
        mask = src < self.indices
        return np.stack([src[mask], self.indices[mask]], axis=1)


def prepare_heuristic(roadmaps: list[Roadmap], heuristic: str) -> None:
    """A planner's set-up, before its clock, for ``heuristic`` on ``roadmaps`` (arms of one
    model share one): the roadmap heuristic's :meth:`Roadmap.prepare_distances`; l1: nothing."""
    if heuristic == "roadmap":
        for roadmap in {id(rm): rm for rm in roadmaps}.values():
            roadmap.prepare_distances()


class QueryGraph:
    """A roadmap with extra query vertices (start, goal) attached by lazy edges.

    Extra vertices get ids N, N+1, ... and are connected to the roadmap
    vertices within ``radius`` (L1), or to the ``k_fallback`` nearest when none
    is that close, and to each other when within ``radius``. The roadmap itself
    is never modified. A query configuration that equals a roadmap vertex is
    that vertex.
    """

    def __init__(self, roadmap: Roadmap, queries: list[np.ndarray], radius: float | None = None,
                 k_fallback: int = 10, heuristic: str = DEFAULT_HEURISTIC):
        if heuristic not in HEURISTICS:
            raise ValueError(f"heuristic must be one of {', '.join(HEURISTICS)}, got {heuristic!r}")
        self.roadmap = roadmap
        self.radius = float(radius if radius is not None else roadmap.radius)
        self.k_fallback = k_fallback
        self.heuristic_kind = heuristic
        self._heuristics: dict[tuple[int, float], list[float]] = {}
        self._lazy: dict[int, np.ndarray] = {}  # goal -> lazy_bound(goal)
        # Extra vertex -> L1 distance of every roadmap vertex to it (the scan that
        # attached it, reused for the heuristic towards it).
        self._scans: dict[int, np.ndarray] = {}
        n = self._n = roadmap.num_vertices  # read on every neighbors() call
        self._extra_configs: list[np.ndarray] = []
        self._extra_adj: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        attach: dict[int, list[tuple[int, float]]] = {}
        self.query_ids: list[int] = []
        for q in queries:
            q = np.asarray(q, dtype=np.float64)
            # One pass over all vertices: for the N of a roadmap (up to ~1e5, 7 joints) a
            # vectorised L1 scan takes a fraction of a millisecond, less than building a
            # KD tree, and the goal's scan is its heuristic.
            dist = roadmap.l1_to(q) if n else np.zeros(0)
            if n:
                nearest = int(np.argmin(dist))
                if dist[nearest] < 1e-12:
                    self.query_ids.append(nearest)
                    continue
            vid = n + len(self._extra_configs)
            self._extra_configs.append(q)
            self.query_ids.append(vid)
            self._scans[vid] = dist
            attach[vid] = self._near(dist)
        # Extra vertices near each other connect directly (e.g. start close to goal).
        extra_ids = list(attach)
        for i, a in enumerate(extra_ids):
            for b in extra_ids[i + 1:]:
                d = float(np.abs(self.config(a) - self.config(b)).sum())
                if d <= self.radius:
                    attach[a].append((b, d))
                    attach[b].append((a, d))
        back: dict[int, list[tuple[int, float]]] = {}
        for vid, lst in attach.items():
            for u, d in lst:
                if u < n:
                    back.setdefault(u, []).append((vid, d))
        for vid, lst in attach.items():
            self._extra_adj[vid] = (np.array([u for u, _ in lst], dtype=np.int64),
                                    np.array([d for _, d in lst], dtype=np.float64))
        # Roadmap vertex -> its edges to extra vertices, as (id, length) pairs; its
        # merged neighbour arrays are built when a search first asks for them
        # (most attached vertices are never expanded).
        self._back = back
        self._merged: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._lists: dict[int, tuple[list[int], list[float]]] = {}  # neighbor_lists
        self._extra_arr = (np.array(self._extra_configs).reshape(-1, roadmap.dof)
                           if self._extra_configs else np.zeros((0, roadmap.dof)))

    def _near(self, dist: np.ndarray) -> list[tuple[int, float]]:
        """Roadmap vertices within ``radius`` (else the ``k_fallback`` nearest), by index,
        given the L1 distances ``dist`` of every roadmap vertex to the query."""
        if len(dist) == 0:
            return []
        idx = np.flatnonzero(dist <= self.radius)
        if len(idx) == 0:
            k = min(self.k_fallback, len(dist))
            idx = np.sort(np.argpartition(dist, k - 1)[:k])
        return list(zip(idx.tolist(), dist[idx].tolist()))

    @property
    def num_vertices(self) -> int:
        return self.roadmap.num_vertices + len(self._extra_configs)

    @property
    def start(self) -> int:
        return self.query_ids[0]

    @property
    def goal(self) -> int:
        return self.query_ids[1]

    def config(self, v: int) -> np.ndarray:
        n = self._n
        return self.roadmap.vertices[v] if v < n else self._extra_configs[v - n]

    @cached_property
    def all_configs(self) -> np.ndarray:
        return np.vstack([self.roadmap.vertices, self._extra_arr])

    def neighbors(self, v: int) -> tuple[np.ndarray, np.ndarray]:
        n = self._n
        if v >= n:
            return self._extra_adj[v]
        extra = self._back.get(v)
        if extra is None:
            return self.roadmap.neighbors(v)
        merged = self._merged.get(v)
        if merged is None:
            ids, lens = self.roadmap.neighbors(v)
            merged = self._merged[v] = (
                np.concatenate([ids, np.fromiter((u for u, _ in extra), np.int64, len(extra))]),
                np.concatenate([lens, np.fromiter((d for _, d in extra), np.float64, len(extra))]))
        return merged

    def neighbor_lists(self, v: int) -> tuple[list[int], list[float]]:
        """:meth:`neighbors` as Python lists, converted once per vertex and kept.

        The searches' inner loops index plain lists (several times faster than
        numpy scalars), and every search on this graph shares them: LazySP's
        rounds and CBS's constrained searches expand the same vertices again.
        """
        out = self._lists.get(v)
        if out is None:
            ids, lens = self.neighbors(v)
            out = self._lists[v] = (ids.tolist(), lens.tolist())
        return out

    def attachment(self, v: int) -> tuple[np.ndarray, np.ndarray]:
        """The neighbours of ``v`` and their edge lengths, shortest edge first
        (for a query vertex: the lazy edges that attach it to the graph)."""
        ids, lens = self.neighbors(v)
        order = np.argsort(lens, kind="stable")
        return ids[order], lens[order]

    def augment(self, configs: np.ndarray, links: list[tuple[int, int]] = ()) -> list[int]:
        """Add vertices to this query graph (never to its roadmap) and return their ids.

        Every new vertex is joined by lazy edges to every vertex of the graph
        (roadmap or extra, old or new) within ``radius``, or to the
        ``k_fallback`` nearest roadmap vertices when none is that close.
        ``links`` adds edges whatever their length, as pairs of indices where
        ``i < 0`` means new vertex ``-i - 1`` and ``i >= 0`` an existing id
        (e.g. the consecutive states of a sampled path). Ids already handed
        out keep their meaning, so constraints on them stay valid.
        """
        configs = np.asarray(configs, dtype=np.float64).reshape(-1, self.roadmap.dof)
        n = self.roadmap.num_vertices
        base = self.num_vertices
        new_ids = list(range(base, base + len(configs)))
        adj: dict[int, dict[int, float]] = {}

        def join(a: int, b: int, d: float) -> None:
            if a != b:
                adj.setdefault(a, {})[b] = d
                adj.setdefault(b, {})[a] = d

        for k, q in enumerate(configs):
            vid = new_ids[k]
            for u, d in self._near(self.roadmap.l1_to(q)):
                join(vid, u, d)
            # Other extra vertices: earlier ones and the new ones before this one.
            if base - n + k:
                others = np.vstack([self._extra_arr, configs[:k]])
                dist = l1_to(others, q)
                for j in np.flatnonzero(dist <= self.radius):
                    join(vid, n + int(j), float(dist[j]))
        for a, b in links:
            a = new_ids[-a - 1] if a < 0 else int(a)
            b = new_ids[-b - 1] if b < 0 else int(b)
            join(a, b, float(np.abs(self._config_of(a, configs, base) -
                                    self._config_of(b, configs, base)).sum()))
        self._extra_configs.extend(configs)
        self._extra_arr = np.vstack([self._extra_arr, configs])
        for v, nbrs in adj.items():
            if v < n:
                known = dict(self._back.get(v, ()))
                known.update(nbrs)
                self._back[v] = list(known.items())
                self._merged.pop(v, None)
                continue
            ids, lens = self._extra_adj.get(v, (np.zeros(0, np.int64), np.zeros(0)))
            known = dict(zip(ids.tolist(), lens.tolist()))
            known.update(nbrs)
            self._extra_adj[v] = (np.fromiter(known, dtype=np.int64, count=len(known)),
                                  np.fromiter(known.values(), dtype=np.float64, count=len(known)))
        # Derived data no longer covers every vertex (and old vertices gained neighbours).
        self._lists.clear()
        self._heuristics.clear()
        self._lazy.clear()
        self.__dict__.pop("all_configs", None)
        return new_ids

    def _config_of(self, v: int, new: np.ndarray, base: int) -> np.ndarray:
        return new[v - base] if v >= base else self.config(v)

    def edge_validity(self, evaluator: Evaluator, arm: int) -> Callable[[int, int], bool]:
        """``valid(u, v)`` for the searches: arm ``arm``'s motion between two of
        this graph's vertices, answered (and counted, and cached) by ``evaluator``."""
        config = self.config

        def valid(u: int, v: int) -> bool:
            return evaluator.motion_valid(arm, config(u), config(v))
        return valid

    def heuristic(self, goal: int, eps: float = 1.0) -> list[float]:
        """eps times a lower bound on every vertex's path length to ``goal``, as a
        list (the searches index it per step; list indexing is several times
        faster than numpy's).

        ``heuristic="l1"``: the L1 distance. ``"roadmap"`` (the default): the
        larger of the L1 distance and the shortest path to ``goal`` on this
        graph with every edge taken as free (:meth:`lazy_bound`). A path
        that avoids collisions uses only edges of this graph, so it is no
        shorter: the bound is admissible, and it is consistent on every edge,
        so the searches stay optimal at eps = 1, while the L1 distance, the
        same up to the roadmap's detours (a median ~10 % on a 7-joint roadmap
        of 10 000 vertices), makes LEA* evaluate every edge within that margin
        of the optimum.

        Cached: CBS asks for it again in every constraint-tree node. Do not modify.
        """
        key = (goal, float(eps))
        h = self._heuristics.get(key)
        if h is None:
            d = self._l1_from(goal)
            if self.heuristic_kind == "roadmap":
                lazy = self._lazy.get(goal)
                if lazy is None:
                    lazy = self._lazy[goal] = self.lazy_bound(goal)
                np.maximum(d, lazy, out=d, where=np.isfinite(lazy))
            h = self._heuristics[key] = (eps * d).tolist()
        return h

    def lazy_bound(self, goal: int) -> np.ndarray:
        """A lower bound on every vertex's shortest path to ``goal`` on this graph,
        every edge taken as free, consistent on every edge; ``inf`` where no path leads.

        Exact (:meth:`lazy_distances`) except around an extra start vertex: a path
        through the start costs at least the L1 distance to it plus the start's own
        distance, and that bound replaces the start's part in the shortest paths.
        Without it, the start (linked to every roadmap vertex within the radius, some
        of them not linked to each other) shortens its neighbours' ways and the
        Dijkstra would run twice; the searches leave from the start and never come
        back to it on a shortest path, so the bound costs them nothing.
        """
        start = self.start
        if start < self._n or start == goal:
            return self.lazy_distances(goal)
        d = self.lazy_distances(goal, without=start)
        ids, lens = self.neighbors(start)
        d[start] = float((lens + d[ids]).min()) if len(ids) else np.inf
        if np.isfinite(d[start]):
            np.minimum(d, self._l1_from(start) + d[start], out=d)
        return d

    def _l1_from(self, v: int) -> np.ndarray:
        """L1 distance from every vertex of this graph to vertex ``v`` (a new array;
        for an extra vertex, the roadmap part is the scan that attached it)."""
        q = self.config(v)
        scan = self._scans.get(v)
        return np.concatenate([self.roadmap.l1_to(q) if scan is None else scan,
                               l1_to(self._extra_arr, q)])

    def lazy_distances(self, goal: int, without: int | None = None) -> np.ndarray:
        """Shortest-path length from every vertex of this graph (roadmap and extra
        vertices) to ``goal``, every edge taken as free; ``inf`` where none leads.
        ``without``: an extra vertex left out of the graph (its distance ``inf``).

        A compiled Dijkstra over the roadmap (:meth:`Roadmap.distances`), seeded
        at the goal's roadmap neighbours; the extra vertices (a few: start, goal,
        any added by :meth:`augment`) are relaxed around it, and where one of
        them shortens a roadmap vertex's way, the Dijkstra runs again from the
        shortened vertices too, until nothing shortens.
        """
        n, total = self._n, self.num_vertices
        extra = np.full(total - n, np.inf)
        seeds: dict[int, float] = {}
        if goal < n:
            seeds[goal] = 0.0
        else:
            extra[goal - n] = 0.0
            for u, w in zip(*(a.tolist() for a in self._extra_adj[goal])):
                if u < n:
                    seeds[u] = min(w, seeds.get(u, np.inf))
        while True:
            d = self.roadmap.distances(seeds) if seeds else np.full(n, np.inf)
            # Extra vertices: their shortest way out through the roadmap, then through
            # each other (a small Dijkstra over the few of them).
            extra[:] = np.inf
            if goal >= n:
                extra[goal - n] = 0.0
            for x in range(n, total):
                ids, lens = self._extra_adj.get(x, _NO_EDGES)
                out = ids < n
                if x != goal and x != without and out.any():
                    extra[x - n] = float((lens[out] + d[ids[out]]).min())
            heap = [(float(extra[i]), n + i) for i in range(total - n) if np.isfinite(extra[i])]
            heapify(heap)
            while heap:
                dx, x = heappop(heap)
                if dx > extra[x - n]:
                    continue
                for y, w in zip(*(a.tolist() for a in self._extra_adj.get(x, _NO_EDGES))):
                    if y >= n and y != without and dx + w < extra[y - n]:
                        extra[y - n] = dx + w
                        heappush(heap, (dx + w, y))
            # Roadmap vertices an extra vertex brings closer: seeds of another round.
            shorter = False
            for u, links in self._back.items():
                for x, w in links:
                    if extra[x - n] + w < d[u] and extra[x - n] + w < seeds.get(u, np.inf):
                        seeds[u], shorter = extra[x - n] + w, True
            if not shorter:
                return np.concatenate([d, extra])
