"""The evaluator with and without its memo of configuration verdicts, alternating in one process.

CBLS on the 3-Panda work cells (``--cells`` queries, eps 1) and LEA* and
LazySP on the Panda 8-box tabletop queries (generator seed 208, ``--queries``),
N = 10000, deferred certification (the defaults), a fresh evaluator per run
with its checkers and certificates built before the clock; the memo-free runs
turn the memo of every checker off (what ``tests/test_endpoint_memo.py``
compares with). Per planner: the median of the per-query CPU time ratio
(memo / memo-free, the thread's CPU time: the machine's load moves wall time
more), the median query time, the configurations checked and the edges
evaluated (equal, or the script stops) in both.

    nice -n 5 .venv/bin/python benchmarks/endpoint_memo.py --runs 2
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from lazymapf.evaluator import Evaluator
from lazymapf.scenegen import generate
from lazymapf.session import Session

HERE = Path(__file__).parent


def run(session: Session, planner: str, memo: bool) -> tuple[float, float, int, int, float]:
    """(CPU s, wall s, configurations checked, edges evaluated, cost) of one plan."""
    name, settings = session.settings(planner, {"n": 10000, "eps": 1.0, "shortcut": False})
    pl = session.planner(name, settings)
    ev = Evaluator(session.world, resolution=settings.resolution, certified=True)
    ev.prepare(pairs=session.problem.num_arms > 1, certificates=True)
    if not memo:
        for checker in ev._collision.values():
            checker.known = None
    t0 = time.thread_time()
    plan = pl.plan(session.problem, ev, settings)
    cpu = time.thread_time() - t0
    return cpu, plan.time_s, plan.stats.config_checks, plan.stats.edge_evaluations, plan.cost


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2, help="runs per query and setting (best kept)")
    ap.add_argument("--cells", type=int, default=20, help="3-Panda work-cell queries (q00 on)")
    ap.add_argument("--queries", type=int, default=20, help="tabletop queries")
    args = ap.parse_args()
    cells = sorted((HERE / "scenes/workcell-3xpanda-b4-s303").glob("scene_q*.toml"))[:args.cells]
    tabletops = generate("tabletop", "panda", args.queries, 208, boxes=8)
    for planner, scenes in (("cbls", cells), ("leastar", tabletops), ("lazysp", tabletops)):
        rows = []
        for scene in scenes:
            session = Session(scene)
            best: dict[bool, tuple] = {}
            for r in range(args.runs):
                for memo in ((True, False) if r % 2 == 0 else (False, True)):
                    out = run(session, planner, memo)
                    best[memo] = min(best.get(memo, out), out)
            if best[True][3:] != best[False][3:]:
                raise RuntimeError(f"{planner}: the memo changed the edges or the cost on {scene}")
            rows.append(best)
        ratio = statistics.median(b[True][0] / b[False][0] for b in rows)
        med = {m: statistics.median(b[m][1] for b in rows) * 1e3 for m in (True, False)}
        cfg = {m: sum(b[m][2] for b in rows) for m in (True, False)}
        print(f"{planner}: CPU memo/memo-free median {ratio:.3f}; median query {med[True]:.0f} / "
              f"{med[False]:.0f} ms; configurations {cfg[True]} / {cfg[False]} "
              f"({cfg[True] / cfg[False]:.3f}); edges {sum(b[True][3] for b in rows)} in both",
              flush=True)


if __name__ == "__main__":
    main()
