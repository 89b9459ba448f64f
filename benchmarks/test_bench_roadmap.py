"""Roadmap building: seconds per build, with vertex/edge counts as extra info.

Small sizes so the suite runs in minutes; the N = 10000 / 40000 numbers in
benchmarks/README.md come from ``lazymapf roadmap build`` (see there).

Run: ``make bench`` or ``.venv/bin/python -m pytest benchmarks/test_bench_roadmap.py --benchmark-enable``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from lazymapf.roadmap import RoadmapParams, build_roadmap
from robots import load_robot


@pytest.mark.parametrize("n", [300, 1000])
@pytest.mark.parametrize("name", ["panda", "iiwa14"])
def test_build(benchmark, name, n):
    robot = load_robot(name)
    params = RoadmapParams.for_robot(robot, n=n)
    rm = benchmark.pedantic(build_roadmap, args=(robot, params), kwargs={"progress": False},
                            rounds=1, iterations=1)
    adj = csr_matrix((np.ones_like(rm.lengths), rm.indices, rm.indptr),
                     shape=(rm.num_vertices, rm.num_vertices))
    _, labels = connected_components(adj, directed=False)
    benchmark.extra_info.update(
        vertices=rm.num_vertices, edges=rm.num_edges,
        mean_degree=float(np.diff(rm.indptr).mean()),
        largest_component=float(np.bincount(labels).max() / rm.num_vertices))
