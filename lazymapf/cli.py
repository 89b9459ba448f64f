"""The ``lazymapf`` command line (docs/cli.rst).

Exit status: 0 solved; 1 no solution (timeout or exhausted); 2 input rejected.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import re
import sys
from pathlib import Path

from .bench.commands import add_bench_commands
from .files import write_text_atomic
from .roadmap.commands import add_roadmap_commands

EXIT_SOLVED, EXIT_UNSOLVED, EXIT_INPUT = 0, 1, 2


def _error(message: str) -> int:
    # One line whatever the message quotes (a path or a name may hold a newline).
    line = " ".join(str(message).split("\n"))
    print(f"lazymapf: error: {line}", file=sys.stderr)
    return EXIT_INPUT


# Options that are not planner settings (lazymapf.settings checks those): (lowest, highest,
# lowest excluded?). None: not given.
def _option_bounds() -> dict[str, tuple[float, float, bool]]:
    from . import limits

    return {
        "step_time": (0, limits.MAX_TIME, True),
        "max_steps": (0, 10**9, False),
    }


class OptionError(ValueError):
    """A command-line option the run cannot work with (one line)."""


def check_options(args: argparse.Namespace) -> None:
    """Reject an empty ``--planner``, simulation options outside their bounds and outputs
    that cannot be written, before any work is done; raises :class:`OptionError`.
    (Planner settings such as ``--n`` are checked by :mod:`lazymapf.settings`.)"""
    import math

    for name, (lo, hi, open_lo) in _option_bounds().items():
        value = getattr(args, name, None)
        if value is None:
            continue
        flag = "--" + name.replace("_", "-")
        if not math.isfinite(value) or value < lo or value > hi or (open_lo and value == lo):
            lo_s, hi_s = (str(x) if isinstance(x, int) else f"{x:g}" for x in (lo, hi))
            span = f"({lo_s}, {hi_s}]" if open_lo else f"[{lo_s}, {hi_s}]"
            raise OptionError(f"{flag} must be in {span}, got {value:g}")
    planner = getattr(args, "planner", None)
    if planner is not None and not planner.strip():
        raise OptionError("--planner: empty name")
    check_outputs(args)


def check_outputs(args: argparse.Namespace) -> None:
    """``--json``, ``--csv`` and ``--html`` can be written, are not the same file and not the
    scene."""
    from .files import check_writable

    seen = {}
    scene = Path(args.scene).resolve() if getattr(args, "scene", None) else None
    for flag in ("json", "csv", "html"):
        value = getattr(args, flag, None)
        if value is None:
            continue
        try:
            path = check_writable(value, f"--{flag}")
        except OSError as exc:
            raise OptionError(str(exc)) from None
        real = path.resolve()
        if real == scene:
            raise OptionError(f"--{flag} {value}: is the scene file")
        if real in seen:
            raise OptionError(f"--{flag} {value}: same file as --{seen[real]}")
        seen[real] = flag


def write_outputs(args: argparse.Namespace, payload: dict, render,
                  csv=None) -> tuple[list[str], str | None]:
    """Write ``--json``, ``--csv`` and ``--html`` (``csv(path)`` and ``render(path)`` write
    theirs and return a note).

    Returns the files written (with their notes) and an error message when an
    output could not be written after all (the paths were checked before
    planning, so that is rare: a full disk, a folder removed meanwhile).
    """
    wrote: list[str] = []
    status = payload.get("status")
    for flag, write in (("json", lambda p: write_json_atomic(p, payload) or ""), ("csv", csv),
                        ("html", render)):
        path = getattr(args, flag, None)
        if path is None:
            continue
        try:
            wrote.append(path + write(path))
        except OSError as exc:
            return wrote, f"the plan ended {status}, but --{flag} {path} could not be written: {exc}"
    return wrote, None


def json_text(payload: dict) -> str:
    """``payload`` as indented JSON with every list of numbers on one line.

    A plan's configurations and trajectory samples stay one row per line, and
    the few containers around them go through :func:`json.dumps`'s pure-Python
    indenting encoder: for a ten-arm plan's trajectory (~50 000 numbers) that
    takes ~30 ms instead of ~0.3 s with every number on its own line.
    """
    rows: list[str] = []

    def pack(value):
        if isinstance(value, dict):
            return {k: pack(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            if value and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
                # float.__repr__ is what json writes for a finite float (this skips
                # json.dumps's per-call set-up); "nan"/"inf" need json's spelling.
                row = (", ".join(map(float.__repr__, value))
                       if all(type(v) is float for v in value) else "n")
                rows.append(f"[{row}]" if "n" not in row else json.dumps(value))
                return _ROW.format(len(rows) - 1)
            return [pack(v) for v in value]
        return value

    text = json.dumps(pack(payload), indent=2)
    if len(_ROW_REF.findall(text)) != len(rows):  # a string of the payload looks like a placeholder
        return json.dumps(payload, indent=2)
    return _ROW_REF.sub(lambda m: rows[int(m.group(1))], text)


# Placeholders for the one-line rows (C1 control characters: no name, status or
# reason of a plan contains them).
_ROW = "\u0091row{}\u0092"
_ROW_REF = re.compile(r'"\\u0091row(\d+)\\u0092"')


def write_json_atomic(path: str | Path, payload: dict) -> None:
    """Write JSON through a temp file and a rename, so readers never see half a file."""
    write_text_atomic(path, json_text(payload) + "\n")


# The settings ``lazymapf simulate`` takes (it replans with cbls or cbs).
SIMULATE_FLAGS = ("eps", "time_limit", "resolution", "certified", "n")


def planner_settings() -> dict[str, tuple[dataclasses.Field, tuple[str, ...]]]:
    """Every setting of every registered planner, in declaration order: its field and the
    planners that take it. The command line's planner flags are made from these, so their
    help states the defaults :func:`lazymapf.plan` uses."""
    from .planners import planner_class, planner_names

    found: dict[str, tuple[dataclasses.Field, list[str]]] = {}
    names = planner_names()
    for name in names:
        for f in dataclasses.fields(planner_class(name).settings_type):
            found.setdefault(f.name, (f, []))[1].append(name)
    return {k: (f, tuple(users) if len(users) < len(names) else ()) for k, (f, users) in found.items()}


def _default_text(name: str, f: dataclasses.Field) -> str:
    from .settings import ROADMAP_KEYS

    value = f.default
    shown = {True: "on", False: "off", None: "none"}.get(value, value) \
        if isinstance(value, (bool, type(None))) else f"{value:g}" if isinstance(value, float) \
        else str(value)
    if name in ROADMAP_KEYS:
        return f"default: the scene's [roadmap] {name}, else {shown}"
    return f"default {shown}"


def add_setting_flags(parser: argparse.ArgumentParser,
                      names: tuple[str, ...] | None = None) -> tuple[str, ...]:
    """Add a flag for each planner setting (all of them, or ``names``); returns the names.
    With every setting, each flag's help names the planners it applies to.

    A flag not given is None, so the scene's value (or the default) stands; the
    settings classes check the values (:mod:`lazymapf.settings`)."""
    settings = planner_settings()
    chosen = tuple(settings) if names is None else tuple(names)
    for name in chosen:
        f, users = settings[name]
        kind = str(f.type)
        text = f.metadata.get("doc", name)
        if users and names is None:
            text += f" [{', '.join(users)}]"
        text = (text + f" ({_default_text(name, f)})").replace("%", "%%")
        kwargs: dict = {"help": text, "default": None}
        if kind == "bool":
            kwargs["action"] = argparse.BooleanOptionalAction
        elif f.metadata.get("choices"):
            kwargs["choices"] = f.metadata["choices"]
        elif "float" in kind:
            kwargs["type"] = float
        elif "int" in kind:
            kwargs["type"] = int
        parser.add_argument(flag(name), **kwargs)
    return chosen


def flag(setting: str) -> str:
    """The command-line flag of a setting: ``time_limit`` -> ``--time-limit``."""
    return "--" + setting.replace("_", "-")


def _cmd_plan(args: argparse.Namespace) -> int:
    from robots import RobotLoadError

    from .planners import PlannerError
    from .roadmap import RoadmapFileError, RoadmapParamsError
    from .scene import SceneError
    from .session import Session
    from .settings import SettingsError

    # A flag not given is None, so the scene's value (or the default) stands.
    overrides = {k: getattr(args, k) for k in args.setting_names}
    try:
        check_options(args)
        session = Session(args.scene, progress=not args.quiet, untrusted=args.untrusted)
        name, settings = session.settings(args.planner, overrides, label=flag)
        plan = session.plan(name, settings)
    except (SceneError, RobotLoadError, PlannerError, RoadmapFileError, RoadmapParamsError,
            SettingsError, OptionError) as exc:
        return _error(str(exc))
    scene = session.scene

    payload = plan.to_json(scene.robot_names)

    def render(path: str) -> str:
        if plan.solved:
            from .render import render_plan

            render_plan(scene.world, plan, path)  # plays the trajectory
            return ""
        # Nothing to animate, but a file from an earlier run must not pass for this one.
        write_scene_html(scene, path)
        return " (the scene only: no motion, nothing was solved)"

    def csv(path: str) -> str:
        from .trajectory import csv_columns, csv_header

        columns = csv_columns(scene.world)
        if plan.trajectory is None:
            # No samples, but a file from an earlier run must not pass for this one.
            write_text_atomic(path, csv_header(columns))
            return " (the header only: nothing was solved)"
        write_text_atomic(path, plan.trajectory.csv_text(columns))
        return ""

    wrote, failed = write_outputs(args, payload, render, csv)
    if not args.quiet:
        print(summary_line(plan, wrote))
        if not plan.solved and plan.extra.get("reason"):
            # Why, beside the summary (stdout keeps its one line for scripts).
            print(f"{plan.planner}: not solved: {plan.extra['reason']}", file=sys.stderr)
    if failed:
        return _error(failed)
    return EXIT_SOLVED if plan.solved else EXIT_UNSOLVED


def summary_line(plan, wrote: list[str]) -> str:
    """One line on what a plan did: status, time, cost, work, and the files written."""
    s = plan.stats
    head = (f"{plan.planner}: solved in {plan.time_s:.3f} s, cost {plan.cost:.3f}" if plan.solved
            else f"{plan.planner}: {plan.status} after {plan.time_s:.3f} s")
    work = f"{s.edge_evaluations} edge evaluations ({s.cache_hits} cache hits)"
    if s.ct_nodes:  # constraint-tree planners only (CBS, CBLS); the others have none
        work += f", {s.ct_nodes} CT nodes"
    method = plan.extra.get("method")  # a CBS turn's answer, not the tree's
    if method == "prioritized":
        work += f", answer by prioritized planning ({plan.extra['prioritized_trigger']})"
    elif method == "staged":
        st = plan.extra["staged"]
        arms = " and ".join(f"arm {a + 1}" for a in st["arms"])
        work += f", answer by the staged turn ({arms} {st['order'].split()[-1]})"
    elif method == "composite rrtconnect":
        work += ", answer by RRT-Connect in the composite space"
    post = ""
    if plan.shortcut is not None:
        post += (f"; shortcut from {plan.raw_cost:.3f} ({plan.shortcut['shortcuts']} cuts in "
                 f"{plan.shortcut['shortcut_time_s']:.3f} s)")
    if plan.trajectory is not None:
        post += f"; trajectory {plan.trajectory.duration_s:.2f} s"
    return f"{head}, {work}{post}" + (f"; wrote {', '.join(wrote)}" if wrote else "")


def write_scene_html(scene, out: str | Path) -> Path:
    """The scene without a motion: every arm shown alternately at its start and its goal
    (faint copies mark both), for looking at a scene before, or instead of, planning."""
    import numpy as np

    from .render import render_html

    hold = 45  # frames at 30 fps: 1.5 s at the start, 1.5 s at the goal, then again
    paths = [np.array([s] * hold + [g] * hold)
             for s, g in zip(scene.problem.starts, scene.problem.goals)]
    title = f"lazymapf scene {scene.path.name}" if scene.path is not None else "lazymapf scene"
    return render_html(scene.world, paths, out, fps=30, seconds_per_step=1 / 30, title=title)


def _report(path: Path, problems: list[str]) -> None:
    """One ``lazymapf: error:`` line per problem, each naming the file."""
    for problem in problems:
        where = problem if problem.startswith(f"{path}: ") else f"{path}: {problem}"
        print(f"lazymapf: error: {where}", file=sys.stderr)


def _cmd_check(args: argparse.Namespace) -> int:
    """Validate a scene and report every problem; optionally render it without planning."""
    from .files import read_toml
    from .planners import PlannerError
    from .scene import SceneError, endpoint_problems, parse_scene
    from .session import Session
    from .settings import SettingsError

    path = Path(args.scene)
    try:
        check_outputs(args)
    except OptionError as exc:
        return _error(str(exc))
    try:
        data = read_toml(path, SceneError, "scene file")
        scene = parse_scene(data, base_dir=path.parent, source=path, check=False,
                            untrusted=args.untrusted)
    except SceneError as exc:
        _report(path, exc.problems)
        print(f"{path}: {len(exc.problems)} problem{'s' if len(exc.problems) > 1 else ''}",
              file=sys.stderr)
        return EXIT_INPUT
    problems = []
    try:
        name, settings = Session(scene).settings()
        resolution = settings.resolution
    except (PlannerError, SettingsError) as exc:
        problems.append(str(exc))
        name, resolution = scene.planner.get("name", "cbls"), scene.planner.get("resolution", 0.05)
    problems += endpoint_problems(scene, resolution)
    if args.html:
        write_scene_html(scene, args.html)
    _report(path, problems)
    world = scene.world
    arms = ", ".join(f"{a.robot.name} ({a.dof} joints)" for a in world.arms)
    verdict = (f"{len(problems)} problem{'s' if len(problems) > 1 else ''}" if problems
               else f"ok: starts and goals free of collision at resolution {resolution:g}, "
                    f"planner {name}")
    print(f"{path}: {world.num_arms} arm{'s' if world.num_arms > 1 else ''} [{arms}], "
          f"{len(world.obstacles)} obstacle{'s' if len(world.obstacles) != 1 else ''}; {verdict}"
          + (f"; wrote {args.html} (arms shown at start and goal, nothing planned)"
             if args.html else ""), file=sys.stderr if problems else sys.stdout)
    return EXIT_INPUT if problems else EXIT_SOLVED


def _cmd_simulate(args: argparse.Namespace) -> int:
    """Receding-horizon replanning among moving obstacles (lazymapf.replan.simulate).

    Exit status: 0 every arm reached its goal without touching a moving
    obstacle; 1 otherwise; 2 the input was rejected.
    """
    from robots import RobotLoadError

    from .planners import PlannerError
    from .replan import simulate
    from .roadmap import RoadmapFileError, RoadmapParamsError
    from .scene import SceneError, load_scene
    from .session import Session
    from .settings import SettingsError

    if args.horizon < 0:
        return _error(f"--horizon must be >= 0 steps, got {args.horizon}")
    overrides = {k: getattr(args, k) for k in args.setting_names}
    try:
        check_options(args)
        session = Session(load_scene(args.scene, untrusted=args.untrusted), progress=not args.quiet)
        planner, settings = session.settings(args.planner, overrides, label=flag)
        sim = simulate(session, args.horizon, planner=planner, settings=settings,
                       step_time=args.step_time, max_steps=args.max_steps)
    except (SceneError, RobotLoadError, RoadmapFileError, RoadmapParamsError, PlannerError,
            SettingsError, OptionError) as exc:
        return _error(str(exc))
    scene = session.scene
    payload = sim.to_json(scene.robot_names)
    payload["planner"] = planner

    def render(path: str) -> str:
        from .render import render_html

        render_html(scene.world, sim.paths, path, step_time=sim.step_time)
        return ""

    _, failed = write_outputs(args, payload, render)
    if not args.quiet:
        times = sim.plan_times[1:]
        per = f", {1e3 * sum(times) / len(times):.1f} ms per replan (max {1e3 * max(times):.1f})" if times else ""
        print(f"{planner}: horizon {sim.horizon_steps} steps ({sim.horizon_steps * sim.step_time:g} s), "
              f"{sim.steps} steps executed, {sim.replans} replans{per}, "
              f"{'reached' if sim.reached else 'did not reach'} the goals, "
              f"{'touched a moving obstacle ' + str(len(sim.contacts)) + ' times' if sim.contact else 'no contact'}"
              + (f", wrote {args.html}" if args.html else ""))
    if failed:
        return _error(failed)
    return EXIT_SOLVED if sim.success else EXIT_UNSOLVED


UNTRUSTED_HELP = ("the scene comes from elsewhere: refuse every file it refers to (URDF, SRDF, "
                  "meshes) outside its folder and the robot packages")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="lazymapf", description="Fast multi-manipulator motion planning (CBLS).")
    parser.add_argument("--version", action="version", version=f"lazymapf {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a scene file and report the result",
                       description="Plan a scene file. Planner flags override the scene's "
                                   "[planner] table; the defaults shown are lazymapf.plan's. "
                                   "Flags marked [...] apply only to those planners.")
    p.add_argument("scene", help="scene file (TOML)")
    from .planners import planner_names

    p.add_argument("--planner", help=f"{' | '.join(planner_names())} (default: the scene's "
                                     f"[planner] name, else cbls)")
    p.set_defaults(setting_names=add_setting_flags(p))
    p.add_argument("--json", help="write the result as JSON here")
    p.add_argument("--csv", help="write the timed trajectory here: one row per sample, time "
                                 "then every arm's joints (unsolved: the header only)")
    p.add_argument("--html", help="write a meshcat animation of the solution here (plays the "
                                  "trajectory in real time; unsolved: the scene only)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or summary output")
    p.add_argument("--untrusted", action="store_true", help=UNTRUSTED_HELP)
    p.set_defaults(func=_cmd_plan)
    s = sub.add_parser("simulate", help="execute a scene with moving obstacles, replanning over a horizon")
    s.add_argument("scene", help="scene file (TOML); obstacles may carry a trajectory")
    s.add_argument("--horizon", type=int, required=True,
                   help="steps of the obstacles' trajectories the planner sees (0: static planning)")
    s.add_argument("--planner", help="cbls (default) | cbs: a planner that replans around moving obstacles")
    s.add_argument("--step-time", type=float, help="seconds per roadmap step (default: [planner] step_time, else 0.2)")
    s.add_argument("--max-steps", type=int, help="stop after this many steps")
    s.set_defaults(setting_names=add_setting_flags(s, SIMULATE_FLAGS))
    s.add_argument("--json", help="write the simulation report as JSON here")
    s.add_argument("--html", help="write a meshcat animation of the executed motion here")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress or summary output")
    s.add_argument("--untrusted", action="store_true", help=UNTRUSTED_HELP)
    s.set_defaults(func=_cmd_simulate)
    c = sub.add_parser("check", help="validate a scene file, reporting every problem, without planning")
    c.add_argument("scene", help="scene file (TOML)")
    c.add_argument("--html", help="write the scene here (arms at start and goal, no motion)")
    c.add_argument("--untrusted", action="store_true", help=UNTRUSTED_HELP)
    c.set_defaults(func=_cmd_check)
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
