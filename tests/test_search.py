"""Single-arm searches on toy graphs: optimality, Proposition 3, constraints, timeouts."""

from __future__ import annotations

import time
from collections import Counter
from heapq import heappop, heappush

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from lazymapf.result import Stats, Status
from lazymapf.roadmap.graph import QueryGraph, Roadmap
from lazymapf.search import SEARCHES, astar, lazysp, leastar
from lazymapf.search.astar import astar_core
from lazymapf.search.keys import edge_entry, tie_band
from lazymapf.search.leastar import leastar_core
from lazymapf.search.protocol import EdgeMemo
from lazymapf.search.spacetime import DEAD, FOREVER, ConstraintSet, Labels, SpaceTime

# --------------------------------------------------------------------------- toy graphs


class Toy:
    """A random query graph with a fixed, symmetric edge validity.

    ``exact`` puts vertices on a half-integer grid: every L1 sum is then exact
    in floating point, so mathematical f-ties are real ties (the hard case
    for tie-breaking) instead of rounding noise.
    """

    def __init__(self, seed: int, n: int = 40, dim: int = 3, p_invalid: float = 0.3,
                 exact: bool = True, degree: float = 6.0):
        rng = np.random.default_rng(seed)
        if exact:
            pts = np.unique(rng.integers(0, 5, size=(n + 2, dim)), axis=0) / 2.0
            pts = pts[rng.permutation(len(pts))]
        else:
            pts = rng.random((n + 2, dim))
        queries, pts = pts[:2], pts[2:]
        d = np.abs(pts[:, None, :] - pts[None, :, :]).sum(axis=2)
        iu = np.triu_indices(len(pts), k=1)
        radius = float(np.quantile(d[iu], min(1.0, degree / max(len(pts) - 1, 1))))
        mask = d[iu] <= radius
        edges = np.stack([iu[0][mask], iu[1][mask]], axis=1)
        self.graph = QueryGraph(Roadmap.from_edges(pts, edges, {"radius": radius}),
                                list(queries))
        self.validity: dict[tuple[int, int], bool] = {}
        for u in range(self.graph.num_vertices):
            for v in self.graph.neighbors(u)[0].tolist():
                key = (min(u, v), max(u, v))
                if key not in self.validity:
                    self.validity[key] = bool(rng.random() >= p_invalid)
        self.calls: list[tuple[int, int]] = []

    def valid(self, u: int, v: int) -> bool:
        self.calls.append((u, v))
        return self.validity[(min(u, v), max(u, v))]

    def evaluated(self) -> set[frozenset[int]]:
        return {frozenset(c) for c in self.calls}

    def reset(self) -> None:
        self.calls = []

    def optimum(self) -> float:
        """Dijkstra cost on the fully evaluated graph (inf when disconnected)."""
        gr = self.graph
        rows, cols, data = [], [], []
        for u in range(gr.num_vertices):
            ids, lens = gr.neighbors(u)
            for v, w in zip(ids.tolist(), lens.tolist()):
                if self.validity[(min(u, v), max(u, v))]:
                    rows.append(u)
                    cols.append(v)
                    data.append(w)
        m = csr_matrix((data, (rows, cols)), shape=(gr.num_vertices,) * 2)
        return float(dijkstra(m, indices=gr.start)[gr.goal])


def path_toy(k: int = 5) -> Toy:
    """A corridor 0 - 1 - ... - k-1 along the x axis, all edges valid."""
    toy = Toy.__new__(Toy)
    pts = np.zeros((k, 3))
    pts[:, 0] = np.arange(k)
    edges = np.stack([np.arange(k - 1), np.arange(1, k)], axis=1)
    toy.graph = QueryGraph(Roadmap.from_edges(pts, edges, {"radius": 1.0}), [pts[0], pts[-1]])
    toy.validity = {(i, i + 1): True for i in range(k - 1)}
    toy.calls = []
    return toy


def path_cost(graph: QueryGraph, vertices: list[int]) -> float:
    c = [graph.config(v) for v in vertices]
    return float(sum(np.abs(b - a).sum() for a, b in zip(c, c[1:])))


def forbidden(constraints, u: int, v: int, t: int) -> bool:
    """Is the step u -> v at time t ruled out by a point or range constraint?"""
    for c in constraints:
        t0, t1 = (c[2], c[2]) if len(c) == 3 else (c[2], c[3])
        if c[0] == u and c[1] == v and t0 <= t <= t1:
            return True
    return False


def check_path(toy: Toy, res, constraints=frozenset()) -> None:
    """The path runs start -> goal over valid edges or waits, honours constraints
    (including the goal waits after arrival, which last forever)."""
    gr = toy.graph
    vs = res.vertices
    assert vs[0] == gr.start and vs[-1] == gr.goal
    assert res.configs.shape == (len(vs), gr.config(0).shape[0])
    for t, (u, v) in enumerate(zip(vs, vs[1:])):
        assert not forbidden(constraints, u, v, t)
        if u != v:
            assert toy.validity[(min(u, v), max(u, v))]
    arrival = len(vs) - 1
    assert not any(c[0] == c[1] == gr.goal and (c[2] >= arrival or (len(c) == 4 and c[3] >= arrival))
                   for c in constraints)
    by = getattr(constraints, "arrive_by", None)
    assert by is None or arrival <= by
    assert res.cost == pytest.approx(path_cost(gr, vs))


def spacetime_reference(toy: Toy, constraints, wait_cost: float = 0.0) -> float:
    """Optimal constrained cost by brute force: Dijkstra over explicit (v, t) states.

    Past the latest constraint time T nothing is constrained, and from there a
    shortest path needs fewer than n more steps, so times up to T + 1 + n suffice.
    """
    gr = toy.graph
    n = gr.num_vertices
    cons = set(constraints)
    by = getattr(constraints, "arrive_by", None)
    latest = max([c[2] for c in cons] + [c[3] for c in cons if len(c) == 4 and c[3] < FOREVER]
                 + ([by] if by is not None else []), default=-1)
    cap = latest + 1 + n
    goal_waits = [c for c in cons if c[0] == c[1] == gr.goal]
    if any(len(c) == 4 and c[3] >= FOREVER for c in goal_waits):
        return float("inf")
    goal_from = max((c[-1] for c in goal_waits), default=-1) + 1
    dist = {(gr.start, 0): 0.0}
    heap = [(0.0, gr.start, 0)]
    while heap:
        d, v, t = heappop(heap)
        if d > dist[(v, t)]:
            continue
        if v == gr.goal and t >= goal_from and (by is None or t <= by):
            return d
        if t == cap:
            continue
        ids, lens = gr.neighbors(v)
        moves = [(v, wait_cost)] + [(x, w) for x, w in zip(ids.tolist(), lens.tolist())
                              if toy.validity[(min(v, x), max(v, x))]]
        for x, w in moves:
            if forbidden(cons, v, x, t) or d + w >= dist.get((x, t + 1), float("inf")):
                continue
            dist[(x, t + 1)] = d + w
            heappush(heap, (d + w, x, t + 1))
    return float("inf")


seeds = st.integers(0, 2**31 - 1)

# --------------------------------------------------------------------------- optimality


@settings(max_examples=60, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), exact=st.booleans(),
       name=st.sampled_from(sorted(SEARCHES)))
def test_cost_matches_dijkstra(seed, dim, exact, name):
    toy = Toy(seed, dim=dim, exact=exact)
    best = toy.optimum()
    for eps in (1.0, 1.5, 3.0):
        toy.reset()
        res = SEARCHES[name](toy.graph, toy.valid, eps=eps)
        if not np.isfinite(best):
            assert res.status is Status.NO_SOLUTION and res.vertices == []
            continue
        assert res.status is Status.SOLVED
        check_path(toy, res)
        if eps == 1.0:
            assert res.cost == pytest.approx(best)
        assert best - 1e-9 <= res.cost <= eps * best + 1e-9
        # Never the same motion twice in one run (in either direction).
        assert max(Counter(frozenset(c) for c in toy.calls).values(), default=0) == 1
        assert res.stats.vertex_expansions > 0 and res.stats.queue_operations > 0


@pytest.mark.parametrize("name", sorted(SEARCHES))
def test_disconnected_is_no_solution(name):
    toy = Toy(3, n=30)
    for key in toy.validity:
        if toy.graph.goal in key:
            toy.validity[key] = False
    res = SEARCHES[name](toy.graph, toy.valid)
    assert res.status is Status.NO_SOLUTION and not res.solved
    assert res.cost == float("inf")


@pytest.mark.parametrize("name", sorted(SEARCHES))
def test_timeout(name):
    toy = Toy(5)
    res = SEARCHES[name](toy.graph, toy.valid, deadline=time.perf_counter() - 1.0)
    assert res.status is Status.TIMEOUT


# --------------------------------------------------------------------------- Proposition 3


def assert_leastar_subset(toy: Toy, eps: float) -> None:
    a = astar(toy.graph, toy.valid, eps=eps)
    by_astar = toy.evaluated()
    toy.reset()
    e = leastar(toy.graph, toy.valid, eps=eps)
    assert toy.evaluated() <= by_astar
    assert e.status is a.status
    if a.solved:
        assert e.cost == pytest.approx(a.cost)


@settings(max_examples=300, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), exact=st.booleans(),
       p_invalid=st.sampled_from([0.0, 0.2, 0.5]))
# Rounding: f = g + w + h[x] came out an ulp below its source's g + h on an
# edge heading straight for the goal, so LEA* evaluated an edge out of a
# vertex A* never expands (both now snap such keys to the source's: search.keys).
@example(seed=121639, dim=3, exact=False, p_invalid=0.0)
@example(seed=15285, dim=3, exact=False, p_invalid=0.0)
@example(seed=9317, dim=3, exact=False, p_invalid=0.2)
def test_leastar_evaluates_subset_of_astar(seed, dim, exact, p_invalid):
    """Proposition 3 (eps = 1, a consistent heuristic), compared as unordered pairs."""
    assert_leastar_subset(Toy(seed, dim=dim, exact=exact, p_invalid=p_invalid), 1.0)


@pytest.mark.parametrize("seed", [35, 46, 141, 219, 222])
def test_leastar_subset_on_exact_ties(seed):
    """Graphs on which LEA* breaking f(e)-ties by the source's (-g, id) alone,
    without first putting edges from lower-f sources ahead, evaluates edges A*
    never does."""
    assert_leastar_subset(Toy(seed, dim=3 + 4 * (seed % 2), p_invalid=0.5), 1.0)


@settings(max_examples=100, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), exact=st.booleans(),
       eps=st.sampled_from([1.5, 2.0, 3.0]), p_invalid=st.sampled_from([0.0, 0.2, 0.5]))
def test_leastar_inflated_evaluates_no_more_than_astar(seed, dim, exact, eps, p_invalid):
    """eps > 1 makes eps * L1 inconsistent, which Proposition 3 assumes away: the
    subset can fail (e.g. Toy(1155, dim=7, p_invalid=0.5) at eps = 2: keys are no longer
    monotone, so LEA* may evaluate out of a vertex A* never expands). Fewer
    evaluations held on every graph tried."""
    toy = Toy(seed, dim=dim, exact=exact, p_invalid=p_invalid)
    a = astar(toy.graph, toy.valid, eps=eps)
    n_astar = len(toy.evaluated())
    toy.reset()
    e = leastar(toy.graph, toy.valid, eps=eps)
    assert len(toy.evaluated()) <= n_astar
    assert e.status is a.status


def test_lazy_searches_evaluate_less_than_astar():
    toy = Toy(11, n=150, dim=7, p_invalid=0.1)
    counts = {}
    for name, search in SEARCHES.items():
        toy.reset()
        assert search(toy.graph, toy.valid).solved
        counts[name] = len(toy.calls)
    assert counts["leastar"] <= counts["astar"] and counts["lazysp"] <= counts["astar"]


# --------------------------------------------------------------------------- space-time


@pytest.mark.parametrize("search", [astar, leastar])
def test_corridor_constraint_resolved_by_waiting(search):
    toy = path_toy(5)
    plain = search(toy.graph, toy.valid)
    assert plain.vertices == [0, 1, 2, 3, 4]
    cons = frozenset({(1, 2, 1), (2, 3, 3)})
    res = search(toy.graph, toy.valid, constraints=cons)
    assert res.solved
    check_path(toy, res, cons)
    assert res.cost == pytest.approx(plain.cost)
    assert len(res.vertices) > len(set(res.vertices))  # a wait


@pytest.mark.parametrize("search", [astar, leastar])
def test_vertex_wait_constraint_blocks_waiting(search):
    toy = path_toy(4)
    # Move 1->2 is forbidden at t=1 and waiting at 1 at t=1 too: wait at 0 instead.
    cons = frozenset({(1, 2, 1), (1, 1, 1)})
    res = search(toy.graph, toy.valid, constraints=cons)
    check_path(toy, res, cons)
    assert res.vertices[:3] == [0, 0, 1] and res.cost == pytest.approx(3.0)


@pytest.mark.parametrize("search", [astar, leastar])
def test_late_goal_wait_constraint_delays_arrival(search):
    toy = path_toy(4)
    cons = frozenset({(3, 3, 6)})
    res = search(toy.graph, toy.valid, constraints=cons)
    check_path(toy, res, cons)
    # The arm may not sit at the goal during step 6, so it arrives at t >= 7.
    assert len(res.vertices) >= 8 and res.vertices[-2] != 3
    assert res.cost == pytest.approx(3.0)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]))
def test_unconstrained_spacetime_is_plain(seed, dim):
    toy = Toy(seed, dim=dim)
    for search in (astar, leastar):
        toy.reset()
        plain = search(toy.graph, toy.valid)
        calls = toy.calls
        toy.reset()
        spt = search(toy.graph, toy.valid, constraints=frozenset())
        assert toy.calls == calls
        assert spt.status is plain.status and spt.vertices == plain.vertices
        assert spt.cost == plain.cost
        assert spt.stats.vertex_expansions == plain.stats.vertex_expansions


def lazysp_spacetime(toy: Toy, eps: float):
    """LazySP's rounds on the space-time A* loop (what lazysp ran before its
    constraint-free A*): the reference its rounds must repeat exactly."""
    known: dict = {}
    while True:
        status, goal, labels = astar_core(
            toy.graph, lambda u, v: known.get((min(u, v), max(u, v)), True), eps, None, None,
            Stats())
        if status is not Status.SOLVED:
            return status, []
        path = labels.path(goal)
        for u, v in zip(path, path[1:]):
            key = (min(u, v), max(u, v))
            if key not in known:
                known[key] = toy.valid(u, v)
                if not known[key]:
                    break
        else:
            return status, path


@settings(max_examples=150, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), exact=st.booleans(),
       eps=st.sampled_from([1.0, 2.0]), p_invalid=st.sampled_from([0.0, 0.3, 0.6]),
       wait_cost=st.sampled_from([0.0, 1.0]))
def test_constraint_free_loops_repeat_the_spacetime_loops(seed, dim, exact, eps, p_invalid, wait_cost):
    """A*, LEA* and LazySP without constraints run label-free loops (search.plain):
    they must evaluate the same edges in the same order and return the same path
    as the space-time loops (``*_core``) do without constraints."""
    toy = Toy(seed, dim=dim, exact=exact, p_invalid=p_invalid)
    for search, core in ((astar, astar_core), (leastar, leastar_core)):
        toy.reset()
        plain = search(toy.graph, toy.valid, eps=eps, wait_cost=wait_cost)
        calls = toy.calls
        toy.reset()
        stats = Stats()
        status, lid, labels = core(toy.graph, EdgeMemo(toy.valid), eps, None, None, stats, wait_cost)
        spt = labels.result(toy.graph, status, stats, 0.0, lid)
        assert toy.calls == calls
        assert spt.status is plain.status and spt.vertices == plain.vertices
        assert spt.cost == plain.cost
        assert spt.stats.vertex_expansions == plain.stats.vertex_expansions
    toy.reset()
    res = lazysp(toy.graph, toy.valid, eps=eps)
    calls = toy.calls
    toy.reset()
    status, path = lazysp_spacetime(toy, eps)
    assert toy.calls == calls
    assert res.status is status and res.vertices == path


@settings(max_examples=60, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), k=st.integers(1, 12))
def test_spacetime_astar_and_leastar_agree_under_constraints(seed, dim, k):
    toy = Toy(seed, dim=dim, p_invalid=0.2)
    rng = np.random.default_rng(seed)
    plain = astar(toy.graph, toy.valid)
    if not plain.solved:
        return
    # Block steps of the plain path (the ones CBS would add) and some random moves.
    vs = plain.vertices
    cons = set()
    for _ in range(k):
        if len(vs) > 1 and rng.random() < 0.7:
            t = int(rng.integers(0, len(vs) - 1))
            u, v = vs[t], vs[t + 1] if rng.random() < 0.8 else vs[t]
        else:
            u = int(rng.integers(0, toy.graph.num_vertices))
            nb = toy.graph.neighbors(u)[0].tolist() + [u]
            v, t = int(rng.choice(nb)), int(rng.integers(0, 8))
        cons.add((u, v, t))
    cons = frozenset(cons)
    a = astar(toy.graph, toy.valid, constraints=cons)
    e = leastar(toy.graph, toy.valid, constraints=cons)
    assert a.status is e.status
    if a.solved:
        check_path(toy, a, cons)
        check_path(toy, e, cons)
        assert e.cost == pytest.approx(a.cost)
        assert a.cost >= plain.cost - 1e-9


def random_constraints(toy: Toy, seed: int, k: int, trap: bool) -> frozenset:
    """Constraints like CBS adds: on the optimal path's moves and waits, at the
    times it takes them or at other times in 0..15, plus a few random ones.

    A "blockade" forbids every move out of a path vertex during a time window
    and waiting through its end: an arm arriving there during the window is
    stuck, so arriving later at equal cost is *not* always as good.
    ``trap`` pins the arm at the start at t = 0 (no wait, no move): no solution."""
    gr = toy.graph
    rng = np.random.default_rng(seed)
    plain = astar(gr, toy.valid)
    vs = plain.vertices if plain.solved else [gr.start]
    cons = set()
    for _ in range(k):
        r = rng.random()
        i = int(rng.integers(0, len(vs)))
        t = i if rng.random() < 0.5 else int(rng.integers(0, 16))
        if r < 0.1:
            u, t1 = vs[i], t + int(rng.integers(0, 4))
            cons |= {(u, x, tb) for x in gr.neighbors(u)[0].tolist() for tb in range(t, t1 + 1)}
            cons.add((u, u, t1))
        elif r < 0.45 and i + 1 < len(vs):
            cons.add((vs[i], vs[i + 1], t))
        elif r < 0.8:
            u = gr.goal if rng.random() < 0.3 else vs[i]
            cons.add((u, u, t))
        else:
            u = int(rng.integers(0, gr.num_vertices))
            nb = gr.neighbors(u)[0].tolist() + [u]
            cons.add((u, int(rng.choice(nb)), int(rng.integers(0, 16))))
    if trap:
        s = gr.start
        cons |= {(s, x, 0) for x in gr.neighbors(s)[0].tolist()} | {(s, s, 0)}
    return frozenset(cons)


@settings(max_examples=150, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), exact=st.booleans(), k=st.integers(0, 14),
       trap=st.sampled_from([False] * 9 + [True]), p_invalid=st.sampled_from([0.0, 0.2, 0.4]))
def test_spacetime_matches_brute_force(seed, dim, exact, k, trap, p_invalid):
    """Safe-interval A* and LEA* against Dijkstra on the explicit (v, t) graph:
    same optimal cost at eps = 1, within eps of it at eps = 1.5, same no-solution."""
    toy = Toy(seed, n=25, dim=dim, exact=exact, p_invalid=p_invalid)
    cons = random_constraints(toy, seed, k, trap)
    best = spacetime_reference(toy, cons)
    for search in (astar, leastar):
        for eps in (1.0, 1.5):
            toy.reset()
            res = search(toy.graph, toy.valid, eps=eps, constraints=cons)
            if not np.isfinite(best):
                assert res.status is Status.NO_SOLUTION, (search.__name__, eps)
                continue
            assert res.status is Status.SOLVED, (search.__name__, eps)
            check_path(toy, res, cons)
            if eps == 1.0:
                assert res.cost == pytest.approx(best)
            assert best - 1e-9 <= res.cost <= eps * best + 1e-9
            assert max(Counter(frozenset(c) for c in toy.calls).values(), default=0) == 1


def roadmap_graph(seed: int, n: int, dim: int, degree: int = 12) -> QueryGraph:
    """A random n-vertex roadmap (radius graph, about ``degree`` neighbours each)
    with start and goal near opposite corners."""
    rng = np.random.default_rng(seed)
    pts = rng.random((n, dim))
    tree = cKDTree(pts)
    radius = float(np.median(tree.query(pts[:200], k=degree + 1, p=1)[0][:, -1]))
    edges = np.array(sorted(tree.query_pairs(radius, p=1)), dtype=np.int64)
    return QueryGraph(Roadmap.from_edges(pts, edges, {"radius": radius}),
                      [np.full(dim, 0.1), np.full(dim, 0.9)])


@pytest.mark.parametrize("search", [astar, leastar])
def test_goal_wait_constraint_costs_few_expansions(search):
    """A late goal-wait constraint must not copy the search once per time step
    (free waits made the time-expanded search ~25x the plain one)."""
    gr = roadmap_graph(0, 2000, 7)
    rng = np.random.default_rng(0)
    validity: dict[tuple[int, int], bool] = {}

    def valid(u: int, v: int) -> bool:
        return validity.setdefault((min(u, v), max(u, v)), bool(rng.random() >= 0.1))

    plain = search(gr, valid)
    assert plain.solved
    for cons in ({(gr.goal, gr.goal, 30)},
                 {(u, v, t) for t, (u, v) in enumerate(zip(plain.vertices, plain.vertices[1:]))}):
        res = search(gr, valid, constraints=frozenset(cons))
        assert res.solved and res.cost >= plain.cost - 1e-9
        assert res.stats.vertex_expansions <= 3 * plain.stats.vertex_expansions


def test_start_is_goal():
    toy = path_toy(3)
    gr = QueryGraph(toy.graph.roadmap, [toy.graph.config(1), toy.graph.config(1)])
    for name, search in SEARCHES.items():
        res = search(gr, toy.valid)
        assert res.solved and res.vertices == [1] and res.cost == 0.0, name


@settings(max_examples=120, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), k=st.integers(1, 6),
       deadline_slack=st.sampled_from([None, 0, 1, 3, 8]), p_invalid=st.sampled_from([0.0, 0.3]))
def test_open_ranges_and_arrival_deadline_match_brute_force(seed, dim, k, deadline_slack, p_invalid):
    """CBS's target-conflict constraints: a move or wait forbidden from t on
    forever, and an arrival deadline, against the explicit (v, t) reference."""
    toy = Toy(seed, n=25, dim=dim, p_invalid=p_invalid)
    rng = np.random.default_rng(seed)
    gr = toy.graph
    plain = astar(gr, toy.valid)
    vs = plain.vertices if plain.solved else [gr.start]
    items = set(random_constraints(toy, seed, k // 2, False))
    for _ in range(k):
        i = int(rng.integers(0, len(vs)))
        t0 = int(rng.integers(0, 8))
        u = vs[i]
        v = vs[i + 1] if i + 1 < len(vs) and rng.random() < 0.7 else u
        if v == gr.goal == u:
            continue
        items.add((u, v, t0, FOREVER))
    by = None if deadline_slack is None else len(vs) - 1 + deadline_slack
    cons = ConstraintSet(frozenset(items), by)
    best = spacetime_reference(toy, cons)
    for search in (astar, leastar):
        toy.reset()
        res = search(gr, toy.valid, eps=1.0, constraints=cons)
        if not np.isfinite(best):
            assert res.status is Status.NO_SOLUTION, search.__name__
            continue
        assert res.status is Status.SOLVED, search.__name__
        check_path(toy, res, cons)
        assert res.cost == pytest.approx(best)


@settings(max_examples=80, deadline=None)
@given(seed=seeds, k=st.integers(1, 10), wait_cost=st.sampled_from([0.3, 1.0, 4.0]))
def test_wait_cost_matches_brute_force(seed, k, wait_cost):
    """Charging waits inside the search: same optimum as the reference with
    wait edges of that cost (waits at the goal after arrival stay free)."""
    toy = Toy(seed, n=25, dim=3, p_invalid=0.2)
    cons = random_constraints(toy, seed, k, False)
    best = spacetime_reference(toy, cons, wait_cost)
    for search in (astar, leastar):
        toy.reset()
        res = search(toy.graph, toy.valid, eps=1.0, constraints=cons, wait_cost=wait_cost)
        if not np.isfinite(best):
            assert res.status is Status.NO_SOLUTION
            continue
        assert res.solved and res.cost == pytest.approx(best)
        waits = sum(u == v for u, v in zip(res.vertices, res.vertices[1:]))
        assert res.cost == pytest.approx(path_cost(toy.graph, res.vertices) + wait_cost * waits)


def leastar_per_edge(graph, valid, eps: float, constraints, wait_cost: float):
    """LEA* over space-time labels as the paper states it: every out-edge of an
    expanded label is a queue entry of its own (keyed by ``keys.edge_entry``),
    left out when dominated at the expansion and skipped when dominated at its
    pop. The reference the run-queued loops of ``leastar`` must repeat.
    Returns (status, path, cost, expansions)."""
    labels = Labels.for_query(graph, constraints, wait_cost)
    spt = labels.st
    n = spt.n
    h = graph.heuristic(graph.goal, eps)
    heap: list = []
    expansions = 0

    def expand(lid: int, fs: float) -> None:
        nonlocal expansions
        expansions += 1
        v, a, gs = labels.rec[lid][:3]
        lo, hi = tie_band(fs)
        ids, lens = graph.neighbors(v)
        for x, w, depart, a1, iv in spt.successors(v, a, ids.tolist(), lens.tolist()):
            gn = gs + w
            if labels.dominated(iv, a1, gn):
                continue
            f = gn + h[x]
            heappush(heap, edge_entry(fs if lo <= f <= hi else f, fs, gs, labels.key(lid), gn,
                                      a1 * n + x, (lid, x, a1, gn, depart, iv)))

    found, best = -1, float("inf")
    if labels.accepts(0):
        found = 0
    elif not spt.hopeless:  # no acceptable arrival: nothing to search (tested on its own)
        expand(0, h[graph.start])
    while heap:
        item = heappop(heap)
        if best <= item[0]:
            break
        lid, x, a1, gn, depart, iv = item[-1]
        if labels.status[lid] == DEAD or labels.dominated(iv, a1, gn):
            continue
        if not valid(labels.rec[lid][0], x):
            continue
        nid = labels.add(iv, x, a1, gn, lid, depart)
        if labels.accepts(nid):
            if item[0] < best:
                best, found = item[0], nid
            continue
        expand(nid, item[0])
    if found < 0:
        return Status.NO_SOLUTION, [], float("inf"), expansions
    return Status.SOLVED, labels.path(found), labels.rec[found][2], expansions


@settings(max_examples=200, deadline=None)
@given(seed=seeds, dim=st.sampled_from([3, 7]), exact=st.booleans(), k=st.integers(0, 12),
       eps=st.sampled_from([1.0, 2.0]), wait_cost=st.sampled_from([0.0, 1.0]),
       p_invalid=st.sampled_from([0.0, 0.3, 0.6]), ranges=st.booleans(),
       deadline_slack=st.sampled_from([None, 0, 2]))
def test_leastar_repeats_the_per_edge_queue(seed, dim, exact, k, eps, wait_cost, p_invalid, ranges,
                                            deadline_slack):
    """LEA*'s loops (constraint-free and space-time) queue a label's out-edges as
    one run (a heap, popped in key order) and skip what they know to be
    dominated: they must evaluate the same edges in the same order, and return
    the same path, cost and expansions, as the per-edge queue does, with and
    without constraints (points, open ranges, arrival deadlines, waits charged
    or free)."""
    toy = Toy(seed, n=30, dim=dim, exact=exact, p_invalid=p_invalid)
    gr = toy.graph
    items = set(random_constraints(toy, seed, k, False)) if k else set()
    plain = astar(gr, toy.valid)
    vs = plain.vertices if plain.solved else [gr.start]
    rng = np.random.default_rng(seed)
    if ranges and k:
        for _ in range(max(1, k // 3)):
            i = int(rng.integers(0, len(vs)))
            u = vs[i]
            v = vs[i + 1] if i + 1 < len(vs) and rng.random() < 0.7 else u
            if not v == gr.goal == u:
                items.add((u, v, int(rng.integers(0, 8)), FOREVER))
    by = None if deadline_slack is None or not k else len(vs) - 1 + deadline_slack
    cons = ConstraintSet(frozenset(items), by) if k else None
    toy.reset()
    res = leastar(gr, toy.valid, eps=eps, constraints=cons, wait_cost=wait_cost)
    calls = toy.calls
    toy.reset()
    status, path, cost, expansions = leastar_per_edge(gr, EdgeMemo(toy.valid), eps, cons, wait_cost)
    assert calls == toy.calls
    assert res.status is status and res.vertices == path
    if res.solved:
        assert res.cost == cost
    assert res.stats.vertex_expansions == expansions


@settings(max_examples=100, deadline=None)
@given(seed=seeds, k=st.integers(1, 12), ranges=st.booleans(),
       deadline_slack=st.sampled_from([None, 0, 2]), wait_cost=st.sampled_from([0.0, 1.0]))
def test_successors_follow_the_general_rule(seed, k, ranges, deadline_slack, wait_cost):
    """``SpaceTime.successors`` takes shortcuts for the moves no constraint
    touches; they must give exactly the moves, in the order, that the general
    rule (``_moves_to`` for every neighbour below the horizon) gives, at every
    vertex and arrival time, with move, wait, open-range and deadline constraints."""
    toy = Toy(seed, n=30, dim=3, p_invalid=0.0)
    gr = toy.graph
    rng = np.random.default_rng(seed)
    items = set(random_constraints(toy, seed, k, False))
    # Vertices with neighbours: a vertex drawn from all of them may have none, and a
    # k = 1 draw then constrained no edge (seed 1237736).
    linked = [v for v in range(gr.num_vertices) if len(gr.neighbors(v)[0])]
    for _ in range(k):  # constrained edges out of vertices with many other neighbours
        u = int(rng.choice(linked))
        x = int(rng.choice(gr.neighbors(u)[0].tolist()))
        items.add((u, x, int(rng.integers(0, 10)), FOREVER) if ranges else
                  (u, x, int(rng.integers(0, 10))))
    by = None if deadline_slack is None else 6 + deadline_slack
    spt = SpaceTime(gr.num_vertices, gr.goal, ConstraintSet(frozenset(items), by), wait_cost)
    assert spt.moves_out
    for v in range(gr.num_vertices):
        ids, lens = (arr.tolist() for arr in gr.neighbors(v))
        for a in range(spt.horizon):
            wv = spt.waits.get(v, [])
            last = next((t for t in wv if t >= a), spt.horizon)
            expected: list = []
            for x, w in zip(ids, lens):
                spt._moves_to(expected, v, x, w, a, last)
            assert spt.successors(v, a, ids, lens) == expected, (v, a)


@settings(max_examples=60, deadline=None)
@given(seed=seeds, slack=st.sampled_from([0, 1, 2]), wait_cost=st.sampled_from([0.0, 1.0]))
def test_arrival_deadline_evaluates_no_dead_end(seed, slack, wait_cost):
    """With an arrival deadline, a move that reaches a vertex other than the goal
    at the deadline leads nowhere: A* and LEA* never evaluate one (a move u -> x
    arrives no earlier than x's hop distance from the start)."""
    toy = Toy(seed, n=40, dim=3, p_invalid=0.2)
    gr = toy.graph
    plain = astar(gr, toy.valid)
    if not plain.solved:
        return
    by = len(plain.vertices) - 1 + slack
    cons = ConstraintSet(frozenset({(gr.goal, gr.goal, 0)}), by)
    hops = {gr.start: 0}
    frontier = [gr.start]
    while frontier:
        nxt = []
        for u in frontier:
            for x in gr.neighbors(u)[0].tolist():
                if x not in hops:
                    hops[x] = hops[u] + 1
                    nxt.append(x)
        frontier = nxt
    for search in (astar, leastar):
        toy.reset()
        res = search(gr, toy.valid, constraints=cons, wait_cost=wait_cost)
        assert res.solved
        assert all(x == gr.goal or hops[x] <= by - 1 for _, x in toy.calls), search.__name__


@pytest.mark.parametrize("search", [astar, leastar])
def test_contradictory_goal_constraints_evaluate_nothing(search):
    """A goal wait through the arrival deadline (CBS's two target-conflict
    branches, inherited by one node), or forbidden forever: no arrival can end
    the plan, so the search answers no solution without evaluating an edge."""
    toy = Toy(3, n=30, dim=3, p_invalid=0.0)
    gr = toy.graph
    plain = search(gr, toy.valid)
    assert plain.solved
    for cons in (ConstraintSet(frozenset({(gr.goal, gr.goal, 5)}), 5),
                 ConstraintSet(frozenset({(gr.goal, gr.goal, 2, FOREVER)}))):
        toy.reset()
        res = search(gr, toy.valid, constraints=cons)
        assert res.status is Status.NO_SOLUTION and toy.calls == []
        assert spacetime_reference(toy, cons) == float("inf")
    toy.reset()  # one step later the deadline leaves room: solved as before
    cons = ConstraintSet(frozenset({(gr.goal, gr.goal, 5)}), 6 + len(plain.vertices))
    res = search(gr, toy.valid, constraints=cons)
    assert res.solved and toy.calls
