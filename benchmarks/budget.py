"""The root searches' vertex budget (``fallback_after``, completion step 3) on the hard
scenes and held-out 1-3 arm scenes: every scene planned with lazymapf.plan's defaults at
each budget (rotated per scene, one process per plan), every answer re-checked at 4x the
resolution (path and trajectory), and each arm's first bounded root search recorded
(distinct vertices, status).

    .venv/bin/python benchmarks/budget.py run OUT.jsonl 25 50 100 -- SCENE.toml...
    .venv/bin/python benchmarks/budget.py summary OUT.jsonl
    .venv/bin/python benchmarks/budget.py one SCENE.toml K     # one JSON row
"""
import json
import statistics as st
import subprocess
import sys
import time
from collections import defaultdict

import numpy as np


import lazymapf
from lazymapf import completion
from lazymapf.scene import load_scene
from lazymapf.validate import dense_contacts


def one(path: str, k: int) -> dict:
    """One plan at fallback_after=k, re-checked at 4x, with its arms' root searches."""
    roots = []
    orig = completion._Root.run  # private: the bounded search of step 3

    def run(self, budget, until=None):
        first = not self.info and not getattr(self, "_seen", False)
        self._seen = True
        rec_out = {}
        try:
            res, rec = orig(self, budget, until)
            rec_out = dict(sources=len(rec.sources), status=res.status.name)
            return res, rec
        except Exception as e:
            rec_out = dict(sources=None, status=type(e).__name__)
            raise
        finally:
            if first:
                roots.append(dict(arm=self.arm, budget=budget, **rec_out))

    completion._Root.run = run
    scene = load_scene(path)
    t0 = time.perf_counter()
    plan = lazymapf.plan(path, fallback_after=k)
    wall = time.perf_counter() - t0
    d = plan.to_json(scene.robot_names)
    row = dict(scene=path, k=k, status=d["status"], time_s=d.get("time_s"), wall_s=round(wall, 2),
               cost=d.get("cost"), raw_cost=d["stats"].get("raw_cost"), method=d.get("method"),
               ct=d["stats"].get("ct_nodes"), edges=d["stats"].get("edge_evaluations"), roots=roots,
               fallback=[(f.get("arm"), f.get("trigger")) for f in plan.extra.get("fallback", [])])
    if plan.solved:
        res = d["stats"]["resolution"]
        row["contacts"] = len(dense_contacts(scene.world, [np.asarray(a["path"]) for a in d["arms"]], res, factor=4))
        tr = d.get("trajectory")
        if tr:
            row["traj_contacts"] = len(dense_contacts(scene.world, [np.asarray(a["positions"]) for a in tr["arms"]], res, factor=4))
    return row


def summary(out: str) -> None:
    """Per budget: solved, contacts, fallbacks, time and cost against 50; the root searches' vertex counts."""
    rows = [json.loads(l) for l in open(out)]
    by = defaultdict(dict)
    for r in rows:
        by[r["scene"]][r["k"]] = r
    ks = sorted({r["k"] for r in rows})
    full = {s: d for s, d in by.items() if all(k in d for k in ks)}
    print(len(full), "scenes with all of", ks)
    def grp(s):
        return "shipped-hard" if s.startswith("benchmarks") else ("ho-g" if "/ho/g/" in s else "ho-x")
    for k in ks:
        rs = [d[k] for d in full.values()]
        solved = sum(r["status"] == "solved" for r in rs)
        cont = sum((r.get("contacts") or 0) + (r.get("traj_contacts") or 0) for r in rs)
        fb = sum(len(r.get("fallback") or []) for r in rs)
        tt = sum(r.get("time_s") or 0 for r in rs)
        print(f"K={k}: solved {solved}/{len(rs)}, contacts {cont}, arms with fallback {fb}, total time {tt:.1f} s, "
              f"median time {st.median([r.get('time_s') or 0 for r in rs]):.3f} s")
    base = 50
    for k in ks:
        if k == base:
            continue
        both = [d for d in full.values() if d[k]["status"] == "solved" and d[base]["status"] == "solved"]
        tr = [d[k]["time_s"] / d[base]["time_s"] for d in both]
        cr = [d[k]["cost"] / d[base]["cost"] for d in both]
        rr = [d[k]["raw_cost"] / d[base]["raw_cost"] for d in both if d[k].get("raw_cost") and d[base].get("raw_cost")]
        print(f"K={k} vs {base} on {len(both)} both-solved: time ratio median {st.median(tr):.3f}, "
              f"sum {sum(d[k]['time_s'] for d in both):.1f}/{sum(d[base]['time_s'] for d in both):.1f} s; "
              f"cost ratio median {st.median(cr):.4f} mean {st.mean(cr):.4f} (dearer {sum(c > 1.0001 for c in cr)}, cheaper {sum(c < 0.9999 for c in cr)}); "
              f"raw cost mean {st.mean(rr):.4f}")
        for g in ("shipped-hard", "ho-g", "ho-x"):
            b = [d for s, d in full.items() if grp(s) == g and d[k]["status"] == "solved" and d[base]["status"] == "solved"]
            if b:
                print(f"   {g}: n={len(b)} time med {st.median([d[k]['time_s']/d[base]['time_s'] for d in b]):.3f} "
                      f"sum {sum(d[k]['time_s'] for d in b):.1f}/{sum(d[base]['time_s'] for d in b):.1f}; cost mean {st.mean([d[k]['cost']/d[base]['cost'] for d in b]):.4f}")
        diff = [s for s, d in full.items() if (d[k]["status"] == "solved") != (d[base]["status"] == "solved")]
        for s in diff:
            print("   solved differs:", s, {kk: (full[s][kk]["status"], full[s][kk].get("time_s")) for kk in ks})
    # Root search vertex counts from the largest-K run (first bounded search of each arm).
    kmax = ks[-1]
    need = []; over = 0; other = defaultdict(int)
    for d in full.values():
        firsts = {}
        for r in d[kmax].get("roots", []):
            firsts.setdefault(r["arm"], r)  # an arm's first root search (later ones replay the cache)
        for r in firsts.values():
            if r["status"] == "SOLVED":
                need.append(r["sources"])
            elif r["status"] == "TIMEOUT" and r["sources"] is not None and r["sources"] > kmax:
                over += 1
            else:
                other[r["status"]] += 1
    need.sort()
    n = len(need) + over
    print(f"root searches (K={kmax} run): {len(need)} solved within {kmax}, {over} over {kmax}, other {dict(other)}")
    if need:
        q = lambda p: need[min(len(need) - 1, int(p * len(need)))]
        print(f"  solved: median {st.median(need)}, 90% (of solved) {q(0.9)}; <=25: {sum(x <= 25 for x in need)}, "
              f"<=50: {sum(x <= 50 for x in need)}, <=100: {len(need)} of {n}")
    slow = sorted(((d[k].get('time_s') or 0, s.split('/')[-2] + '/' + s.split('/')[-1], k) for s, d in full.items() for k in ks), reverse=True)[:8]
    print("slowest:", slow)


def run(out: str, ks: list[int], scenes: list[str]) -> None:
    for i, s in enumerate(scenes):
        for j in range(len(ks)):
            k = ks[(i + j) % len(ks)]
            try:
                r = subprocess.run([sys.executable, __file__, "one", s, str(k)], capture_output=True,
                                   text=True, timeout=300)
                row = r.stdout.strip().splitlines()[-1] if r.returncode == 0 else None
            except subprocess.TimeoutExpired:
                row = None
            with open(out, "a") as f:
                f.write((row or json.dumps({"scene": s, "k": k, "status": "error"})) + "\n")


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "one":
        print(json.dumps(one(sys.argv[2], int(sys.argv[3])), default=str))
    elif cmd == "summary":
        summary(sys.argv[2])
    else:
        cut = sys.argv.index("--")
        run(sys.argv[2], [int(k) for k in sys.argv[3:cut]], sys.argv[cut + 1:])
