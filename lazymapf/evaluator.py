"""The edge evaluator: every planner's one source of collision answers.

Pinocchio kinematics and Coal collision queries through a broadphase
manager. Motions go to one kind of motion checker, picked when the evaluator
is built: sampled (swept interpolation, samples at most ``resolution`` apart
in the max-norm, endpoints included, bisection order, stopping at the first
collision) or certified (:mod:`lazymapf.certified`); both answer
``motion_free(q0, q1) -> (free, configurations visited)``. Which geometry
pairs a check looks at is the world's rule (:meth:`World.checked_model`).
Motion results are cached per arm and configuration pair, arm-arm results
per motion pair; cache hits are counted apart from real evaluations. Each
check's verdicts of single configurations (a motion's endpoints, and
configurations checked alone) are kept too: a roadmap vertex ends many
motions, and a motion whose endpoint is known to collide is refused without a
check, one whose endpoints are known free checks only its other samples (the
same verdict; ``Stats.config_checks`` counts the configurations really checked).

A certified evaluator can also *screen* (:meth:`Evaluator.screening`): inside
that context, motions and arm pairs not yet certified are answered by the
sampled check, a collision it finds is recorded as a certified collision (the
samples lie on the motion and the certified geometry contains the URDF
meshes), and a "free" stays provisional until :meth:`Evaluator.motion_valid`
or :meth:`Evaluator.arms_apart` certify it outside the context. Roadmap
planners search while screening and certify only their answer
(:meth:`lazymapf.problem.Planner.plan`).

Arm-arm checks first go through a sound pre-filter
(:class:`lazymapf.pairfilter.PairFilter`): arms whose reach spheres never
meet, and motions whose bounding spheres provably stay apart, are answered
"apart" without the exact check. ``Stats.pair_checks`` counts exact checks
only, ``Stats.pair_filtered`` the answers the filter gave.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from functools import cached_property, partial
from itertools import combinations
from typing import TYPE_CHECKING, Protocol

import numpy as np
import pinocchio as pin

from .interpolation import many_motion_samples, motion_samples
from .result import Stats
from .world import World

if TYPE_CHECKING:
    from .certified import FirstGrid, SweptSampleCertifier
    from .pairfilter import PairFilter

DEFAULT_RESOLUTION = 0.05


class CollisionChecker:
    """One Pinocchio model and geometry model with an explicit pair set.

    Answers "is anything in collision at q?" through a dynamic AABB tree
    broadphase, with contact computation off. Whole motions go to Pinocchio's
    batched check in one call: measured on a Panda among 8 boxes, 0.155 ms per
    roadmap edge against 0.216 ms for a Python loop over the samples, and
    0.114 ms with two threads.
    """

    def __init__(self, model: pin.Model, geom: pin.GeometryModel, pairs: list[tuple[str, str]],
                 threads: int = 1, memo: bool = False):
        self.model = model
        self.geom = geom
        geom.removeAllCollisionPairs()
        for a, b in pairs:
            geom.addCollisionPair(pin.CollisionPair(geom.getGeometryId(a), geom.getGeometryId(b)))
        self.num_pairs = len(pairs)
        self.data = model.createData()
        self.threads = max(1, int(threads))
        self._pool = (pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(model, geom, self.threads)
                      if self.num_pairs else None)
        # With ``memo``: whether a configuration collides, by its bytes, for the
        # configurations checked alone or as a motion's endpoint. A roadmap vertex
        # is the endpoint of every motion to or from it, and the same bytes always
        # get the same verdict, so a check answered here is the check's answer.
        self.known: dict[bytes, bool] | None = {} if memo else None

    # Single configurations go through a broadphase manager of their own, built on
    # first use: an arm-pair checker mostly checks motions (the pool above), and on a
    # ring of eight arms most pair checkers never check a single configuration.
    @cached_property
    def gdata(self) -> pin.GeometryData:
        """Geometry data of single-configuration checks (contacts off), built on first use."""
        gdata = self.geom.createData()
        for req in gdata.collisionRequests:
            req.enable_contact = False
            req.num_max_contacts = 1
        return gdata

    @cached_property
    def manager(self):
        """The broadphase manager of single-configuration checks (None without pairs),
        built on first use."""
        if not self.num_pairs:
            return None
        return pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(self.model, self.geom, self.gdata)

    def collides(self, q: np.ndarray) -> bool:
        if self.manager is None:
            return False
        return bool(pin.computeCollisions(self.model, self.data, self.manager, q, True))

    def collides_memo(self, q: np.ndarray) -> tuple[bool, int]:
        """(collides, configurations really checked: 0 or 1): :meth:`collides`, through
        the memo when there is one."""
        known = self.known
        if known is None:
            return self.collides(q), 1
        key = _key(q)
        hit = known.get(key)
        if hit is not None:
            return hit, 0
        hit = known[key] = self.collides(q)
        return hit, 1

    def first_collision(self, samples: np.ndarray) -> tuple[bool, int]:
        """Check configurations (rows) in order, stopping at the first collision.

        Returns (any collision, configurations checked).
        """
        if self._pool is None or not len(samples):
            return False, len(samples)
        hit = pin.computeCollisionsInParallel(self.threads, self._pool,
                                              np.asfortranarray(samples.T), True, True).tolist()
        if True in hit:  # a list: ~10x cheaper than numpy's search for a few samples
            return True, hit.index(True) + 1
        return False, len(samples)

    def collisions(self, samples: np.ndarray) -> np.ndarray:
        """Whether each configuration (row) collides, all checked in one batched call."""
        if self._pool is None:
            return np.zeros(len(samples), dtype=bool)
        return np.asarray(pin.computeCollisionsInParallel(self.threads, self._pool,
                                                          np.asfortranarray(samples.T), True, False),
                          dtype=bool)

    def colliding_pairs(self, q: np.ndarray) -> list[tuple[str, str]]:
        """Every colliding pair at q, by geometry name (for error messages and tests)."""
        if not self.num_pairs:
            return []
        pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, False)
        out = []
        for k, pair in enumerate(self.geom.collisionPairs):
            if self.gdata.collisionResults[k].isCollision():
                out.append((self.geom.geometryObjects[pair.first].name,
                            self.geom.geometryObjects[pair.second].name))
        return out


class SampledChecker:
    """Motion checks by swept interpolation on the URDF collision geometry.

    Samples at most ``resolution`` apart in the max-norm, endpoints included,
    in bisection order, stopping at the first collision. A composite vector
    (several arms' joints side by side) gets one common grid, fine enough for
    the arm that moves most.
    """

    certified = False

    def __init__(self, collision: CollisionChecker, resolution: float):
        self.collision = collision
        self.resolution = float(resolution)

    def config_free(self, q: np.ndarray) -> bool:
        return not self.collision.collides(np.asarray(q, dtype=float))

    def motion_free(self, q0: np.ndarray, q1: np.ndarray,
                    spacing: float | None = None) -> tuple[bool, int]:
        """(free, configurations checked) for the straight motion q0 -> q1, sampled at most
        ``spacing`` apart (default: the resolution)."""
        samples = motion_samples(np.asarray(q0, dtype=float), np.asarray(q1, dtype=float),
                                 self.resolution if spacing is None else spacing)
        collision = self.collision
        known = collision.known
        if known is None:
            hit, checked = collision.first_collision(samples)
            return not hit, checked
        # Rows 0 and 1 are the far endpoint and the start (bisection order): the
        # configurations this motion shares with others, whose verdicts the memo may
        # hold. The other samples are checked in their order, as without the memo.
        k_end, k_start = samples[0].tobytes(), samples[1].tobytes()
        end, start = known.get(k_end), known.get(k_start)
        if end or start:
            return False, 0
        if end is None:
            unknown = [k_end] if start is not None else [k_end, k_start]
            if start is not None:
                samples[1] = samples[0]  # the far endpoint, then the rest: skip the start
                samples = samples[1:]
        else:
            unknown = [] if start is not None else [k_start]
            samples = samples[1:] if start is None else samples[2:]
        hit, checked = collision.first_collision(samples)
        # The unknown endpoints are the first rows checked. In order, every row before
        # the first collision was checked and is free; a parallel check may skip rows,
        # so of a colliding motion only its hit is known.
        in_order = not hit or collision.threads == 1
        for pos, key in enumerate(unknown):
            if hit and pos == checked - 1:
                known[key] = True
            elif pos < checked and in_order:
                known[key] = False
        return not hit, checked

    def motions_free(self, q0: np.ndarray, q1: np.ndarray) -> tuple[np.ndarray, int]:
        """(free mask, configurations checked) of the motions ``q0[k] -> q1[k]``.

        The same samples as :meth:`motion_free` of each, all in one batched
        call without early stop: for many motions that are mostly free (a
        roadmap's edges) the per-call overhead, not the checks, is what this saves.
        """
        samples, starts = many_motion_samples(q0, q1, self.resolution)
        if not len(samples):
            return np.ones(0, dtype=bool), 0
        hit = self.collision.collisions(samples)
        return ~np.logical_or.reduceat(hit, starts[:-1]), len(samples)


class CertifiedMotions:
    """Certified motion checks, the cheapest certificate first.

    1. One batched collision check of the conservative geometry, each moving
       geometry inflated by half of how far it can move between samples
       (:class:`~lazymapf.certified.SweptSampleCertifier`, coarse: few
       samples, up to 5 cm of inflation): certifies most free motions at about
       the price of the sampled check.
    2. The sampled check on the URDF geometry: a sample in collision is a
       collision of the motion (most rejected motions end here, cheaply).
    3. The inflated check again, refined where it fails: the intervals next to
       touching samples are halved, with half the inflation, until all are
       certified (:meth:`~lazymapf.certified.SweptSampleCertifier.refined_free`;
       the pairs of one arm that share most of their chain, a wrist and its
       flange, checked apart, each with its own margin). A motion passing a few
       mm from something costs samples only near that place. The samples step 1
       passed (and, without split pairs, the one it stopped at) are not checked
       again.
    4. Conservative advancement with Coal distances
       (:class:`~lazymapf.certified.CertifiedChecker`): the final word, where
       step 3 gives up (hulls touching at a sample, or past its budget).

    Every "free" comes from a sound certificate, and every "not free" from a
    real collision or from step 4, so this accepts at least what step 4 alone
    does.

    Step 4's checker, the dearest to build (10-25 ms), is built on first use
    (``exact`` is a factory): a search that screens certifies only its
    answer, and most of its motions and arm pairs pass steps 1-3 (on a ring of
    ten arms 4 of the 40 checkers ever need step 4).
    """

    certified = True

    def __init__(self, swept: SweptSampleCertifier, sampled: SampledChecker,
                 exact: Callable[[], MotionChecker]):
        self.swept = swept
        self.sampled = sampled
        self._make_exact = exact

    @cached_property
    def exact(self) -> MotionChecker:
        return self._make_exact()

    def config_free(self, q: np.ndarray) -> bool:
        return self.exact.config_free(q)

    def motion_free(self, q0: np.ndarray, q1: np.ndarray, screened: bool = False) -> tuple[bool, int]:
        """(free, configurations visited). ``screened``: the motion passed a deferred
        search's screen (its samples at the screen's spacing are free), so it is most
        likely free and step 3 goes before step 2 (the same answer either way: step 3
        certifies no motion with a sample in collision); otherwise step 2 rejects
        colliding motions first."""
        ok, visited, first = self.swept.first_try(q0, q1)
        if ok:
            return True, visited
        steps = (self._refined, self._sampled) if screened else (self._sampled, self._refined)
        for step in steps:
            verdict, n = step(q0, q1, first)
            visited += n
            if verdict is not None:
                return verdict, visited
        ok, n = self.exact.motion_free(q0, q1)
        return ok, visited + n

    def _sampled(self, q0: np.ndarray, q1: np.ndarray, first: FirstGrid | None) -> tuple[bool | None, int]:
        """Step 2: False when a sample collides, None (undecided) otherwise."""
        ok, n = self.sampled.motion_free(q0, q1)
        return (None if ok else False), n

    def _refined(self, q0: np.ndarray, q1: np.ndarray, first: FirstGrid | None) -> tuple[bool | None, int]:
        """Step 3: True when certified, None (undecided) otherwise; step 1's samples are
        not checked again (``first``)."""
        ok, n = self.swept.refined_free(q0, q1, first=first)
        return (True if ok else None), n


class MotionChecker(Protocol):
    """What the evaluator asks of a motion checker (sampled or certified): one
    model of some arms, its geometry pairs set once."""

    certified: bool

    def config_free(self, q: np.ndarray) -> bool: ...

    def motion_free(self, q0: np.ndarray, q1: np.ndarray) -> tuple[bool, int]:
        """(free, configurations visited) for the straight motion q0 -> q1."""
        ...


Scope = tuple[tuple[int, ...], bool]
"""(arms, environment) of a check, as :meth:`World.checked_model` takes them."""


_F64 = np.dtype(np.float64)


def _key(q: np.ndarray) -> bytes:
    if type(q) is np.ndarray and q.dtype is _F64:
        return q.tobytes()  # C order, contiguous or not: the same bytes, without a copy first
    return np.ascontiguousarray(q, dtype=np.float64).tobytes()


def _motion_key(i: int, q0: np.ndarray, q1: np.ndarray) -> tuple:
    """The cache key of arm i's motion, the same for either direction."""
    k0, k1 = _key(q0), _key(q1)
    return (i, k0, k1) if k0 <= k1 else (i, k1, k0)


def _pair_key(i: int, qi0: np.ndarray, qi1: np.ndarray, k: int, qk0: np.ndarray,
              qk1: np.ndarray) -> tuple:
    """The cache key of arms i < k moving together over one step."""
    return (i, k, _key(qi0), _key(qi1), _key(qk0), _key(qk1))


class Evaluator:
    """Collision answers for one world.

    ``motion_valid(i, q0, q1)``: arm i moving straight from q0 to q1 is free of
    self-collision and of the obstacles. ``arms_apart(i, ..., k, ...)``: arms i
    and k do not touch while both move over one time step on a common grid.
    ``composite_*``: all arms at once (self, obstacles and every pair), for
    planners in the composite space.

    Motions go to one kind of checker, chosen here once: sampled (swept
    interpolation at ``resolution``) or ``certified`` (conservative
    advancement, :mod:`lazymapf.certified`). Configurations are always checked
    on the URDF collision geometry. With ``pair_filter`` (the default) arm
    pairs that provably stay apart skip the exact check
    (:mod:`lazymapf.pairfilter`); the answers are the same either way.
    ``cache=False`` keeps no motion, pair or configuration answers (each check
    is done afresh: for timing a check, or comparing with one).
    """

    def __init__(self, world: World, resolution: float = DEFAULT_RESOLUTION, cache: bool = True,
                 threads: int = 1, certified: bool = False, pair_filter: bool = True):
        if not resolution > 0:
            raise ValueError(f"resolution must be positive, got {resolution}")
        self.world = world
        self.threads = threads
        self.certified = bool(certified)
        self.resolution = float(resolution)
        self.cache_enabled = cache
        # Real work only: time_s is the time spent in collision checks.
        self.counters = Stats()
        self._motion_cache: dict[tuple, bool] = {}
        self._pair_cache: dict[tuple, bool] = {}
        # Screening (certified evaluators only): motions and pairs whose samples
        # are free but which are not certified yet. A sampled collision goes
        # straight to the caches above (it is a certified collision too).
        self.screening_active = False
        self._screen_spacing: float | None = None
        self._screened: dict[tuple, bool] = {}
        self._screened_pairs: dict[tuple, bool] = {}
        self._collision: dict[Scope, CollisionChecker] = {}
        self._motions: dict[Scope, MotionChecker] = {}
        self._make_motions = self._certified_checker if self.certified else self._sampled_checker
        self.pair_filter_enabled = bool(pair_filter)
        self._filter: PairFilter | None = None
        self._arm = [self._motion_checker(((i,), True)) for i in range(world.num_arms)]
        self._arm_sampled = [getattr(c, "sampled", c) for c in self._arm]  # the screening tier
        all_arms = tuple(range(world.num_arms))
        self._composite_scope: Scope = (all_arms, True)

    def prepare(self, pairs: bool = False, composite: bool = False,
                certificates: bool = False) -> None:
        """Build the arm-pair or composite checkers now (idempotent).

        Planners call this before starting their clock, so that their time
        counts checks, not set-up (a few ms per arm pair, ~40 ms for five arms'
        composite); anything not prepared is built on first use. The
        conservative-advancement step of certified checkers stays on first use
        (see :class:`CertifiedMotions`: few motions need it), but for the
        composite, whose motions are always certified. ``certificates``
        (certified evaluators): build that step too for the arms and the
        prepared pairs (10-25 ms each), for timing queries without any
        one-off set-up.
        """
        if pairs:
            self._pair_filter()
            for i, k in combinations(range(self.world.num_arms), 2):
                if self.arms_can_touch(i, k):
                    self._motion_checker(((i, k), False))
        if composite:
            self._collision_checker(self._composite_scope)
            checker = self._motion_checker(self._composite_scope)
            if isinstance(checker, CertifiedMotions):
                checker.exact  # noqa: B018 (a cached property: built now)
        if certificates:
            for checker in self._motions.values():
                if isinstance(checker, CertifiedMotions):
                    checker.exact  # noqa: B018 (a cached property: built now)

    @property
    def screen_spacing(self) -> float | None:
        """The active screen's sample spacing (None: not screening, or at the resolution)."""
        return self._screen_spacing if self.screening_active else None

    @contextmanager
    def screening(self, spacing: float | None = None) -> Iterator[None]:
        """Answer motions and pairs by the sampled check until certified (certified evaluators).

        Inside, ``motion_valid`` and ``arms_apart`` answer "free" for a motion
        whose samples, at most ``spacing`` apart (default: the resolution), are
        free and that is not known to collide; outside, they certify as always.
        A sampled collision is a certified collision at any spacing, so a search
        on screened answers never drops a certified-free motion. A coarser
        screen checks fewer samples per motion and lets more colliding motions
        through, to fail their certificate later. No-op for a sampled evaluator
        (and inside a screening already active: its spacing holds). Composite
        motions are always certified.
        """
        if not self.certified or self.screening_active:
            yield
            return
        if spacing is not None and not spacing > 0:
            raise ValueError(f"screening spacing must be positive, got {spacing}")
        self.screening_active = True
        self._screen_spacing = spacing
        try:
            yield
        finally:
            self.screening_active = False
            self._screen_spacing = None

    @contextmanager
    def certifying(self) -> Iterator[None]:
        """Certify inside :meth:`screening`: motions and pairs are answered as outside it.

        For a planner's fallback that must hand over a certified answer at once
        (:func:`lazymapf.completion.composite_rrtconnect`) instead of leaving it
        to the deferred certification of the whole answer.
        """
        was = self.screening_active
        self.screening_active = False
        try:
            yield
        finally:
            self.screening_active = was

    # -- building ---------------------------------------------------------
    def _collision_checker(self, scope: Scope) -> CollisionChecker:
        """The URDF-geometry checker of a scope (configurations, reports, sampled motions)."""
        checker = self._collision.get(scope)
        if checker is None:
            model, geom, pairs = self.world.checked_model(*scope)
            checker = self._collision[scope] = CollisionChecker(model, geom, pairs, self.threads,
                                                                memo=self.cache_enabled)
            if scope[1]:
                checker.manager  # noqa: B018 (one arm's checks include single configurations: now)
        return checker

    def _motion_checker(self, scope: Scope) -> MotionChecker:
        checker = self._motions.get(scope)
        if checker is None:
            checker = self._motions[scope] = self._make_motions(scope)
        return checker

    def _sampled_checker(self, scope: Scope) -> MotionChecker:
        return SampledChecker(self._collision_checker(scope), self.resolution)

    def _certified_checker(self, scope: Scope) -> MotionChecker:
        from .certified import certified_checker, swept_certifier

        sampled = SampledChecker(self._collision_checker(scope), self.resolution)
        return CertifiedMotions(swept_certifier(self.world, *scope), sampled,
                                partial(certified_checker, self.world, *scope))

    def _timed_motion(self, checker: MotionChecker, q0: np.ndarray, q1: np.ndarray,
                      **kwargs: float | bool | None) -> bool:
        """One real motion check, its time and visited configurations counted."""
        t0 = time.perf_counter()
        ok, checked = checker.motion_free(q0, q1, **kwargs)
        self.counters.config_checks += checked
        self.counters.time_s += time.perf_counter() - t0
        return ok

    # -- single arm -------------------------------------------------------
    def config_valid(self, i: int, q: np.ndarray) -> bool:
        """Arm i at q is free of self-collision and of the obstacles."""
        t0 = time.perf_counter()
        hit, checked = self._collision_checker(((i,), True)).collides_memo(np.asarray(q, dtype=float))
        self.counters.config_checks += checked
        self.counters.time_s += time.perf_counter() - t0
        return not hit

    def collision_report(self, i: int, q: np.ndarray) -> list[tuple[str, str]]:
        """The colliding geometry pairs of arm i at q (empty when free)."""
        return self._collision_checker(((i,), True)).colliding_pairs(np.asarray(q, dtype=float))

    def motion_valid(self, i: int, q0: np.ndarray, q1: np.ndarray) -> bool:
        """Arm i moving straight from q0 to q1 is free (one edge evaluation, cached).

        While :meth:`screening`, a motion not yet certified is answered by its
        samples (and certified later, on a call outside the context).
        """
        key = _motion_key(i, q0, q1)
        if self.cache_enabled:
            hit = self._motion_cache.get(key)
            if hit is not None:
                self.counters.cache_hits += 1
                return hit
        screened = self._screened.get(key)
        if self.screening_active:
            if screened is not None:
                self.counters.cache_hits += 1
                return screened
            self.counters.edge_evaluations += 1
            ok = self._timed_motion(self._arm_sampled[i], q0, q1, spacing=self._screen_spacing)
            if ok:
                self._screened[key] = True
            else:
                self._motion_cache[key] = False
            return ok
        self.counters.edge_evaluations += 1
        if screened:
            self.counters.certifications += 1
        # a motion that passed the screen is most likely free: certificate first (CertifiedMotions)
        ok = (self._timed_motion(self._arm[i], q0, q1, screened=True) if screened
              else self._timed_motion(self._arm[i], q0, q1))
        if screened:
            self._screened[key] = ok  # a failed certificate is seen by later screening
        if self.cache_enabled or screened is not None:
            self._motion_cache[key] = ok
        return ok

    def motions_valid(self, i: int, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """:meth:`motion_valid` of the motions ``q0[k] -> q1[k]`` of arm i (rows), uncached.

        A sampled evaluator checks them all in one batched call (a roadmap's
        edges at build time); a certified one certifies them one by one.
        """
        q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        checker = self._arm[i]
        if checker.certified:
            return np.fromiter((self.motion_valid(i, a, b) for a, b in zip(q0, q1)),
                               dtype=bool, count=len(q0))
        t0 = time.perf_counter()
        free, checked = checker.motions_free(q0, q1)
        self.counters.edge_evaluations += len(q0)
        self.counters.config_checks += checked
        self.counters.time_s += time.perf_counter() - t0
        return free

    def _samples_free(self, scope: Scope, q0: np.ndarray, q1: np.ndarray,
                      spacing: float | None = None) -> bool:
        """The sampled check of a scope's motion (the screening tier of a certified checker)."""
        checker = self._motion_checker(scope)
        return self._timed_motion(getattr(checker, "sampled", checker), q0, q1, spacing=spacing)

    def samples_free(self, i: int, q0: np.ndarray, q1: np.ndarray,
                     spacing: float | None = None) -> bool:
        """Arm i's samples along q0 -> q1, at most ``spacing`` apart (default: the
        resolution), are free of self-collision and of the obstacles.

        URDF geometry, nothing certified: the sampled check (and the screening
        tier of a certified evaluator). A motion already evaluated is answered
        from the cache. A sample in collision is a collision of the motion under
        either checker, so a coarse ``spacing`` refuses motions cheaply; with a
        certified evaluator the collision is cached as the motion's answer.
        """
        key = _motion_key(i, q0, q1)
        hit = self._motion_cache.get(key)
        if hit is not None:
            self.counters.cache_hits += 1
            return hit
        ok = self._samples_free(((i,), True), np.asarray(q0, dtype=float),
                                np.asarray(q1, dtype=float), spacing)
        if not ok and self.certified:
            self._motion_cache[key] = False
        return ok

    def evaluated_motions(self, i: int | None = None) -> set[tuple[bytes, bytes]]:
        """The configuration pairs whose motions were really evaluated (cache keys,
        screened ones included)."""
        return {(k0, k1) for (a, k0, k1) in (*self._motion_cache, *self._screened)
                if i is None or a == i}

    # -- arm pairs --------------------------------------------------------
    def _pair_filter(self) -> PairFilter | None:
        if self._filter is None and self.pair_filter_enabled:
            from .pairfilter import PairFilter  # conservative hulls: built on first use

            t0 = time.perf_counter()
            self._filter = PairFilter(self.world)
            self.counters.time_s += time.perf_counter() - t0
        return self._filter

    def arms_can_touch(self, i: int, k: int) -> bool:
        """False when arms i and k can never touch, whatever their joint values
        (their reach spheres do not meet): callers may skip the pair entirely."""
        pf = self._pair_filter()
        return pf is None or pf.can_touch(i, k)

    def arms_apart(self, i: int, qi0: np.ndarray, qi1: np.ndarray,
                   k: int, qk0: np.ndarray, qk1: np.ndarray) -> bool:
        """Arms i and k stay apart while moving simultaneously over one step."""
        pf = self._filter if self._filter is not None else self._pair_filter()
        if pf is not None and not pf.can_touch(i, k):
            self.counters.pair_filtered += 1
            return True
        if i > k:
            i, qi0, qi1, k, qk0, qk1 = k, qk0, qk1, i, qi0, qi1
        key = _pair_key(i, qi0, qi1, k, qk0, qk1)
        if self.cache_enabled:
            hit = self._pair_cache.get(key)
            if hit is not None:
                self.counters.pair_cache_hits += 1
                return hit
        screened = self._screened_pairs.get(key)
        if screened is not None and self.screening_active:
            self.counters.pair_cache_hits += 1
            return screened
        if pf is not None and screened is None:
            t0 = time.perf_counter()
            apart = pf.apart(i, qi0, qi1, k, qk0, qk1)
            self.counters.time_s += time.perf_counter() - t0
            if apart:
                self.counters.pair_filtered += 1
                if self.cache_enabled:
                    self._pair_cache[key] = True
                return True
        self.counters.pair_checks += 1
        checker = self._motion_checker(((i, k), False))
        q0, q1 = np.concatenate([qi0, qk0]), np.concatenate([qi1, qk1])
        if self.screening_active:
            ok = self._samples_free(((i, k), False), q0, q1, self._screen_spacing)
            if ok:
                self._screened_pairs[key] = True
            else:
                self._pair_cache[key] = False
            return ok
        if screened:
            self.counters.pair_certifications += 1
        ok = (self._timed_motion(checker, q0, q1, screened=True) if screened
              else self._timed_motion(checker, q0, q1))
        if screened:
            self._screened_pairs[key] = ok
        if self.cache_enabled or screened is not None:
            self._pair_cache[key] = ok
        return ok

    def pair_samples_free(self, i: int, qi0: np.ndarray, qi1: np.ndarray, k: int,
                          qk0: np.ndarray, qk1: np.ndarray, spacing: float | None = None) -> bool:
        """:meth:`samples_free` for arms i and k moving simultaneously over one step:
        no sample on their common grid, at most ``spacing`` apart, has them touch."""
        if not self.arms_can_touch(i, k):
            return True
        if i > k:
            i, qi0, qi1, k, qk0, qk1 = k, qk0, qk1, i, qi0, qi1
        key = _pair_key(i, qi0, qi1, k, qk0, qk1)
        hit = self._pair_cache.get(key)
        if hit is not None:
            self.counters.pair_cache_hits += 1
            return hit
        ok = self._samples_free(((i, k), False), np.concatenate([qi0, qk0]),
                                np.concatenate([qi1, qk1]), spacing)
        if not ok and self.certified:
            self._pair_cache[key] = False
        return ok

    def pair_config_valid(self, i: int, qi: np.ndarray, k: int, qk: np.ndarray) -> bool:
        """Arms i and k at qi and qk do not touch (one configuration, URDF geometry)."""
        if not self.arms_can_touch(i, k):
            return True
        if i > k:
            i, qi, k, qk = k, qk, i, qi
        t0 = time.perf_counter()
        self.counters.config_checks += 1
        ok = not self._collision_checker(((i, k), False)).collides(np.concatenate([qi, qk]))
        self.counters.time_s += time.perf_counter() - t0
        return ok

    def pair_report(self, i: int, qi: np.ndarray, k: int, qk: np.ndarray) -> list[tuple[str, str]]:
        if i > k:
            i, qi, k, qk = k, qk, i, qi
        return self._collision_checker(((i, k), False)).colliding_pairs(np.concatenate([qi, qk]))

    # -- composite (all arms at once) -------------------------------------
    def composite_config_valid(self, q: np.ndarray) -> bool:
        t0 = time.perf_counter()
        self.counters.config_checks += 1
        ok = not self._collision_checker(self._composite_scope).collides(np.asarray(q, dtype=float))
        self.counters.time_s += time.perf_counter() - t0
        return ok

    def composite_motion_valid(self, q0: np.ndarray, q1: np.ndarray) -> bool:
        """All arms moving straight from q0 to q1 together (one edge evaluation, not cached).

        The max-norm over the composite vector bounds every arm's step, so this
        is the same common-grid rule as the arm-pair check.
        """
        self.counters.edge_evaluations += 1
        return self._timed_motion(self._motion_checker(self._composite_scope), q0, q1)

    # -- bookkeeping ------------------------------------------------------
    def stats(self) -> Stats:
        """A snapshot of the counters (``time_s``: time spent in collision checks)."""
        return replace(self.counters)

    def clear_cache(self) -> None:
        for checker in self._collision.values():
            if checker.known is not None:
                checker.known.clear()
        self._motion_cache.clear()
        self._pair_cache.clear()
        self._screened.clear()
        self._screened_pairs.clear()
