"""The TOML scene file: arms, obstacles, roadmap and planner settings (docs/scene_file.rst).

A scene with problems is rejected with one :class:`SceneError` whose message
names the file, the table and the field, e.g. ``scene.toml: [[arms]] #2 .start:
6 values given, panda has 7 joints``. Validation goes on past the first problem:
``SceneError.problems`` lists every one found (``lazymapf check`` prints them).
Arms and obstacles are numbered from 1 everywhere, as their tables are.
"""

from __future__ import annotations

import math
import os
import reprlib
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np

from robots import RobotLoadError, RobotSpec, load_robot
from robots.checks import DescriptionError, mesh_references, one_line, package_roots

from . import limits
from .evaluator import DEFAULT_RESOLUTION, Evaluator
from .files import read_toml
from .problem import Problem
from .world import Obstacle, World, make_obstacle, se3

OBSTACLE_TYPES = ("box", "sphere", "cylinder", "capsule", "mesh")

_ARM_KEYS = {"robot", "urdf", "srdf", "base", "base_rpy", "start", "goal"}
_OBSTACLE_KEYS = {"type", "size", "radius", "length", "path", "scale", "position", "rpy", "name",
                  "trajectory"}
_ROADMAP_KEYS = {"n", "m_dist", "radius", "max_count", "seed"}
# [planner] keys besides the planners' settings: the planner's name and the
# simulation step (lazymapf.replan).
PLANNER_EXTRA_KEYS = {"name", "step_time"}
_TOP_KEYS = {"arms", "obstacles", "roadmap", "planner"}


class SceneError(ValueError):
    """A scene was rejected; the message names the table and field.

    ``problems`` holds every problem found, each naming its table and field; the
    message is the first of them (with a count of the others).
    """

    def __init__(self, message: str, problems: list[str] | None = None):
        super().__init__(message)
        self.problems = list(problems) if problems else [message]

    @classmethod
    def of(cls, problems: list[str]) -> SceneError:
        more = len(problems) - 1
        tail = (f" (and {more} more problem{'s' if more > 1 else ''}: lazymapf check lists them all)"
                if more else "")
        return cls(problems[0] + tail, problems)

    def in_file(self, path: Path) -> SceneError:
        """The same problems, each prefixed with the file they are in."""
        return SceneError.of([f"{path}: {p}" for p in self.problems])


class _Problems:
    """Collects the problems of independent parts of a scene, so that all are reported."""

    def __init__(self) -> None:
        self.items: list[str] = []

    def run(self, fn, *args):
        """``fn(*args)``, or None after recording its SceneError."""
        try:
            return fn(*args)
        except SceneError as exc:
            self.items.extend(exc.problems)
            return None

    def raise_if_any(self) -> None:
        if self.items:
            raise SceneError.of(self.items)


@dataclass
class Scene:
    """A loaded, validated scene."""

    path: Path | None
    problem: Problem
    roadmap: dict[str, Any] = field(default_factory=dict)
    planner: dict[str, Any] = field(default_factory=dict)

    @property
    def world(self) -> World:
        return self.problem.world

    @property
    def robot_names(self) -> list[str]:
        return [a.robot.name for a in self.world.arms]


def _where(table: str, index: int | None, key: str | None = None) -> str:
    loc = f"[[{table}]] #{index + 1}" if index is not None else f"[{table}]"
    return f"{loc} .{key}" if key else loc


_SHOW = reprlib.Repr()
_SHOW.maxlevel, _SHOW.maxlist, _SHOW.maxdict, _SHOW.maxstring, _SHOW.maxother = 2, 8, 4, 40, 40


def _show(value: Any) -> str:
    """A short repr for messages: a huge or deeply nested value stays one short line."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**15:
        return f"an integer of {len(str(abs(value)))} digits"
    return _SHOW.repr(value)


def _real(v: Any) -> float | None:
    """``v`` as a float, or None when it is not a number (bools are not numbers)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        return float(v)
    except OverflowError:  # an integer beyond the float range
        return math.inf


def _vector(value: Any, where: str, length: int | None = None, positive: bool = False,
            bound: float | None = None, bounds: tuple[float, float] | None = None) -> np.ndarray:
    """A list of finite numbers; ``bound``: |each| <= bound; ``bounds``: lo <= each <= hi."""
    if not isinstance(value, list):
        raise SceneError(f"{where}: expected a list of numbers, got {_show(value)}")
    if length is not None and len(value) != length:
        raise SceneError(f"{where}: expected {length} values, got {len(value)}")
    reals = [_real(v) for v in value]
    if any(r is None for r in reals):
        raise SceneError(f"{where}: expected a list of numbers, got {_show(value)}")
    arr = np.asarray(reals, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise SceneError(f"{where}: values must be finite (got {_show(value)})")
    if positive and not np.all(arr > 0):
        raise SceneError(f"{where}: values must be positive (got {_show(value)})")
    if bound is not None and np.any(np.abs(arr) > bound):
        raise SceneError(f"{where}: values must be within [-{bound:g}, {bound:g}] (got {_show(value)})")
    if bounds is not None and np.any((arr < bounds[0]) | (arr > bounds[1])):
        raise SceneError(f"{where}: values must be within [{bounds[0]:g}, {bounds[1]:g}] "
                         f"(got {_show(value)})")
    return arr


def _number(value: Any, where: str, positive: bool = False, integer: bool = False,
            lo: float | None = None, hi: float | None = None) -> float:
    """A finite number (``integer``: an integer) within [lo, hi] (positive: > 0)."""
    ok_type = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, ok_type):
        kind = "an integer" if integer else "a number"
        raise SceneError(f"{where}: expected {kind}, got {_show(value)}")
    if not integer and not math.isfinite(_real(value)):
        raise SceneError(f"{where}: must be finite, got {_show(value)}")
    if positive and not value > 0:
        raise SceneError(f"{where}: must be positive, got {_show(value)}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        span = f"[{'-inf' if lo is None else _fmt(lo)}, {'inf' if hi is None else _fmt(hi)}]"
        raise SceneError(f"{where}: must be within {span}, got {_show(value)}")
    return value


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e12 else f"{x:g}"


def _string(value: Any, where: str, what: str = "a string", max_len: int = 4096) -> str:
    if not isinstance(value, str):
        raise SceneError(f"{where}: expected {what}, got {_show(value)}")
    if len(value) > max_len or "\0" in value:
        raise SceneError(f"{where}: expected {what} (at most {max_len} characters, no NUL)")
    return value


def _check_keys(table: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        shown = [k if k.isidentifier() and len(k) <= 40 else _show(k) for k in unknown[:5]]
        more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
        raise SceneError(f"{where}: unknown field(s) {', '.join(shown)}{more}; "
                         f"allowed: {', '.join(sorted(allowed))}")


def _resolve(base_dir: Path, p: str, where: str, untrusted: bool) -> Path:
    """A referenced file's path (relative ones against the scene's folder).

    Untrusted scenes may refer only to files inside the scene's folder or the
    robot packages; that is checked before the file is looked at, so the
    error does not tell whether a file outside exists.
    """
    path = Path(p)
    path = path if path.is_absolute() else base_dir / path
    if untrusted:
        _confine(path, base_dir, where, p)
    return path


def allowed_roots(base_dir: Path) -> tuple[Path, ...]:
    """Where an untrusted scene may refer to files: its folder and the robot packages."""
    return (Path(base_dir).resolve(), *package_roots())


def _confine(path: Path, base_dir: Path, where: str, shown: str) -> None:
    real = Path(os.path.realpath(path))  # symbolic links and .. resolved
    if not any(real.is_relative_to(root) for root in allowed_roots(base_dir)):
        raise SceneError(f"{where}: {shown!r} is outside the scene's folder and the robot "
                         f"packages (untrusted scene)")


def _load_arm(table: Any, i: int, base_dir: Path, untrusted: bool = False):
    where = _where("arms", i)
    if not isinstance(table, dict):
        raise SceneError(f"{where}: expected a table")
    problems = _Problems()
    problems.run(_check_keys, table, _ARM_KEYS, where)
    if ("robot" in table) == ("urdf" in table):
        raise SceneError(f"{where}: give exactly one of robot = \"name\" or urdf = \"path.urdf\"")
    if "srdf" in table and "urdf" not in table:
        raise SceneError(f"{_where('arms', i, 'srdf')}: an srdf goes with urdf = \"path.urdf\" "
                         f"(a named robot brings its own)")
    if "robot" in table:
        spec = RobotSpec(name=_string(table["robot"], _where("arms", i, "robot"), "a robot name"))
        field_name = "robot"
    else:
        w_urdf, w_srdf = _where("arms", i, "urdf"), _where("arms", i, "srdf")
        urdf = _resolve(base_dir, _string(table["urdf"], w_urdf, "a path"), w_urdf, untrusted)
        srdf = None
        if "srdf" in table:
            srdf = _resolve(base_dir, _string(table["srdf"], w_srdf, "a path"), w_srdf, untrusted)
        if not urdf.is_file():
            raise SceneError(f"{w_urdf}: file not found: {urdf}")
        if srdf is not None and not srdf.is_file():
            raise SceneError(f"{w_srdf}: file not found: {srdf}")
        if untrusted:
            _confine_meshes(urdf, base_dir, i)
        spec = RobotSpec(urdf=str(urdf), srdf=str(srdf) if srdf else None)
        field_name = "urdf"
    try:
        robot = load_robot(spec)
    except RobotLoadError as exc:
        # The loader says which file of a URDF + SRDF pair was wrong.
        field_name = getattr(exc, "field", None) or field_name
        problems.items.append(f"{_where('arms', i, field_name)}: {one_line(exc)}")
        problems.raise_if_any()
    base = problems.run(_vector, table.get("base", [0.0, 0.0, 0.0]), _where("arms", i, "base"), 3,
                        False, limits.MAX_COORDINATE)
    rpy = problems.run(_vector, table.get("base_rpy", [0.0, 0.0, 0.0]), _where("arms", i, "base_rpy"),
                       3, False, limits.MAX_ANGLE)
    start, goal = (problems.run(_configuration, table, key, robot, i) for key in ("start", "goal"))
    problems.raise_if_any()
    return robot, se3(base, rpy), start, goal


def _configuration(table: dict, key: str, robot, i: int) -> np.ndarray:
    """An arm's ``start`` or ``goal``: joint values, or the name of an SRDF group state."""
    w = _where("arms", i, key)
    if key not in table:
        raise SceneError(f"{w}: missing")
    value = table[key]
    if isinstance(value, str):
        named = robot.named_configurations
        if value not in named:
            if named:
                raise SceneError(f"{w}: {robot.name} has no named configuration {value!r}; "
                                 f"its SRDF defines {', '.join(sorted(named))}")
            raise SceneError(f"{w}: {robot.name} has no named configurations (no SRDF "
                             f"group_state sets all its joints); give {robot.dof} joint values")
        value = named[value].tolist()
    if isinstance(value, list) and len(value) != robot.dof:
        raise SceneError(f"{w}: {len(value)} values given, {robot.name} has {robot.dof} joints "
                         f"({', '.join(robot.joint_names)})")
    q = _vector(value, w, robot.dof)
    bad = np.flatnonzero((q < robot.lower - 1e-9) | (q > robot.upper + 1e-9))
    if bad.size:
        j = int(bad[0])
        raise SceneError(f"{w}: joint {robot.joint_names[j]} = {q[j]:.4f} is outside its limits "
                         f"[{robot.lower[j]:.4f}, {robot.upper[j]:.4f}]")
    return q


def _confine_meshes(urdf: Path, base_dir: Path, i: int) -> None:
    """Untrusted scenes: every mesh a URDF refers to lies where the scene's files may."""
    where = _where("arms", i, "urdf")
    try:
        meshes = mesh_references(urdf, (urdf.parent, urdf.parent.parent, *package_roots()))
    except DescriptionError as exc:
        raise SceneError(f"{where}: {exc}") from None
    for uri, found in meshes:
        _confine(found, base_dir, where, f"{urdf.name}: mesh {uri}")


def _load_obstacle(table: Any, k: int, base_dir: Path, untrusted: bool = False) -> Obstacle:
    where = _where("obstacles", k)
    if not isinstance(table, dict):
        raise SceneError(f"{where}: expected a table")
    _check_keys(table, _OBSTACLE_KEYS, where)
    kind = table.get("type")
    if not isinstance(kind, str) or kind not in OBSTACLE_TYPES:
        raise SceneError(f"{_where('obstacles', k, 'type')}: unknown obstacle type {_show(kind)}; "
                         f"expected one of {', '.join(OBSTACLE_TYPES)}")

    def f(key: str) -> str:
        return _where("obstacles", k, key)
    need = {"box": ["size"], "sphere": ["radius"], "cylinder": ["radius", "length"],
            "capsule": ["radius", "length"], "mesh": ["path"]}[kind]
    for key in need:
        if key not in table:
            raise SceneError(f"{f(key)}: missing (required for a {kind})")
    trajectory = None
    if "trajectory" in table:
        if "position" in table:
            raise SceneError(f"{f('position')}: give either position or trajectory, not both "
                             f"(a moving obstacle starts at its first trajectory sample)")
        trajectory = _trajectory(table["trajectory"], f("trajectory"))
        position = trajectory[0, 1:]
    elif "position" not in table:
        raise SceneError(f"{f('position')}: missing (required for a {kind} without a trajectory)")
    else:
        position = _vector(table["position"], f("position"), 3, bound=limits.MAX_COORDINATE)
    rpy = _vector(table.get("rpy", [0.0, 0.0, 0.0]), f("rpy"), 3, bound=limits.MAX_ANGLE)
    size = (limits.MIN_SIZE, limits.MAX_SIZE)
    kw: dict[str, Any] = {}
    if kind == "box":
        kw["size"] = _vector(table["size"], f("size"), 3, positive=True, bounds=size)
    if kind in ("sphere", "cylinder", "capsule"):
        kw["radius"] = _number(table["radius"], f("radius"), positive=True, lo=size[0], hi=size[1])
    if kind in ("cylinder", "capsule"):
        kw["length"] = _number(table["length"], f("length"), positive=True, lo=size[0], hi=size[1])
    if kind == "mesh":
        path = _resolve(base_dir, _string(table["path"], f("path"), "a path"), f("path"), untrusted)
        if not path.is_file():
            raise SceneError(f"{f('path')}: mesh file not found: {path}")
        if path.suffix.lower() not in (".stl", ".obj", ".dae"):
            raise SceneError(f"{f('path')}: unsupported mesh format {path.suffix!r} (STL, OBJ or DAE)")
        if path.stat().st_size > limits.MAX_MESH_BYTES:
            raise SceneError(f"{f('path')}: mesh file is {path.stat().st_size} bytes, more than the "
                             f"limit of {limits.MAX_MESH_BYTES}")
        kw["mesh_path"] = path
        kw["scale"] = _vector(table.get("scale", [1.0, 1.0, 1.0]), f("scale"), 3, positive=True,
                              bounds=size)
    name = _string(table.get("name", ""), f("name"), "a string", max_len=200)
    try:
        return make_obstacle(kind, se3(position, rpy), name=name, trajectory=trajectory, **kw)
    except Exception as exc:  # a mesh Coal cannot read: its message spans several lines
        field_name = f("path") if kind == "mesh" else where
        raise SceneError(f"{field_name}: cannot build {kind}: {one_line(exc)}") from None


def _trajectory(value: Any, where: str) -> np.ndarray:
    """``[[t, x, y, z], ...]``: finite, four numbers a sample, times strictly increasing."""
    if not isinstance(value, list) or not value:
        raise SceneError(f"{where}: expected a non-empty list of [t, x, y, z] samples, "
                         f"got {_show(value)}")
    if len(value) > limits.MAX_TRAJECTORY_SAMPLES:
        raise SceneError(f"{where}: {len(value)} samples, more than the limit of "
                         f"{limits.MAX_TRAJECTORY_SAMPLES}")
    rows = [_vector(row, f"{where} sample {k + 1} [t, x, y, z]", 4, bound=limits.MAX_COORDINATE)
            for k, row in enumerate(value)]
    out = np.stack(rows)
    if np.any(np.abs(out[:, 0]) > limits.MAX_TIME):
        raise SceneError(f"{where}: times must be within [-{limits.MAX_TIME:g}, {limits.MAX_TIME:g}] s")
    for k in range(1, len(out)):
        if not out[k, 0] > out[k - 1, 0]:
            raise SceneError(f"{where}: times must be strictly increasing; sample {k + 1} has t = "
                             f"{out[k, 0]:g} after t = {out[k - 1, 0]:g}")
    return out


def planner_keys() -> set[str]:
    """The keys a ``[planner]`` table may hold: every registered planner's settings
    (:mod:`lazymapf.settings`; the roadmap size is ``[roadmap] n``), its name and
    ``step_time``."""
    from .planners import planner_class, planner_names  # the registry (entry points)

    keys = set(PLANNER_EXTRA_KEYS)
    for name in planner_names():
        keys |= set(planner_class(name).settings_type.names())
    return keys - {"n"}


# [planner] and [roadmap] numbers: (integer?, lowest, highest, lowest excluded?).
_SETTING_BOUNDS: dict[str, dict[str, tuple[bool, float, float, bool]]] = {
    "roadmap": {
        "n": (True, 1, limits.MAX_VERTICES, False),
        "max_count": (True, 1, limits.MAX_SAMPLING_COUNT, False),
        "seed": (True, 0, limits.MAX_SEED, False),
        "m_dist": (False, 0, limits.MAX_L1_LENGTH, True),
        "radius": (False, 0, limits.MAX_L1_LENGTH, True),
    },
    "planner": {
        "eps": (False, 1, limits.MAX_EPS, False),
        "focal_w": (False, 1, limits.MAX_EPS, False),
        "time_limit": (False, 0, limits.MAX_TIME, True),
        "step_time": (False, 0, limits.MAX_TIME, True),
        "resolution": (False, limits.MIN_RESOLUTION, limits.MAX_RESOLUTION, False),
        "wait_cost": (False, 0, limits.MAX_COST_WEIGHT, False),
        "seed": (True, 0, limits.MAX_SEED, False),
        "max_ct_nodes": (True, 1, limits.MAX_CT_NODES, False),
    },
}


def _load_settings(data: dict) -> tuple[dict, dict]:
    roadmap = data.get("roadmap", {})
    planner = data.get("planner", {})
    for name, table, keys in (("roadmap", roadmap, _ROADMAP_KEYS), ("planner", planner, planner_keys())):
        if not isinstance(table, dict):
            raise SceneError(f"[{name}]: expected a table")
        _check_keys(table, keys, f"[{name}]")
    for name, table in (("roadmap", roadmap), ("planner", planner)):
        for key, (integer, lo, hi, open_lo) in _SETTING_BOUNDS[name].items():
            if key in table:
                _number(table[key], _where(name, None, key), positive=open_lo, integer=integer,
                        lo=lo, hi=hi)
    if "name" in planner:
        from .planners import planner_names  # the registry (entry points)

        if not isinstance(planner["name"], str) or planner["name"] not in planner_names():
            raise SceneError(f"[planner] .name: unknown planner {_show(planner['name'])}; "
                             f"expected one of {', '.join(planner_names())}")
    for key in ("simplify", "certified", "deferred_certification", "shortcut"):
        if key in planner and not isinstance(planner[key], bool):
            raise SceneError(f"[planner] .{key}: expected true or false, got {_show(planner[key])}")
    return dict(roadmap), dict(planner)


def parse_scene(data: dict, base_dir: Path | None = None, source: Path | None = None,
                check: bool = True, untrusted: bool = False) -> Scene:
    """Validate a parsed TOML document and build the scene.

    Every arm, obstacle and settings table is checked, so the SceneError raised lists
    all their problems; the start/goal collision check (``check``) runs when they have none.
    ``untrusted``: the scene may refer only to files inside ``base_dir`` (its
    folder) and the robot packages (see :func:`allowed_roots`); use it for
    scenes from elsewhere.
    """
    base_dir = base_dir or Path.cwd()
    if not isinstance(data, dict):
        raise SceneError("scene: expected a TOML document (a table)")
    problems = _Problems()
    problems.run(_check_keys, data, _TOP_KEYS, "scene")
    arms = data.get("arms")
    if not isinstance(arms, list) or not arms:
        problems.items.append("[[arms]]: a scene needs at least one [[arms]] table")
        arms = []
    obstacles_raw = data.get("obstacles", [])
    if not isinstance(obstacles_raw, list):
        problems.items.append("[[obstacles]]: expected an array of tables")
        obstacles_raw = []
    # The size limits before anything is built: such a scene is refused whole.
    if len(arms) > limits.MAX_ARMS:
        raise SceneError(f"[[arms]]: {len(arms)} arms, more than the limit of {limits.MAX_ARMS}")
    if len(obstacles_raw) > limits.MAX_OBSTACLES:
        raise SceneError(f"[[obstacles]]: {len(obstacles_raw)} obstacles, more than the limit of "
                         f"{limits.MAX_OBSTACLES}")
    if len(arms) * len(obstacles_raw) > limits.MAX_ARM_OBSTACLES:
        raise SceneError(f"[[obstacles]]: {len(arms)} arms and {len(obstacles_raw)} obstacles, more "
                         f"than the limit of {limits.MAX_ARM_OBSTACLES} arm-obstacle pairs")
    loaded = [problems.run(_load_arm, t, i, base_dir, untrusted) for i, t in enumerate(arms)]
    obstacles = [problems.run(_load_obstacle, t, k, base_dir, untrusted)
                 for k, t in enumerate(obstacles_raw)]
    settings = problems.run(_load_settings, data)
    problems.raise_if_any()
    roadmap, planner = settings
    world = World([(r, b) for r, b, _, _ in loaded], obstacles)
    problem = Problem(world, [s for _, _, s, _ in loaded], [g for _, _, _, g in loaded])
    scene = Scene(source, problem, roadmap, planner)
    if check:
        check_endpoints(scene, planner.get("resolution", DEFAULT_RESOLUTION))
    return scene


def _geometry_label(world: World, name: str, arm: int | None = None) -> str:
    """A geometry named as the scene file counts: arms and obstacles from 1.

    Inside the world, arm i's geometries carry the prefix ``arm{i}/`` (from 0) and
    unnamed obstacles ``obstacle{k}:{type}``; a message says ``arm 2 forearm_link_0``
    or ``[[obstacles]] #3 (box)`` instead. ``arm``: the arm the message is about,
    whose own geometries need no arm number.
    """
    for k, ob in enumerate(world.obstacles):
        if ob.name == name:
            auto = name == f"obstacle{k}:{ob.kind}"
            return f"[[obstacles]] #{k + 1} ({ob.kind})" if auto else f"[[obstacles]] #{k + 1} {name!r}"
    prefix, _, geom = name.partition("/")
    if prefix.startswith("arm") and prefix[3:].isdigit():
        i = int(prefix[3:])
        return geom if i == arm else f"arm {i + 1} {geom}"
    return name


def endpoint_problems(scene: Scene, resolution: float = DEFAULT_RESOLUTION) -> list[str]:
    """Every start or goal in collision: with itself, an obstacle, or another arm's start/goal.

    Each problem names the arm's table and field; colliding geometries are named
    with arms and obstacles numbered from 1, as their tables are.
    """
    ev = Evaluator(scene.world, resolution=resolution, cache=False)
    p, world = scene.problem, scene.world
    out = []
    for key, qs in (("start", p.starts), ("goal", p.goals)):
        for i, q in enumerate(qs):
            if not ev.config_valid(i, q):
                pairs = ev.collision_report(i, q)
                what = ", ".join(f"{_geometry_label(world, a, i)} / {_geometry_label(world, b, i)}"
                                 for a, b in pairs[:3]) or "collision"
                out.append(f"{_where('arms', i, key)}: configuration is in collision ({what})")
        for i, k in combinations(range(p.num_arms), 2):
            if not ev.arms_apart(i, qs[i], qs[i], k, qs[k], qs[k]):
                pairs = ev.pair_report(i, qs[i], k, qs[k])
                what = ", ".join(f"{_geometry_label(world, a)} / {_geometry_label(world, b)}"
                                 for a, b in pairs[:3]) or "contact"
                out.append(f"{_where('arms', k, key)}: arm {k + 1} collides with arm {i + 1} at "
                           f"their {key}s ({what})")
    return out


def check_endpoints(scene: Scene, resolution: float = DEFAULT_RESOLUTION) -> None:
    """Reject a start or goal in collision (self, obstacles, or another arm's start/goal).

    The SceneError lists every such problem, prefixed with the scene's file when it has one.
    """
    problems = endpoint_problems(scene, resolution)
    if problems:
        exc = SceneError.of(problems)
        raise exc.in_file(scene.path) if scene.path is not None else exc


def load_scene(path: str | Path, check: bool = True, untrusted: bool = False) -> Scene:
    """Load and validate a TOML scene file; raises SceneError with one clear message.

    Every message starts with the file's path; ``SceneError.problems`` lists all problems.
    ``untrusted``: confine every file the scene refers to (URDF, SRDF, the
    URDF's meshes, obstacle meshes) to the scene's folder and the robot
    packages (:func:`parse_scene`).
    """
    path = Path(path)
    data = read_toml(path, SceneError, "scene file")
    try:
        scene = parse_scene(data, base_dir=path.parent, source=path, check=False,
                            untrusted=untrusted)
    except SceneError as exc:
        raise exc.in_file(path) from None
    if check:
        check_endpoints(scene, scene.planner.get("resolution", DEFAULT_RESOLUTION))
    return scene
