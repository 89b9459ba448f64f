"""The edge evaluator: every planner's one source of collision answers.

Pinocchio kinematics and Coal collision queries through a broadphase
manager; motions are checked by swept interpolation (samples at most
``resolution`` apart in the max-norm, endpoints included, bisection order,
stopping at the first collision). Motion results are cached per arm and
configuration pair, arm-arm results per motion pair; cache hits are
counted apart from real evaluations.
"""

from __future__ import annotations

import time
from dataclasses import replace
from itertools import combinations

import numpy as np
import pinocchio as pin

from .interpolation import joint_samples, motion_samples
from .result import Stats
from .world import World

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
                 threads: int = 1):
        self.model = model
        self.geom = geom
        geom.removeAllCollisionPairs()
        for a, b in pairs:
            geom.addCollisionPair(pin.CollisionPair(geom.getGeometryId(a), geom.getGeometryId(b)))
        self.num_pairs = len(pairs)
        self.data = model.createData()
        self.gdata = geom.createData()
        for req in self.gdata.collisionRequests:
            req.enable_contact = False
            req.num_max_contacts = 1
        self.manager = (pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(model, geom, self.gdata)
                        if self.num_pairs else None)
        self.threads = max(1, int(threads))
        self._pool = (pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(model, geom, self.threads)
                      if self.num_pairs else None)

    def collides(self, q: np.ndarray) -> bool:
        if self.manager is None:
            return False
        return bool(pin.computeCollisions(self.model, self.data, self.manager, q, True))

    def first_collision(self, samples: np.ndarray) -> tuple[bool, int]:
        """Check configurations (rows) in order, stopping at the first collision.

        Returns (any collision, configurations checked).
        """
        if self._pool is None:
            return False, len(samples)
        hit = pin.computeCollisionsInParallel(self.threads, self._pool,
                                              np.asfortranarray(samples.T), True, True)
        idx = np.flatnonzero(hit)
        if idx.size:
            return True, int(idx[0]) + 1
        return False, len(samples)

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


def _key(q: np.ndarray) -> bytes:
    return np.ascontiguousarray(q, dtype=np.float64).tobytes()


class Evaluator:
    """Collision answers for one world.

    ``motion_valid(i, q0, q1)``: arm i moving straight from q0 to q1 is free of
    self-collision and of the obstacles. ``arms_apart(i, ..., k, ...)``: arms i
    and k do not touch while both move over one time step on a common grid.
    ``composite_*``: all arms at once (self, obstacles and every pair), for
    planners in the composite space.
    """

    def __init__(self, world: World, resolution: float = DEFAULT_RESOLUTION, cache: bool = True,
                 threads: int = 1, certified: bool = False):
        if not resolution > 0:
            raise ValueError(f"resolution must be positive, got {resolution}")
        self.world = world
        self.threads = threads
        # certified: motions checked by conservative advancement (lazymapf.certified)
        self.certified = bool(certified)
        self._certified = None
        self.resolution = float(resolution)
        self.cache_enabled = cache
        # Real work only: time_s is the time spent in collision checks.
        self.counters = Stats()
        self._motion_cache: dict[tuple, bool] = {}
        self._pair_cache: dict[tuple, bool] = {}
        obstacles = world.obstacle_objects()
        self._arm = [self._arm_checker(arm, obstacles, threads) for arm in world.arms]
        self._pairs: dict[tuple[int, int], CollisionChecker] = {}
        self._composite: CollisionChecker | None = None
        if self.certified:
            cert = self._certified_checks()
            for i in range(world.num_arms):
                cert.arm(i)

    def prepare(self, pairs: bool = False, composite: bool = False) -> None:
        """Build the arm-pair or composite checkers now (idempotent).

        Planners call this before starting their clock, so that their time
        counts checks, not set-up (a few ms per arm pair, ~40 ms for five arms'
        composite); anything not prepared is built on first use.
        """
        cert = self._certified_checks() if self.certified else None
        if pairs:
            for i, k in combinations(range(self.world.num_arms), 2):
                self._pair_checker(i, k)
                if cert is not None:
                    cert.pair(i, k)
        if composite:
            self._composite_checker()
            if cert is not None:
                cert.composite()

    # -- building ---------------------------------------------------------
    @staticmethod
    def _arm_checker(arm, obstacles, threads: int = 1) -> CollisionChecker:
        geom = arm.collision.copy()
        for ob in obstacles:
            geom.addGeometryObject(ob)
        # Geometry fixed to the world (the base link) cannot move: its contact
        # with an obstacle it stands on is not a collision of any motion.
        pairs = list(arm.self_pairs) + [(g, ob.name) for g in arm.moving_geometry() for ob in obstacles]
        return CollisionChecker(arm.model, geom, pairs, threads)

    def _pair_checker(self, i: int, k: int) -> CollisionChecker:
        key = (i, k)
        if key not in self._pairs:
            a, b = self.world.arms[i], self.world.arms[k]
            model, geom = pin.appendModel(a.model, b.model, a.collision, b.collision, 0, pin.SE3.Identity())
            pairs = [(ga.name, gb.name) for ga in a.collision.geometryObjects
                     for gb in b.collision.geometryObjects]
            self._pairs[key] = CollisionChecker(model, geom, pairs, self.threads)
        return self._pairs[key]

    def _composite_checker(self) -> CollisionChecker:
        if self._composite is None:
            arms = self.world.arms
            model, geom = pin.Model(arms[0].model), arms[0].collision.copy()
            for arm in arms[1:]:
                model, geom = pin.appendModel(model, arm.model, geom, arm.collision, 0, pin.SE3.Identity())
            obstacles = self.world.obstacle_objects()
            for ob in obstacles:
                geom.addGeometryObject(ob)
            pairs = []
            for arm in arms:
                pairs += arm.self_pairs
                pairs += [(g, ob.name) for g in arm.moving_geometry() for ob in obstacles]
            for a, b in combinations(arms, 2):
                pairs += [(ga.name, gb.name) for ga in a.collision.geometryObjects
                          for gb in b.collision.geometryObjects]
            self._composite = CollisionChecker(model, geom, pairs, self.threads)
        return self._composite

    def _certified_checks(self):
        if self._certified is None:
            from .certified import CertifiedChecks
            self._certified = CertifiedChecks(self.world)
        return self._certified

    # -- single arm -------------------------------------------------------
    def config_valid(self, i: int, q: np.ndarray) -> bool:
        """Arm i at q is free of self-collision and of the obstacles."""
        t0 = time.perf_counter()
        self.counters.config_checks += 1
        ok = not self._arm[i].collides(np.asarray(q, dtype=float))
        self.counters.time_s += time.perf_counter() - t0
        return ok

    def collision_report(self, i: int, q: np.ndarray) -> list[tuple[str, str]]:
        """The colliding geometry pairs of arm i at q (empty when free)."""
        return self._arm[i].colliding_pairs(np.asarray(q, dtype=float))

    def motion_valid(self, i: int, q0: np.ndarray, q1: np.ndarray) -> bool:
        """Arm i moving straight from q0 to q1 is free (one edge evaluation, cached)."""
        key = None
        if self.cache_enabled:
            k0, k1 = _key(q0), _key(q1)
            key = (i, k0, k1) if k0 <= k1 else (i, k1, k0)
            hit = self._motion_cache.get(key)
            if hit is not None:
                self.counters.cache_hits += 1
                return hit
        t0 = time.perf_counter()
        self.counters.edge_evaluations += 1
        if self.certified:
            ok, checked = self._certified_checks().arm(i).motion_free(q0, q1)
        else:
            samples = motion_samples(np.asarray(q0, dtype=float), np.asarray(q1, dtype=float), self.resolution)
            hit, checked = self._arm[i].first_collision(samples)
            ok = not hit
        self.counters.config_checks += checked
        self.counters.time_s += time.perf_counter() - t0
        if key is not None:
            self._motion_cache[key] = ok
        return ok

    def is_cached(self, i: int, q0: np.ndarray, q1: np.ndarray) -> bool:
        k0, k1 = _key(q0), _key(q1)
        return ((i, k0, k1) if k0 <= k1 else (i, k1, k0)) in self._motion_cache

    def evaluated_motions(self, i: int | None = None) -> set[tuple[bytes, bytes]]:
        """The configuration pairs whose motions were really evaluated (cache keys)."""
        return {(k0, k1) for (a, k0, k1) in self._motion_cache if i is None or a == i}

    # -- arm pairs --------------------------------------------------------
    def arms_apart(self, i: int, qi0: np.ndarray, qi1: np.ndarray,
                   k: int, qk0: np.ndarray, qk1: np.ndarray) -> bool:
        """Arms i and k stay apart while moving simultaneously over one step."""
        if i > k:
            i, qi0, qi1, k, qk0, qk1 = k, qk0, qk1, i, qi0, qi1
        key = None
        if self.cache_enabled:
            key = (i, k, _key(qi0), _key(qi1), _key(qk0), _key(qk1))
            hit = self._pair_cache.get(key)
            if hit is not None:
                self.counters.pair_cache_hits += 1
                return hit
        t0 = time.perf_counter()
        self.counters.pair_checks += 1
        if self.certified:
            ok, checked = self._certified_checks().pair(i, k).motion_free(np.concatenate([qi0, qk0]),
                                                                          np.concatenate([qi1, qk1]))
        else:
            si, sk = joint_samples([np.asarray(qi0, float), np.asarray(qk0, float)],
                                   [np.asarray(qi1, float), np.asarray(qk1, float)], self.resolution)
            hit, checked = self._pair_checker(i, k).first_collision(np.hstack([si, sk]))
            ok = not hit
        self.counters.config_checks += checked
        self.counters.time_s += time.perf_counter() - t0
        if key is not None:
            self._pair_cache[key] = ok
        return ok

    def pair_report(self, i: int, qi: np.ndarray, k: int, qk: np.ndarray) -> list[tuple[str, str]]:
        if i > k:
            i, qi, k, qk = k, qk, i, qi
        return self._pair_checker(i, k).colliding_pairs(np.concatenate([qi, qk]))

    # -- composite (all arms at once) -------------------------------------
    def composite_config_valid(self, q: np.ndarray) -> bool:
        t0 = time.perf_counter()
        self.counters.config_checks += 1
        ok = not self._composite_checker().collides(np.asarray(q, dtype=float))
        self.counters.time_s += time.perf_counter() - t0
        return ok

    def composite_motion_valid(self, q0: np.ndarray, q1: np.ndarray) -> bool:
        """All arms moving straight from q0 to q1 together (one edge evaluation, not cached).

        The max-norm over the composite vector bounds every arm's step, so this
        is the same common-grid rule as the arm-pair check.
        """
        t0 = time.perf_counter()
        self.counters.edge_evaluations += 1
        if self.certified:
            ok, checked = self._certified_checks().composite().motion_free(q0, q1)
        else:
            samples = motion_samples(np.asarray(q0, float), np.asarray(q1, float), self.resolution)
            hit, checked = self._composite_checker().first_collision(samples)
            ok = not hit
        self.counters.config_checks += checked
        self.counters.time_s += time.perf_counter() - t0
        return ok

    # -- bookkeeping ------------------------------------------------------
    def stats(self) -> Stats:
        """A snapshot of the counters (``time_s``: time spent in collision checks)."""
        return replace(self.counters)

    def clear_cache(self) -> None:
        self._motion_cache.clear()
        self._pair_cache.clear()
