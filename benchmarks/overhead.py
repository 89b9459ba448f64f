"""Where the query time outside collision checks goes (issue 18, search overhead).

Plans the 3 Panda 8-box tabletop queries (generator seed 208) with LEA* and
LazySP and the 3-Panda work cells q00-q04 with CBLS (eps 1), deferred
certification, N = 10000 by default, a fresh evaluator per run with its
checkers and certificates built before the clock, and prints per planner the
median query time, the share outside collision checks (``1 - evaluator time /
query time``, median per query and pooled) and, per query, the pooled time of
the parts below outside the checks they make and in them:

- ``query graphs``: attaching start and goal (``QueryGraph.__init__``);
- ``heuristic``: the first heuristic of a graph (inside the first search; the
  roadmap heuristic's Dijkstra);
- ``root searches``: the constraint-free searches with their completion steps
  (``completion.solve_root``; the heuristic is in there);
- ``constrained LEA*``: CBLS's space-time replanning (``leastar_core``);
- ``LazySP rounds``: its A* runs on the lazy graph (``astar_plain``);
- ``conflicts``, ``certify answer``: the arm-pair scan and the deferred
  certificates' bookkeeping.

It wraps those functions in place (a few hundred calls per query, so the
wrapping costs little); run it on another tree with ``PYTHONPATH=TREE``, e.g.
alternating with the tree of an older commit, to compare:

    nice -n 5 .venv/bin/python benchmarks/overhead.py --runs 3

``--cells 20`` plans all twenty 3-Panda cells (the CBLS median of issue 18's
target), ``--profile OUT`` writes a cProfile of every run (``pstats``).
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import importlib
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

from lazymapf.evaluator import Evaluator
from lazymapf.scenegen import generate
from lazymapf.session import Session

HERE = Path(__file__).parent
PARTS = {  # label: (module, attribute path)
    "query graphs": ("lazymapf.roadmap.graph", "QueryGraph.__init__"),
    "heuristic": ("lazymapf.roadmap.graph", "QueryGraph.heuristic"),
    "root searches": ("lazymapf.multi.cbs", "solve_root"),
    "root searches ": ("lazymapf.planners", "solve_root"),
    "constrained LEA*": ("lazymapf.search.leastar", "leastar_core"),
    "LazySP rounds": ("lazymapf.search.lazysp", "astar_plain"),
    "conflicts": ("lazymapf.multi.conflicts", "FirstConflict.find"),
    "certify answer": ("lazymapf.problem", "certify_answer"),
}


class Parts:
    """Wall and check time spent inside the wrapped functions."""

    def __init__(self) -> None:
        self.evaluator: Evaluator | None = None
        self.acc: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0])

    def wrap(self, label: str, module: str, path: str) -> None:
        owner = importlib.import_module(module)
        *outer, name = path.split(".")
        for part in outer:
            owner = getattr(owner, part)
        fn = getattr(owner, name)

        @functools.wraps(fn)
        def timed(*args, **kwargs):
            ev = self.evaluator
            c0, t0 = ev.counters.time_s if ev else 0.0, time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                row = self.acc[label.strip()]
                row[0] += time.perf_counter() - t0
                row[1] += (ev.counters.time_s if ev else 0.0) - c0
        setattr(owner, name, timed)


def plan_once(parts: Parts, scene, planner: str, n: int, eps: float,
              profiler: cProfile.Profile | None = None) -> tuple[float, float]:
    s = Session(scene)
    overrides = {"n": n, "eps": eps, "certified": True, "shortcut": False,
                 "deferred_certification": True}
    name, settings = s.settings(planner, overrides)
    pl = s.planner(name, settings)
    ev = Evaluator(s.world, resolution=settings.resolution, certified=True)
    ev.prepare(pairs=s.problem.num_arms > 1, certificates=True)
    parts.evaluator = ev
    before = ev.stats()
    if profiler:
        profiler.enable()
    plan = pl.plan(s.problem, ev, settings)
    if profiler:
        profiler.disable()
    parts.evaluator = None
    if not plan.solved:
        raise RuntimeError(f"{planner} did not solve {scene}")
    return plan.time_s, ev.stats().minus(before).time_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--runs", type=int, default=3, help="runs per query")
    ap.add_argument("--planners", nargs="*", default=["leastar", "lazysp", "cbls"])
    ap.add_argument("--cells", type=int, default=5, help="3-Panda work cells q00.. for CBLS")
    ap.add_argument("--profile", metavar="OUT", help="write a cProfile of the runs here")
    args = ap.parse_args()
    profiler = cProfile.Profile() if args.profile else None
    singles = generate("tabletop", "panda", 3, 208, boxes=8)
    cells = sorted((HERE / "scenes/workcell-3xpanda-b4-s303").glob("scene_q*.toml"))[:args.cells]
    import lazymapf
    print(f"tree: {Path(lazymapf.__file__).parent.parent}", file=sys.stderr)
    for planner in args.planners:
        parts = Parts()
        for label, (module, path) in PARTS.items():
            parts.wrap(label, module, path)
        scenes = cells if planner == "cbls" else singles
        per_query, total, checks = [], 0.0, 0.0
        for scene in scenes:
            runs = [plan_once(parts, scene, planner, args.n, 1.0, profiler)
                    for _ in range(args.runs)]
            per_query.append(runs)
            total += sum(t for t, _ in runs)
            checks += sum(c for _, c in runs)
        count = sum(len(r) for r in per_query)
        median = statistics.median(statistics.median(t for t, _ in r) for r in per_query)
        share = statistics.median(statistics.median(1 - c / t for t, c in r) for r in per_query)
        print(f"{planner}: median query {median * 1e3:.0f} ms, outside checks {share * 100:.0f} % "
              f"(pooled {(1 - checks / total) * 100:.0f} %, {(total - checks) / count * 1e3:.1f} ms "
              f"per query)")
        for label, (wall, inside) in sorted(parts.acc.items(), key=lambda kv: kv[1][1] - kv[1][0]):
            print(f"    {label:18s} {(wall - inside) / count * 1e3:6.1f} ms outside checks, "
                  f"{inside / count * 1e3:6.1f} ms in checks per query")
        # Undo the wrapping before the next planner (fresh imports keep one layer each).
        for label, (module, path) in PARTS.items():
            owner = importlib.import_module(module)
            *outer, name = path.split(".")
            for part in outer:
                owner = getattr(owner, part)
            setattr(owner, name, getattr(owner, name).__wrapped__)
    if profiler:
        profiler.dump_stats(args.profile)


if __name__ == "__main__":
    main()
