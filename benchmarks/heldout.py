"""Held-out check: new-seeded scenes of the shipped kinds, planned with lazymapf.plan's
defaults, every answer re-checked by lazymapf.validate at 4x the resolution on its path
and on its trajectory samples.

    .venv/bin/python benchmarks/heldout.py gen DIR [--seed S] [--no-walls]
        # 60 scenes; seeds S+1... (default S = 9100, the set of session 3). --no-walls
        # keeps only queries that lazymapf.walls does not prove infeasible (from up to
        # 12 drawn per cell), so that the set measures solving, not proofs.
    .venv/bin/python benchmarks/heldout.py extra DIR [--seed S] [--no-walls]
        # kinds and mixes gen under-covers: every robot alone at a shelf, UR5 / xArm7 /
        # iiwa14 side by side at shelves and in work cells, all four robots mixed in
        # work cells, rings and rows, and tight cells (bases 0.55 m apart, 16-box tables).
    .venv/bin/python benchmarks/heldout.py run DIR OUT.jsonl [--filter TEXT]
    .venv/bin/python benchmarks/heldout.py one SCENE.toml    # one JSON row

``run`` plans each scene in its own process (a crash or hang is a row too),
resumes from OUT.jsonl, and prints one line per scene.
"""
import glob
import json
import os
import subprocess
import sys
import time
from pathlib import Path
import numpy as np

def without_walls(scenes, keep):
    """The first ``keep`` scenes in which no arm has a wall between its start and goal."""
    from lazymapf.walls import find_wall
    good = [s for s in scenes
            if not any(find_wall(s.world, i, s.problem.starts[i], s.problem.goals[i])
                       for i in range(s.problem.num_arms))]
    return good[:keep]


def gen(out, seed=9100, no_walls=False):
    from lazymapf import scenegen
    from lazymapf.scenegen import (generate, sample_queries, sample_queries_sequential, workcell_bases,
        workcell_obstacles, shelf_obstacles, rows_bases, _arm_yaw)
    out = Path(out)
    S = seed
    draws = 12 if no_walls else 2

    def write_scenes(scenes, directory, stem):
        if no_walls:
            scenes = without_walls(scenes, 2)
            print(directory.name, len(scenes), "wall-free queries", flush=True)
        if scenes:
            scenegen.write_scenes(scenes, directory, stem)
    for robot in ("panda", "ur5", "xarm7", "iiwa14"):
        for boxes in (8, 12):
            S += 1
            write_scenes(generate("tabletop", robot, draws, S, boxes=boxes), out / f"tabletop-{robot}-b{boxes}", "q")
    for arms in (2, 3, 4, 5):
        S += 1
        write_scenes(generate("workcell", "panda", draws, S, arms=arms, boxes=4), out / f"workcell-{arms}xpanda", "q")
    S += 1
    write_scenes(generate("shelf", "panda", draws, S, arms=4), out / "shelf-4xpanda", "q")
    mixed = ("panda", "ur5", "xarm7")
    for arms in (3, 5):
        S += 1
        rng = np.random.default_rng(S)
        robots = [mixed[i % 3] for i in range(arms)]
        bases = workcell_bases(arms, spacing=0.7)
        obs = workcell_obstacles(rng, bases, 4)
        write_scenes(sample_queries_sequential(robots, bases, obs, rng, draws, yaws=[_arm_yaw(b) for b in bases]),
                     out / f"workcell-{arms}xmixed", "q")
    for layout in ("ring", "rows"):
        for mix in ("panda", "mixed"):
            for arms in (6, 8, 10):
                S += 1
                rng = np.random.default_rng(S)
                robots = ["panda"] * arms if mix == "panda" else [mixed[i % 3] for i in range(arms)]
                if layout == "ring":
                    bases = workcell_bases(arms, spacing=0.75, layout="ring"); yaws = [_arm_yaw(b) for b in bases]
                else:
                    bases, yaws = rows_bases(arms, spacing=0.75, gap=1.2)
                obs = workcell_obstacles(rng, bases, 4)
                write_scenes(sample_queries_sequential(robots, bases, obs, rng, draws, yaws=yaws),
                             out / f"{layout}-{arms}x{mix}", "q")
    for robot in ("panda", "ur5", "xarm7"):
        S += 1
        rng = np.random.default_rng(S)
        bases = workcell_bases(1, spacing=0.7, layout="line")
        obs = shelf_obstacles(bases, depth=0.35, levels=(0.25, 0.6, 0.95)) + workcell_obstacles(rng, bases, 12)[1:]
        write_scenes(sample_queries([robot], bases, obs, rng, draws, yaws=[np.pi / 2]), out / f"hard-1x{robot}", "q")

def extra(out, seed=9700, no_walls=False):
    """Scenes of the shipped kinds in the mixes :func:`gen` leaves out (see the module doc)."""
    from lazymapf import scenegen
    from lazymapf.scenegen import (generate, sample_queries, sample_queries_sequential, workcell_bases,
        workcell_obstacles, shelf_obstacles, rows_bases, _arm_yaw)
    out = Path(out)
    S = seed
    draws = 12 if no_walls else 2
    four = ("panda", "ur5", "xarm7", "iiwa14")

    def write_scenes(scenes, name):
        if no_walls:
            scenes = without_walls(scenes, 2)
            print(name, len(scenes), "wall-free queries", flush=True)
        if scenes:
            scenegen.write_scenes(scenes, out / name, "q")

    def cell(robots, bases, yaws, obs, rng, name, sequential=True):
        sampler = sample_queries_sequential if sequential else sample_queries
        try:
            write_scenes(sampler(robots, bases, obs, rng, draws, yaws=yaws), name)
        except RuntimeError as exc:  # no free queries in this cell: say so, go on
            print(name, "skipped:", exc, flush=True)
    for robot in four:
        S += 1
        write_scenes(generate("shelf", robot, draws, S, arms=1), f"shelf-1x{robot}")
    S += 1
    rng = np.random.default_rng(S)
    bases = workcell_bases(1, spacing=0.7, layout="line")
    obs = shelf_obstacles(bases, depth=0.35, levels=(0.25, 0.6, 0.95)) + workcell_obstacles(rng, bases, 12)[1:]
    cell(["iiwa14"], bases, [np.pi / 2], obs, rng, "hard-1xiiwa14", sequential=False)
    for robot in ("ur5", "xarm7", "iiwa14"):
        for arms in (2, 3):
            S += 1
            rng = np.random.default_rng(S)
            bases = workcell_bases(arms, spacing=0.7, layout="line")
            cell([robot] * arms, bases, [np.pi / 2] * arms, shelf_obstacles(bases), rng, f"shelf-{arms}x{robot}")
    S += 1
    rng = np.random.default_rng(S)
    bases = workcell_bases(4, spacing=0.7, layout="line")
    cell(list(four), bases, [np.pi / 2] * 4, shelf_obstacles(bases), rng, "shelf-4xmixed4")
    for robot in ("iiwa14", "xarm7", "ur5"):
        for arms in (3, 4):
            S += 1
            rng = np.random.default_rng(S)
            bases = workcell_bases(arms, spacing=0.7)
            cell([robot] * arms, bases, [_arm_yaw(b) for b in bases], workcell_obstacles(rng, bases, 4), rng,
                 f"workcell-{arms}x{robot}")
    for arms in (4, 5):
        S += 1
        rng = np.random.default_rng(S)
        bases = workcell_bases(arms, spacing=0.7)
        cell([four[i % 4] for i in range(arms)], bases, [_arm_yaw(b) for b in bases],
             workcell_obstacles(rng, bases, 4), rng, f"workcell-{arms}xmixed4")
    for layout in ("ring", "rows"):
        for arms in (6, 8, 10):
            S += 1
            rng = np.random.default_rng(S)
            if layout == "ring":
                bases = workcell_bases(arms, spacing=0.75, layout="ring"); yaws = [_arm_yaw(b) for b in bases]
            else:
                bases, yaws = rows_bases(arms, spacing=0.75, gap=1.2)
            cell([four[i % 4] for i in range(arms)], bases, yaws, workcell_obstacles(rng, bases, 4), rng,
                 f"{layout}-{arms}xmixed4")
    for arms in (6, 8):
        S += 1
        rng = np.random.default_rng(S)
        bases = workcell_bases(arms, spacing=0.75, layout="ring")
        cell(["iiwa14"] * arms, bases, [_arm_yaw(b) for b in bases], workcell_obstacles(rng, bases, 4), rng,
             f"ring-{arms}xiiwa14")
    for arms in (3, 4):  # tight: neighbours 0.55 m apart
        S += 1
        rng = np.random.default_rng(S)
        bases = workcell_bases(arms, spacing=0.55)
        cell(["panda"] * arms, bases, [_arm_yaw(b) for b in bases], workcell_obstacles(rng, bases, 6), rng,
             f"tight-{arms}xpanda")
    for robot in four:
        S += 1
        write_scenes(generate("tabletop", robot, draws, S, boxes=16), f"tabletop-{robot}-b16")


def run_one(path):
    import lazymapf
    from lazymapf.scene import load_scene
    from lazymapf.validate import dense_contacts
    scene = load_scene(path)
    t0 = time.perf_counter()
    plan = lazymapf.plan(path)
    wall = time.perf_counter() - t0
    d = plan.to_json(scene.robot_names)
    row = {"scene": str(path), "status": d["status"], "time_s": d.get("time_s"), "wall_s": round(wall, 2),
           "cost": d.get("cost"), "raw_cost": d["stats"].get("raw_cost"), "method": d.get("method"),
           "shortcut_time_s": d["stats"].get("shortcut_time_s"), "shortcuts": d["stats"].get("shortcuts"),
           "shortcut_stopped": d["stats"].get("shortcut_stopped"), "reason": d.get("reason"),
           "ct_nodes": d["stats"].get("ct_nodes"), "edges": d["stats"].get("edge_evaluations")}
    if plan.solved:
        res = d["stats"]["resolution"]
        paths = [np.asarray(a["path"]) for a in d["arms"]]
        row["contacts"] = len(dense_contacts(scene.world, paths, res, factor=4))
        tr = d.get("trajectory")
        if tr:
            tpaths = [np.asarray(a["positions"]) for a in tr["arms"]]
            row["traj_contacts"] = len(dense_contacts(scene.world, tpaths, res, factor=4))
    return row

def run_all(out, res, filt=""):
    """Plan every scene under ``out`` in its own process, appending rows to ``res`` (resumes)."""
    done = set()
    if os.path.exists(res):
        done = {json.loads(l)["scene"] for l in open(res)}
    for p in sorted(glob.glob(f"{out}/*/*.toml")):
        if filt not in p or p in done:
            continue
        try:
            r = subprocess.run([sys.executable, __file__, "one", p], capture_output=True, text=True, timeout=900)
            row = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else {"scene": p, "status": "error", "err": r.stderr[-500:]}
        except subprocess.TimeoutExpired:
            row = {"scene": p, "status": "hang"}
        with open(res, "a") as f:
            f.write(json.dumps(row) + "\n")
        print(row["scene"].split("/")[-2:], row["status"], row.get("time_s"), row.get("contacts"), row.get("traj_contacts"), flush=True)


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(description="Held-out scenes: generate them, plan them with the "
                                 "defaults, re-check every answer at 4x the resolution.")
    sub = ap.add_subparsers(dest="command", required=True)
    for name, default, what in (("gen", 9100, "the shipped kinds"), ("extra", 9700, "the kinds gen under-covers")):
        g = sub.add_parser(name, help=f"write new-seeded scenes of {what} under DIR")
        g.add_argument("dir")
        g.add_argument("--seed", type=int, default=default)
        g.add_argument("--no-walls", action="store_true",
                       help="keep only queries lazymapf.walls does not prove infeasible")
    r = sub.add_parser("run", help="plan every DIR/*/*.toml in its own process, rows to OUT.jsonl")
    r.add_argument("dir")
    r.add_argument("out")
    r.add_argument("--filter", default="", help="only scene paths containing this text")
    o = sub.add_parser("one", help="plan one scene; print its JSON row")
    o.add_argument("scene")
    args = ap.parse_args(argv)
    if args.command == "gen":
        gen(args.dir, args.seed, args.no_walls)
    elif args.command == "extra":
        extra(args.dir, args.seed, args.no_walls)
    elif args.command == "one":
        print(json.dumps(run_one(args.scene)))
    else:
        run_all(args.dir, args.out, args.filter)


if __name__ == "__main__":
    main()
