"""Completion: an arm's root search that does not stop where its roadmap does.

A roadmap built once without obstacles need not connect an arm's start and
goal in a cluttered scene: the goal may sit in a pocket no roadmap edge
reaches, or every edge attaching it may collide. A plain search then proves
there is no path on the graph, which LEA* may take the whole time limit to
do. :func:`solve_root` runs an arm's unconstrained (root) search in four
steps instead:

1. **Attachment.** The lazy edges that attach the start and the goal are
   tried shortest first until one is free (usually the first, and the search
   would ask for it anyway). An endpoint none of whose edges is free cannot
   reach the roadmap, which is known before any search.
2. **Enclosure.** Such an endpoint is tested for being enclosed: short
   motions (``escape_step`` rad in the max-norm) along every joint axis, both
   ways, and ``escape_directions`` seeded random directions. If none is free
   the answer is ``no_solution`` at once, with the reason. This is a local
   test, not a proof: a configuration whose every short motion collides has
   no way out a sampling planner could find either.
3. **Bounded search.** The root search runs until it finds a path, exhausts
   the graph (proved: no path on this graph), or is suspected to be stuck:
   it has expanded ``suspect_after`` vertices (really evaluated motions out
   of that many distinct vertices; default :data:`DEFAULT_SUSPECT_AFTER`). The bound
   counts work, not time, so whether the fallback runs does not depend on
   the machine's load, and it counts vertices rather than edge evaluations
   because those are comparable across searches: by Proposition 3 LEA*
   checks motions only out of vertices A* expands, while A* checks every
   edge of them (10-20x LEA*'s evaluations on the same query). A* still
   expands about twice the vertices LEA* checks motions out of, so it
   reaches the bound sooner: with it, CBS and CBLS may answer one query on
   different graphs (``suspect_after=None`` keeps them equal). With the
   roadmap heuristic (the default) root searches need few vertices: of the
   124 first root searches on the hard scenes and the held-out 1-3 arm scenes
   (screened, as deferred certification searches; see benchmarks/README.md,
   issue 15, session 8), one exhausts its graph, 117 finish within 50
   (median 5, 115 within 25), one needs 90 and five 109-581. Those within
   the budget are answered exactly as without the fallback, the rest get
   RRT-Connect's help after a bounded effort instead of spending the time
   limit. 25 and 100 solve the same problems in about the same time and cost,
   but 25 sends arms that need 43-50 vertices to the fallback (hard-5xmixed
   q02: 9 % dearer), and above 50 the fallback's path, clear of the arms
   among which it runs (step 4), is missed where it lets CBS finish at once
   (a shelf iiwa14 that needs 90 vertices: 30 CT nodes at 100, 1 at 50),
   while letting the slow searches run on (budget 1000) costs time
   (hard-1xxarm7 q05: 1.8 s instead of 1.2 s) for roadmap paths that are no
   cheaper on the whole after shortcutting (-3 % to +21 %).
   A search that stops short is followed by a test for a **wall**
   (:mod:`lazymapf.walls`): a joint value between the start's and the goal's
   at which a link always meets an obstacle, whatever the other joints do
   (a UR5's upper arm in the floor). Every path crosses that value, so a wall
   found is a proof: ``no_solution``, with the joint and the link named.
   The test costs up to a second or two on 6-7 DoF arms among many boxes,
   while RRT-Connect (the default fallback) finds most paths in a few hundred
   motion checks: after a suspected failure it runs first and pauses after
   ``wall_after`` checks (default :data:`DEFAULT_WALL_AFTER`; a count, like
   ``suspect_after``) for the test, and its trees grow on only if there is
   no wall. After a proved failure (no path on the graph) the test comes first.
4. **Fallback.** The arm's query graph grows and the search runs again on
   it with the time left. ``rrtconnect`` (the default): OMPL RRT-Connect in
   the arm's joint space, on the same evaluator (states: ``config_valid``,
   motions: ``motion_valid``, so its motions are cache hits for the search);
   the path's states become query-graph vertices, joined in order and to
   every graph vertex within the connection radius by lazy edges, so the
   search can leave the sampled path for shorter roadmap edges. That search
   is bounded like step 3 (``suspect_after`` vertices again, counting only
   motions not checked before, so the budget goes to new ground); if it does not
   finish, the sampled path itself is the arm's answer (every motion on it
   was checked).
   ``densify``: rounds of random vertices around the start, the goal and the
   frontier of what the search reached (the reached vertices nearest the
   goal), in boxes that grow each round. After a suspected failure the
   fallback gets at most ``fallback_share`` of the time left and the search
   then continues on whatever graph it has (where it exhausts that graph, the
   fallback runs again, on new trees or samples, with all the time left: an exhausted
   graph proves nothing of the arm's space); after a proved one it gets all.

Among other arms (CBS/CBLS pass them as ``resting``), the rrtconnect fallback
first looks for a path clear of them at their starts and goals, which CBS can
let the arm take while they wait (clear by the sampled check, at the screen's
spacing while the plan screens: a preference, not an answer; CBS checks the
answer's arm pairs and the plan certifies them); and while the plan screens (deferred
certification) a root search certifies its own answer, halving a motion whose
certificate fails, so that a failure costs one more search of this arm, not
a new round of the whole plan. RRT-Connect's own motions and states are checked
certified.
When CBS/CBLS find no answer on the grown graphs, :func:`composite_rrtconnect`
(RRT-Connect in the composite space of all arms) gets a turn
(``composite_after``, :mod:`lazymapf.multi.cbs`), and before it, when
prioritized planning fails, the staged turn runs it for the two arms that
block each other, the others resting.

When the deadline passes inside any step, the outcome is a timeout whose
reason names the arm (:func:`solve_root` never lets the clock's
``OutOfTime`` escape).

Vertices and edges added by a query live in its :class:`QueryGraph` only; the
roadmap (and its cache file) is never changed. CBS/CBLS run unchanged on the
augmented graphs, whose old vertex ids keep their meaning.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .result import SearchResult, Stats, Status
from .rrt import rrt_connect
from .search.protocol import OutOfTime, valid_until

if TYPE_CHECKING:  # the command line imports FALLBACKS without the collision stack
    from .evaluator import Evaluator
    from .roadmap.graph import QueryGraph

FALLBACKS = ("rrtconnect", "densify", "off")
# Vertices a root search may expand before it is suspected to be stuck (step 3).
DEFAULT_SUSPECT_AFTER = 50
# Motion checks of the rrtconnect fallback before the wall test (step 3b).
DEFAULT_WALL_AFTER = 256
# Checks (the arm's motions and its pair checks against resting arms, together) the
# rrtconnect fallback of one arm among others spends looking for a path clear of them at
# their starts and goals (Completion._rrtconnect): 1024 motions next to two resting arms.
# A count of motions alone cost 13 s in a row of ten Pandas (15 pair checks per motion).
CLEAR_AFTER = 5120
# Halvings of a motion whose certificate fails (_Root.certified_path).
SPLIT_DEPTH = 3


@dataclass(frozen=True)
class Completion:
    """How :func:`solve_root` goes past a roadmap that does not connect an arm's query.

    ``method``: one of :data:`FALLBACKS`; ``suspect_after``: vertices a root
    search may expand (distinct vertices out of which it really evaluated
    motions) before the fallback runs (None: only after a proved failure); ``fallback_share``:
    share of the time left that a fallback after a suspected failure may use; ``escape_step`` (rad, max-norm)
    and ``escape_directions``: the enclosure test; ``wall_after``: motion checks
    of the rrtconnect fallback before the wall test (0: the test first); ``densify_samples`` per
    centre and round, ``densify_rounds``: the densify fallback.
    """

    method: str = "rrtconnect"
    suspect_after: int | None = DEFAULT_SUSPECT_AFTER
    fallback_share: float = 0.75
    escape_step: float = 0.1
    escape_directions: int = 32
    wall_after: int = DEFAULT_WALL_AFTER
    densify_samples: int = 25
    densify_rounds: int = 8

    def __post_init__(self) -> None:
        if self.method not in FALLBACKS:
            raise ValueError(f"fallback must be one of {', '.join(FALLBACKS)}, got {self.method!r}")
        if self.suspect_after is not None and not (isinstance(self.suspect_after, int)
                                                   and self.suspect_after >= 1):
            raise ValueError(f"suspect_after must be a positive integer, got {self.suspect_after!r}")
        if isinstance(self.wall_after, bool) or not (isinstance(self.wall_after, int)
                                                     and self.wall_after >= 0):
            raise ValueError(f"wall_after must be an integer >= 0, got {self.wall_after!r}")
        if not 0 < self.fallback_share <= 1:
            raise ValueError(f"fallback_share must be in (0, 1], got {self.fallback_share!r}")

    @classmethod
    def from_settings(cls, settings) -> Completion:
        """From a planner's settings: their ``fallback`` and ``fallback_after``, if they have them."""
        return cls(method=getattr(settings, "fallback", cls.method),
                   suspect_after=getattr(settings, "fallback_after", DEFAULT_SUSPECT_AFTER))


def fallback_method(value) -> str:
    """A ``fallback`` setting as a method name: one of :data:`FALLBACKS`, or a bool
    (True: the default method, ``rrtconnect``; False: ``off``)."""
    if isinstance(value, bool):
        return Completion.method if value else "off"
    if value not in FALLBACKS:
        raise ValueError(f"must be true, false or one of {', '.join(FALLBACKS)}, got {value!r}")
    return value


@dataclass
class RootOutcome:
    """The root search's answer, why it failed (``reason``), what the fallback did."""

    result: SearchResult
    reason: str | None = None
    fallback: dict = field(default_factory=dict)


class _Suspected(Exception):
    """The root search expanded as many vertices as its budget allows."""


class _Recorder:
    """``valid`` that records the free edges it answered and enforces a budget of
    expanded vertices: distinct sources ``u`` of the motions it really evaluated
    (the evaluator's counter; a search evaluates motions out of a vertex when it
    expands it, and cache hits are free, so a search after the graph grew
    spends its budget on new ground)."""

    def __init__(self, valid: Callable[[int, int], bool], evaluator: Evaluator, budget: int | None):
        self._valid = valid
        self._counters = evaluator.counters
        self._budget = budget
        self.sources: set[int] = set()
        self.free: list[tuple[int, int]] = []

    def __call__(self, u: int, v: int) -> bool:
        before = self._counters.edge_evaluations
        ok = self._valid(u, v)
        if u not in self.sources and self._counters.edge_evaluations > before:
            self.sources.add(u)
            if self._budget is not None and len(self.sources) > self._budget:
                raise _Suspected
        if ok:
            self.free.append((u, v))
        return ok

    def reached(self, start: int) -> set[int]:
        """Vertices joined to ``start`` by edges found free."""
        adj: dict[int, list[int]] = {}
        for u, v in self.free:
            adj.setdefault(u, []).append(v)
            adj.setdefault(v, []).append(u)
        seen, todo = {start}, deque([start])
        while todo:
            for x in adj.get(todo.popleft(), ()):
                if x not in seen:
                    seen.add(x)
                    todo.append(x)
        return seen


def attaches(graph: QueryGraph, valid: Callable[[int, int], bool], v: int) -> tuple[bool, int]:
    """Is one of ``v``'s edges free? Tried shortest first; returns (answer, edges tried)."""
    ids, _ = graph.attachment(v)
    for k, u in enumerate(ids.tolist()):
        if valid(v, u):
            return True, k + 1
    return False, len(ids)


def enclosed(evaluator: Evaluator, arm: int, q: np.ndarray, step: float = 0.1,
             directions: int = 32, seed: int = 0) -> tuple[bool, int]:
    """Does every motion of ``step`` rad (max-norm) from ``q`` collide?

    Tried: both ways along every joint axis, then ``directions`` random
    directions (seeded). Returns (answer, motions tried); stops at the first
    free one.
    """
    robot = evaluator.world.arms[arm].robot
    q = np.asarray(q, dtype=float)
    dof = len(q)
    eye = np.eye(dof)
    rand = np.random.default_rng(seed).normal(size=(directions, dof))
    dirs = np.vstack([eye, -eye, rand / np.abs(rand).max(axis=1, keepdims=True)])
    tried = 0
    for d in dirs:
        q1 = np.clip(q + step * d, robot.lower, robot.upper)
        if np.abs(q1 - q).max() < 1e-9:
            continue  # at a joint limit in this direction
        tried += 1
        if evaluator.motion_valid(arm, q, q1):
            return False, tried
    return True, tried


def solve_root(graph: QueryGraph, evaluator: Evaluator, arm: int, search: Callable[..., SearchResult],
               *, eps: float = 1.0, deadline: float, seed: int = 0,
               completion: Completion | None = None,
               resting: Sequence[tuple[int, np.ndarray]] = (), **search_kw) -> RootOutcome:
    """Arm ``arm``'s root search on ``graph`` with the completion steps of this module.

    ``search`` is a single-arm search of :mod:`lazymapf.search` (called with
    ``eps``, ``deadline`` and ``search_kw``). ``graph`` may grow (see
    :meth:`QueryGraph.augment`). The outcome's ``reason`` says, for a failure,
    which arm and what failed; ``fallback`` what the fallback did, if it ran.
    A deadline that passes inside it gives a ``TIMEOUT`` outcome (never
    :class:`~lazymapf.search.protocol.OutOfTime`). ``resting``: the other arms
    of a multi-arm problem at their starts and goals, as (arm, configuration);
    the rrtconnect fallback first looks for a path clear of them.
    """
    root = _Root(graph, evaluator, arm, search, eps, deadline, seed, completion or Completion(),
                 search_kw, resting)
    try:
        out = root.solve()
    except OutOfTime:  # the clock, read before a motion check, stopped a search
        out = RootOutcome(SearchResult(Status.TIMEOUT), root.timeout_reason(), root.info)
    out.result.stats = root.stats
    if root.splits and out.fallback:
        out.fallback["splits"] = root.splits
    return out


class _Root:
    """The state of one :func:`solve_root` call: its steps share the graph, the
    deadline-checked ``valid``, the accumulated stats and the fallback record."""

    def __init__(self, graph, evaluator, arm, search, eps, deadline, seed, completion, search_kw,
                 resting=()):
        self.graph, self.evaluator, self.arm, self.search = graph, evaluator, arm, search
        self.eps, self.deadline, self.seed, self.completion = eps, deadline, seed, completion
        self.search_kw = search_kw
        self.who = f"arm {arm + 1} ({evaluator.world.arms[arm].robot.name})"
        # The clock is read before every motion check (OutOfTime past the deadline): one
        # expansion of A* checks every neighbour, more than a short time limit allows.
        self.valid = valid_until(deadline, graph.edge_validity(evaluator, arm))
        self.stats = Stats()
        self.info: dict = {}  # the fallback's record, once it runs
        self.why: str | None = None  # why the roadmap alone failed, once known
        self.wall_reason: str | None = None  # the proof of no path, once a wall is found
        self.resting: list[tuple[int, np.ndarray]] = list(resting)  # the other arms at rest
        self.splits = 0  # motions halved because their certificate failed
        self.wall_tested = False

    def run(self, budget: int | None, until: float | None = None) -> tuple[SearchResult, _Recorder]:
        """One search of at most ``budget`` expanded vertices (``TIMEOUT`` when it stops
        there, or at ``until``); past the deadline, OutOfTime."""
        rec = _Recorder(self.valid, self.evaluator, budget)
        while True:
            try:
                res = self.search(self.graph, rec, eps=self.eps, deadline=until or self.deadline,
                                  **self.search_kw)
            except _Suspected:
                return SearchResult(Status.TIMEOUT), rec
            self.stats.add(res.stats)
            if res.status is Status.TIMEOUT and (until is None or time.perf_counter() >= self.deadline):
                raise OutOfTime  # the search's own periodic clock saw the deadline
            if not res.solved:
                return res, rec
            # A failed certificate is a collision from then on: the search goes on (its
            # budget counts new evaluations only, so the replay is free).
            path = self.certified_path(res.vertices)
            if path is not None:
                return (res if path == res.vertices else _chain_result(self.graph, path)), rec

    def certified_path(self, vertices: list[int]) -> list[int] | None:
        """While the evaluator screens (deferred certification): certify a path's motions
        now, here, where a failure costs one more search of this arm, not a new round
        of the whole plan (a goal whose every attaching edge passes the samples but not
        the certificate took 6 such rounds: hard-1xxarm7 q05). A motion that fails is
        halved (its midpoint a new query-graph vertex), up to :data:`SPLIT_DEPTH`
        times, as shorter motions get tighter certificates. Returns the path with the
        midpoints it took, or None when a piece still fails. Only once the fallback
        has run: a search the roadmap answers alone is answered exactly as with the
        fallback off, its certification left to the whole plan."""
        if not self.evaluator.screening_active or not self.info:
            return vertices
        out = [vertices[0]]
        with self.evaluator.certifying():
            for u, v in zip(vertices[:-1], vertices[1:]):
                more = [v] if u == v else self._certified_motion(u, v, SPLIT_DEPTH)
                if more is None:
                    return None
                out += more
        return out

    def _certified_motion(self, u: int, v: int, depth: int) -> list[int] | None:
        if self.valid(u, v):
            return [v]
        a, b = self.graph.config(u), self.graph.config(v)
        if depth == 0 or np.abs(b - a).max() < 2 * self.evaluator.resolution:
            return None
        mid = self.graph.augment(0.5 * (a + b)[None, :], [(u, -1), (-1, v)])[0]
        self.splits += 1
        first = self._certified_motion(u, mid, depth - 1)
        second = self._certified_motion(mid, v, depth - 1) if first is not None else None
        return None if second is None else first + second

    def timeout_reason(self) -> str:
        """Why the clock stopped this root search, for a ``TIMEOUT`` outcome."""
        if not self.why:
            return f"{self.who}: the time limit ran out in its first search"
        if "time_s" not in self.info:
            return f"{self.why}; the time limit ran out in the {self.info['method']} fallback"
        return (f"{self.why}; {self.info['method']} found no path in {self.info['time_s']:.2f} s "
                f"and the search on the graph ran out of time")

    def solve(self) -> RootOutcome:
        completion, graph = self.completion, self.graph
        who = self.who

        def done(res: SearchResult, reason: str | None = None) -> RootOutcome:
            return RootOutcome(res, None if res.solved else reason, self.info)

        # 1-2: endpoints that cannot attach, and enclosed ones.
        unattached = []
        for which, v in (("start", graph.start), ("goal", graph.goal)):
            ok, tried = attaches(graph, self.valid, v)
            if ok:
                continue
            shut, motions = enclosed(self.evaluator, self.arm, graph.config(v), completion.escape_step,
                                     completion.escape_directions, self.seed)
            if shut:
                return done(SearchResult(Status.NO_SOLUTION),
                            f"{who} {which} is enclosed: none of its {tried} roadmap edges and none of "
                            f"{motions} motions of {completion.escape_step:g} rad away from it is free")
            unattached.append(f"{which} cannot attach to the roadmap ({_attach_text(graph, v, tried)})")

        fallback = completion.method != "off"
        rec = _Recorder(self.valid, self.evaluator, None)
        if unattached:
            proved = True
            self.why = f"{who} {' and '.join(unattached)}"
        else:
            # 3: the bounded search.
            res, rec = self.run(completion.suspect_after if fallback else None)
            if res.solved:
                return done(res)
            proved = res.status is Status.NO_SOLUTION
            self.why = (f"{who}: its roadmap does not connect start and goal (search exhausted)"
                        if proved else f"{who}: no roadmap path found within "
                                       f"{completion.suspect_after} expanded vertices")
        # 3b: a joint value every path crosses where a link always meets an obstacle (a
        # UR5's upper arm in the floor): a proof, first when the roadmap proved there
        # is no path on it. After a suspected failure RRT-Connect, which mostly finds
        # a path within a few hundred motion checks when there is one, tries first.
        if (completion.method != "rrtconnect" or proved) and self.walled():
            return done(SearchResult(Status.NO_SOLUTION), self.wall_reason)
        if not fallback:
            return done(SearchResult(Status.NO_SOLUTION), self.why + "; fallback is off")

        # 4: the fallback.
        started = time.perf_counter()
        deadline = self.deadline
        until = deadline if proved else min(deadline, started + completion.fallback_share * (deadline - started))
        self.info.update(arm=self.arm, method=completion.method,
                         trigger="proved" if proved else "suspected")

        def fallback(until: float, seed: int) -> SearchResult:
            res = (self._rrtconnect(until, seed) if completion.method == "rrtconnect"
                   else self._densify(until, rec, seed))
            self.info["time_s"] = round(time.perf_counter() - started, 4)
            return res

        res = fallback(until, self.seed)
        if not res.solved and not self.wall_reason and not proved:
            # The fallback did not find a way in its share of time: the search goes on.
            res = self.run(None)[0]
            if res.status is Status.NO_SOLUTION and time.perf_counter() < deadline:
                # The grown graph is exhausted, which proves nothing of the arm's space:
                # the fallback gets the time left (on new trees, or new samples).
                res = fallback(deadline, self.seed + 1)
        if res.solved:
            return done(res)
        if self.wall_reason:
            return done(SearchResult(Status.NO_SOLUTION), self.wall_reason)
        failed = f"{completion.method} found no path in {self.info['time_s']:.2f} s"
        status = Status.TIMEOUT if time.perf_counter() >= deadline else Status.NO_SOLUTION
        return done(SearchResult(status), f"{self.why}; {failed}")

    def walled(self) -> bool:
        """Is there a wall between the arm's start and goal (:mod:`lazymapf.walls`)?
        Found: ``wall_reason`` says where."""
        from .walls import find_wall  # the collision stack, only once the roadmap failed

        graph = self.graph
        start, goal = graph.config(graph.start), graph.config(graph.goal)
        self.wall_tested = True
        wall = find_wall(self.evaluator.world, self.arm, start, goal, self.deadline)
        if wall is None:
            return False
        self.wall_reason = f"{self.who} has no path: {wall.text(start[wall.joint], goal[wall.joint])}"
        return True

    def _rrtconnect(self, until: float, seed: int) -> SearchResult:
        """RRT-Connect's path added to the graph, then the search on the grown graph.

        Unless the wall test ran already, RRT-Connect pauses after ``wall_after``
        motion checks for it and goes on, on the same trees, only if it finds no
        wall. With other arms (``resting``), the first checks look for a path
        clear of them at their starts and goals: CBS can then let this arm pass
        while they wait, or after they arrived, where a path through them leaves
        conflicts a thin query graph cannot resolve (hard-3xmixed q01: a UR5
        whose start attaches to no roadmap edge, 2273 CT nodes in 60 s). Each
        such check also checks the arm against every resting arm it can touch,
        so the pause comes after ``wall_after`` checks of either kind. Without
        such a path (or a wall), any path, on new trees. ``seed``: RRT-Connect's."""
        ev, arm, info = self.evaluator, self.arm, self.info
        after = None if self.wall_tested else self.completion.wall_after
        if self.resting:
            resting = [(k, r) for k, r in self.resting if ev.arms_can_touch(arm, k)]

            def clear(q) -> bool:
                return ev.config_valid(arm, q) and all(ev.pair_config_valid(arm, q, k, r)
                                                       for k, r in resting)

            # The resting arms are checked by samples (at the screen's spacing while the plan
            # screens): which path keeps clear of them is this fallback's preference, not part
            # of its answer, whose arm pairs CBS checks and the plan certifies. Their
            # certificates cost more than the arm's own (the motions are long: 1.5-2 rad on
            # 3-Panda cells). After the arm's own check, which refuses most motions tried
            # where the obstacles crowd the arm (hard-3xmixed q01: 629 checks, 25 kept).
            spacing = ev.screen_spacing

            def clear_motion(a, b) -> bool:
                return ev.motion_valid(arm, a, b) and all(
                    ev.pair_samples_free(arm, a, b, k, r, r, spacing) for k, r in resting)

            def on_pause() -> bool:
                if self.wall_tested:
                    return False  # no clear path within its share of CLEAR_AFTER checks
                return not self.walled()

            per_motion = 1 + len(resting)
            clear_after = max(1, CLEAR_AFTER // per_motion)
            pauses = [clear_after] if after is None else sorted([after // per_motion, clear_after])
            ends = self.graph.config(self.graph.start), self.graph.config(self.graph.goal)
            # A start or goal that meets a resting arm leaves no clear path: OMPL would
            # only go on sampling for a valid end until ``until`` (11 s in a mixed row).
            chain = (_rrt_augment(self.graph, ev, arm, seed, until, info, pauses, on_pause,
                                  clear, clear_motion)
                     if all(clear(q) for q in ends) else None)
            if chain is None and "rrt" not in info:
                info["rrt"] = {"tree_vertices": 0, "motion_checks": 0, "skipped": "start or goal not clear"}
            info["clear_of_resting"] = chain is not None
            if chain is None and not self.wall_reason:
                info["rrt_clear"] = info.pop("rrt")
                if not self.wall_tested and self.walled():  # the try ended before its pause
                    return SearchResult(Status.NO_SOLUTION)
                chain = _rrt_augment(self.graph, ev, arm, seed, until, info)
        else:
            chain = _rrt_augment(self.graph, ev, arm, seed, until, info, after,
                                 lambda: not self.walled())
        if chain is None:
            return SearchResult(Status.NO_SOLUTION)
        # The search improves on the sampled path through roadmap edges, but an
        # optimal search must rule out every cheaper path first, which can take
        # long when the sampled path is long: bounded, else the path as sampled.
        res = self.run(self.completion.suspect_after)[0]
        if not res.solved:
            path = self.certified_path(chain)
            if path is None:
                self.info["answer"] = "sampled path failed its certificate"
                return SearchResult(Status.NO_SOLUTION)
            res = _chain_result(self.graph, path)
            self.info["answer"] = "sampled path"
        return res

    def _densify(self, until: float, rec: _Recorder, seed: int) -> SearchResult:
        """Rounds of local samples around start, goal and the search's frontier
        (``seed``: the samples')."""
        graph, completion, arm = self.graph, self.completion, self.arm
        robot = self.evaluator.world.arms[arm].robot
        rng = np.random.default_rng(seed * 1009 + arm)
        dof = robot.dof
        goal_q = graph.config(graph.goal)
        # Half-width whose mean L1 offset is the connection radius: samples link to the centre's neighbours.
        width = 2.0 * graph.radius / dof
        res = SearchResult(Status.NO_SOLUTION)
        added = rounds = 0
        for r in range(completion.densify_rounds):
            if time.perf_counter() >= until:
                break
            rounds = r + 1
            reached = rec.reached(graph.start)
            near_goal = sorted(reached, key=lambda v: float(np.abs(graph.config(v) - goal_q).sum()))[:5]
            centres = [graph.config(graph.start), goal_q] + [graph.config(v) for v in near_goal]
            w = width * 1.5 ** r
            kept = []
            for c in centres:
                qs = np.clip(c + rng.uniform(-w, w, size=(completion.densify_samples, dof)),
                             robot.lower, robot.upper)
                kept += [q for q in qs if self.evaluator.config_valid(arm, q)]
            if kept:
                graph.augment(np.array(kept))
                added += len(kept)
            self.info["vertices_added"] = added
            self.info["rounds"] = rounds
            res, rec = self.run(completion.suspect_after, until)
            if res.solved:
                break
        self.info["vertices_added"] = added
        self.info["rounds"] = rounds
        return res


def _attach_text(graph: QueryGraph, v: int, tried: int) -> str:
    if tried == 0:
        return "it has no edges"
    _, lens = graph.attachment(v)
    if lens[0] > graph.radius:
        return (f"no roadmap vertex within the radius {graph.radius:.2f}; "
                f"all {tried} edges to its nearest vertices collide")
    return f"all {tried} edges to its neighbours within the radius {graph.radius:.2f} collide"


def _rrt_augment(graph: QueryGraph, evaluator: Evaluator, arm: int, seed: int, until: float,
                 info: dict, pause_after: int | None = None,
                 on_pause: Callable[[], bool] | None = None,
                 state_valid: Callable[[np.ndarray], bool] | None = None,
                 motion_valid: Callable[[np.ndarray, np.ndarray], bool] | None = None,
                 ) -> list[int] | None:
    """Connect the arm's start and goal by RRT-Connect, add the path to ``graph`` and
    return it as graph vertices (None when RRT-Connect found none by ``until``, or
    ``on_pause`` stopped it; see :func:`lazymapf.rrt.rrt_connect`). The checks are
    the arm's ``config_valid`` and ``motion_valid`` unless others are given."""
    robot = evaluator.world.arms[arm].robot
    start, goal = graph.start, graph.goal
    # Certified checks even while the evaluator screens: RRT-Connect then builds its
    # path of motions that certify (under screening, a goal in a tight spot drew
    # motions whose samples are free and whose certificates fail, halves included).
    with evaluator.certifying():
        out = rrt_connect(robot.lower, robot.upper, graph.config(start), graph.config(goal),
                          state_valid or (lambda q: evaluator.config_valid(arm, q)),
                          motion_valid or (lambda a, b: evaluator.motion_valid(arm, a, b)),
                          seed=seed * 1009 + arm, deadline=until, pause_after=pause_after,
                          on_pause=on_pause)
    info["rrt"] = {k: out.info[k] for k in ("tree_vertices", "motion_checks", "paused_after")
                   if k in out.info}
    if not out.solved:
        return None
    inner = out.states[1:-1]
    k = len(inner)
    # The path in order: start, new vertices -1 .. -k, goal.
    chain = [start] + [-(j + 1) for j in range(k)] + [goal]
    ids = graph.augment(inner, list(zip(chain[:-1], chain[1:])))
    info["vertices_added"] = k
    return [start, *ids, goal]


def _chain_result(graph: QueryGraph, chain: list[int]) -> SearchResult:
    """The answer along ``chain`` (graph vertices whose consecutive motions were checked free)."""
    configs = np.array([graph.config(v) for v in chain])
    cost = float(np.abs(np.diff(configs, axis=0)).sum())
    return SearchResult(Status.SOLVED, list(chain), configs, cost)


def completion_extra(outcomes: list[RootOutcome]) -> dict:
    """The Plan extras of root outcomes: the first failure's ``reason`` and the
    ``fallback`` records of every arm whose fallback ran."""
    extra: dict = {}
    reasons = [o.reason for o in outcomes if o.reason]
    if reasons:
        extra["reason"] = reasons[0]
    used = [o.fallback for o in outcomes if o.fallback]
    if used:
        extra["fallback"] = used
    return extra


def composite_rrtconnect(evaluator: Evaluator, starts: list[np.ndarray], goals: list[np.ndarray],
                         *, seed: int, until: float, info: dict,
                         moving: Sequence[int] | None = None,
                         max_checks: int | None = None) -> list[np.ndarray] | None:
    """All arms at once: RRT-Connect in the composite joint space, as the baseline plans,
    returning one (K, dof_i) path per arm (every arm moving on every step) or None.

    ``moving``: the arms that plan (default all); every other arm rests at its
    start, which must be its goal, and is an obstacle to them (its path repeats
    that configuration). The staged turn of :mod:`lazymapf.multi.cbs` moves two
    arms that block each other this way, the others held still. ``max_checks``:
    give up after that many composite motion checks (``info["paused"]``).

    States and motions are checked by the checks a CBS answer is judged by: each
    arm's ``config_valid`` / ``motion_valid`` and ``pair_config_valid`` /
    ``arms_apart`` for every pair of arms that can touch, on their caches,
    certified even while the evaluator screens (:meth:`Evaluator.certifying`);
    not by the composite checker, whose every geometry pair of every two arms
    takes 0.5-0.7 s to build for ten arms, more than a late turn has.
    So the answer is certified like any other, and the deferred certification
    of the whole answer finds it in the caches. ``info`` gets RRT-Connect's
    ``motion_checks`` and ``tree_vertices``, or ``in_collision``: ``"start"`` or
    ``"goal"``, where the composite state is not free (None at once).
    """
    world = evaluator.world
    n = len(world.arms)
    arms = list(range(n)) if moving is None else sorted(set(moving))
    held = {k: np.asarray(starts[k], dtype=float) for k in range(n) if k not in arms}
    for k, q in held.items():
        if not np.array_equal(q, goals[k]):
            raise ValueError(f"composite_rrtconnect: arm {k} does not move, but its goal is "
                             f"not its start")
    cuts = np.cumsum([world.dofs[i] for i in arms])[:-1]
    pairs = [(i, k) for a, i in enumerate(arms) for k in arms[a + 1:]
             if evaluator.arms_can_touch(i, k)]
    against = [(i, k) for i in arms for k in held if evaluator.arms_can_touch(i, k)]
    lower = np.concatenate([world.arms[i].robot.lower for i in arms]).astype(float)
    upper = np.concatenate([world.arms[i].robot.upper for i in arms]).astype(float)
    start = np.concatenate([np.asarray(starts[i], dtype=float) for i in arms])
    goal = np.concatenate([np.asarray(goals[i], dtype=float) for i in arms])

    clock = time.perf_counter

    def state_free(q: np.ndarray) -> bool:
        a = dict(zip(arms, np.split(q, cuts)))
        return (all(evaluator.config_valid(i, a[i]) for i in arms)
                and all(evaluator.pair_config_valid(i, a[i], k, a[k]) for i, k in pairs)
                and all(evaluator.pair_config_valid(i, a[i], k, held[k]) for i, k in against))

    def step_free(q0: np.ndarray, q1: np.ndarray) -> bool:
        # One composite motion is up to n certified motions and n (n - 1) / 2 certified
        # pairs (seconds for ten arms near each other): past ``until`` it is refused
        # between two of them (unchecked, so nothing is cached), and the search stops.
        a, b = dict(zip(arms, np.split(q0, cuts))), dict(zip(arms, np.split(q1, cuts)))
        for i in arms:
            if clock() > until:
                return False
            if not np.array_equal(a[i], b[i]) and not evaluator.motion_valid(i, a[i], b[i]):
                return False
        return (all(clock() <= until and evaluator.arms_apart(i, a[i], b[i], k, a[k], b[k])
                    for i, k in pairs)
                and all(clock() <= until and evaluator.arms_apart(i, a[i], b[i], k, held[k], held[k])
                        for i, k in against))

    with evaluator.certifying():
        # An end in collision (a moving arm's goal where a held arm rests) has no path,
        # which RRT-Connect would only find out at the deadline.
        for end, q in (("start", start), ("goal", goal)):
            if not state_free(q):
                info["in_collision"] = end
                return None
        out = rrt_connect(lower, upper, start, goal, state_free, step_free,
                          seed=seed, deadline=until, pause_after=max_checks)
    info.update({k: out.info[k] for k in ("motion_checks", "tree_vertices", "paused")
                 if k in out.info})
    if not out.solved:
        return None
    planned = dict(zip(arms, np.split(out.states, cuts, axis=1)))
    steps = len(out.states)
    return [np.ascontiguousarray(planned[i]) if i in planned else np.tile(held[i], (steps, 1))
            for i in range(n)]
