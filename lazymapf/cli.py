"""The ``lazymapf`` command line (DESIGN.md "Command line").

Exit status: 0 solved; 1 no solution (timeout or exhausted); 2 input rejected.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from .bench.commands import add_bench_commands
from .files import write_text_atomic
from .roadmap.commands import add_roadmap_commands

EXIT_SOLVED, EXIT_UNSOLVED, EXIT_INPUT = 0, 1, 2


def _error(message: str) -> int:
    print(f"lazymapf: error: {message}", file=sys.stderr)
    return EXIT_INPUT


def write_json_atomic(path: str | Path, payload: dict) -> None:
    """Write JSON through a temp file and a rename, so readers never see half a file."""
    write_text_atomic(path, json.dumps(payload, indent=2) + "\n")


def _cmd_plan(args: argparse.Namespace) -> int:
    from robots import RobotLoadError

    from .evaluator import DEFAULT_RESOLUTION, Evaluator
    from .planners import PlannerError, make_planner, needs_roadmap
    from .problem import PlannerSettings
    from .roadmap import RoadmapFileError, RoadmapParams, get_roadmap
    from .scene import SceneError, check_endpoints, load_scene

    try:
        scene = load_scene(args.scene, check=False)
        cfg = dict(scene.planner)
        name = args.planner or cfg.get("name", "cbls")
        eps = args.eps if args.eps is not None else float(cfg.get("eps", 1.0))
        time_limit = args.time_limit if args.time_limit is not None else float(cfg.get("time_limit", 15.0))
        resolution = args.resolution if args.resolution is not None else float(
            cfg.get("resolution", DEFAULT_RESOLUTION))
        # Certified by default: a sampled check can miss a graze between samples.
        certified = args.certified if args.certified is not None else bool(cfg.get("certified", True))
        seed = args.seed if args.seed is not None else int(cfg.get("seed", scene.roadmap.get("seed", 0)))
        if eps < 1 or not eps < float("inf"):
            return _error(f"--eps must be a finite number >= 1, got {eps}")
        if not time_limit > 0:
            return _error(f"--time-limit must be positive, got {time_limit}")
        if not resolution > 0:
            return _error(f"--resolution must be positive, got {resolution}")
        if args.focal_w is not None and not args.focal_w >= 1:
            return _error(f"--focal-w must be >= 1, got {args.focal_w}")
        check_endpoints(scene, resolution)
        roadmaps = None
        if needs_roadmap(name):
            # Roadmap loading or building is excluded from the planning time.
            overrides = {k: scene.roadmap[k] for k in ("m_dist", "radius", "max_count", "seed")
                         if k in scene.roadmap}
            n = args.n or scene.roadmap.get("n", 1000)
            by_robot = {}
            roadmaps = []
            for arm in scene.world.arms:
                key = arm.robot.identity
                if key not in by_robot:
                    params = RoadmapParams.for_robot(arm.robot, n=n, **overrides)
                    by_robot[key] = get_roadmap(arm.robot, params, progress=not args.quiet)
                roadmaps.append(by_robot[key])
        planner = make_planner(name, roadmaps)
        options = {k: cfg[k] for k in ("focal_w", "wait_cost", "simplify") if k in cfg}
        if args.focal_w is not None:
            options["focal_w"] = args.focal_w
        if args.wait_cost is not None:
            if not args.wait_cost >= 0:
                return _error(f"--wait-cost must be >= 0, got {args.wait_cost}")
            options["wait_cost"] = args.wait_cost
        if args.simplify:
            options["simplify"] = True
        settings = PlannerSettings(eps=eps, time_limit=time_limit, seed=seed,
                                   max_ct_nodes=args.max_ct_nodes or cfg.get("max_ct_nodes"),
                                   options=options)
        evaluator = Evaluator(scene.world, resolution=resolution, certified=certified)
        plan = planner.plan(scene.problem, evaluator, settings)
    except (SceneError, RobotLoadError, PlannerError, RoadmapFileError) as exc:
        return _error(str(exc))

    payload = plan.to_json(scene.robot_names)
    payload["stats"]["resolution"] = resolution
    payload["stats"]["certified"] = certified
    if args.json:
        write_json_atomic(args.json, payload)
    if args.html and plan.solved:
        from .render import render_html

        render_html(scene.world, plan.paths, args.html)
    if not args.quiet:
        s = plan.stats
        print(f"{plan.planner}: {plan.status} in {plan.time_s:.3f} s, cost {plan.cost:.3f}, "
              f"{s.edge_evaluations} edge evaluations ({s.cache_hits} cache hits), "
              f"{s.ct_nodes} CT nodes" + (f", wrote {args.html}" if args.html and plan.solved else ""))
    return EXIT_SOLVED if plan.solved else EXIT_UNSOLVED


def _cmd_simulate(args: argparse.Namespace) -> int:
    """Receding-horizon replanning among moving obstacles (lazymapf.replan.simulate).

    Exit status: 0 every arm reached its goal without touching a moving
    obstacle; 1 otherwise; 2 the input was rejected.
    """
    from robots import RobotLoadError

    from .replan import scene_roadmaps, simulate
    from .roadmap import RoadmapFileError
    from .scene import SceneError, load_scene

    if args.horizon < 0:
        return _error(f"--horizon must be >= 0 steps, got {args.horizon}")
    for flag, value in (("--step-time", args.step_time), ("--time-limit", args.time_limit)):
        if value is not None and not value > 0:
            return _error(f"{flag} must be positive, got {value}")
    if args.eps is not None and not 1 <= args.eps < float("inf"):
        return _error(f"--eps must be a finite number >= 1, got {args.eps}")
    try:
        scene = load_scene(args.scene)
        planner = args.planner or scene.planner.get("name", "cbls")
        if planner not in ("cbls", "cbs"):
            return _error(f"simulate replans with cbls or cbs, not {planner!r}")
        roadmaps = scene_roadmaps(scene, n=args.n, progress=not args.quiet)
        sim = simulate(scene, args.horizon, roadmaps, planner=planner, eps=args.eps,
                       time_limit=args.time_limit, step_time=args.step_time, max_steps=args.max_steps)
    except (SceneError, RobotLoadError, RoadmapFileError, ValueError) as exc:
        return _error(str(exc))
    payload = sim.to_json(scene.robot_names)
    payload["planner"] = planner
    if args.json:
        write_json_atomic(args.json, payload)
    if args.html:
        from .render import render_html

        render_html(scene.world, sim.paths, args.html, step_time=sim.step_time)
    if not args.quiet:
        times = sim.plan_times[1:]
        per = f", {1e3 * sum(times) / len(times):.1f} ms per replan (max {1e3 * max(times):.1f})" if times else ""
        print(f"{planner}: horizon {sim.horizon_steps} steps ({sim.horizon_steps * sim.step_time:g} s), "
              f"{sim.steps} steps executed, {sim.replans} replans{per}, "
              f"{'reached' if sim.reached else 'did not reach'} the goals, "
              f"{'touched a moving obstacle ' + str(len(sim.contacts)) + ' times' if sim.contact else 'no contact'}"
              + (f", wrote {args.html}" if args.html else ""))
    return EXIT_SOLVED if sim.success else EXIT_UNSOLVED


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lazymapf", description="Fast multi-manipulator motion planning (CBLS).")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a scene file and report the result")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--planner", help="cbls | cbs | leastar | astar | lazysp | rrtconnect")
    p.add_argument("--eps", type=float, help="heuristic inflation (>= 1)")
    p.add_argument("--time-limit", type=float, help="seconds (default 15)")
    p.add_argument("--seed", type=int, help="random seed (roadmap and sampling planners)")
    p.add_argument("--resolution", type=float, help="swept-interpolation step in rad (default 0.05)")
    p.add_argument("--certified", action=argparse.BooleanOptionalAction, default=None,
                   help="certified motion checks: no contact anywhere between samples (conservative "
                        "advancement on convex-hull/primitive geometry; the default). --no-certified "
                        "checks samples only, as the paper does (faster)")
    p.add_argument("--n", type=int, help="roadmap size (default: the scene's [roadmap] n, else 1000)")
    p.add_argument("--max-ct-nodes", type=int, help="limit on constraint-tree nodes (cbs/cbls)")
    p.add_argument("--focal-w", type=float, help="ECBS-style focal bound for cbs/cbls (>= 1)")
    p.add_argument("--wait-cost", type=float,
                   help="cbs/cbls: search cost per step waited (default 1.0; reported cost keeps waits free)")
    p.add_argument("--simplify", action="store_true", help="simplify sampling-planner paths")
    p.add_argument("--json", help="write the result as JSON here")
    p.add_argument("--html", help="write a meshcat animation of the solution here")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or summary output")
    p.set_defaults(func=_cmd_plan)
    s = sub.add_parser("simulate", help="execute a scene with moving obstacles, replanning over a horizon")
    s.add_argument("scene", help="scene file (TOML); obstacles may carry a trajectory")
    s.add_argument("--horizon", type=int, required=True,
                   help="steps of the obstacles' trajectories the planner sees (0: static planning)")
    s.add_argument("--planner", help="cbls (default) | cbs")
    s.add_argument("--eps", type=float, help="heuristic inflation (>= 1)")
    s.add_argument("--time-limit", type=float, help="seconds per plan (default 15)")
    s.add_argument("--step-time", type=float, help="seconds per roadmap step (default: [planner] step_time, else 0.2)")
    s.add_argument("--max-steps", type=int, help="stop after this many steps")
    s.add_argument("--n", type=int, help="roadmap size (default: the scene's [roadmap] n, else 1000)")
    s.add_argument("--json", help="write the simulation report as JSON here")
    s.add_argument("--html", help="write a meshcat animation of the executed motion here")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress or summary output")
    s.set_defaults(func=_cmd_simulate)
    add_roadmap_commands(sub)
    add_bench_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.WARNING, format="lazymapf: %(message)s")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
