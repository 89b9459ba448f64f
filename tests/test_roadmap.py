"""Roadmap building, storage, cache, query attachment and the roadmap commands."""

from __future__ import annotations

import argparse
import logging
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from lazymapf.evaluator import Evaluator
from lazymapf.roadmap import (
    QueryGraph,
    Roadmap,
    RoadmapFileError,
    RoadmapParams,
    build_roadmap,
    connect,
    get_roadmap,
    load_roadmap,
    save_roadmap,
    sparse_sampling,
)
from lazymapf.roadmap import build as build_mod
from lazymapf.roadmap import build as build_mod
from lazymapf.roadmap import storage as storage_mod
from lazymapf.roadmap.cache import cache_path, default_cache_dir
from lazymapf.roadmap.commands import add_roadmap_commands
from lazymapf.roadmap.params import PAPER_TABLE, REFERENCE_EXTENTS, paper_defaults, scale_length
from lazymapf.world import World, se3
from robots import load_robot

ARRAYS = ("vertices", "indptr", "indices", "lengths")


@pytest.fixture(scope="module")
def robot():
    return load_robot("panda")


@pytest.fixture(scope="module")
def params(robot):
    return RoadmapParams.for_robot(robot, n=200, resolution=0.1)


@pytest.fixture(scope="module")
def roadmap(robot, params):
    return build_roadmap(robot, params, progress=False)


def fresh_evaluator(robot, resolution):
    return Evaluator(World([(robot, se3([0, 0, 0]))], []), resolution=resolution, cache=False)


def snapshot(rm: Roadmap) -> dict[str, np.ndarray]:
    return {k: getattr(rm, k).copy() for k in ARRAYS}


def assert_same_arrays(a: Roadmap, b: Roadmap) -> None:
    for k in ARRAYS:
        x, y = getattr(a, k), getattr(b, k)
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), k


# -- vertices ----------------------------------------------------------------
def test_vertices_spaced_and_self_collision_free(robot, params, roadmap):
    v = roadmap.vertices
    assert v.shape == (params.n, robot.dof)
    assert pdist(v, "cityblock").min() >= params.m_dist
    assert np.all(v >= robot.lower) and np.all(v <= robot.upper)
    ev = fresh_evaluator(robot, params.resolution)
    assert all(ev.config_valid(0, q) for q in v)


def test_sampling_stops_at_max_count(robot):
    # A huge m_dist leaves room for few vertices: sampling must end by rejections.
    v = sparse_sampling(robot, 1000, m_dist=25.0, max_count=50, seed=3, progress=False)
    assert 1 <= len(v) < 1000
    assert len(v) == 1 or pdist(v, "cityblock").min() >= 25.0


def test_same_seed_identical_other_seed_differs(robot):
    a = sparse_sampling(robot, 120, 3.0, seed=7, progress=False)
    b = sparse_sampling(robot, 120, 3.0, seed=7, progress=False)
    c = sparse_sampling(robot, 120, 3.0, seed=8, progress=False)
    assert a.tobytes() == b.tobytes()
    assert a.shape == c.shape and not np.array_equal(a, c)


def test_densification_keeps_old_vertices(robot, roadmap, params):
    old = roadmap.vertices
    m_new = params.m_dist * 0.8
    dense = sparse_sampling(robot, len(old) + 150, m_new, seed=1, initial=old, progress=False)
    assert len(dense) == len(old) + 150
    assert dense[:len(old)].tobytes() == old.tobytes()
    new = dense[len(old):]
    assert pdist(new, "cityblock").min() >= m_new
    assert np.abs(new[:, None, :] - old[None, :, :]).sum(axis=2).min() >= m_new
    # build_roadmap densifies from a Roadmap as well.
    rm = build_roadmap(robot, params.replace(n=len(old) + 20, m_dist=m_new), progress=False,
                       initial=roadmap)
    assert rm.vertices[:len(old)].tobytes() == old.tobytes()
    assert rm.meta["initial_vertices"] == len(old)


# -- edges -------------------------------------------------------------------
def test_connect_matches_brute_force():
    rng = np.random.default_rng(0)
    v = rng.uniform(-1, 1, size=(80, 4))
    d = np.abs(v[:, None] - v[None]).sum(axis=2)
    want = np.argwhere(np.triu(d <= 1.5, k=1))
    got = connect(v, 1.5)
    assert got.dtype == np.int64 and np.array_equal(got, want)


def test_edges_within_radius_and_self_collision_free(robot, params, roadmap):
    ev = fresh_evaluator(robot, params.resolution)
    edges = roadmap.edge_list()
    assert len(edges) > 0
    v = roadmap.vertices
    assert np.abs(v[edges[:, 0]] - v[edges[:, 1]]).sum(axis=1).max() <= params.radius
    assert all(ev.motion_valid(0, v[a], v[b]) for a, b in edges)
    # The candidates that were dropped really are in self-collision.
    stored = {tuple(e) for e in edges.tolist()}
    dropped = [e for e in connect(v, params.radius).tolist() if tuple(e) not in stored]
    assert len(dropped) == roadmap.meta["candidate_edges"] - len(edges)
    assert not any(ev.motion_valid(0, v[a], v[b]) for a, b in dropped)


def test_csr_symmetric_with_l1_lengths(roadmap):
    n = roadmap.num_vertices
    src = np.repeat(np.arange(n), np.diff(roadmap.indptr))
    fwd = set(zip(src.tolist(), roadmap.indices.tolist()))
    assert fwd == {(b, a) for a, b in fwd}
    assert all(a != b for a, b in fwd)
    l1 = np.abs(roadmap.vertices[src] - roadmap.vertices[roadmap.indices]).sum(axis=1)
    np.testing.assert_array_equal(roadmap.lengths, l1)
    assert roadmap.num_edges == len(fwd) // 2


def test_serial_equals_process_pool(robot, params, roadmap, monkeypatch):
    # Small chunks, so that the work really is split over both workers.
    monkeypatch.setattr(build_mod, "CHUNK", 97)
    with ProcessPoolExecutor(2) as pool:
        rm = build_roadmap(robot, params, executor=pool, progress=False)
    assert_same_arrays(rm, roadmap)
    # The default: a local pool once there are enough edges.
    monkeypatch.setattr(build_mod, "PARALLEL_THRESHOLD", 1)
    assert_same_arrays(build_roadmap(robot, params, progress=False), roadmap)


def test_meta(robot, params, roadmap):
    m = roadmap.meta
    assert m["robot_identity"] == robot.identity and m["robot"] == "panda"
    assert m["params"] == params.to_dict() and m["seed"] == params.seed
    assert m["format_version"] == storage_mod.FORMAT_VERSION and m["build_time_s"] >= 0
    assert roadmap.radius == params.radius


# -- params ------------------------------------------------------------------
def test_paper_table_and_reference_scaling():
    for n, (m, r) in PAPER_TABLE.items():
        assert paper_defaults(n) == pytest.approx((m, r))
    m_mid, r_mid = paper_defaults(2000)
    assert 2.7 < m_mid < 3.0 and 4.5 < r_mid < 5.0
    small, big = paper_defaults(200), paper_defaults(80000)
    assert small[0] > 3.0 and big[0] < 2.0
    # The reference arm's own box maps every length to itself.
    lo, up = -REFERENCE_EXTENTS / 2, REFERENCE_EXTENTS / 2
    for x in (2.0, 3.0, 5.0):
        assert scale_length(x, lo, up) == pytest.approx(x, rel=1e-3)
    # A box twice as wide in every joint doubles lengths.
    assert scale_length(3.0, 2 * lo, 2 * up) == pytest.approx(6.0, rel=1e-2)


def test_paper_arm_gets_the_paper_values():
    iiwa = load_robot("iiwa14")
    for n in (5000, 10000, 40000):  # above the degree floor
        p = RoadmapParams.for_robot(iiwa, n=n)
        assert (p.m_dist, p.radius) == pytest.approx(PAPER_TABLE[n], rel=2e-3)
    assert RoadmapParams.for_robot(iiwa, n=1000).m_dist == pytest.approx(3.0, rel=2e-3)


def test_params_validation_and_overrides(robot):
    p = RoadmapParams.for_robot(robot, n=500, seed=4, radius=4.0)
    assert p.seed == 4 and p.radius == 4.0 and p.n == 500
    again = RoadmapParams.from_dict(p.to_dict())
    assert again == p and again.digest() == p.digest()
    assert p.digest() != p.replace(seed=5).digest()
    for bad in ({"n": 0}, {"radius": 0.0}, {"m_dist": float("nan")}, {"max_count": 0},
                {"resolution": -1.0}):
        with pytest.raises(ValueError):
            p.replace(**bad)


# -- storage -----------------------------------------------------------------
def test_save_load_round_trip(tmp_path, robot, params, roadmap):
    path = save_roadmap(roadmap, tmp_path / "rm.npz")
    rm = load_roadmap(path, expect_identity=robot.identity, expect_params=params)
    assert_same_arrays(rm, roadmap)
    assert rm.meta == roadmap.meta
    assert [p.name for p in tmp_path.iterdir()] == ["rm.npz"]  # no temp file left behind


def test_corrupted_file_refused(tmp_path, roadmap):
    path = save_roadmap(roadmap, tmp_path / "rm.npz")
    data = bytearray(path.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 8] = bytes(b ^ 0xFF for b in data[mid:mid + 8])
    path.write_bytes(bytes(data))
    with pytest.raises(RoadmapFileError, match="rm.npz"):
        load_roadmap(path)


def test_truncated_file_refused(tmp_path, roadmap):
    path = save_roadmap(roadmap, tmp_path / "rm.npz")
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(RoadmapFileError, match="rm.npz"):
        load_roadmap(path)


def test_mismatch_refused(tmp_path, robot, params, roadmap, monkeypatch):
    path = save_roadmap(roadmap, tmp_path / "rm.npz")
    with pytest.raises(RoadmapFileError, match="identity"):
        load_roadmap(path, expect_identity="0" * 64)
    with pytest.raises(RoadmapFileError, match="params"):
        load_roadmap(path, expect_params=params.replace(seed=99))
    with pytest.raises(RoadmapFileError, match="no such file"):
        load_roadmap(tmp_path / "missing.npz")
    monkeypatch.setattr(storage_mod, "FORMAT_VERSION", 99)
    save_roadmap(roadmap, tmp_path / "v99.npz")
    monkeypatch.undo()
    with pytest.raises(RoadmapFileError, match="version"):
        load_roadmap(tmp_path / "v99.npz")
    assert issubclass(RoadmapFileError, ValueError)


# -- cache -------------------------------------------------------------------
def test_default_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "a"))
    assert default_cache_dir() == tmp_path / "a"
    monkeypatch.delenv("LAZYMAPF_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert default_cache_dir() == tmp_path / "x" / "lazymapf"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert str(default_cache_dir()).endswith(".cache/lazymapf")


def test_get_roadmap_caches_and_rebuilds_after_corruption(tmp_path, robot, monkeypatch, caplog):
    p = RoadmapParams.for_robot(robot, n=40, resolution=0.1)
    first = get_roadmap(robot, p, cache_dir=tmp_path, progress=False)
    path = cache_path(robot, p, tmp_path)
    assert path.is_file()
    assert cache_path(robot, p.replace(seed=1), tmp_path) != path

    def no_build(*a, **k):
        raise AssertionError("should have loaded from the cache")

    monkeypatch.setattr(build_mod, "build_roadmap", no_build)
    assert_same_arrays(get_roadmap(robot, p, cache_dir=tmp_path), first)
    monkeypatch.undo()

    path.write_bytes(path.read_bytes()[:100])
    with caplog.at_level(logging.WARNING, logger="lazymapf.roadmap.cache"):
        again = get_roadmap(robot, p, cache_dir=tmp_path, progress=False)
    assert "rebuilding" in caplog.text
    assert_same_arrays(again, first)
    assert_same_arrays(load_roadmap(path), first)


# -- query attachment --------------------------------------------------------
def _free_config(robot, rng):
    ev = fresh_evaluator(robot, 0.1)
    while True:
        q = robot.sample_uniform(rng)
        if ev.config_valid(0, q):
            return q


def test_query_graph_attaches_without_touching_roadmap(robot, roadmap):
    rng = np.random.default_rng(5)
    before = snapshot(roadmap)
    q0, q1 = _free_config(robot, rng), _free_config(robot, rng)
    qg = QueryGraph(roadmap, [q0, q1])
    n, r = roadmap.num_vertices, roadmap.radius
    assert (qg.start, qg.goal) == (n, n + 1) and qg.num_vertices == n + 2
    for vid, q in ((qg.start, q0), (qg.goal, q1)):
        d = np.abs(roadmap.vertices - q).sum(axis=1)
        near = set(np.flatnonzero(d <= r).tolist())
        ids, lens = qg.neighbors(vid)
        assert set(ids.tolist()) & set(range(n)) == near and near
        for u, length in zip(ids.tolist(), lens.tolist()):
            assert length == pytest.approx(np.abs(qg.config(u) - q).sum())
            assert vid in qg.neighbors(u)[0].tolist()  # attached both ways
    for k, a in before.items():
        assert getattr(roadmap, k).tobytes() == a.tobytes(), k


def _reference_distances(graph: QueryGraph, goal: int, without: int | None = None) -> np.ndarray:
    """Dijkstra over the query graph's own adjacency (every vertex's neighbours),
    optionally without one vertex."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    rows, cols, vals = [], [], []
    for u in range(graph.num_vertices):
        ids, lens = graph.neighbors(u)
        keep = (ids != without) if u != without else np.zeros(len(ids), bool)
        rows += [u] * int(keep.sum())
        cols += ids[keep].tolist()
        vals += lens[keep].tolist()
    m = coo_matrix((vals, (rows, cols)), shape=(graph.num_vertices,) * 2).tocsr()
    d = dijkstra(m, directed=True, indices=goal)
    if without is not None:
        d[without] = np.inf
    return d


def test_lazy_distances_are_the_query_graphs_shortest_paths(robot, roadmap):
    """The roadmap heuristic: exact shortest paths on the query graph (extra vertices
    included, also where they shorten the roadmap's own ways); around the start, the
    documented bound: admissible, never below L1, and consistent on every edge."""
    rng = np.random.default_rng(4)
    lo, hi = robot.lower, robot.upper
    qg = QueryGraph(roadmap, [rng.uniform(lo, hi), rng.uniform(lo, hi)])
    n = roadmap.num_vertices
    before = qg.lazy_distances(qg.goal)
    np.testing.assert_allclose(before, _reference_distances(qg, qg.goal), rtol=1e-12)
    # A straight chain between the two roadmap vertices farthest apart on the roadmap:
    # shorter than the roadmap's way between them, so it shortens roadmap vertices' ways.
    far = int(np.argmax(np.where(np.isfinite(before[:n]), before[:n], -1)))
    near = int(np.argmin(before[:n]))
    a, b = roadmap.vertices[far], roadmap.vertices[near]
    chain = a + np.linspace(0, 1, 12)[1:-1, None] * (b - a)
    links = [(far, -1)] + [(-k - 1, -k - 2) for k in range(len(chain) - 1)] + [(-len(chain), near)]
    qg.augment(chain, links)
    after = qg.lazy_distances(qg.goal)
    ref = _reference_distances(qg, qg.goal)
    np.testing.assert_allclose(after, ref, rtol=1e-12)
    assert (after[:n] < before[:n] - 1e-9).any()
    without = _reference_distances(qg, qg.goal, without=qg.start)
    np.testing.assert_allclose(qg.lazy_distances(qg.goal, without=qg.start), without, rtol=1e-12)
    # The bound: exact without the start, and through it L1 to the start plus its distance.
    bound = qg.lazy_bound(qg.goal)
    l1_start = np.abs(qg.all_configs - qg.config(qg.start)).sum(axis=1)
    expected = np.minimum(without, l1_start + ref[qg.start])
    expected[qg.start] = ref[qg.start]
    np.testing.assert_allclose(bound, expected, rtol=1e-12)
    assert np.all(bound <= ref + 1e-9)
    h = qg.heuristic(qg.goal)
    l1 = np.abs(qg.all_configs - qg.config(qg.goal)).sum(axis=1)
    reach = np.isfinite(ref)
    assert np.all(np.asarray(h) >= l1 - 1e-12)
    assert np.all(np.asarray(h)[reach] <= np.maximum(ref, l1)[reach] + 1e-9)
    for u in range(qg.num_vertices):
        ids, lens = qg.neighbors(u)
        assert all(h[u] <= w + h[v] + 1e-9 for v, w in zip(ids.tolist(), lens.tolist()))
    plain = QueryGraph(roadmap, [qg.config(qg.start), qg.config(qg.goal)], heuristic="l1")
    assert plain.heuristic(plain.goal) == pytest.approx(
        np.abs(plain.all_configs - plain.config(plain.goal)).sum(axis=1).tolist(), rel=1e-12)
    with pytest.raises(ValueError, match="heuristic"):
        QueryGraph(roadmap, [qg.config(qg.start), qg.config(qg.goal)], heuristic="euclid")


def test_neighbor_lists_follow_the_graph(robot, roadmap):
    """The searches' list form of ``neighbors``: the same ids and lengths for every
    vertex, kept per vertex, and renewed where ``augment`` adds edges (fails if the
    kept lists outlived the augmentation)."""
    rng = np.random.default_rng(8)
    lo, hi = robot.lower, robot.upper
    qg = QueryGraph(roadmap, [rng.uniform(lo, hi), rng.uniform(lo, hi)])

    def same_everywhere():
        for v in range(qg.num_vertices):
            ids, lens = qg.neighbors(v)
            assert qg.neighbor_lists(v) == (ids.tolist(), lens.tolist())

    same_everywhere()
    assert qg.neighbor_lists(qg.start) is qg.neighbor_lists(qg.start)  # kept
    near = int(qg.neighbor_lists(qg.goal)[0][0])
    before = list(qg.neighbor_lists(near)[0])
    new = qg.augment(qg.config(near)[None, :] + 1e-3)
    assert new[0] in qg.neighbor_lists(near)[0] and new[0] not in before
    same_everywhere()


def test_query_graph_fallback_and_vertex_queries(robot, roadmap):
    before = snapshot(roadmap)
    q = _free_config(robot, np.random.default_rng(6))
    qg = QueryGraph(roadmap, [q, roadmap.vertices[3]], radius=1e-3, k_fallback=5, heuristic="l1")
    ids, _ = qg.neighbors(qg.start)
    d = np.abs(roadmap.vertices - q).sum(axis=1)
    assert set(ids.tolist()) == set(np.argsort(d)[:5].tolist())
    assert qg.goal == 3  # a query on a roadmap vertex is that vertex
    h = qg.heuristic(qg.goal, eps=2.0)
    assert h[3] == 0 and h[qg.start] == pytest.approx(2 * np.abs(q - roadmap.vertices[3]).sum())
    for k, a in before.items():
        assert getattr(roadmap, k).tobytes() == a.tobytes(), k


# -- commands ----------------------------------------------------------------
def _run(argv):
    parser = argparse.ArgumentParser(prog="lazymapf")
    add_roadmap_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_commands_build_and_info(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "p.npz"
    assert _run(["roadmap", "build", "--robot", "panda", "--n", "30", "--seed", "2",
                 "--out", str(out), "--no-progress"]) == 0
    assert out.is_file()
    capsys.readouterr()
    assert _run(["roadmap", "info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "vertices: 30" in text and "components:" in text and str(out) in text
    # --robot looks in the cache, which is still empty.
    assert _run(["roadmap", "info", "--robot", "panda", "--n", "30"]) == 2
    assert capsys.readouterr().err.startswith("lazymapf: error: no cached roadmap")


def test_commands_errors(tmp_path, capsys):
    assert _run(["roadmap", "build", "--robot", "no_such_arm"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lazymapf: error:") and err.count("\n") == 1
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    assert _run(["roadmap", "info", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.npz" in err and err.count("\n") == 1


def test_command_densify_keeps_the_coarse_vertices(tmp_path, capsys):
    coarse, fine = tmp_path / "coarse.npz", tmp_path / "fine.npz"
    assert _run(["roadmap", "build", "--robot", "panda", "--n", "40", "--out", str(coarse),
                 "--no-progress"]) == 0
    assert _run(["roadmap", "build", "--robot", "panda", "--n", "80", "--densify", str(coarse),
                 "--out", str(fine), "--no-progress"]) == 0
    a, b = load_roadmap(coarse), load_roadmap(fine)
    assert b.num_vertices > a.num_vertices
    assert b.vertices[:a.num_vertices].tobytes() == a.vertices.tobytes()
    capsys.readouterr()
    # Without --out, or onto a roadmap that is already as large: one clear error.
    assert _run(["roadmap", "build", "--robot", "panda", "--n", "80", "--densify", str(coarse)]) == 2
    assert "--densify needs --out" in capsys.readouterr().err
    assert _run(["roadmap", "build", "--robot", "panda", "--n", "40", "--densify", str(fine),
                 "--out", str(tmp_path / "x.npz")]) == 2
    assert "already has" in capsys.readouterr().err


@pytest.mark.parametrize("dof", [2, 6, 7, 9])
def test_roadmap_l1_scan_is_metric_l1_to_the_bit(dof):
    """Roadmap.l1_to sums columns (fast for up to 7 joints); the query graph's
    edge lengths and heuristic must stay metric.l1_to's to the last bit, or the
    searches' ties could order differently."""
    from lazymapf.metric import l1_to
    rng = np.random.default_rng(dof)
    pts = rng.uniform(-3.0, 3.0, size=(5000, dof))
    pts[:100] = np.round(pts[:100] * 4) / 4  # exact sums too
    rm = Roadmap.from_edges(pts, np.zeros((0, 2), dtype=np.int64))
    for q in (rng.uniform(-3.0, 3.0, size=dof), pts[7], pts[50] + 1e-13):
        assert np.array_equal(rm.l1_to(q), l1_to(pts, q))
