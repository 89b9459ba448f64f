"""Conflict-based search over per-arm roadmaps (paper Algorithm 3).

Generic over the low-level search: with space-time A* it is CBS, with
space-time LEA* it is CBLS. Every low-level search of one query shares the
evaluator, so its motion cache makes an edge checked in one constraint-tree
node free in every other; arm-arm results are cached the same way.

Waits cost nothing, so the paper's split loops forever when an arm B runs
into an arm A that already sits at its goal: B waits one more step at the
same cost, meets A again, and so on. Such *target conflicts* are split as in
CBSH2-RTC (Li et al. 2021): either A arrives for good only after t (a goal
wait constraint), or A is at its goal by t and B may never take that motion
from t on (an open-ended constraint for B, an arrival deadline for A). Both
children together keep every solution, so the search stays optimal.

Free waits also let one conflict be postponed step after step at no cost,
so that a constraint tree can grow without bound at one cost when only a
detour resolves a conflict. Inside the search each step an arm waits before
its goal therefore costs ``wait_cost`` (default 1.0, in L1 radians; 0 gives
the paper's objective). The plan's reported cost keeps the rule of the plan
semantics (docs/concepts.rst): waits are free.

Beyond the paper, ``focal_w`` switches on ECBS-style focal selection at the
high level: among open nodes whose cost is within ``focal_w`` times the best,
expand the one with the fewest conflicts. The cost stays within ``focal_w``
of the best the low level can find.

Many arms (settings of :class:`~lazymapf.settings.CBSSettings`):

``high_level``
    ``"incremental"`` (default): a node's first conflict is found by the
    paper's scan (time forwards, pairs in index order, stop at the first
    collision), but a child inherits what its parent learnt about every pair
    of arms that kept their paths, and the pair checks are memoised on integer
    vertex ids (:class:`~.conflicts.PairMemo`) instead of configuration bytes.
    Same tree, same answer as ``"plain"`` (the paper's), fewer lookups.
    ``"bypass"``: every conflict of every node is kept
    (:class:`~.conflicts.ConflictTable`, also giving focal search its counts
    for free) and a child as cheap as its parent with fewer conflicts lends
    the parent its paths instead of branching (ICBS bypass, Boyarski et al.
    2015). Both keep the optimum at eps = 1; bypass checks every step of every
    pair, which costs more pair checks than it saves on the shipped cells.
``prioritized``, ``prioritized_ct_nodes``, ``prioritized_after``, ``prioritized_from_arms``, ``prioritized_searches``
    Defaults: on, 50, 0.2, 6 and 20. Once the tree has expanded ``prioritized_ct_nodes`` nodes (with
    ``prioritized_from_arms`` arms or more, 0 = off: once the root has a conflict) or
    used ``prioritized_after`` of the time limit without an answer, prioritized
    planning (:mod:`.prioritized`, each arm searched at most
    ``prioritized_searches`` times per order at first, 0 = no bound) gets half of the
    remaining time (``FALLBACK_SHARE``; with fewer than ``prioritized_from_arms`` arms a
    quarter, ``FEW_ARMS_FALLBACK_SHARE``, so that the composite turn after it has time of
    its own); if it finds no answer, CBS goes on where it was. On the
    6-10 arm cells prioritized planning from the root answered most problems
    sooner than the tree did (benchmarks/README.md, issue 17). When
    ``max_ct_nodes`` cuts the tree off, the fallback gets all the time left.
    A fallback answer is conflict-free but not optimal; the plan says which
    method produced it (``extra["method"]``: the planner's name or
    ``"prioritized"``) and why the fallback ran (``extra["prioritized_trigger"]``).
    With ``prioritized=False`` (and ``composite_after = 1``) every answer at
    eps = 1 is optimal.
The staged turn
    With the completion fallback on, when the prioritized turn finds no order,
    the (up to) two arms its orders stopped on most (its ``failed_arms``) get
    half of the time left (``STAGED_SHARE``) to move alone: by RRT-Connect in
    their composite space with the other arms resting at their starts, then
    the others by CBS (this planner, without the staged and composite turns)
    with those two resting at their goals; or the other way round, the others
    first with the two resting at their starts (:meth:`ConflictBasedSearch._staged`).
    Both orders' searches for the two get ``STAGED_PROBE`` composite checks
    first, as one of them is often much the easier. Two arms that block each
    other in every priority order can often pass each other while the rest
    keep still. On the held-out scenes it answered four 3-10 arm problems that
    no other turn answered within 15 s, and the four that only the composite
    turn answered (benchmarks/README.md, issue 15, session 10). Its answer is ``extra["method"] = "staged"``, with the ``staged``
    record (the arms, the order that answered, each order's stages).
``composite_after``
    Default 0.2. With the completion fallback on, once that share of the time
    limit has passed without an answer (and after the prioritized and staged turns),
    RRT-Connect in the composite space of all arms
    (:func:`lazymapf.completion.composite_rrtconnect`, certified checks) gets
    ``COMPOSITE_SHARE`` (3/4) of the time left, then CBS resumes. Its answer
    is ``extra["method"] = "composite rrtconnect"``. Not with moving obstacles
    (``external_conflicts``), which it does not see.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..completion import Completion, RootOutcome, completion_extra, composite_rrtconnect, solve_root
from ..evaluator import Evaluator
from ..metric import path_length
from ..problem import Outcome, Planner, Problem
from ..result import SearchResult, Stats, Status
from ..roadmap.graph import QueryGraph, Roadmap, prepare_heuristic
from ..search.protocol import valid_until
from ..search.spacetime import FOREVER, ConstraintSet
from ..settings import HIGH_LEVELS, CBSSettings
from .conflicts import (
    Conflict,
    ConflictTable,
    FirstConflict,
    OutOfTime,
    PairMemo,
    all_conflicts,
    first_conflict,
    padded,
    padded_configs,
)
from .prioritized import prioritized

LowLevel = Callable[..., SearchResult]
ExternalConflicts = Callable[[int, list, np.ndarray], list]
# Of the time left when the fallback's turn comes, its share (CBS resumes after it):
# with prioritized_from_arms arms or more it is the main method, with fewer it is one
# of two fallbacks, and the composite turn after it needs time of its own.
FALLBACK_SHARE = 0.5
FEW_ARMS_FALLBACK_SHARE = 0.25
# Of the time left when the composite turn comes, its share (CBS resumes after it).
COMPOSITE_SHARE = 0.75
# Of the time left when the staged turn comes, its share; of that, the blockers'
# RRT-Connect search takes at most STAGED_COMPOSITE_SHARE (the others' CBS the rest).
STAGED_SHARE = 0.5
STAGED_COMPOSITE_SHARE = 2 / 3
# The staged turn moves the arms prioritized planning stopped on most: this many.
STAGED_ARMS = 2
# Composite motion checks each order's search for the blockers gets in a first round:
# with the others resting at their starts or at their goals, one of the two is often
# much the easier (a blocker's goal beside where another arm starts).
STAGED_PROBE = 256


@dataclass
class _Context:
    """What the splitting helpers of one query share."""

    raw_solve: Callable[..., SearchResult]
    memo: PairMemo
    deadline: float
    mode: str
    # The low level stops (OutOfTime) at this time: the fallback's turn, or its end.
    until: float | None = None
    # The arms' graphs for prioritized planning's detours (prioritized.Around).
    around: Callable | None = None

    def solve(self, arm: int, cs: ConstraintSet) -> SearchResult:
        return self.raw_solve(arm, cs, until=self.until)

    def interrupted(self) -> bool:
        """Was an OutOfTime the soft ``until``, with time left before the deadline?"""
        return time.perf_counter() < self.deadline

    @property
    def tables(self) -> bool:
        """Full conflict tables per node (bypass needs the counts)."""
        return self.mode == "bypass"




@dataclass
class CTNode:
    constraints: tuple[ConstraintSet, ...]
    results: tuple[SearchResult, ...]
    cost: float
    conflicts: int = 0
    table: ConflictTable | None = None  # high_level "bypass": every conflict
    scan: FirstConflict | None = None  # high_level "incremental": the first, inherited
    # What produced an answer node: {"method": ...} and, for the fallback, why it ran.
    extra: dict = field(default_factory=dict)
    # An answer found off the graphs (the composite turn): each arm's path as it is.
    paths: list[np.ndarray] | None = None

    def configs(self) -> list[np.ndarray]:
        return [r.configs for r in self.results]


class ConflictBasedSearch(Planner):
    """CBS / CBLS planner: one roadmap per arm (arms of one model share it)."""

    settings_type = CBSSettings
    needs_roadmaps = True
    takes_external_conflicts = True

    def __init__(self, name: str, low_level: LowLevel, roadmaps: list[Roadmap],
                 external_conflicts: ExternalConflicts | None = None):
        self.name = name
        self.low_level = low_level
        super().__init__(roadmaps)
        # Optional: conflicts of one arm's path with something outside the CBS
        # problem (moving obstacles): (u, v, t) motions that arm must not take.
        # They are checked before arm-arm conflicts and become constraints of
        # that arm in a single child, as no choice between arms is involved.
        self.external_conflicts = external_conflicts

    def _setup(self, problem: Problem, evaluator: Evaluator, settings: CBSSettings) -> None:
        evaluator.prepare(pairs=True)
        prepare_heuristic(self.roadmaps, settings.heuristic)

    def _solve(self, problem: Problem, evaluator: Evaluator, settings: CBSSettings,
               deadline: float, staged: bool = True) -> Outcome:
        # ``staged``: whether the staged turn may run (not in the staged turn's own CBS).
        stats = Stats()
        focal_w = settings.focal_w
        wait_cost = settings.wait_cost
        graphs = [QueryGraph(rm, [s, g], heuristic=settings.heuristic) for rm, s, g in
                  zip(self.roadmaps, problem.starts, problem.goals)]
        def around(i: int, v: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            ids, lens = graphs[i].neighbors(v)
            return ids, lens, graphs[i].all_configs[ids]

        # The clock is read before every motion check, the root's searches included.
        valid = [valid_until(deadline, g.edge_validity(evaluator, i)) for i, g in enumerate(graphs)]

        completion = Completion.from_settings(settings)
        roots: dict[int, RootOutcome] = {}

        def resting(i: int) -> list[tuple[int, np.ndarray]]:
            """The other arms at their starts and goals (the fallback's first try avoids them)."""
            return [(k, q) for k in range(problem.num_arms) if k != i
                    for q in (problem.starts[k], problem.goals[k])]

        def solve(i: int, constraints: ConstraintSet, until: float | None = None) -> SearchResult:
            # ``until``: an earlier deadline of the high level's (the prioritized turn).
            if not constraints and i not in roots:
                # The root search of an arm: where the completion fallback may grow its graph.
                out = roots[i] = solve_root(graphs[i], evaluator, i, self.low_level, eps=settings.eps,
                                            deadline=deadline, seed=settings.seed,
                                            completion=completion, resting=resting(i),
                                            constraints=None, wait_cost=wait_cost)
                res = out.result
            else:
                res = self.low_level(graphs[i], valid[i], eps=settings.eps,
                                     constraints=constraints or None,
                                     deadline=deadline if until is None else min(until, deadline),
                                     wait_cost=wait_cost)
            stats.vertex_expansions += res.stats.vertex_expansions
            stats.queue_operations += res.stats.queue_operations
            if res.status is Status.TIMEOUT:
                raise OutOfTime
            return res

        status, best = Status.NO_SOLUTION, None
        turns: dict = {}  # what a prioritized or composite turn that found nothing did
        try:
            status, best = self._search(problem, evaluator, settings, solve, stats, focal_w, deadline,
                                        turns, around, staged)
        except OutOfTime:
            status = Status.TIMEOUT
        extra = completion_extra([roots[i] for i in sorted(roots)])
        if best is None:
            extra.update(turns)
            if "reason" not in extra:
                extra["reason"] = _ct_reason(status, stats, settings)
                names = [arm.robot.name for arm in evaluator.world.arms]
                if turns.get("prioritized"):
                    extra["reason"] += "; " + _prioritized_clause(turns, names)
                if turns.get("staged"):
                    extra["reason"] += "; " + _staged_clause(turns["staged"], names)
            elif status is Status.TIMEOUT:  # in a root search (roots run in arm order)
                solved = sum(out.result.solved for out in roots.values())
                extra["reason"] += f" ({solved} of {problem.num_arms} arms had found a path)"
            return Outcome(status, stats=stats, extra=extra)
        if best.paths is not None:
            paths = best.paths
        else:
            k = max(len(r.vertices) for r in best.results)
            paths = [padded_configs(r.configs, k) for r in best.results]
        # The search objective: L1 plus the wait charge, what the CT minimises.
        extra.update({"objective": float(best.cost), "wait_cost": wait_cost})
        if focal_w:
            extra["focal_w"] = focal_w
        extra.update(best.extra)
        return Outcome(Status.SOLVED, paths, stats, extra)

    def _search(self, problem, evaluator, settings, solve, stats, focal_w, deadline, turns,
                around=None, staged=True):
        """Best-first search of the constraint tree; returns (status, CTNode or None).

        The node's ``extra`` says which method produced it (and why the fallback ran);
        ``turns`` gets the record of a prioritized or composite turn that found nothing.
        """
        opts = settings
        ctx = _Context(solve, PairMemo(evaluator), deadline, opts.high_level, around=around)
        started = time.perf_counter()
        n = problem.num_arms
        empty = ConstraintSet()
        root_results = []
        for i in range(n):
            res = ctx.solve(i, empty)
            if not res.solved:
                return Status.NO_SOLUTION, None
            root_results.append(res)
        root = CTNode(tuple([empty] * n), tuple(root_results), sum(r.cost for r in root_results))
        if ctx.tables:
            root.table = ConflictTable.build(ctx.memo, root_results, deadline)
            root.conflicts = root.table.count
        elif ctx.mode == "incremental":
            root.scan = FirstConflict()
        if focal_w and not ctx.tables:
            root.conflicts = len(all_conflicts(evaluator, root.configs(), deadline))
        tie = itertools.count()
        open_list: list[tuple[float, int, CTNode]] = [(root.cost, next(tie), root)]
        max_nodes = settings.max_ct_nodes
        pending = opts.prioritized  # the fallback's turn is still to come
        # Many arms: prioritized planning right after the root (see the module doc).
        many = 0 < opts.prioritized_from_arms <= n
        ct_bound = 1 if many else opts.prioritized_ct_nodes
        # The composite turn (RRT-Connect for all arms at once) after the prioritized one.
        composite_at = self._composite_at(problem, settings, started)
        ctx.until = started + opts.prioritized_after * settings.time_limit if pending else composite_at
        try:
            while open_list:
                if time.perf_counter() > deadline:
                    raise OutOfTime
                node = self._pop(open_list, focal_w)
                stats.ct_nodes += 1
                try:
                    status, found = self._expand(node, open_list, tie, evaluator, focal_w, ctx,
                                                 max_nodes, stats)
                except OutOfTime:
                    if not ((pending or composite_at is not None) and ctx.interrupted()):
                        raise
                    # The fallback's time came in the middle of this node: it is
                    # expanded again afterwards, so CBS loses nothing.
                    heapq.heappush(open_list, (node.cost, next(tie), node))
                    status, found = None, None
                if status is not None:
                    if status is Status.SOLVED or not opts.prioritized:
                        return status, found
                    # max_ct_nodes cut the tree off: the fallback gets the time left.
                    ctx.until = None
                    found = self._fallback(node, ctx, settings, deadline,
                                           f"max_ct_nodes = {max_nodes} reached", turns)
                    return (Status.SOLVED, found) if found is not None else (Status.TIMEOUT, None)
                now = time.perf_counter()
                if pending and (stats.ct_nodes >= ct_bound or now >= ctx.until):
                    pending = False  # once: afterwards CBS goes on alone
                    trigger = (f"{stats.ct_nodes} CT nodes >= prioritized_ct_nodes = "
                               f"{opts.prioritized_ct_nodes}" if stats.ct_nodes >= opts.prioritized_ct_nodes
                               else f"{n} arms >= prioritized_from_arms = "
                                    f"{opts.prioritized_from_arms}" if stats.ct_nodes >= ct_bound
                               else f"{now - started:.3f} s >= prioritized_after = "
                                    f"{opts.prioritized_after:g} of the time limit")
                    share = FALLBACK_SHARE if many else FEW_ARMS_FALLBACK_SHARE
                    ctx.until = now + share * (deadline - now)
                    found = self._fallback(node, ctx, settings, ctx.until, trigger, turns)
                    if found is None and staged:
                        blockers = self._blockers(problem, settings, turns)
                        if blockers:
                            now = time.perf_counter()
                            found = self._staged(problem, evaluator, settings, blockers,
                                                 now + STAGED_SHARE * (deadline - now), turns, stats)
                    ctx.until = composite_at
                    if found is not None:
                        return Status.SOLVED, found
                now = time.perf_counter()
                if not pending and composite_at is not None and now >= composite_at:
                    composite_at = ctx.until = None  # once: afterwards CBS goes on alone
                    found = self._composite(problem, evaluator, settings,
                                            now + COMPOSITE_SHARE * (deadline - now), now - started,
                                            turns)
                    if found is not None:
                        return Status.SOLVED, found
            return Status.NO_SOLUTION, None
        finally:
            stats.pair_cache_hits += ctx.memo.hits

    def _expand(self, node: CTNode, open_list, tie, evaluator, focal_w, ctx: _Context,
                max_nodes: int | None, stats: Stats) -> tuple[Status | None, CTNode | None]:
        """Expand one node: (SOLVED, node) if it has no conflict, (TIMEOUT, None) if
        the node limit is reached, else (None, None) with its children queued."""
        if self.external_conflicts is not None:
            changes = self._external(node)
            if changes:
                child = self._child(node, changes, ctx)
                if child is not None:
                    self._count(child, evaluator, focal_w, ctx)
                    heapq.heappush(open_list, (child.cost, next(tie), child))
                return None, None
        conflict = self._first(node, evaluator, ctx)
        if conflict is None:
            node.extra = {"method": self.name}
            return Status.SOLVED, node
        if max_nodes is not None and stats.ct_nodes >= max_nodes:
            return Status.TIMEOUT, None
        children = self._split(node, conflict, ctx)
        if ctx.mode == "bypass":
            adopted = self._bypass(node, children)
            if adopted is not None:
                heapq.heappush(open_list, (adopted.cost, next(tie), adopted))
                return None, None
        for child in children:
            self._count(child, evaluator, focal_w, ctx)
            heapq.heappush(open_list, (child.cost, next(tie), child))
        return None, None

    @staticmethod
    def _first(node: CTNode, evaluator, ctx: _Context) -> Conflict | None:
        if node.table is not None:
            return node.table.first()
        if node.scan is not None:
            return node.scan.find(ctx.memo, node.results, ctx.deadline)
        return first_conflict(evaluator, node.configs(), ctx.deadline)

    @staticmethod
    def _count(node: CTNode, evaluator, focal_w, ctx: _Context) -> None:
        """Set ``node.conflicts`` where focal selection needs it (free with tables)."""
        if ctx.tables:
            node.conflicts = node.table.count
        elif focal_w:
            node.conflicts = len(all_conflicts(evaluator, node.configs(), ctx.deadline))

    @staticmethod
    def _bypass(node: CTNode, children: list[CTNode]) -> CTNode | None:
        """ICBS bypass (Boyarski et al. 2015): a child as cheap as ``node`` with
        fewer conflicts lends ``node`` its paths, and ``node`` is expanded again
        instead of branching.

        The child's paths honour the child's constraints, a superset of the
        node's, so the node keeps its constraints and its cost: optimality is kept.
        """
        best = None
        for child in children:
            if child.cost <= node.cost + 1e-9 and child.table.count < node.table.count and (
                    best is None or child.table.count < best.table.count):
                best = child
        if best is None:
            return None
        return CTNode(node.constraints, best.results, node.cost, best.table.count, table=best.table)

    def _fallback(self, node: CTNode, ctx: _Context, settings, budget_end: float,
                  trigger: str, turns: dict) -> CTNode | None:
        """Prioritized planning, until ``budget_end``; None if no order succeeded in time
        (and its record in ``turns``).

        The first order puts first the arms that CBS constrained most in ``node``
        (the most contested ones), then the longer paths.
        """
        n = len(node.results)
        order = sorted(range(n), key=lambda a: (-len(node.constraints[a]), -node.results[a].cost, a))
        extra = None
        if self.external_conflicts is not None:
            def extra(arm: int, res: SearchResult) -> set:
                return set(self.external_conflicts(arm, res.vertices, res.configs))
        t0 = time.perf_counter()
        record: dict = {}
        try:
            found = prioritized(n, ctx.solve, ctx.memo, order, budget_end, seed=settings.seed,
                                external=extra, max_searches=settings.prioritized_searches or None,
                                around=ctx.around, record=record)
        except OutOfTime:
            if not ctx.interrupted():
                raise
            found = None
        info = {"prioritized_trigger": trigger, "prioritized_time_s": time.perf_counter() - t0}
        if found is None:
            turns.update(info, prioritized=record)
            return None
        return CTNode(tuple(found.constraints), tuple(found.results),
                      sum(r.cost for r in found.results),
                      extra={"method": "prioritized", **info, "priority_order": found.order,
                             "priority_orders_tried": found.orders_tried})

    def _sampling_turns(self, settings: CBSSettings) -> bool:
        """May the turns that plan off the graphs by RRT-Connect (staged, composite) run?
        Only with the completion fallback on, and not among moving obstacles, which
        they do not see."""
        return self.external_conflicts is None and Completion.from_settings(settings).method != "off"

    def _composite_at(self, problem: Problem, settings: CBSSettings, started: float) -> float | None:
        """When the composite turn comes (None: never)."""
        if (settings.composite_after >= 1 or problem.num_arms < 2
                or not self._sampling_turns(settings)):
            return None
        return started + settings.composite_after * settings.time_limit

    @staticmethod
    def _composite(problem: Problem, evaluator: Evaluator, settings: CBSSettings, until: float,
                   after: float, turns: dict) -> CTNode | None:
        """RRT-Connect in the composite space until ``until`` (:func:`composite_rrtconnect`);
        None (and its record in ``turns``) when it finds no path."""
        t0 = time.perf_counter()
        info: dict = {}
        paths = composite_rrtconnect(evaluator, problem.starts, problem.goals, seed=settings.seed,
                                     until=until, info=info)
        info = {"composite_trigger": f"{after:.3f} s >= composite_after = "
                                     f"{settings.composite_after:g} of the time limit",
                "composite_time_s": round(time.perf_counter() - t0, 4), "composite": info}
        if paths is None:
            turns.update(info)
            return None
        cost = float(sum(path_length(p) for p in paths))
        return CTNode((), (), cost, extra={"method": "composite rrtconnect", **info}, paths=paths)

    def _blockers(self, problem: Problem, settings: CBSSettings, turns: dict) -> list[int]:
        """The arms the staged turn moves alone: the :data:`STAGED_ARMS` that the failed
        prioritized turn stopped on most, if they are fewer than all arms; [] for no turn
        (among moving obstacles, or with the completion fallback off)."""
        if not self._sampling_turns(settings):
            return []
        failed = turns.get("prioritized", {}).get("failed_arms", [])
        blockers = sorted(a for a, _ in failed[:STAGED_ARMS])
        return blockers if 0 < len(blockers) < problem.num_arms else []

    def _staged(self, problem: Problem, evaluator: Evaluator, settings: CBSSettings,
                blockers: list[int], until: float, turns: dict, stats: Stats) -> CTNode | None:
        """The staged turn, until ``until``: two stages one after the other, in one of
        two orders. Blockers first: ``blockers`` move alone, by RRT-Connect in their
        composite space (:func:`composite_rrtconnect`, certified) with the other arms
        resting at their starts, then the others plan by CBS (this planner, without
        this turn) with the blockers resting at their goals, free to step aside and
        come back. Blockers last: the others first, the blockers resting at their
        starts, then the blockers with the others at their goals.

        Arms that block each other in every priority order (prioritized planning's
        ``failed_arms``) are often free to pass each other once the rest keep still,
        and the rest find their way once the two are out of the way. None (and the
        turn's record in ``turns``) when neither order finds an answer in time.
        """
        t0 = time.perf_counter()
        n = problem.num_arms
        moving = set(blockers)
        record: dict = {"arms": list(blockers), "orders": []}
        ruled_out: set[bool] = set()  # orders with no answer to find (in collision, or the others')
        # Round one probes both orders with STAGED_PROBE checks each; round two gives the
        # first order left STAGED_COMPOSITE_SHARE of the time, then the other what is left.
        for probe in (STAGED_PROBE, None):
            for first in (True, False):
                now = time.perf_counter()
                if now >= until:
                    break
                if first in ruled_out:
                    continue
                # Where the others rest while the blockers move, and the blockers while the
                # others do.
                others_at = problem.starts if first else problem.goals
                blockers_at = problem.goals if first else problem.starts
                info: dict = {}
                entry = {"order": "blockers first" if first else "blockers last", "composite": info}
                record["orders"].append(entry)
                stage_end = now + STAGED_COMPOSITE_SHARE * (until - now)
                moved = composite_rrtconnect(
                    evaluator, [problem.starts[i] if i in moving else others_at[i] for i in range(n)],
                    [problem.goals[i] if i in moving else others_at[i] for i in range(n)],
                    seed=settings.seed, until=stage_end, info=info, moving=blockers,
                    max_checks=probe)
                if moved is None:
                    entry["failed"] = "blockers"
                    if "in_collision" in info:
                        ruled_out.add(first)
                    elif probe is None:
                        break  # out of time: the other order's search has less, and was probed
                    continue
                rest = Problem(problem.world,
                               [blockers_at[i] if i in moving and first else problem.starts[i]
                                for i in range(n)],
                               [blockers_at[i] if i in moving and not first else problem.goals[i]
                                for i in range(n)])
                left = until - time.perf_counter()
                if left <= 0:
                    break
                out = self._solve(rest, evaluator,
                                  settings.replace(time_limit=left, composite_after=1.0),
                                  until, staged=False)
                stats.add(out.stats)
                entry["others"] = (out.extra.get("method") if out.status is Status.SOLVED
                                   else out.status.value)
                if out.status is not Status.SOLVED:
                    entry["failed"] = "others"
                    ruled_out.add(first)
                    continue
                stages = (moved, out.paths) if first else (out.paths, moved)
                paths = [np.concatenate([a, b[1:]]) for a, b in zip(*stages)]
                record["order"] = entry["order"]
                record["time_s"] = round(time.perf_counter() - t0, 4)
                cost = float(sum(path_length(p) for p in paths))
                return CTNode((), (), cost, extra={"method": "staged", "staged": record}, paths=paths)
        record["time_s"] = round(time.perf_counter() - t0, 4)
        turns["staged"] = record
        return None

    def _external(self, node: CTNode) -> dict[int, ConstraintSet]:
        """New constraint sets for the arms whose paths have external conflicts."""
        changes = {}
        for i, r in enumerate(node.results):
            found = [c for c in self.external_conflicts(i, r.vertices, r.configs)
                     if c not in node.constraints[i]]
            if found:
                changes[i] = ConstraintSet(node.constraints[i].items | set(found),
                                           node.constraints[i].arrive_by)
        return changes

    @staticmethod
    def _pop(open_list, focal_w) -> CTNode:
        if not focal_w:
            return heapq.heappop(open_list)[2]
        bound = open_list[0][0] * focal_w + 1e-9
        # Focal list: the nodes within the bound, fewest conflicts first.
        best = min((e for e in open_list if e[0] <= bound), key=lambda e: (e[2].conflicts, e[0], e[1]))
        open_list.remove(best)
        heapq.heapify(open_list)
        return best[2]

    @staticmethod
    def _split(node: CTNode, conflict: Conflict, ctx: _Context) -> list[CTNode]:
        """The children of a conflict: one new constraint set per side."""
        t = conflict.t
        steps = [padded(r.vertices, t + 2) for r in node.results]
        arrived = [len(r.vertices) - 1 <= t for r in node.results]
        i, k = conflict.i, conflict.k
        if arrived[i] != arrived[k]:
            # Target conflict: ``sitter`` waits at its goal for good, ``mover`` runs into it.
            sitter, mover = (i, k) if arrived[i] else (k, i)
            goal = steps[sitter][-1]
            u, v = steps[mover][t], steps[mover][t + 1]
            return [c for c in (
                ConflictBasedSearch._child(node, {sitter: node.constraints[sitter].with_constraint(
                    (goal, goal, t))}, ctx),
                ConflictBasedSearch._child(node, {
                    mover: node.constraints[mover].with_constraint((u, v, t, FOREVER)),
                    sitter: node.constraints[sitter].with_deadline(t)}, ctx),
            ) if c is not None]
        children = []
        for arm in (i, k):
            move = (steps[arm][t], steps[arm][t + 1], t)
            child = ConflictBasedSearch._child(
                node, {arm: node.constraints[arm].with_constraint(move)}, ctx)
            if child is not None:
                children.append(child)
        return children

    @staticmethod
    def _child(node: CTNode, changes: dict[int, ConstraintSet], ctx: _Context) -> CTNode | None:
        """A copy of ``node`` with new constraint sets; arms whose path breaks one are replanned."""
        constraints = list(node.constraints)
        results = list(node.results)
        replanned = []
        for arm, cs in changes.items():
            constraints[arm] = cs
            if not _honours(results[arm].vertices, cs):
                new = ctx.solve(arm, cs)
                if not new.solved:
                    return None
                results[arm] = new
                replanned.append(arm)
        cost = sum(r.cost for r in results)
        child = CTNode(tuple(constraints), tuple(results), cost)
        if node.table is not None:
            child.table = (node.table.updated(ctx.memo, results, replanned, ctx.deadline)
                           if replanned else node.table)
        elif node.scan is not None:
            child.scan = node.scan.child(replanned)
        return child


def _ct_reason(status: Status, stats: Stats, settings: CBSSettings) -> str:
    """Why a constraint-tree search ended without a plan that the root searches did not explain."""
    nodes = f"after {stats.ct_nodes} constraint-tree nodes"
    if status is Status.TIMEOUT:
        if settings.max_ct_nodes is not None and stats.ct_nodes >= settings.max_ct_nodes:
            return f"max_ct_nodes = {settings.max_ct_nodes} reached with arm-arm conflicts left"
        return f"the time limit of {settings.time_limit:g} s ran out resolving arm-arm conflicts {nodes}"
    return f"every arm reaches its goal alone, but no conflict-free combination exists on the graphs ({nodes})"


def _prioritized_clause(turns: dict, names: list[str]) -> str:
    """What a prioritized turn that found nothing tried (``turns`` as :meth:`_fallback` fills it)."""
    rec = turns["prioritized"]
    tried = rec.get("orders_tried", 0)
    text = (f"prioritized planning tried {tried} priority order{'s' if tried != 1 else ''} "
            f"in {turns['prioritized_time_s']:.1f} s")
    failed = rec.get("failed_arms")
    if failed:
        text += ", stopped by " + ", ".join(
            f"arm {a + 1} ({names[a]}) {c} time{'s' if c != 1 else ''}" for a, c in failed)
    return text


def _staged_clause(record: dict, names: list[str]) -> str:
    """What a staged turn that found nothing tried (``record`` as :meth:`_staged` fills it)."""
    arms = " and ".join(f"arm {a + 1} ({names[a]})" for a in record["arms"])
    last = {e["order"]: e["failed"] for e in record["orders"] if e.get("failed")}
    tried = ", ".join(f"{order}: {'their' if failed == 'blockers' else 'the others'} stage failed"
                      for order, failed in last.items())
    return f"moving {arms} alone found nothing in {record['time_s']:.1f} s" + (
        f" ({tried})" if tried else "")


def _honours(vertices: list[int], cs: ConstraintSet) -> bool:
    """Does a path (one vertex per step, waiting at its end forever) satisfy ``cs``?"""
    end = len(vertices) - 1
    if cs.arrive_by is not None and end > cs.arrive_by:
        return False
    goal = vertices[-1]
    for c in cs:
        u, v, t0 = c[0], c[1], c[2]
        t1 = c[3] if len(c) == 4 else t0
        if u == v == goal and t1 >= end:
            return False  # the arm waits at its goal during the forbidden steps
        for t in range(t0, min(t1, end - 1) + 1):
            if vertices[t] == u and vertices[t + 1] == v:
                return False
    return True
