"""Typed planner settings: what every planner is told, and what only some are.

Each planner declares its settings class (``Planner.settings_type``). The
classes are frozen dataclasses whose fields carry their documentation and
their check; a value that breaks a check raises :class:`SettingsError`
naming the field. :func:`resolve_settings` is the one place that merges a
scene's ``[planner]`` table with explicit overrides (command-line flags or
keyword arguments of :func:`lazymapf.plan`) and rejects an override the
chosen planner does not take.

Hierarchy::

    PlannerSettings           time_limit, seed, resolution, certified, shortcut,
                              shortcut_share, shortcut_search_ratio, velocity_scale,
                              acceleration_scale (every planner)
    +-- SearchSettings        + eps, heuristic, n, fallback, fallback_after, deferred_certification,
    |                           screen_factor
    |                           (roadmap searches: leastar, astar, lazysp)
    |   +-- CBSSettings       + focal_w, wait_cost, max_ct_nodes,  (cbs, cbls)
    |                           high_level, prioritized, prioritized_ct_nodes, prioritized_after,
    |                           prioritized_from_arms, prioritized_searches, composite_after
    +-- RRTConnectSettings    + simplify, range   (baselines.rrtconnect)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from . import limits
from .completion import DEFAULT_SUSPECT_AFTER, FALLBACKS, fallback_method
from .evaluator import DEFAULT_RESOLUTION
from .roadmap.graph import DEFAULT_HEURISTIC, HEURISTICS
from .roadmap.params import DEFAULT_N

DEFAULT_TIME_LIMIT = 15.0
# Shortcutting's bound is at least this long (lazymapf.postprocess.shortcut_budget): the
# cuts of a plan found in a few milliseconds are kept only once the plan they leave is
# certified, which takes tens of milliseconds near obstacles (benchmarks/README.md,
# issue 18, session 9).
SHORTCUT_FLOOR_S = 0.25
DEFAULT_WAIT_COST = 1.0
HIGH_LEVELS = ("plain", "incremental", "bypass")
# Settings a scene's [roadmap] table supplies when its [planner] table does not.
ROADMAP_KEYS = ("n", "seed")


class SettingsError(ValueError):
    """A setting with a wrong value, or one the chosen planner does not take."""


# ------------------------------------------------------------------ field checks
# A check returns the value, converted to the field's type, or raises
# ValueError with the end of a sentence ("must be ..., got ...").

def _real(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"must be finite, got {value!r}")
    return float(value)


def positive(value: Any) -> float:
    v = _real(value)
    if not v > 0:
        raise ValueError(f"must be positive, got {value!r}")
    return v


def at_least(lo: float) -> Callable[[Any], float]:
    def check(value: Any) -> float:
        v = _real(value)
        if not v >= lo:
            raise ValueError(f"must be a finite number >= {lo:g}, got {value!r}")
        return v
    return check


def within(lo: float, hi: float, open_lo: bool = False) -> Callable[[Any], float]:
    """A finite number in [lo, hi] (``open_lo``: (lo, hi]); the bounds are :mod:`lazymapf.limits`."""
    def check(value: Any) -> float:
        v = _real(value)
        if open_lo and lo == 0 and not v > 0:
            raise ValueError(f"must be positive, got {value!r}")
        if not (v > lo if open_lo else v >= lo):
            raise ValueError(f"must be a finite number {'>' if open_lo else '>='} {lo:g}, "
                             f"got {value!r}")
        if not v <= hi:
            raise ValueError(f"must be a finite number <= {hi:g}, got {value!r}")
        return v
    return check


def integer(lo: int | None = None, hi: int | None = None) -> Callable[[Any], int]:
    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"must be an integer, got {value!r}")
        if lo is not None and value < lo:
            raise ValueError(f"must be an integer >= {lo}, got {value!r}")
        if hi is not None and value > hi:
            raise ValueError(f"must be an integer <= {hi}, got {value!r}")
        return int(value)
    return check


def boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"must be true or false, got {value!r}")
    return value


def one_of(choices: tuple[str, ...]) -> Callable[[Any], str]:
    def check(value: Any) -> str:
        if value not in choices:
            raise ValueError(f"must be one of {', '.join(choices)}, got {value!r}")
        return value
    return check


def fraction(value: Any) -> float:
    """A number in (0, 1]."""
    v = _real(value)
    if not 0 < v <= 1:
        raise ValueError(f"must be a number in (0, 1], got {value!r}")
    return v


def optional(check: Callable[[Any], Any]) -> Callable[[Any], Any]:
    return lambda value: None if value is None else check(value)


def setting(default: Any, check: Callable[[Any], Any], doc: str,
            choices: tuple[str, ...] | None = None) -> Any:
    """A settings field: its default, its check, one line of documentation and, for a
    choice among names, the names (the command line offers them)."""
    return field(default=default, metadata={"check": check, "doc": doc, "choices": choices})


# ------------------------------------------------------------------ the settings

@dataclass(frozen=True)
class PlannerSettings:
    """Settings every planner takes.

    ``time_limit``: seconds of planning time (roadmap loading excluded);
    ``seed``: the random seed (roadmap planners: the roadmap's sampling seed;
    sampling planners: their sampler's); ``resolution``: max-norm step (rad)
    of the swept motion check; ``certified``: prove every motion free between
    samples (conservative advancement) instead of checking samples only.

    What happens to a solved plan (:mod:`lazymapf.postprocess`):
    ``shortcut``: shorten it by coordinated shortcutting (False: the
    planner's raw path); ``shortcut_share``: the share of ``time_limit``
    shortcutting may take after planning; ``shortcut_search_ratio``: and no more
    than this many times the planning time, or
    :data:`SHORTCUT_FLOOR_S` where that is longer (a large
    value leaves only the share);
    ``velocity_scale`` and
    ``acceleration_scale``: factors in (0, 1] on the joint limits its
    trajectory is timed under.
    """

    time_limit: float = setting(DEFAULT_TIME_LIMIT, within(0, limits.MAX_TIME, open_lo=True),
                                "seconds of planning time")
    seed: int = setting(0, integer(0, limits.MAX_SEED),
                        "random seed (roadmap sampling, or the sampling planner's)")
    resolution: float = setting(DEFAULT_RESOLUTION,
                                within(limits.MIN_RESOLUTION, limits.MAX_RESOLUTION),
                                "max-norm step (rad) of the swept motion check")
    certified: bool = setting(True, boolean,
                              "certified motion checks: no contact anywhere on a motion, not "
                              "only at its samples (no-: samples only, as the paper; faster)")
    shortcut: bool = setting(True, boolean, "shorten solved plans by coordinated shortcutting "
                                            "(no-: the planner's raw path, as the paper)")
    shortcut_share: float = setting(0.25, fraction,
                                    "share of time_limit that shortcutting may take, in (0, 1]")
    shortcut_search_ratio: float = setting(
        2.0, within(0, 1000, open_lo=True),
        "shortcutting may take at most this many times the planning time "
        f"(at least {SHORTCUT_FLOOR_S:g} s)")
    velocity_scale: float = setting(1.0, fraction, "factor in (0, 1] on the joint velocity limits")
    acceleration_scale: float = setting(1.0, fraction,
                                        "factor in (0, 1] on the joint acceleration limits")

    def __post_init__(self) -> None:
        for f in fields(self):
            check = f.metadata.get("check")
            if check is None:
                continue
            try:
                value = check(getattr(self, f.name))
            except ValueError as exc:
                raise SettingsError(f"{f.name} {exc}") from None
            object.__setattr__(self, f.name, value)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The setting names this class takes."""
        return tuple(f.name for f in fields(cls))

    def replace(self, **changes: Any) -> PlannerSettings:
        """A copy with some settings changed (checked like the original)."""
        unknown = sorted(set(changes) - set(self.names()))
        if unknown:
            raise SettingsError(f"{', '.join(unknown)}: not a setting of "
                                f"{type(self).__name__} (it has {', '.join(self.names())})")
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class SearchSettings(PlannerSettings):
    """Roadmap searches (A*, LazySP, LEA*): heuristic inflation and roadmap size.

    ``eps``: the heuristic is ``eps`` times a lower bound on the way to the goal
    (1: optimal on the graph); ``heuristic``: that bound, ``roadmap`` (the
    shortest path to the goal on the query graph with every edge taken as free,
    never below the L1 distance: :meth:`lazymapf.roadmap.graph.QueryGraph.heuristic`)
    or ``l1`` (the L1 distance, as in the paper); ``n``: roadmap vertices per robot (the facade loads
    or builds that roadmap; a planner given its roadmaps directly ignores it);
    ``fallback``: the completion fallback of :mod:`lazymapf.completion`;
    ``fallback_after``: vertices an arm's first search may expand before that
    fallback runs (None: only once the search has exhausted the graph). A
    count of work, not a time, so the answer does not depend on the machine's load.
    ``deferred_certification`` (with ``certified``): search on the sampled
    check and certify only the answer's motions and arm pairs, searching again
    when one fails (:mod:`lazymapf.problem`); the answer is certified and, at
    eps = 1, as cheap as the eagerly certified search's. ``screen_factor``: the
    screen samples every motion at most ``screen_factor * resolution`` apart
    (None: :func:`lazymapf.problem.screen_factor`'s choice by arm count). A
    sampled collision is a collision at any spacing, so a coarse screen is as
    sound and, at eps = 1, as optimal; it checks fewer samples per motion and lets a
    few more colliding motions through to fail their certificate.
    """

    eps: float = setting(1.0, within(1, limits.MAX_EPS),
                         "heuristic inflation (>= 1; 1 is optimal on the roadmap)")
    heuristic: str = setting(DEFAULT_HEURISTIC, one_of(HEURISTICS),
                             "the searches' lower bound on the way to the goal: roadmap (the "
                             "shortest path on the roadmap with every edge free, at least the "
                             "L1 distance) or l1 (the L1 distance, the paper's)",
                             choices=HEURISTICS)
    n: int = setting(DEFAULT_N, integer(1, limits.MAX_VERTICES), "roadmap vertices per robot")
    fallback: str = setting("rrtconnect", fallback_method,
                            "how an arm's query graph grows when its roadmap does not connect "
                            "start and goal: rrtconnect, densify or off (true / false: "
                            "rrtconnect / off)", choices=FALLBACKS)
    fallback_after: int | None = setting(DEFAULT_SUSPECT_AFTER,
                                         optional(integer(1, limits.MAX_VERTICES)),
                                         "vertices an arm's first search may expand before the "
                                         "fallback runs")
    deferred_certification: bool = setting(True, boolean,
                                           "with certified checks: search on sampled checks and "
                                           "certify only the answer (false: certify every motion "
                                           "the search checks)")
    screen_factor: float | None = setting(None, optional(within(1, limits.MAX_SCREEN_FACTOR)),
                                          "with deferred certification: the sampled screen's "
                                          "step, in multiples of resolution (1: the plain "
                                          "check's samples; default: 4 up to 3 arms, else 1)")


@dataclass(frozen=True)
class CBSSettings(SearchSettings):
    """CBS and CBLS: the high level's switches.

    ``focal_w``: ECBS-style focal bound (None: plain best-first); ``wait_cost``:
    search cost per step an arm waits before its goal (the reported cost keeps
    waits free); ``max_ct_nodes``: give up (timeout) after this many
    constraint-tree nodes (None: no limit), or hand over to prioritized planning.
    ``high_level``, ``prioritized``, ``prioritized_ct_nodes``, ``prioritized_after``,
    ``prioritized_from_arms`` and ``prioritized_searches``:
    how the constraint tree is searched and when and how prioritized planning is tried
    (see :mod:`lazymapf.multi.cbs`). ``composite_after``: when RRT-Connect in
    the composite space of all arms gets its turn (with ``fallback`` on; 1:
    never). With ``prioritized=False`` and ``composite_after=1`` every answer
    at eps = 1 is optimal.
    """

    focal_w: float | None = setting(None, optional(within(1, limits.MAX_EPS)),
                                    "ECBS focal bound (>= 1)")
    wait_cost: float = setting(DEFAULT_WAIT_COST, within(0, limits.MAX_COST_WEIGHT),
                               "search cost per step waited (>= 0)")
    max_ct_nodes: int | None = setting(None, optional(integer(1, limits.MAX_CT_NODES)),
                                       "limit on constraint-tree nodes")
    high_level: str = setting("incremental", one_of(HIGH_LEVELS),
                              "constraint-tree search: plain (the paper's), incremental, bypass",
                              choices=HIGH_LEVELS)
    prioritized: bool = setting(True, boolean,
                                "prioritized planning when the constraint tree grows past a bound")
    prioritized_ct_nodes: int = setting(50, integer(1, limits.MAX_CT_NODES),
                                        "CT nodes after which prioritized planning is tried")
    prioritized_after: float = setting(0.2, fraction, "share of the time limit after which "
                                                      "prioritized planning is tried")
    prioritized_from_arms: int = setting(
        6, integer(0, limits.MAX_ARMS),
        "arm count from which prioritized planning is tried as soon as the root node has a "
        "conflict (0: never, only the other bounds)")
    prioritized_searches: int = setting(
        20, integer(0, limits.MAX_CT_NODES),
        "searches of one arm in one priority order before that order is given up at first "
        "(doubling each time it is; 0: no bound)")
    composite_after: float = setting(
        0.2, fraction,
        "share of the time limit after which RRT-Connect in the composite space of all arms "
        "gets a turn, with the fallback on (1: never)")


# ------------------------------------------------------------------ building them

def resolve_settings(settings_type: type[PlannerSettings], planner: str,
                     scene: Mapping[str, Any] | None = None,
                     overrides: Mapping[str, Any] | None = None, *,
                     fallbacks: Mapping[str, Any] | None = None,
                     label: Callable[[str], str] = str, scene_applies: bool = True) -> PlannerSettings:
    """``settings_type`` from explicit overrides, a scene's ``[planner]`` table and fallbacks.

    Overrides win (``None`` means "not given"), then the scene table, then
    ``fallbacks`` (values from elsewhere in the scene, e.g. its ``[roadmap]``
    n and seed, used only where the settings type has the field), then the
    defaults. An override the planner does not take is an error. A key of the
    scene table the planner does not take is an error when the scene names
    this planner (``scene_applies``), and ignored when another planner was
    chosen over the scene's. ``label`` names a field in messages (``--eps``
    on the command line).
    """
    known = settings_type.names()
    overrides = {k: v for k, v in (overrides or {}).items() if v is not None}
    unknown = sorted(set(overrides) - set(known))
    if unknown:
        raise SettingsError(f"{', '.join(label(k) for k in unknown)} "
                            f"{'does' if len(unknown) == 1 else 'do'} not apply to planner "
                            f"{planner!r} (it takes {', '.join(label(k) for k in known)})")
    values: dict[str, Any] = {k: v for k, v in (fallbacks or {}).items() if k in known}
    origin = {k: f"[roadmap] .{k}" for k in values}
    for key, value in (scene or {}).items():
        if key in known:
            values[key] = value
            origin[key] = f"[planner] .{key}"
        elif scene_applies:
            raise SettingsError(f"[planner] .{key} does not apply to planner {planner!r}")
    values.update(overrides)
    for key in overrides:
        origin.pop(key, None)
    try:
        return settings_type(**values)
    except SettingsError as exc:
        name, _, rest = str(exc).partition(" ")
        raise SettingsError(f"{origin.get(name, label(name))} {rest}") from None
