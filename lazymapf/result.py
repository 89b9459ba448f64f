"""Result types shared by every planner: single-arm searches, CBS/CBLS and baselines."""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .trajectory import Trajectory


class Status(enum.StrEnum):
    SOLVED = "solved"
    TIMEOUT = "timeout"
    NO_SOLUTION = "no_solution"

    def __str__(self) -> str:
        return self.value


@dataclass
class Stats:
    """Work counters. ``edge_evaluations`` counts real motion checks, never cache hits.

    ``pair_checks`` counts exact arm-arm checks; ``pair_filtered`` the arm-arm
    questions the evaluator's sound pre-filter answered "apart" without one
    (:mod:`lazymapf.pairfilter`); ``pair_cache_hits`` those answered from the cache.
    With deferred certification (:meth:`lazymapf.evaluator.Evaluator.screening`)
    a motion can be checked twice, sampled while searching and certified in the
    answer: both count in ``edge_evaluations`` (``pair_checks``), the second
    also in ``certifications`` (``pair_certifications``).
    """

    edge_evaluations: int = 0
    cache_hits: int = 0
    vertex_expansions: int = 0
    queue_operations: int = 0
    ct_nodes: int = 0
    config_checks: int = 0
    pair_checks: int = 0
    pair_cache_hits: int = 0
    pair_filtered: int = 0
    certifications: int = 0
    pair_certifications: int = 0
    time_s: float = 0.0

    def add(self, other: Stats) -> None:
        # By field name, not asdict: a search adds its counters several times per query,
        # and asdict's deep copy cost more than the additions.
        for k in _STATS_FIELDS:
            setattr(self, k, getattr(self, k) + getattr(other, k))

    def minus(self, earlier: Stats) -> Stats:
        """The work done since ``earlier`` (a snapshot of the same counters)."""
        return Stats(**{k: getattr(self, k) - getattr(earlier, k) for k in _STATS_FIELDS})

    def as_dict(self) -> dict:
        return asdict(self)


_STATS_FIELDS = tuple(f.name for f in fields(Stats))


@dataclass
class SearchResult:
    """A single-arm search answer on a query graph.

    ``vertices`` are query-graph vertex ids, one per time step (a repeated id is
    a wait); ``configs`` the matching configurations, shape (len(vertices), dof).
    """

    status: Status
    vertices: list[int] = field(default_factory=list)
    configs: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    cost: float = float("inf")
    stats: Stats = field(default_factory=Stats)

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED


@dataclass
class Plan:
    """A multi-arm answer, in the plan semantics every planner keeps (docs/concepts.rst).

    ``paths[i]`` has shape (K, dof_i) and every arm has the same K: waypoint k
    is the arm's configuration at time step k.

    After post-processing (:mod:`lazymapf.postprocess`) a solved plan also
    carries ``raw_cost`` (the cost of the planner's own path), ``shortcut``
    (what shortcutting did and took; None when it was off) and
    ``trajectory`` (the timed composite path); ``time_s`` and ``stats``
    stay the planner's.
    """

    status: Status
    planner: str
    eps: float
    paths: list[np.ndarray]
    cost: float
    time_s: float
    stats: Stats = field(default_factory=Stats)
    extra: dict = field(default_factory=dict)
    # How motions were checked: the evaluator's resolution and certified mode.
    resolution: float | None = None
    certified: bool | None = None
    raw_cost: float | None = None
    shortcut: dict | None = None
    trajectory: Trajectory | None = None

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED

    def to_json(self, robot_names: list[str]) -> dict:
        out = {
            "status": str(self.status),
            "planner": self.planner,
            "eps": float(self.eps),
            "time_s": float(self.time_s),
            "cost": float(self.cost) if np.isfinite(self.cost) else None,
            # An unsolved plan still names every arm, with an empty path.
            "arms": [
                {"robot": name, "path": np.asarray(p, dtype=float).tolist() if p is not None else []}
                for name, p in zip(robot_names, list(self.paths) + [None] * len(robot_names))
            ],
            "stats": self.stats.as_dict(),
        }
        if self.resolution is not None:
            out["stats"]["resolution"] = float(self.resolution)
        if self.certified is not None:
            out["stats"]["certified"] = bool(self.certified)
        if self.raw_cost is not None:
            out["stats"]["raw_cost"] = float(self.raw_cost)
        if self.shortcut is not None:
            out["stats"].update(self.shortcut)
        if self.trajectory is not None:
            out["trajectory"] = self.trajectory.to_json()
        out.update(self.extra)
        return out
