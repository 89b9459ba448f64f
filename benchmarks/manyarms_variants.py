"""CBLS variants on the 6-10 arm cells (issue "many arms"), one CSV row per run.

Runs every chosen variant on the first ``--queries`` queries of each chosen
scene set (``benchmarks/scenes/<set>``, written by ``make_scenes.py --many``),
with the scene's roadmap size, and prints per arm count and variant: success
within the time limit, median and worst time and median CPU time of the timed
part (unsolved runs count as the limit; CPU time is what a loaded machine
changes least), mean cost and median CT nodes over the problems every variant solved,
and which method produced the answers. Rows go to ``--csv`` (appended; a
rerun skips runs already there), so a long sweep can be resumed.

    .venv/bin/python benchmarks/manyarms_variants.py --sets 'ring-8x*' \
        --variants today,default --eps 2 --queries 5 --time-limit 15 --csv out.csv

A variant is a planner name and its options (see ``VARIANTS``);
``rrtconnect`` runs OMPL's RRT-Connect in the composite space with seed 0.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import time
from collections import defaultdict
from pathlib import Path

from tqdm import tqdm

from lazymapf.evaluator import Evaluator
from lazymapf.planners import make_planner, needs_roadmap
from lazymapf.roadmap import RoadmapParams, get_roadmap
from lazymapf.scene import load_scene

HERE = Path(__file__).parent
# name -> (planner, options)
VARIANTS: dict[str, tuple[str, dict]] = {
    "today": ("cbls", {"high_level": "plain", "prioritized": False}),
    "default": ("cbls", {}),
    "incremental": ("cbls", {"high_level": "incremental", "prioritized": False}),
    "bypass": ("cbls", {"high_level": "bypass", "prioritized": False}),
    "no-prioritized": ("cbls", {"prioritized": False}),
    "focal1.2": ("cbls", {"focal_w": 1.2}),
    "prioritized": ("cbls", {"max_ct_nodes": 1}),
    # The fallback before the search cap and the many-arm trigger (session of issue 17, part 1).
    "previous": ("cbls", {"prioritized_searches": 0, "prioritized_from_arms": 0}),
    "cbs-first": ("cbls", {"prioritized_from_arms": 0}),
    "trigger10": ("cbls", {"prioritized_ct_nodes": 10, "prioritized_from_arms": 0}),
    "cbs": ("cbs", {}),
    "rrtconnect": ("rrtconnect", {}),
}
FIELDS = ["variant", "set", "arms", "query", "eps", "certified", "status", "method", "time_s",
          "cost", "ct_nodes", "edge_evaluations", "pair_checks", "pair_cache_hits", "trigger", "fallback_s", "orders", "cpu_s"]


def run_one(variant: str, path: Path, eps: float, time_limit: float, certified: bool) -> dict:
    scene = load_scene(path)
    planner_name, options = VARIANTS[variant]
    options = dict(options)
    max_ct = options.pop("max_ct_nodes", None)
    roadmaps = None
    if needs_roadmap(planner_name):
        by_robot, roadmaps = {}, []
        for arm in scene.world.arms:
            if arm.robot.identity not in by_robot:
                params = RoadmapParams.for_robot(arm.robot, n=scene.roadmap.get("n", 10000))
                by_robot[arm.robot.identity] = get_roadmap(arm.robot, params, progress=False)
            roadmaps.append(by_robot[arm.robot.identity])
    planner = make_planner(planner_name, roadmaps)
    if needs_roadmap(planner_name):
        options.update(eps=eps, max_ct_nodes=max_ct)
    settings = planner.settings_type(time_limit=time_limit, certified=certified, **options)
    # CPU time of the timed part (Planner._solve): on a loaded machine wall time
    # is several times what the same work takes alone; CPU time barely changes.
    cpu, solve = [0.0], planner._solve

    def timed_solve(*args):
        c0 = time.process_time()
        try:
            return solve(*args)
        finally:
            cpu[0] = time.process_time() - c0
    planner._solve = timed_solve
    plan = planner.plan(scene.problem, Evaluator(scene.world, certified=certified), settings)
    s = plan.stats
    return {"status": str(plan.status), "method": plan.extra.get("method", planner_name),
            "time_s": f"{plan.time_s:.4f}", "cost": f"{plan.cost:.4f}" if plan.solved else "",
            "ct_nodes": s.ct_nodes, "edge_evaluations": s.edge_evaluations,
            "pair_checks": s.pair_checks, "pair_cache_hits": s.pair_cache_hits,
            "trigger": plan.extra.get("prioritized_trigger", ""),
            "fallback_s": f"{plan.extra.get('prioritized_time_s', 0.0):.4f}",
            "orders": plan.extra.get("priority_orders_tried", ""), "cpu_s": f"{cpu[0]:.4f}"}


def summarize(rows: list[dict], time_limit: float) -> None:
    by = defaultdict(lambda: defaultdict(dict))  # (arms, eps) -> variant -> problem -> row
    for r in rows:
        by[(int(r["arms"]), r["eps"])][r["variant"]][(r["set"], r["query"])] = r
    for (arms, eps), variants in sorted(by.items()):
        problems = set.union(*(set(v) for v in variants.values()))
        common = [p for p in problems if all(p in v and v[p]["status"] == "solved"
                                            for v in variants.values())]
        print(f"\n{arms} arms, eps {eps}: {len(problems)} problems, {len(common)} solved by all")
        print("| variant | success | median time (s) | worst time (s) | median CPU (s) | mean cost* | "
              "median CT nodes* | methods |")
        print("|---|---|---|---|---|---|---|---|")
        for name, runs in variants.items():
            rs = list(runs.values())
            times = [float(r["time_s"]) if r["status"] == "solved" else time_limit for r in rs]
            # CPU time of solved runs; an unsolved one counts as the limit, like its wall time.
            cpus = [float(r["cpu_s"]) if r["status"] == "solved" and r.get("cpu_s") else time_limit
                    for r in rs]
            solved = [r for r in rs if r["status"] == "solved"]
            methods = defaultdict(int)
            for r in solved:
                methods[r["method"]] += 1
            sub = [runs[p] for p in common]
            cost = statistics.mean(float(r["cost"]) for r in sub) if sub else float("nan")
            ct = statistics.median(int(r["ct_nodes"]) for r in sub) if sub else float("nan")
            print(f"| {name} | {len(solved)}/{len(rs)} | {statistics.median(times):.3f} | "
                  f"{max(times):.3f} | {statistics.median(cpus):.3f} | {cost:.2f} | {ct:g} | "
                  f"{', '.join(f'{m} {c}' for m, c in sorted(methods.items()))} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default="*-*x*-b4-s6*,*-*x*-b4-s7*",
                    help="comma-separated globs of scene-set directories")
    ap.add_argument("--variants", default="today,default")
    ap.add_argument("--eps", type=float, default=2.0)
    ap.add_argument("--queries", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=15.0)
    ap.add_argument("--certified", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--csv", type=Path, required=True)
    ap.add_argument("--summary-only", action="store_true")
    args = ap.parse_args()
    variants = args.variants.split(",")
    for v in variants:
        if v not in VARIANTS:
            ap.error(f"unknown variant {v!r}; known: {', '.join(VARIANTS)}")
    sets = sorted({d for g in args.sets.split(",") for d in (HERE / "scenes").glob(g) if d.is_dir()})
    rows = list(csv.DictReader(open(args.csv))) if args.csv.exists() else []
    if rows and list(rows[0]) != FIELDS and not args.summary_only:
        ap.error(f"{args.csv} has other columns (an older version of this script): use a new file")
    done = {(r["variant"], r["set"], r["query"], r["eps"], r["certified"]) for r in rows}
    todo = [(v, d, k, p) for d in sets for k, p in enumerate(sorted(d.glob("*.toml"))[:args.queries])
            for v in variants]
    eps, cert = f"{args.eps:g}", str(args.certified).lower()
    if not args.summary_only:
        new = not args.csv.exists()
        with open(args.csv, "a", newline="") as fh:
            w = csv.DictWriter(fh, FIELDS)
            if new:
                w.writeheader()
            for v, d, k, p in tqdm(todo, unit="run"):
                if (v, d.name, str(k), eps, cert) in done:
                    continue
                arms = len(load_scene(p, check=False).world.arms)
                row = {"variant": v, "set": d.name, "arms": arms, "query": k, "eps": eps,
                       "certified": cert, **run_one(v, p, args.eps, args.time_limit, args.certified)}
                w.writerow(row)
                fh.flush()
                rows.append({k2: str(x) for k2, x in row.items()})
    wanted = {d.name for d in sets}
    summarize([r for r in rows if r["variant"] in variants and r["set"] in wanted and r["eps"] == eps
               and r["certified"] == cert], args.time_limit)


if __name__ == "__main__":
    main()
