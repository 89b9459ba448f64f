"""Shortcutting and timing, measured: raw vs shortcut cost, shortcut time, trajectory duration.

For every query: CBLS (raw, then shortcut and timed, within the facade's
default bound: no longer than the search took), CBLS again with that bound
lifted (``cbls-unbounded``: ``shortcut_search_ratio`` 1000, only the share
of the limit left), RRT-Connect (raw, then the same
shortcutter and timing)
and RRT-Connect with OMPL's simplifier (``simplify``), each through the
facade with its defaults (certified, resolution 0.05, N = 10000, 15 s) and a
fresh evaluator per run; the post-processing is the facade's own
(:func:`lazymapf.postprocess.finish_plan`). Every shortcut path is re-checked
independently (:func:`lazymapf.validate.dense_contacts` at 4x the resolution;
the ``contacts`` column, summed in the table). Writes one CSV row per run and
prints per-set means and ratios.

    .venv/bin/python benchmarks/shortcut_compare.py --queries 5 --out DIR

Scene sets: the shipped work cells (benchmarks/scenes/workcell-*, 2-5
Pandas) and Table I tabletops (one Panda, one iiwa14, 8 boxes, generated as
the table1 suite does).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
from pathlib import Path

import numpy as np

from lazymapf.bench.runner import generate_scenes
from lazymapf.bench.suite import SceneSpec
from lazymapf.postprocess import finish_plan
from lazymapf.scene import load_scene
from lazymapf.session import Session
from lazymapf.validate import dense_contacts

HERE = Path(__file__).parent
FIELDS = ["set", "query", "planner", "status", "search_s", "raw_cost", "cost", "shortcut_s",
          "shortcuts", "raw_duration_s", "duration_s", "contacts"]


def scene_sets(queries: int):
    for arms in (2, 3, 4, 5):
        d = next(HERE.glob(f"scenes/workcell-{arms}xpanda-*"))
        yield d.name, [load_scene(p) for p in sorted(d.glob("scene_q*.toml"))[:queries]]
    for robot, seed in (("panda", 208), ("iiwa14", 108)):
        spec = SceneSpec(generate="tabletop", robot=robot, boxes=8, queries=queries, seed=seed)
        yield f"tabletop-{robot}-8", generate_scenes(spec)


def run(session: Session, planner: str, time_limit: float, n: int | None, simplify: bool = False,
        post: bool = True, label: str | None = None, **post_settings) -> dict:
    """Plan raw (the facade, shortcut off), then post-process as the facade does."""
    over = {"time_limit": time_limit, "shortcut": False}
    if simplify:
        over["simplify"] = True
    elif planner != "rrtconnect" and n is not None:
        over["n"] = n
    name, settings = session.settings(planner, over)
    raw = session.plan(name, settings)
    row = {"planner": label or planner + ("+simplify" if simplify else ""), "status": str(raw.status),
           "search_s": raw.time_s}
    if not raw.solved:
        return row
    # the simplifier's input is RRT-Connect's raw path
    row.update(raw_cost=raw.extra.get("raw_cost", raw.cost), cost=raw.cost,
               raw_duration_s=raw.trajectory.duration_s, duration_s=raw.trajectory.duration_s)
    if post:
        done = finish_plan(dataclasses.replace(raw, trajectory=None), session.world,
                           session.evaluator(settings),
                           settings.replace(shortcut=True, **post_settings))
        row.update(cost=done.cost, shortcut_s=done.shortcut["shortcut_time_s"],
                   shortcuts=done.shortcut["shortcuts"], duration_s=done.trajectory.duration_s,
                   # the independent dense re-check of the shortcut path, at 4x the resolution
                   contacts=len(dense_contacts(session.world, done.paths, settings.resolution,
                                               factor=4)))
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=15.0)
    ap.add_argument("--n", type=int, default=None, help="roadmap size (default: the library's)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--sets", nargs="*", help="only these scene sets (name prefixes)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "shortcut.csv"
    rows = []
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS)
        w.writeheader()
        for name, scenes in scene_sets(args.queries):
            if args.sets and not any(name.startswith(s) for s in args.sets):
                continue
            for q, scene in enumerate(scenes):
                for planner, simplify, post, label, extra in (
                        ("cbls", False, True, None, {}),
                        ("cbls", False, True, "cbls-unbounded", {"shortcut_search_ratio": 1000.0}),
                        ("rrtconnect", False, True, None, {}), ("rrtconnect", True, False, None, {})):
                    # a new session per run: roadmaps from the cache, empty motion caches
                    try:
                        out = run(Session(scene), planner, args.time_limit, args.n, simplify,
                                  post, label, **extra)
                    except RuntimeError as exc:  # a planner's own verification failed: report it
                        out = {"planner": label or planner + ("+simplify" if simplify else ""),
                               "status": f"error: {exc}"}
                    row = {"set": name, "query": q, **out}
                    w.writerow(row)
                    fh.flush()
                    rows.append(row)
                    print(row, file=sys.stderr)
    summarize(rows)
    return 0


def summarize(rows: list[dict]) -> None:
    """Per set and planner, over the queries every planner solved: means and ratios."""
    sets = dict.fromkeys(r["set"] for r in rows)
    print("| set | planner | solved | search s | raw cost | cost | cost/raw | shortcut s | "
          "shortcut/search | raw duration s | duration s | contacts |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for s in sets:
        mine = [r for r in rows if r["set"] == s]
        queries = sorted({r["query"] for r in mine})
        both = [q for q in queries if all(r["status"] == "solved" for r in mine if r["query"] == q)]
        for planner in dict.fromkeys(r["planner"] for r in mine):
            rs = [r for r in mine if r["planner"] == planner and r["query"] in both]
            solved = sum(r["status"] == "solved" for r in mine if r["planner"] == planner)
            if not rs:
                print(f"| {s} | {planner} | {solved}/{len(queries)} | | | | | | | | | |")
                continue

            def mean(k):
                vals = [float(r[k]) for r in rs if r.get(k) not in (None, "")]
                return float(np.mean(vals)) if vals else float("nan")

            print(f"| {s} | {planner} | {solved}/{len(queries)} | {mean('search_s'):.2f} | "
                  f"{mean('raw_cost'):.1f} | {mean('cost'):.1f} | {mean('cost') / mean('raw_cost'):.2f} | "
                  f"{mean('shortcut_s'):.2f} | {mean('shortcut_s') / mean('search_s'):.2f} | "
                  f"{mean('raw_duration_s'):.2f} | {mean('duration_s'):.2f} | "
                  f"{sum(int(r['contacts']) for r in rs if r.get('contacts') not in (None, ''))} |")


if __name__ == "__main__":
    sys.exit(main())
