"""Completion fallback and default roadmap size, measured on scene sets.

For every scene of the chosen sets: the roadmap planner the command line
would use (LEA* for one arm, CBLS for more; the scene's eps, else 1;
certified checks) with the fallback off and on, at each roadmap size, and
OMPL RRT-Connect in the composite space. Prints one markdown table (success,
median time over the problems solved by every compared run, mean cost over
the same problems) and writes every run to ``--json``.

    LAZYMAPF_CACHE=... .venv/bin/python benchmarks/completion.py \\
        --sets hard --n 10000 --runs off,rrtconnect,densify,rrt --json out.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from lazymapf.bench.runner import generate_scenes
from lazymapf.bench.suite import SceneSpec
from lazymapf.evaluator import Evaluator
from lazymapf.planners import make_planner
from lazymapf.problem import Problem
from lazymapf.roadmap import RoadmapParams, get_roadmap
from lazymapf.scene import load_scene
from lazymapf.validate import dense_contacts

HERE = Path(__file__).parent
SETS = {
    "hard": sorted(str(p) for p in HERE.glob("scenes/hard-*/scene_q*.toml")),
    "shipped": sorted(str(p) for d in HERE.glob("scenes/[sw]*") for p in sorted(d.glob("scene_q0[0-2].toml")))
    + sorted(str(p) for p in (HERE.parent / "lazymapf" / "scenes").glob("three_pandas.toml")),
}
# Mixed-robot rings and rows (issue 17's cells): the first two queries of each.
MIXED = sorted(str(p) for d in HERE.glob("scenes/r*-*xmixed-*") for p in sorted(d.glob("scene_q0[0-1].toml")))
TABLETOP = [SceneSpec(generate="tabletop", robot=r, boxes=b, queries=3, seed=600 + 10 * k + b)
            for k, r in enumerate(("panda", "ur5", "xarm7", "iiwa14")) for b in (4, 8, 12)]


def walked(scene, steps: int = 12, step: float = 0.5, seed: int = 0):
    """The scene with every arm's goal replaced by the end of a seeded random walk of all
    arms at once from their starts: ``steps`` straight composite motions of at most
    ``step`` rad per joint, each certified free (arms, obstacles and every pair), so
    the query has a known path (the walk)."""
    world = scene.world
    ev = Evaluator(world, certified=True)
    rng = np.random.default_rng(seed)
    lower = np.concatenate([a.robot.lower for a in world.arms])
    upper = np.concatenate([a.robot.upper for a in world.arms])
    q = np.concatenate(scene.problem.starts)
    for _ in range(steps):
        for _ in range(200):
            nxt = np.clip(q + rng.uniform(-step, step, size=q.shape), lower, upper)
            if ev.composite_config_valid(nxt) and ev.composite_motion_valid(q, nxt):
                q = nxt
                break
    problem = Problem(world, scene.problem.starts, world.split(q))
    return replace(scene, problem=problem)


def scenes_of(name: str):
    if name == "tabletop":
        return [(f"tabletop-{s.robot}-b{s.boxes}/q{q}", sc) for s in TABLETOP
                for q, sc in enumerate(generate_scenes(s))]
    if name == "mixed":
        return [(str(Path(p).relative_to(HERE.parent)), load_scene(p)) for p in MIXED]
    if name == "walked":  # mixed cells, queries with a known path
        return [(str(Path(p).relative_to(HERE.parent)).replace("scene_", "walk_"), walked(load_scene(p)))
                for p in MIXED]
    return [(str(Path(p).relative_to(HERE.parent)), load_scene(p)) for p in SETS[name]]


def run_one(scene, run: str, n: int, time_limit: float, recheck: bool, roadmaps: dict) -> dict:
    world = scene.world
    eps = float(scene.planner.get("eps", 1.0))
    ev = Evaluator(world, certified=True)
    if run == "rrt":
        planner = make_planner("rrtconnect")
        settings = planner.settings_type(time_limit=time_limit)
    else:
        rms = []
        for arm in world.arms:
            key = (arm.robot.identity, n)
            if key not in roadmaps:
                roadmaps[key] = get_roadmap(arm.robot, RoadmapParams.for_robot(arm.robot, n=n), progress=False)
            rms.append(roadmaps[key])
        planner = make_planner("leastar" if world.num_arms == 1 else "cbls", rms)
        method, _, after = run.partition("-")  # "rrtconnect-50": fallback_after = 50
        extra = {"fallback_after": int(after)} if after else {}
        settings = planner.settings_type(eps=eps, time_limit=time_limit, fallback=method, **extra)
    t = time.perf_counter()
    plan = planner.plan(scene.problem, ev, settings)
    wall = time.perf_counter() - t
    row = {"run": run, "n": n if run != "rrt" else 0, "status": str(plan.status), "time_s": plan.time_s,
           "wall_s": wall, "cost": plan.cost if plan.solved else None,
           "edges": plan.stats.edge_evaluations, "reason": plan.extra.get("reason"),
           "fallback": plan.extra.get("fallback"), "method": plan.extra.get("method"),
           "rounds": plan.extra.get("certification_rounds")}
    if recheck and plan.solved:
        row["contacts"] = len(dense_contacts(world, plan.paths, ev.resolution))
    return row


def table(rows: list[dict], columns: list[tuple[str, int]]) -> str:
    by = {}
    for r in rows:
        by.setdefault((r["scene"], r["run"], r["n"]), r)
    scenes = sorted({r["scene"] for r in rows})
    sets = sorted({s.split("/")[-2] for s in scenes})
    out = ["| set | run | N | solved | median time (s) | mean cost | time ratio to off |",
           "|---|---|---|---|---|---|---|"]
    for st in sets:
        mine = [s for s in scenes if s.split("/")[-2] == st]
        common = [s for s in mine if all(by.get((s, run, n), {}).get("status") == "solved"
                                         for run, n in columns)]
        base = None
        for run, n in columns:
            rs = [by[(s, run, n)] for s in mine if (s, run, n) in by]
            ok = sum(r["status"] == "solved" for r in rs)
            times = [by[(s, run, n)]["time_s"] for s in common]
            costs = [by[(s, run, n)]["cost"] for s in common]
            med = statistics.median(times) if times else float("nan")
            if run == "off" and base is None:
                base = med
            ratio = f"{med / base:.2f}" if base and run != "rrt" else ""
            out.append(f"| {st} | {run} | {n or ''} | {ok}/{len(rs)} | {med:.3f} | "
                       f"{(np.mean(costs) if costs else float('nan')):.2f} | {ratio} |")
    out.append("(median time and mean cost over the problems every run of the set solved)")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sets", default="hard",
                    help="comma list of: hard, shipped, tabletop, mixed (rings and rows of mixed "
                         "robots), walked (those cells, goals at the end of a certified random walk)")
    ap.add_argument("--n", default="10000", help="comma list of roadmap sizes")
    ap.add_argument("--runs", default="off,rrtconnect,rrt",
                    help="fallback methods (off, rrtconnect, densify; METHOD-K: fallback_after K) and rrt")
    ap.add_argument("--time-limit", type=float, default=15.0)
    ap.add_argument("--recheck", action="store_true", help="dense re-check of every answer")
    ap.add_argument("--only", default="", help="run only the scenes whose label contains this")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    ns = [int(x) for x in args.n.split(",")]
    runs = args.runs.split(",")
    columns = [(r, n) for r in runs if r != "rrt" for n in ns] + ([("rrt", 0)] if "rrt" in runs else [])
    rows, roadmaps = [], {}
    if args.json and args.json.exists():
        rows = json.loads(args.json.read_text())
    done = {(r["scene"], r["run"], r["n"]) for r in rows}
    for name in args.sets.split(","):
        for label, scene in scenes_of(name):
            if args.only not in label:
                continue
            for run, n in columns:
                if (label, run, n) in done:
                    continue
                row = run_one(scene, run, n, args.time_limit, args.recheck, roadmaps)
                row["scene"] = label
                rows.append(row)
                print(f"{label} {run} {n}: {row['status']} {row['time_s']:.3f} s cost {row['cost']} "
                      f"edges {row['edges']} {row.get('reason') or ''}", flush=True)
                if args.json:
                    args.json.write_text(json.dumps(rows, indent=1))
    print(table(rows, columns))


if __name__ == "__main__":
    main()
