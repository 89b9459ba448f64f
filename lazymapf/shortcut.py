"""Coordinated shortcutting of solved multi-arm plans.

A plan is the synchronized waypoints of the plan semantics: ``paths[i]`` has
shape (K, dof_i), waypoint k of every arm is its configuration at time step
k, and over a step all arms move straight and simultaneously. Shortcutting
shortens that plan (L1, summed over arms) without leaving what the planner's
evaluator accepts:

* **one arm (or a few) over a window of steps** while the other arms keep
  their motions: between two instants t0 < t1 (continuous, in steps) the
  arm goes straight from where it was at t0 to where it was at t1. The grid
  points inside the window stay, so every arm-arm check is still one motion
  against the other arm's simultaneous motion on a common grid. Where the
  arm is put on its new line at those grid points is either *progress
  preserving* (the fraction of its old path done by then, so it waits where
  it waited before and coordination is kept) or uniform;
* **one joint of one arm** over a window (a partial shortcut): only that
  joint goes straight, the arm's other joints keep their motions. The L1
  length of an arm is the sum of its joints' travels, so a joint that goes
  back and forth gains alone what straightening the whole arm would gain
  from it, with a smaller change of the motion (an arm whose straight line
  hits an obstacle can often still straighten its wrist);
* **all arms at once**: the window is replaced by one straight composite
  motion, re-discretised into steps no longer (max-norm) than the longest
  step of the input plan. This is the kind that removes waits: whoever
  waited inside the window now moves all along it.

Instants between grid points are inserted as new grid points (every arm at
the same fraction of that step, so no arm's motion changes). A candidate is
kept only when every motion it creates is valid under the evaluator that
planned: ``motion_valid`` for self and obstacles, ``arms_apart`` for every
arm pair over every changed step; certified when the evaluator is (then
consecutive steps along one straight line are sampled and certified as one
motion: a certificate covers every part of it, and candidates that move an
arm along the same line, however spaced, share its samples in the
evaluator's caches). Motions of the current plan are valid by construction
and are not asked again.

Order of work: the biggest cuts first. A greedy pass ranks every window
of whole steps by what it would gain (for all arms at once, for each arm
alone and for each joint of each arm alone; only minimal windows, see :meth:`Shortcutter.ranked`; ranking checks
nothing) and checks the best one not yet refused (a refused window stays
refused while the arms whose motions refused it keep them), re-ranking after
every kept cut, until no window left gains ``min_progress`` of the cost. Then
random windows between any two instants refine it, the arm drawn in
proportion to how much longer its path is than its straight line; a random
candidate is checked only if it would gain at least ``min_progress``. That
phase stops when ``patience`` candidates in a row brought nothing, when the
plan is within ``tolerance`` of its lower bound (every arm straight), after
``max_attempts`` candidates, or at its share of the time bound. With a
certified evaluator a candidate is refused at the cheapest tier that can:
coarse samples of its new motions first
(:meth:`lazymapf.evaluator.Evaluator.samples_free`), then every new motion's
samples (:meth:`lazymapf.evaluator.Evaluator.screening`). Most candidates are
refused, and a sampled collision is a certified collision, so refusals cost
no certificates. A candidate whose samples are all free is kept, and
certification is deferred, as the planners defer it to their answer: only
the plan left after the cuts is certified (:meth:`Shortcutter.certify`; most
kept cuts are cut again later, and certifying a motion near an obstacle
costs tens of ms), at checkpoints: half-way through the cuts' time, after
the cuts and after the clean-up below. A motion that is free on its samples but has no
certificate (rare) refutes the plan: the evaluator keeps it as a collision
and the plan backs off to the latest one kept before that is still free on
its samples (:meth:`Shortcutter.checkpoint`). Then steps in which no arm moves are dropped, a corner
pass straightens the composite path across single corners where it can
(the timed trajectory stops at every corner), and runs of steps along one
straight composite line are re-spaced evenly, no longer than the input's
longest step; what they change is certified again.

Guarantees: start and goal are kept bit for bit; a candidate is kept only if
it is shorter (the corner pass: not longer, by the triangle inequality), so
the cost never grows; the plan stays valid (deferred: on its samples) after every kept candidate, so
stopping anywhere (deadline) leaves a valid plan (deferred: the last certified
one, the input before the first checkpoint); one seed gives one answer
(a ``numpy`` Generator draws every random choice; only a deadline cut can
end a run early). Time: the caller's bound (the facade: no more than twice
what the planning took or 0.25 s, whichever is longer, and no more than
``shortcut_share`` of the time limit, see
:func:`lazymapf.postprocess.shortcut_budget`), of which the cuts may use
``1 - corner_share``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .evaluator import Evaluator, _key, _motion_key, _pair_key
from .metric import path_length, same_direction
from .result import Stats

__all__ = ["ShortcutResult", "ShortcutSettings", "Shortcutter", "plan_cost", "shortcut"]

_EPS_T = 1e-9  # instants closer than this to a grid point are that grid point


@dataclass(frozen=True)
class ShortcutSettings:
    """How hard the shortcutter tries.

    ``patience``: random candidates in a row without progress (a gain of at
    least ``min_progress`` of the current cost) before it stops (default
    ``4 + arms``);
    ``max_attempts``: candidates in all. ``min_gain``: a structured cut
    must shorten the plan by more than this fraction of its cost to be kept
    (each kept cut costs checks and grid points).
    ``tolerance``: it also stops once the plan is within this fraction of
    its lower bound, every arm straight from start to goal.
    ``composite_share``: share of the random candidates that move all arms
    at once (the rest move one arm); ``draws``: random candidates drawn per
    attempt, of which only the one that gains most is checked.
    ``corner_share``: share of the time bound kept for certifying the cuts
    (deferred), the corner pass (:meth:`Shortcutter.pull_corners`) and
    re-spacing, which the cuts may not use.
    ``screen_factor``: with a certified evaluator, a candidate's new motions
    are first sampled this many times coarser than the resolution; a
    colliding sample refuses it before any certificate.
    ``defer``: with a certified evaluator, keep candidates on their samples
    and certify only the plan that is left (:meth:`Shortcutter.certify`),
    as the planners defer certification to their answer.
    """

    patience: int | None = None
    max_attempts: int = 2000
    min_gain: float = 1e-3
    composite_share: float = 0.2
    draws: int = 1
    corner_share: float = 0.3
    tolerance: float = 0.005
    min_progress: float = 0.005
    screen_factor: float = 8.0
    defer: bool = True

    def patience_for(self, num_arms: int) -> int:
        return int(self.patience) if self.patience is not None else 4 + num_arms


@dataclass
class ShortcutResult:
    """The shortened plan and what it took.

    ``paths`` are the new synchronized waypoints (same start and goal);
    ``stats`` the evaluator's work while shortcutting (edge evaluations,
    pair checks, cache hits); ``stopped`` why it ended: ``converged``
    (patience ran out), ``attempts``, ``deadline`` or ``nothing`` (no
    motion to shorten).
    """

    paths: list[np.ndarray]
    raw_cost: float
    cost: float
    shortcuts: int
    attempts: int
    time_s: float
    stats: Stats = field(default_factory=Stats)
    stopped: str = "converged"

    def as_dict(self) -> dict:
        return {"raw_cost": float(self.raw_cost), "shortcut_cost": float(self.cost),
                "shortcuts": int(self.shortcuts), "shortcut_attempts": int(self.attempts),
                "shortcut_time_s": float(self.time_s), "shortcut_stopped": self.stopped,
                "shortcut_edge_evaluations": int(self.stats.edge_evaluations),
                "shortcut_pair_checks": int(self.stats.pair_checks),
                "shortcut_pair_filtered": int(self.stats.pair_filtered)}


class _OutOfTime(Exception):
    pass


def plan_cost(paths: Sequence[np.ndarray]) -> float:
    """The plan's cost: L1 length summed over arms."""
    return float(sum(path_length(p) for p in paths))


def _max_step(paths: Sequence[np.ndarray]) -> float:
    """The largest max-norm joint change of any arm over one step."""
    return max((float(np.abs(np.diff(p, axis=0)).max(initial=0.0)) for p in paths if len(p) > 1),
               default=0.0)


class Shortcutter:
    """The shortcutting state of one plan: its current waypoints, the motions known to be
    valid, and the candidates tried on it (:func:`shortcut` runs the whole schedule).

    ``deadline`` is a ``time.perf_counter()`` instant; checks stop there and the
    candidate being checked is dropped, so ``paths`` is always a valid plan.
    """

    def __init__(self, paths: Sequence[np.ndarray], evaluator: Evaluator, deadline: float,
                 rng: np.random.Generator, settings: ShortcutSettings):
        self.ev = evaluator
        self.n = len(paths)
        self.paths = [np.array(p, dtype=float) for p in paths]
        self.deadline = deadline
        self.rng = rng
        self.settings = settings
        # Re-discretised composite shortcuts take steps no longer than the input's.
        self.step_len = max(_max_step(self.paths), evaluator.resolution)
        # inserted grid points are at least this far (max-norm) from their neighbours
        self.snap = evaluator.resolution / 5.0
        # arm pairs that can touch at all (the others need no pair checks)
        self.pairs = [(i, j) for i in range(self.n) for j in range(i + 1, self.n)
                      if evaluator.arms_can_touch(i, j)]
        self.known_motion: set[tuple] = set()
        self.known_pair: set[tuple] = set()
        self.coarse_free: set[tuple] = set()  # motions whose coarse samples are free
        self.blame: tuple[int, ...] = ()  # the arms whose motions refused the last candidate
        # greedy window -> the contents that refused it, of the arms whose motions refused it
        # (kept across the greedy passes a checkpoint separates)
        self.refused_windows: dict[tuple, list[tuple[tuple[int, ...], bytes]]] = {}
        self._learn(self.paths, 0, len(self.paths[0]) - 1)
        # deferred: kept candidates are valid on their samples; the input's motions and
        # those certify() passed are certified
        self.defer = bool(evaluator.certified and settings.defer)
        self.input = [p.copy() for p in self.paths]
        self.certified_motion, self.certified_pair = set(self.known_motion), set(self.known_pair)
        self.refuted = 0  # screened motions that certify() found without a certificate
        # deferred: the last certified plan, and the plans kept since (to back off to)
        self.kept = self.input
        self.history: list[list[np.ndarray]] = []
        self.shortcuts = 0
        self.attempts = 0
        self.lower_bound = sum(float(np.abs(p[-1] - p[0]).sum()) for p in self.paths)
        self.cost = plan_cost(self.paths)

    # -- validity ------------------------------------------------------------
    def _learn(self, P: list[np.ndarray], lo: int, hi: int, motion: set | None = None,
               pair: set | None = None) -> None:
        """Record the motions of steps lo..hi-1 of P as valid (P is the current plan)."""
        motion = self.known_motion if motion is None else motion
        pair = self.known_pair if pair is None else pair
        for k in range(lo, hi):
            keys = [(_key(p[k]), _key(p[k + 1])) for p in P]
            for i in range(self.n):
                motion.add((i,) + keys[i])
            for i, j in self.pairs:
                pair.add((i, j) + keys[i] + keys[j])

    def _check_time(self) -> None:
        if time.perf_counter() >= self.deadline:
            raise _OutOfTime

    def _new_motions(self, P: list[np.ndarray], lo: int, hi: int, motion: set, pair: set,
                     merge: bool) -> tuple[list, list]:
        """The motions of steps lo..hi-1 of P not in ``motion`` / ``pair``: (arm, a, b) and
        (i, j, a, b) over steps lo+a .. lo+b; ``merge``: runs of steps along one line
        that hold a new step as one motion (a certificate holds for every part of the
        motion it covers), else every new step alone."""
        span = range(hi - lo)
        keys = [[(_key(p[k]), _key(p[k + 1])) for k in range(lo, hi)] for p in P]
        steps = [np.diff(p[lo:hi + 1], axis=0) for p in P]
        motions = []
        for i in range(self.n):
            new = [(i,) + keys[i][s] not in motion for s in span]
            if any(new):
                motions += [(i, a, b) for a, b in self._runs(steps[i], new, merge)]
        pairs = []
        for i, j in self.pairs:
            new = [(i, j) + keys[i][s] + keys[j][s] not in pair for s in span]
            if any(new):
                pairs += [(i, j, a, b) for a, b in
                          self._runs(np.hstack([steps[i], steps[j]]), new, merge)]
        return motions, pairs

    def _valid(self, P: list[np.ndarray], lo: int, hi: int) -> bool:
        """Steps lo..hi-1 of P are valid: every arm's motion, then every arm pair.

        Motions of the current plan are not asked again. With a certified
        evaluator, coarse samples first, then every new motion's samples
        (:meth:`lazymapf.evaluator.Evaluator.screening`); then each new motion
        is certified, or (``defer``) left to :meth:`certify`, which certifies
        the plan that is left.
        """
        motions, pairs = self._new_motions(P, lo, hi, self.known_motion, self.known_pair,
                                           merge=self.ev.certified)
        if not (motions or pairs):
            return True
        # Certified: a few samples of the new plan first, then every new motion's
        # samples (cheap; a sampled collision is a certified one), so a refused
        # candidate costs no certificates.
        if self.ev.certified and self._collides_somewhere(P, lo, motions, pairs):
            return False
        if self.ev.certified:
            with self.ev.screening():
                if not self._all_valid(P, lo, motions, pairs):
                    return False
            if self.defer:
                return True
        return self._all_valid(P, lo, motions, pairs)

    def certify(self) -> str:
        """Certify the current plan's motions not yet certified (``defer``): ``ok``,
        ``refuted`` (a motion valid on its samples has no certificate; the evaluator
        keeps it as a collision, so screening refuses it from now on) or ``deadline``.

        Runs of steps along one line are certified as one motion, and step by
        step when that fails. Nothing to do without ``defer``.
        """
        if not self.defer:
            return "ok"
        P, K = self.paths, len(self.paths[0])
        motions, pairs = self._new_motions(P, 0, K - 1, self.certified_motion, self.certified_pair,
                                           merge=True)
        ev = self.ev
        try:
            for i, a, b in motions:
                self._check_time()
                if not ev.motion_valid(i, P[i][a], P[i][b]) and not (
                        b - a > 1 and all(ev.motion_valid(i, P[i][s], P[i][s + 1])
                                          for s in range(a, b))):
                    self.refuted += 1
                    return "refuted"
            for i, j, a, b in pairs:
                self._check_time()
                if not ev.arms_apart(i, P[i][a], P[i][b], j, P[j][a], P[j][b]) and not (
                        b - a > 1 and all(ev.arms_apart(i, P[i][s], P[i][s + 1], j, P[j][s], P[j][s + 1])
                                          for s in range(a, b))):
                    self.refuted += 1
                    return "refuted"
        except _OutOfTime:
            return "deadline"
        self._learn(P, 0, K - 1, self.certified_motion, self.certified_pair)
        return "ok"

    def _collides_somewhere(self, P: list[np.ndarray], lo: int, motions: list,
                            pairs: list) -> bool:
        """A sample of a new motion collides: samples ``screen_factor`` times farther
        apart than the resolution (:meth:`lazymapf.evaluator.Evaluator.samples_free`),
        each arm's motions (self, obstacles) first, then each arm pair's.

        A sound refusal under either checker: the samples lie on the motions,
        and the certified geometry contains the URDF geometry.
        """
        for i, a, b in motions:
            if not self._coarse_motion_free(i, P[i][lo + a], P[i][lo + b]):
                self.blame = (i,)
                return True
        for i, j, a, b in pairs:
            if not self._coarse_pair_free(i, j, P[i][lo + a], P[i][lo + b], P[j][lo + a],
                                          P[j][lo + b]):
                self.blame = (i, j)
                return True
        return False

    def _coarse_motion_free(self, i: int, q0: np.ndarray, q1: np.ndarray) -> bool:
        """Arm i's coarse samples along q0 -> q1 are free (``screen_factor`` times the
        resolution apart). A motion found free is not sampled again (candidates after a
        kept cut repeat most of their motions); a collision the evaluator keeps."""
        key = _motion_key(i, q0, q1)
        if key in self.coarse_free:
            return True
        self._check_time()
        if not self.ev.samples_free(i, q0, q1, self.settings.screen_factor * self.ev.resolution):
            return False
        self.coarse_free.add(key)
        return True

    def _coarse_pair_free(self, i: int, j: int, qi0: np.ndarray, qi1: np.ndarray,
                          qj0: np.ndarray, qj1: np.ndarray) -> bool:
        """:meth:`_coarse_motion_free` for arms i and j moving together over one step."""
        key = _pair_key(i, qi0, qi1, j, qj0, qj1)
        if key in self.coarse_free:
            return True
        self._check_time()
        if not self.ev.pair_samples_free(i, qi0, qi1, j, qj0, qj1,
                                         self.settings.screen_factor * self.ev.resolution):
            return False
        self.coarse_free.add(key)
        return True

    def _all_valid(self, P: list[np.ndarray], lo: int, motions: list, pairs: list) -> bool:
        # self and obstacles first: cheaper, and most refusals come from there
        for i, a, b in motions:
            self._check_time()
            if not self.ev.motion_valid(i, P[i][lo + a], P[i][lo + b]):
                self.blame = (i,)
                return False
        for i, j, a, b in pairs:
            self._check_time()
            if not self.ev.arms_apart(i, P[i][lo + a], P[i][lo + b], j, P[j][lo + a], P[j][lo + b]):
                self.blame = (i, j)
                return False
        return True

    def _runs(self, steps: np.ndarray, new: list[bool], merge: bool) -> list[tuple[int, int]]:
        """Step ranges [a, b) to check: each new step alone, or (``merge``) maximal runs of
        steps along one line that contain a new step."""
        if not merge:
            return [(s, s + 1) for s, fresh in enumerate(new) if fresh]
        cuts = [0] + [s + 1 for s in np.flatnonzero(~_along(steps))] + [len(new)]
        return [(a, b) for a, b in zip(cuts[:-1], cuts[1:]) if any(new[a:b])]

    def _accept(self, P: list[np.ndarray], lo: int, hi: int) -> None:
        self._set_plan(P)
        self._learn(P, lo, hi)
        self.shortcuts += 1

    def _set_plan(self, P: list[np.ndarray]) -> None:
        if self.defer:
            self.history.append(self.paths)
        self.paths = P
        self.cost = plan_cost(P)

    # -- grid ----------------------------------------------------------------
    def _with_instants(self, t0: float, t1: float) -> tuple[list[np.ndarray], int, int, bool, bool]:
        """A copy of the plan with grid points at instants t0 < t1 (in steps).

        Returns the paths, the grid indices of t0 and t1, and whether each was
        inserted (every arm at the same fraction of its step) or already a
        grid point.
        """
        K = len(self.paths[0])

        def split(t: float) -> tuple[int, float]:
            r = round(t)
            if abs(t - r) < _EPS_T:
                return int(min(max(r, 0), K - 1)), 0.0
            k = int(math.floor(t))
            f = t - k
            # no sliver steps: an instant within snap of a grid point is that grid point
            step = max(float(np.abs(p[k + 1] - p[k]).max(initial=0.0)) for p in self.paths)
            if f * step < self.snap:
                return k, 0.0
            if (1.0 - f) * step < self.snap:
                return k + 1, 0.0
            return k, f

        (k0, f0), (k1, f1) = split(t0), split(t1)
        out = []
        for p in self.paths:
            rows = [p[:k0 + 1]]
            if f0:
                rows.append((p[k0] + f0 * (p[k0 + 1] - p[k0]))[None])
            first = k0 + 1
            rows.append(p[first:k1 + 1])
            if f1:
                rows.append((p[k1] + f1 * (p[k1 + 1] - p[k1]))[None])
            rows.append(p[k1 + 1:])
            out.append(np.concatenate(rows, axis=0))
        a = k0 + (1 if f0 else 0)
        b = k1 + (1 if f0 else 0) + (1 if f1 else 0)
        return out, a, b, bool(f0), bool(f1)

    # -- candidates ----------------------------------------------------------
    # A candidate is (paths, lo, hi, gain): the whole new plan, the steps lo..hi-1 that
    # hold new motions, and how much shorter it is. Building one checks nothing.
    def arms_candidate(self, arms: Sequence[int], t0: float, t1: float, progress: bool,
                       joint: int | None = None):
        """Arms ``arms`` straight from instant t0 to t1; the others keep their motions.

        ``joint``: only that joint of each arm moves straight (a partial shortcut; the
        arm's other joints keep their motions). Under the L1 metric an arm's length
        is the sum of its joints' travels, so straightening the one joint that goes
        back and forth gains as much as straightening the arm, with a smaller change.
        """
        P, a, b, ins0, ins1 = self._with_instants(t0, t1)
        if b - a < 2:
            return None  # no grid point inside the window to move
        cols = slice(None) if joint is None else slice(joint, joint + 1)
        gain = 0.0
        for i in arms:
            seg = P[i][a:b + 1]
            lengths = np.abs(np.diff(seg, axis=0)).sum(axis=1)
            total = float(lengths.sum())
            if total <= 0.0:
                continue
            if progress:
                frac = np.concatenate([[0.0], np.cumsum(lengths) / total])
            else:
                frac = np.linspace(0.0, 1.0, b - a + 1)
            line = seg[0, cols] + frac[1:-1, None] * (seg[-1, cols] - seg[0, cols])
            if not np.array_equal(line, seg[1:-1, cols]):
                P[i] = P[i].copy()
                P[i][a + 1:b, cols] = line
                gain += total - path_length(P[i][a:b + 1])
        return P, a - (1 if ins0 else 0), b + (1 if ins1 else 0), gain

    def composite_candidate(self, t0: float, t1: float):
        """All arms along one straight composite motion from instant t0 to t1, re-discretised
        into steps no longer than the input's longest."""
        P, a, b, ins0, ins1 = self._with_instants(t0, t1)
        if b - a < 1:
            return None
        gain = sum(path_length(p[a:b + 1]) - float(np.abs(p[b] - p[a]).sum()) for p in P)
        span = max(float(np.abs(p[b] - p[a]).max(initial=0.0)) for p in P)
        m = max(1, math.ceil(span / self.step_len - 1e-9))
        frac = np.linspace(0.0, 1.0, m + 1)[1:-1, None]
        Q = [np.concatenate([p[:a + 1], p[a] + frac * (p[b] - p[a]), p[b:]], axis=0) for p in P]
        return Q, a - (1 if ins0 else 0), a + m + (1 if ins1 else 0), gain

    def attempt(self, candidate, min_gain: float | None = None) -> bool:
        """Keep ``candidate`` if it gains more than ``min_gain`` (default: the settings' share
        of the cost) and every motion it creates is valid."""
        self.attempts += 1
        if candidate is None:
            return False
        P, lo, hi, gain = candidate
        need = self.settings.min_gain * self.cost if min_gain is None else min_gain
        if not gain > need or not self._valid(P, lo, hi):
            return False
        self._accept(P, lo, hi)
        return True

    def try_arms(self, arms: Sequence[int], t0: float, t1: float, progress: bool) -> bool:
        """Arms ``arms`` straight from instant t0 to t1 (kept if valid and shorter)."""
        return self.attempt(self.arms_candidate(arms, t0, t1, progress))

    def try_composite(self, t0: float, t1: float, min_gain: float | None = None) -> bool:
        """All arms straight from instant t0 to t1 (kept if valid and shorter)."""
        return self.attempt(self.composite_candidate(t0, t1), min_gain)

    def draw(self):
        """The best of ``settings.draws`` random candidates, by gain (nothing checked yet)."""
        s = self.settings
        ex = np.clip(self.excess(), 0.0, None)
        end = len(self.paths[0]) - 1.0
        best = None
        for _ in range(s.draws):
            t0, t1 = np.sort(self.rng.uniform(0.0, end, size=2))
            if self.n > 1 and self.rng.random() < s.composite_share:
                cand = self.composite_candidate(float(t0), float(t1))
            else:
                i = int(self.rng.choice(self.n, p=ex / ex.sum()))
                cand = self.arms_candidate([i], float(t0), float(t1),
                                           progress=bool(self.rng.random() < 0.7))
            if cand is not None and (best is None or cand[3] > best[3]):
                best = cand
        return best

    # -- schedule ------------------------------------------------------------
    def excess(self) -> np.ndarray:
        """Per arm: how much longer its path is than its straight line."""
        return np.array([path_length(p) - float(np.abs(p[-1] - p[0]).sum()) for p in self.paths])

    def ranked(self, above: float = 0.0) -> list[tuple[float, int, int, int, int, int]]:
        """Whole-step window candidates, largest gain first: (gain, kind, arm, joint, a, b).

        kind 0: all arms straight over steps a..b (arm and joint -1); kind 1:
        arm ``arm`` alone (joint -1); kind 2: joint ``joint`` of arm ``arm``
        alone (the arm's other joints keep their motions). An arm's window must
        hold a grid point. Only minimal windows: moving either end inwards by one
        grid point loses gain, so a window never holds steps along which the
        candidate changes nothing (they would only cost checks). Only windows
        that gain more than ``above``. Computing them checks nothing.
        """
        P = self.paths
        K = len(P[0])
        eps = 1e-9 * max(self.cost, 1.0)
        floor = max(eps, float(above))

        def minimal(g: np.ndarray, first: int) -> np.ndarray:
            """Windows a < b (b - a >= ``first``) of the stacked (..., K, K) gains that gain
            more than ``floor`` and lose gain when either end moves inwards."""
            ok = np.triu(g > floor, first)
            ok[..., :-1, :] &= g[..., :-1, :] > g[..., 1:, :] + eps
            ok[..., :, 1:] &= g[..., :, 1:] > g[..., :, :-1] + eps
            return ok

        out: list[tuple[float, int, int, int, int, int]] = []
        comp = np.zeros((K, K))
        for i, p in enumerate(P):
            cum = np.concatenate([np.zeros((1, p.shape[1])), np.cumsum(np.abs(np.diff(p, axis=0)), axis=0)])
            # per joint, gj[j, a, b]: its travel over steps a..b minus the straight line's
            # (L1: the arm's gain is the sum over its joints)
            gj = (cum[None, :, :] - cum[:, None, :] - np.abs(p[:, None, :] - p[None, :, :])).transpose(2, 0, 1)
            g = gj.sum(axis=0)
            comp += g
            a, b = np.nonzero(minimal(g, 2))
            out += [(float(g[x, y]), 1, i, -1, int(x), int(y)) for x, y in zip(a, b)]
            j, a, b = np.nonzero(minimal(gj, 2))
            out += [(float(gj[z, x, y]), 2, i, int(z), int(x), int(y)) for z, x, y in zip(j, a, b)]
        a, b = np.nonzero(minimal(comp, 1))
        out += [(float(comp[x, y]), 0, -1, -1, int(x), int(y)) for x, y in zip(a, b)]
        out.sort(key=lambda c: (-c[0], c[1], c[2], c[3], c[4], c[5]))
        return out

    def window_candidate(self, kind: int, arm: int, joint: int, a: int, b: int, progress: bool):
        """The candidate of a :meth:`ranked` window (nothing checked yet)."""
        if kind == 0:
            return self.composite_candidate(float(a), float(b))
        return self.arms_candidate([arm], float(a), float(b), progress, None if kind == 1 else joint)

    def greedy(self) -> None:
        """Whole-step windows, the largest gain first, until none left gains ``min_progress``.

        A refused candidate is not asked again while the plan over its
        window is unchanged; its straight lines are checked before it is built
        (:meth:`_lines_free`); one arm's (or joint's) cut keeps the arm's progress
        (measured on the 3-5 Panda work cells: uniform spacing passed 1 of 498
        times where progress-preserving spacing had failed).
        """
        s = self.settings
        refused = self.refused_windows

        def content(arms: Sequence[int], a: int, b: int) -> bytes:
            return b"".join(self.paths[x][a:b + 1].tobytes() for x in arms)

        everyone = tuple(range(self.n))
        while self.attempts < s.max_attempts and not self._close_enough():
            need = s.min_progress * self.cost
            kept = False
            for gain, kind, i, j, a, b in self.ranked(above=need):
                window = (kind, i, j, a, b)
                if any(content(arms, a, b) == c for arms, c in refused.get(window, ())):
                    continue
                self._check_time()
                self.blame = everyone
                if not self._lines_free(kind, i, a, b):
                    self.attempts += 1
                else:
                    # one arm's (or joint's) cut keeps the arm's progress (the uniform
                    # spacing of the random phase almost never passes where this failed)
                    kept = self.attempt(self.window_candidate(kind, i, j, a, b, kind != 0),
                                        min_gain=need)
                    if kept:
                        break
                # one arm's (or joint's) candidate is made of that arm's window alone, so
                # it stays refused while the arms that refused it keep their motions there
                arms = everyone if kind == 0 else self.blame
                refused.setdefault(window, []).append((arms, content(arms, a, b)))
            if not kept:
                return

    def _lines_free(self, kind: int, arm: int, a: int, b: int) -> bool:
        """The straight lines a :meth:`ranked` window's candidate moves along are free on
        their coarse samples, checked before the candidate is built (certified evaluators,
        whose candidates get this coarse tier; else True).

        Kind 0 (all arms at once): every arm's line from grid point a to b and every arm
        pair's, which is all the candidate's coarse check; kind 1 (one arm): that arm's
        line, whatever the spacing of the arm on it; kind 2: nothing (the arm's other
        joints keep their motions, so its path is no one line). A line is one motion
        for the evaluator's caches, so windows that share it (an arm alone and all arms
        at once over the same steps) are sampled once.
        """
        if kind == 2 or not self.ev.certified:
            return True
        P = self.paths
        arms = range(self.n) if kind == 0 else (arm,)
        moving = [i for i in arms if not np.array_equal(P[i][a], P[i][b])]
        for i in moving:
            if not self._coarse_motion_free(i, P[i][a], P[i][b]):
                self.blame = (i,)
                return False
        if kind == 1:
            return True
        return all(self._coarse_pair_free(i, j, P[i][a], P[i][b], P[j][a], P[j][b])
                   for i, j in self.pairs if i in moving or j in moving)

    def _close_enough(self) -> bool:
        """Within ``tolerance`` of the lower bound (every arm straight), or no excess left."""
        s = self.settings
        return bool(self.excess().clip(0.0).sum() <= max(s.min_gain * self.cost,
                                                         s.tolerance * self.lower_bound))

    def run(self) -> str:
        K = len(self.paths[0])
        if K < 3 and self.excess().max(initial=0.0) <= self.settings.min_gain * self.cost:
            return "nothing"
        s = self.settings
        try:
            # the biggest cuts first, greedily over whole steps; then random windows
            self.greedy()
            patience, idle = s.patience_for(self.n), 0
            while idle < patience:
                if self.attempts >= s.max_attempts:
                    return "attempts"
                if self._close_enough():
                    return "converged"
                self._check_time()
                before = self.cost
                # checks only for a candidate worth them: small gains do not count as progress
                self.attempt(self.draw(), min_gain=s.min_progress * before)
                idle = 0 if self.cost < before else idle + 1
            return "converged"
        except _OutOfTime:
            return "deadline"

    def shorten(self, end: float) -> str:
        """The whole schedule: the cuts (until ``self.deadline``), dropping waits, the
        corner pass and re-spacing (until ``end``). Returns why it stopped.

        Deferred certification (``defer``) certifies the plan at checkpoints
        (:meth:`checkpoint`): half-way through the cuts' time (if they are still
        going; it may use all the time left, and the cuts then go on for half
        of what it leaves if their own time is up), after the cuts, and after
        the corners and re-spacing (which get half of what is left). Whatever
        happens, the plan left is certified: a bound too short to certify the
        cuts loses the cuts since the last checkpoint, not all of them.
        """
        cuts_end = self.deadline
        stopped = "deadline"
        if self.defer and not math.isinf(cuts_end):
            self.deadline = time.perf_counter() + 0.5 * (cuts_end - time.perf_counter())
            stopped = self.run()
            # this checkpoint may use all the time left (certificates it gets are kept
            # by the evaluator, so the next checkpoint does not ask them again)
            self.deadline = end
            if stopped == "deadline" and not self.checkpoint():
                return stopped
            # the cuts go on until their deadline, or (a long checkpoint: a refuted plan)
            # for half of what is left
            now = time.perf_counter()
            self.deadline = max(cuts_end, now + 0.5 * (end - now))
        if stopped == "deadline":
            stopped = self.run()
        self.deadline = end
        if stopped == "nothing":
            return stopped
        self.drop_waits()
        if not self.checkpoint():
            return "deadline"
        if self.defer and not math.isinf(end):
            # the corners' new motions are certified after them: half of what is left
            self.deadline = time.perf_counter() + 0.5 * (end - time.perf_counter())
        if not self.pull_corners():
            stopped = "deadline"
        self.respace()
        self.deadline = end
        return stopped if self.checkpoint() else "deadline"

    def checkpoint(self) -> bool:
        """Certify the plan (``defer``; else nothing to do); False: the deadline came
        first, and the plan is the last certified one.

        A refuted plan (a motion free on its samples has no certificate; the
        evaluator now keeps it as a collision) backs off to the latest plan kept
        since the last certified one that is still free on its samples, and
        certifies that: at worst the last certified plan itself.
        """
        while True:
            checked = self.certify()
            if checked == "ok":
                self.kept, self.history = self.paths, []
                return True
            if checked == "deadline":
                self.paths, self.history = self.kept, []
                return False
            self.paths = self.kept
            while self.history:
                h = self.history.pop()
                motions, pairs = self._new_motions(h, 0, len(h[0]) - 1, self.certified_motion,
                                                   self.certified_pair, merge=False)
                try:
                    with self.ev.screening():  # answered from what the evaluator knows
                        if self._all_valid(h, 0, motions, pairs):
                            self.paths = h
                            break
                except _OutOfTime:
                    self.paths, self.history = self.kept, []
                    return False
            # what the cuts take as valid from now on: the certified motions and this plan's
            self.known_motion, self.known_pair = set(self.certified_motion), set(self.certified_pair)
            self._learn(self.paths, 0, len(self.paths[0]) - 1)
            self.cost = plan_cost(self.paths)

    def pull_corners(self) -> bool:
        """One sweep that straightens the composite path across single corners (False: cut
        short by the deadline).

        From each grid point a, the composite motion a -> a+2 replaces the
        corner at a+1 when valid (never longer, by the triangle inequality);
        the sweep stays at a while that succeeds, so straight runs grow. Fewer
        corners make the timed trajectory faster: it stops at every corner.
        """
        a, tries = 0, 0
        limit = 4 * len(self.paths[0])
        try:
            while a < len(self.paths[0]) - 2 and tries < limit:
                comp = np.concatenate([p[a:a + 3] for p in self.paths], axis=1)
                if same_direction(comp[1] - comp[0], comp[2] - comp[1]):
                    a += 1
                    continue
                self._check_time()
                tries += 1
                if not self.try_composite(float(a), float(a + 2), min_gain=-1e-12):
                    a += 1
        except _OutOfTime:
            return False
        return True

    # -- clean-up ------------------------------------------------------------
    def drop_waits(self) -> None:
        """Remove steps in which no arm moves (the neighbouring motions stay as they are)."""
        comp = np.concatenate(self.paths, axis=1)
        rows = [0]
        for k in range(1, len(comp)):
            if np.any(comp[k] != comp[rows[-1]]):
                rows.append(k)
        self._set_plan([p[rows] for p in self.paths])

    def respace(self) -> None:
        """Re-space runs of steps along one straight composite line evenly.

        Steps no longer (max-norm) than the longest step of the input; the
        new steps are checked like any candidate, and a run whose new steps
        fail keeps its old grid.
        """
        dofs = [p.shape[1] for p in self.paths]
        comp = np.concatenate(self.paths, axis=1)
        K = len(comp)
        out = [comp[:1]]
        k = 0
        try:
            while k < K - 1:
                r = k + 1
                while r < K - 1 and same_direction(comp[k + 1] - comp[k], comp[r + 1] - comp[r]):
                    r += 1
                seg = comp[k:r + 1]
                span = float(np.abs(comp[r] - comp[k]).max())
                m = max(1, math.ceil(span / self.step_len - 1e-9))
                even = comp[k] + np.linspace(0.0, 1.0, m + 1)[:, None] * (comp[r] - comp[k])
                even[-1] = comp[r]
                if m != r - k or not np.allclose(even, seg, rtol=0.0, atol=1e-12):
                    cand = _split_columns(even, dofs)
                    if self._valid(cand, 0, m):
                        self._learn(cand, 0, m)
                        seg = even
                out.append(seg[1:])
                k = r
        except _OutOfTime:
            out.append(comp[k + 1:])
        self._set_plan(_split_columns(np.concatenate(out, axis=0), dofs))


def _along(steps: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Per pair of consecutive rows of ``steps``: both nonzero and along one line in one
    direction (:func:`lazymapf.metric.same_direction`, for all pairs at once)."""
    d0, d1 = steps[:-1], steps[1:]
    n0, n1 = np.abs(d0).max(axis=1, initial=0.0), np.abs(d1).max(axis=1, initial=0.0)
    dev = np.abs(d0 * n1[:, None] - d1 * n0[:, None]).max(axis=1, initial=0.0)
    return (n0 > 0.0) & (n1 > 0.0) & (dev <= tol * n0 * n1)


def _split_columns(comp: np.ndarray, dofs: Sequence[int]) -> list[np.ndarray]:
    return [np.ascontiguousarray(x) for x in np.split(comp, np.cumsum(dofs)[:-1], axis=1)]


def shortcut(paths: Sequence[np.ndarray], evaluator: Evaluator, *, deadline: float | None = None,
             time_budget: float | None = None, seed: int = 0,
             settings: ShortcutSettings | None = None) -> ShortcutResult:
    """Shorten a solved plan's synchronized waypoints under ``evaluator``.

    ``paths[i]`` is arm i's (K, dof_i) waypoint array, all of one K, valid
    under ``evaluator`` (as every planner's answer is). ``deadline`` is a
    ``time.perf_counter()`` instant, ``time_budget`` seconds from now (the
    earlier wins; neither: no time bound), counted after the evaluator's
    arm-pair checkers are built. Returns the shortened waypoints, never
    longer, with the same first and last waypoints.
    """
    settings = settings or ShortcutSettings()
    paths = [np.atleast_2d(np.asarray(p, dtype=float)) for p in paths]
    if len(paths) != evaluator.world.num_arms:
        raise ValueError(f"{len(paths)} paths for {evaluator.world.num_arms} arms")
    if len({len(p) for p in paths}) != 1 or len(paths[0]) == 0:
        raise ValueError("every path needs the same, non-zero number of waypoints")
    # Set-up is not shortcutting (as planners prepare before their clock starts): the
    # arm-pair checkers a composite planner never built are built now.
    evaluator.prepare(pairs=True)
    t_start = time.perf_counter()
    end = math.inf if deadline is None else float(deadline)
    if time_budget is not None:
        end = min(end, t_start + float(time_budget))
    before = evaluator.stats()
    raw_cost = plan_cost(paths)
    # the random cuts leave corner_share of the time to the corner pass
    cuts_end = end if math.isinf(end) else t_start + (1.0 - settings.corner_share) * (end - t_start)
    sc = Shortcutter(paths, evaluator, cuts_end, np.random.default_rng(seed), settings)
    stopped = sc.shorten(end)
    out = sc.paths
    cost = plan_cost(out)
    if cost > raw_cost:  # float round-off on a plan it could not shorten
        out, cost = [p.copy() for p in paths], raw_cost
    for p, q in zip(out, paths):
        p[0], p[-1] = q[0], q[-1]
    stats = evaluator.stats().minus(before)
    elapsed = time.perf_counter() - t_start
    stats.time_s = elapsed
    return ShortcutResult(out, raw_cost, cost, sc.shortcuts, sc.attempts, elapsed, stats, stopped)
