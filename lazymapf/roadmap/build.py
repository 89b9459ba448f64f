"""Roadmap construction: SparseSampling vertices, PRM*-style radius connection,
self-collision check of every edge (optionally spread over processes)."""

from __future__ import annotations

import os
import sys
import threading
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree
from tqdm import tqdm

from robots import Robot, RobotSpec, load_robot

from ..evaluator import Evaluator
from .graph import Roadmap
from .params import RoadmapParams, check_budget
from .sampling import self_collision_evaluator, sparse_sampling
from .storage import FORMAT_VERSION

# Edges per task: large enough to amortise pickling and scheduling, small
# enough to balance the load and keep the progress bar moving.
CHUNK = 2000
# Below this many edges a process pool costs more to start than it saves.
PARALLEL_THRESHOLD = 20000


def connect(vertices: np.ndarray, radius: float) -> np.ndarray:
    """Every vertex pair within L1 distance ``radius``: (E, 2) int64, u < v, sorted."""
    vertices = np.asarray(vertices, dtype=np.float64)
    if len(vertices) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = cKDTree(vertices).query_pairs(radius, p=1, output_type="ndarray").astype(np.int64)
    pairs.sort(axis=1)
    # query_pairs makes no promise about order; sorting makes the result canonical.
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].reshape(-1, 2)


# How often a worker looks whether the process that started it is still there.
PARENT_POLL_S = 0.25


def _die_with_parent(parent: int) -> None:
    """Process-pool initializer: exit as soon as the parent process is gone.

    A parent killed by SIGKILL cannot shut its pool down; without this its
    workers would go on checking edges for minutes, holding the parent's
    stdout and stderr open (a caller waiting for them would hang too).
    """
    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="lazymapf-parent-watch", daemon=True).start()


@lru_cache(maxsize=4)
def _worker_evaluator(spec: RobotSpec, resolution: float) -> Evaluator:
    # The per-process cache: a worker loads its robot once, not per chunk.
    return self_collision_evaluator(load_robot(spec), resolution)


def check_motions(spec: RobotSpec, resolution: float, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Self-collision validity of the motions q0[k] -> q1[k]: a bool array.

    Module-level and fed only a spec and arrays, so any Executor (process
    pool, dask) can ship it.
    """
    return _worker_evaluator(spec, float(resolution)).motions_valid(0, q0, q1)


def check_edges(robot: Robot, vertices: np.ndarray, edges: np.ndarray, resolution: float,
                executor: Executor | None = None, progress: bool = True) -> np.ndarray:
    """Validity mask of ``edges`` under self-collision.

    With ``executor=None`` a local process pool is used when there are many
    edges and the work is done here otherwise. The result does not depend on
    how the work was split.
    """
    m = len(edges)
    valid = np.zeros(m, dtype=bool)
    if m == 0:
        return valid
    bounds = list(range(0, m, CHUNK)) + [m]
    chunks = list(zip(bounds[:-1], bounds[1:]))
    show = progress and sys.stderr.isatty()
    bar = tqdm(total=m, desc=f"checking edges {robot.name}", unit="e", disable=not show,
               leave=False)
    own = None
    if executor is None and m >= PARALLEL_THRESHOLD and (os.cpu_count() or 1) > 1:
        executor = own = ProcessPoolExecutor(max_workers=os.cpu_count(), initializer=_die_with_parent,
                                             initargs=(os.getpid(),))
    try:
        if executor is None:
            for a, b in chunks:
                valid[a:b] = check_motions(robot.spec, resolution, vertices[edges[a:b, 0]],
                                           vertices[edges[a:b, 1]])
                bar.update(b - a)
        else:
            futures = {executor.submit(check_motions, robot.spec, resolution,
                                       vertices[edges[a:b, 0]], vertices[edges[a:b, 1]]): (a, b)
                       for a, b in chunks}
            for fut in as_completed(futures):
                a, b = futures[fut]
                valid[a:b] = fut.result()
                bar.update(b - a)
    finally:
        bar.close()
        if own is not None:
            own.shutdown()
    return valid


def build_roadmap(robot: Robot, params: RoadmapParams, executor: Executor | None = None,
                  progress: bool = True, initial: Roadmap | np.ndarray | None = None) -> Roadmap:
    """Build a self-collision-free roadmap for ``robot``.

    Vertices by SparseSampling (``initial``: densify an earlier roadmap's
    vertex set, every earlier vertex kept); edges between all pairs within
    ``params.radius`` (L1) whose straight motion is free of self-collision.
    """
    check_budget(robot, params)
    t0 = time.perf_counter()
    init = initial.vertices if isinstance(initial, Roadmap) else initial
    if progress:
        # One line whatever stderr is: a build takes seconds to minutes, and without a
        # terminal (a log, CI) the progress bars below are not drawn.
        print(f"building {robot.name} roadmap N={params.n} (m_dist {params.m_dist:.3g}, "
              f"radius {params.radius:.3g}, seed {params.seed}) ...", file=sys.stderr, flush=True)
    vertices = sparse_sampling(robot, params.n, params.m_dist, params.max_count, params.seed,
                               initial=init, progress=progress)
    t_sample = time.perf_counter() - t0
    candidates = connect(vertices, params.radius)
    valid = check_edges(robot, vertices, candidates, params.resolution, executor, progress)
    build_time = time.perf_counter() - t0
    meta = {
        "format_version": FORMAT_VERSION,
        "robot_identity": robot.identity,
        "robot": robot.spec.label(),
        "dof": robot.dof,
        "params": params.to_dict(),
        "seed": params.seed,
        "radius": params.radius,
        "initial_vertices": 0 if init is None else len(init),
        "candidate_edges": len(candidates),
        "sampling_time_s": round(t_sample, 3),
        "build_time_s": round(build_time, 3),
    }
    return Roadmap.from_edges(vertices, candidates[valid], meta)
