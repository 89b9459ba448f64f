"""Plain, eagerly certified and deferred-certified checks, alternating in one process.

For every problem and planner, runs the sampled check (``plain``), certified
checks on every motion the search asks about (``eager``,
``deferred_certification = false``) and deferred certification (``deferred``,
the default; ``deferred/F`` for each ``--screen-factors`` F, the screen's step
in resolutions), each with a fresh evaluator, one after the other, and prints per
planner and mode the median query time, the median ratio to plain, the share
of query time spent outside collision checks (``1 - evaluator time / query
time``) and the median edge evaluations (both tiers; certificates alone in
brackets). Every evaluator builds its checkers and certificates before the
planner's clock starts (``Evaluator.prepare(..., certificates=True)``).

    python benchmarks/certify_modes.py --single 10000 --multi 10000 [--screen-factors 1 4]
    python benchmarks/certify_modes.py --single --no-eager --all-sets --cells 20
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from lazymapf.evaluator import Evaluator
from lazymapf.scenegen import generate
from lazymapf.session import Session
from lazymapf.validate import dense_contacts

HERE = Path(__file__).parent
def run(session: Session, planner: str, n: int, eps: float, mode: str) -> dict:
    overrides = {"n": n, "eps": eps, "certified": mode != "plain", "shortcut": False,
                 "deferred_certification": mode.startswith("deferred")}
    if mode.startswith("deferred/"):
        overrides["screen_factor"] = float(mode.split("/")[1])
    name, settings = session.settings(planner, overrides)
    pl = session.planner(name, settings)
    ev = Evaluator(session.world, resolution=settings.resolution, certified=mode != "plain")
    # Checkers and certificates built before the clock: query time, not the one-off
    # set-up of a fresh evaluator (certificates are otherwise built on first use).
    ev.prepare(pairs=pl.needs_roadmaps and session.problem.num_arms > 1, certificates=True)
    before = ev.stats()
    plan = pl.plan(session.problem, ev, settings)
    checks = ev.stats().minus(before).time_s
    contacts = len(dense_contacts(session.world, plan.paths, settings.resolution)) if plan.solved else 0
    return {"solved": plan.solved, "time": plan.time_s, "outside": 1 - checks / plan.time_s,
            "edges": plan.stats.edge_evaluations, "cert": plan.stats.certifications,
            "cost": plan.cost, "contacts": contacts}


def report(label: str, rows: dict[str, list[dict]]) -> None:
    plain = rows["plain"]
    for mode in rows:
        rs = rows[mode]
        ratio = statistics.median(r["time"] / p["time"] for r, p in zip(rs, plain))
        print(f"| {label} | {mode} | {statistics.median(r['time'] for r in rs) * 1e3:.0f} ms | "
              f"{ratio:.2f}x | {statistics.median(r['outside'] for r in rs) * 100:.0f} % | "
              f"{statistics.median(r['edges'] for r in rs):.0f} "
              f"({statistics.median(r['cert'] for r in rs):.0f}) | "
              f"{sum(r['solved'] for r in rs)}/{len(rs)} | {sum(r['contacts'] for r in rs)} |",
              flush=True)
    for mode in rows:
        if not mode.startswith("deferred") or "eager" not in rows:
            continue
        costs = [(r["cost"], e["cost"]) for r, e in zip(rows[mode], rows["eager"]) if r["solved"]]
        if any(abs(a - b) > 1e-9 * max(1.0, abs(b)) for a, b in costs):
            print(f"  ({label}: {mode} and eager costs differ: {costs})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--single", type=int, nargs="*", default=[10000], help="roadmap sizes, one arm")
    ap.add_argument("--multi", type=int, nargs="*", default=[10000], help="roadmap sizes, CBLS")
    ap.add_argument("--planners", nargs="*", default=["leastar", "lazysp", "astar"])
    ap.add_argument("--queries", type=int, default=3)
    ap.add_argument("--no-eager", action="store_true", help="leave out the eagerly certified runs")
    ap.add_argument("--cells", type=int, default=5, help="work-cell queries per set (q00 on)")
    ap.add_argument("--all-sets", action="store_true",
                    help="CBLS on every set of the multi-arm suite at eps 1 and 2 (not the demo scene)")
    ap.add_argument("--screen-factors", type=float, nargs="*", default=[],
                    help="deferred runs at these screen steps (default: the setting's default only)")
    args = ap.parse_args()
    modes = ["plain"] + ([] if args.no_eager else ["eager"]) + ([f"deferred/{f:g}" for f in args.screen_factors]
                                  if args.screen_factors else ["deferred"])
    print("| problems | mode | median time | /plain | outside checks | edges (certificates) "
          "| solved | contacts |\n|---|---|---|---|---|---|---|---|")
    singles = generate("tabletop", "panda", args.queries, 208, boxes=8)
    for n in args.single:
        for planner in args.planners:
            rows: dict[str, list[dict]] = {m: [] for m in modes}
            for scene in singles:
                s = Session(scene)
                for mode in modes:
                    rows[mode].append(run(s, planner, n, 1.0, mode))
            report(f"{planner}, Panda tabletop, N={n}", rows)
    multis = [] if args.all_sets else [("three_pandas", [HERE.parent / "lazymapf/scenes/three_pandas.toml"], 1.0)]
    sets = [(f"{a}-Panda work cells", f"workcell-{a}xpanda-b4-s30{a}", e)
            for a, e in ((2, 1.0), (3, 1.0), (4, 2.0))]
    if args.all_sets:  # the multi-arm suite's sets (benchmarks/suites/multiarm.toml), both eps
        sets = [(label, d, e) for label, d in
                [(f"{a}-Panda work cells", f"workcell-{a}xpanda-b4-s30{a}") for a in (2, 3, 4, 5)]
                + [("4-Panda shelf", "shelf-4xpanda-s404")] for e in (1.0, 2.0)]
    for label, folder, eps in sets:
        paths = sorted((HERE / "scenes" / folder).glob("scene_q*.toml"))[:args.cells]
        multis.append((f"{label} q00-q{len(paths) - 1:02d}", paths, eps))
    for n in args.multi:
        for label, paths, eps in multis:
            rows = {m: [] for m in modes}
            for path in paths:
                s = Session(path)
                for mode in modes:
                    rows[mode].append(run(s, "cbls", n, eps, mode))
            report(f"cbls, {label}, eps {eps:g}, N={n}", rows)


if __name__ == "__main__":
    main()
