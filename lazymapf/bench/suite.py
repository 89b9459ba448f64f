"""Benchmark suite files (TOML): what to run, on which scenes, with which parameters.

```toml
[suite]
name = "table1"
planners = ["astar", "lazysp", "leastar", "rrtconnect"]
n = [1000, 5000]          # roadmap sizes
eps = [1.0, 2.0]          # heuristic inflations
seeds = [0, 1, 2]         # for randomized planners; deterministic ones run once
time_limit = 15.0
resolution = 0.05
certified = [false, true] # motion checks: sampled (false) and/or certified (a sweep axis; default true)
heuristic = "l1"          # roadmap planners' heuristic: roadmap (default) or l1 (the paper's)
recheck = true            # re-check solved plans densely (lazymapf.validate)

[[scenes]]                # scene files, relative to the suite file
glob = "../scenes/*.toml"
planners = ["cbls"]       # optional per-entry planners / n / eps / seeds (default: [suite]'s)

[[scenes]]                # or generated scenes, deterministic per seed
generate = "tabletop"     # tabletop | workcell | shelf
robot = "iiwa14"
boxes = 8
queries = 50
seed = 1

[quick]                   # overrides for --quick; "scenes" replaces the list
n = [1000]
```
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..files import read_toml
from ..planners import planner_names
from ..roadmap.graph import HEURISTICS
from ..scenegen import KINDS
from ..settings import PlannerSettings, SearchSettings

GENERATORS = KINDS
_SUITE_KEYS = {"name", "planners", "n", "eps", "seeds", "time_limit", "resolution", "certified",
               "recheck", "heuristic"}
# Sweep lists a [[scenes]] entry may override for its own scenes.
_ENTRY_KEYS = {"planners", "n", "eps", "seeds"}
_GEN_KEYS = {"generate", "name", "robot", "boxes", "arms", "queries", "seed", "spacing"}
# The planners' own defaults (lazymapf.settings), so a suite that says nothing
# runs what `lazymapf plan` runs.
_DEFAULTS: dict[str, Any] = {"n": [SearchSettings().n], "eps": [SearchSettings().eps],
                             "seeds": [PlannerSettings().seed],
                             "time_limit": PlannerSettings().time_limit,
                             "resolution": PlannerSettings().resolution,
                             "certified": [PlannerSettings().certified], "recheck": False,
                             "heuristic": SearchSettings().heuristic}


class SuiteError(ValueError):
    """A suite file was rejected; the message names the file, table and field."""


@dataclass(frozen=True)
class SceneSpec:
    """One ``[[scenes]]`` entry: a glob of scene files or a generator with its parameters."""

    glob: str | None = None
    generate: str | None = None
    name: str = ""
    robot: str = "panda"
    boxes: int = 4
    arms: int = 1
    queries: int = 10
    seed: int = 0
    spacing: float = 0.7
    # Per-entry overrides of the suite's sweep lists (None: the suite's).
    planners: tuple[str, ...] | None = None
    n: tuple[int, ...] | None = None
    eps: tuple[float, ...] | None = None
    seeds: tuple[int, ...] | None = None

    @property
    def id(self) -> str:
        """A stable scene-group name; CSV rows name ``<id>_qNN`` scenes."""
        if self.name:
            return self.name
        if self.generate == "tabletop":
            return f"tabletop-{self.robot}-b{self.boxes}-s{self.seed}"
        boxes = f"-b{self.boxes}" if self.generate == "workcell" else ""  # a shelf has no boxes
        return f"{self.generate}-{self.arms}x{self.robot}{boxes}-s{self.seed}"


@dataclass
class Suite:
    """A validated suite; ``base_dir`` resolves scene globs."""

    name: str
    planners: list[str]
    n: list[int]
    eps: list[float]
    seeds: list[int]
    time_limit: float
    resolution: float
    scenes: list[SceneSpec]
    base_dir: Path = field(default_factory=Path.cwd)
    certified: list[bool] = field(default_factory=lambda: list(_DEFAULTS["certified"]))
    recheck: bool = False
    heuristic: str = _DEFAULTS["heuristic"]


def _int_list(v: Any, where: str, minimum: int) -> list[int]:
    if not isinstance(v, list) or not v or not all(
            isinstance(x, int) and not isinstance(x, bool) and x >= minimum for x in v):
        raise SuiteError(f"{where}: expected a non-empty list of integers >= {minimum}, got {v!r}")
    return list(dict.fromkeys(v))


def _positive(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
        raise SuiteError(f"{where}: expected a positive number, got {v!r}")
    return float(v)


def _planner_list(v: Any, where: str) -> list[str]:
    known = planner_names()
    if not isinstance(v, list) or not v:
        raise SuiteError(f"{where}: expected a non-empty list of planner names")
    for p in v:
        if p not in known:
            raise SuiteError(f"{where}: unknown planner {p!r}; known: {', '.join(known)}")
    return list(dict.fromkeys(v))


def _eps_list(v: Any, where: str) -> list[float]:
    if not isinstance(v, list) or not v or not all(
            isinstance(e, (int, float)) and not isinstance(e, bool) and math.isfinite(e) and e >= 1
            for e in v):
        raise SuiteError(f"{where}: expected a non-empty list of finite numbers >= 1, got {v!r}")
    return list(dict.fromkeys(map(float, v)))


def _bool_list(v: Any, where: str) -> list[bool]:
    if not isinstance(v, list) or not v or not all(isinstance(x, bool) for x in v):
        raise SuiteError(f"{where}: expected a non-empty list of booleans, e.g. [false, true], "
                         f"got {v!r}")
    return list(dict.fromkeys(v))


def _entry_overrides(entry: dict, where: str) -> dict[str, Any]:
    kw: dict[str, Any] = {}
    if "planners" in entry:
        kw["planners"] = tuple(_planner_list(entry["planners"], f"{where} .planners"))
    if "n" in entry:
        kw["n"] = tuple(_int_list(entry["n"], f"{where} .n", 2))
    if "eps" in entry:
        kw["eps"] = tuple(_eps_list(entry["eps"], f"{where} .eps"))
    if "seeds" in entry:
        kw["seeds"] = tuple(_int_list(entry["seeds"], f"{where} .seeds", 0))
    return kw


def _scene_spec(entry: Any, k: int) -> SceneSpec:
    where = f"[[scenes]] #{k + 1}"
    if not isinstance(entry, dict):
        raise SuiteError(f"{where}: expected a table")
    if ("glob" in entry) == ("generate" in entry):
        raise SuiteError(f"{where}: give exactly one of glob = \"dir/*.toml\" or "
                         f"generate = \"{'|'.join(GENERATORS)}\"")
    overrides = _entry_overrides(entry, where)
    if "glob" in entry:
        extra = sorted(set(entry) - {"glob"} - _ENTRY_KEYS)
        if extra:
            raise SuiteError(f"{where}: a glob entry takes no other field than "
                             f"{', '.join(sorted(_ENTRY_KEYS))} (got {', '.join(extra)})")
        if not isinstance(entry["glob"], str):
            raise SuiteError(f"{where} .glob: expected a string")
        return SceneSpec(glob=entry["glob"], **overrides)
    unknown = sorted(set(entry) - _GEN_KEYS - _ENTRY_KEYS)
    if unknown:
        raise SuiteError(f"{where}: unknown field(s) {', '.join(unknown)}; "
                         f"allowed: {', '.join(sorted(_GEN_KEYS | _ENTRY_KEYS))}")
    gen = entry["generate"]
    if gen not in GENERATORS:
        raise SuiteError(f"{where} .generate: unknown generator {gen!r}; "
                         f"expected one of {', '.join(GENERATORS)}")
    kw: dict[str, Any] = {"generate": gen, **overrides}
    for key, lo in (("boxes", 0), ("arms", 1), ("queries", 1), ("seed", 0)):
        if key in entry:
            v = entry[key]
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise SuiteError(f"{where} .{key}: expected an integer >= {lo}, got {v!r}")
            kw[key] = v
    for key in ("robot", "name"):
        if key in entry:
            if not isinstance(entry[key], str) or not entry[key]:
                raise SuiteError(f"{where} .{key}: expected a non-empty string")
            kw[key] = entry[key]
    if "spacing" in entry:
        kw["spacing"] = _positive(entry["spacing"], f"{where} .spacing")
    if gen == "tabletop" and kw.get("arms", 1) != 1:
        raise SuiteError(f"{where} .arms: tabletop scenes have one arm")
    if gen != "tabletop" and kw.get("arms", 1) < 2:
        raise SuiteError(f"{where} .arms: {gen} scenes need arms >= 2")
    return SceneSpec(**kw)


def parse_suite(data: dict, base_dir: Path, quick: bool = False) -> Suite:
    """Validate a parsed suite document (``quick``: apply its ``[quick]`` overrides)."""
    unknown = sorted(set(data) - {"suite", "scenes", "quick"})
    if unknown:
        raise SuiteError(f"unknown table(s) {', '.join(unknown)}; expected [suite], [[scenes]], "
                         f"[quick]")
    table = data.get("suite")
    if not isinstance(table, dict):
        raise SuiteError("[suite]: missing (a suite needs name and planners)")
    quick_table = data.get("quick", {})
    if not isinstance(quick_table, dict):
        raise SuiteError("[quick]: expected a table")
    for name, t, allowed in (("[suite]", table, _SUITE_KEYS),
                             ("[quick]", quick_table, _SUITE_KEYS | {"scenes"})):
        bad = sorted(set(t) - allowed)
        if bad:
            raise SuiteError(f"{name}: unknown field(s) {', '.join(bad)}; "
                             f"allowed: {', '.join(sorted(allowed))}")
    cfg = {**_DEFAULTS, **table}
    scenes_raw = data.get("scenes", [])
    if quick:
        cfg.update({k: v for k, v in quick_table.items() if k != "scenes"})
        scenes_raw = quick_table.get("scenes", scenes_raw)
    where = "[quick]" if quick else "[suite]"
    name = cfg.get("name")
    if not isinstance(name, str) or not name:
        raise SuiteError(f"{where} .name: expected a non-empty string")
    planners = _planner_list(cfg.get("planners"), f"{where} .planners")
    eps = _eps_list(cfg["eps"], f"{where} .eps")
    certified = _bool_list(cfg["certified"], f"{where} .certified")
    if not isinstance(cfg["recheck"], bool):
        raise SuiteError(f"{where} .recheck: expected true or false, got {cfg['recheck']!r}")
    if cfg["heuristic"] not in HEURISTICS:
        raise SuiteError(f"{where} .heuristic: expected one of {', '.join(HEURISTICS)}, "
                         f"got {cfg['heuristic']!r}")
    if not isinstance(scenes_raw, list) or not scenes_raw:
        raise SuiteError("[[scenes]]: a suite needs at least one [[scenes]] entry")
    return Suite(name=name, planners=planners,
                 n=_int_list(cfg["n"], f"{where} .n", 2), eps=eps,
                 seeds=_int_list(cfg["seeds"], f"{where} .seeds", 0),
                 time_limit=_positive(cfg["time_limit"], f"{where} .time_limit"),
                 resolution=_positive(cfg["resolution"], f"{where} .resolution"),
                 scenes=[_scene_spec(e, k) for k, e in enumerate(scenes_raw)], base_dir=base_dir,
                 certified=certified, recheck=cfg["recheck"], heuristic=cfg["heuristic"])


def load_suite(path: str | Path, quick: bool = False) -> Suite:
    """Load and validate a suite file; raises SuiteError with one clear message."""
    path = Path(path)
    data = read_toml(path, SuiteError, "suite file")
    try:
        return parse_suite(data, path.parent.resolve(), quick)
    except SuiteError as exc:
        raise SuiteError(f"{path}: {exc}") from None
