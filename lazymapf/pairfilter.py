"""Cheap proofs that two arms stay apart, before any exact arm-arm check.

Everything here bounds the conservative geometry of the certified check
(:func:`lazymapf.certified.conservative_object`: primitives as they are,
meshes by their convex hulls), which contains the URDF collision geometry,
so an "apart" from this module is sound for the sampled and the certified
check alike. Two arms count as touching when closer than ``margin`` (the
certified check's 0.1 mm).

Static reach: whatever the joint values, every point of a geometry hanging
from an arm's first joint lies within ``W[g, j1]`` of that joint's origin,
which is fixed in the world (``W`` the displacement weights of
:func:`lazymapf.certified.displacement_weights`: the chain of joint offsets
from the joint to the farthest point of the geometry). Geometry fixed to the
world has its bounding sphere. Two arms none of whose reach spheres meet
can never touch: :meth:`PairFilter.can_touch` is False and every check of
that pair is answered at once.

Per motion: each geometry ``g`` has a bounding sphere (centre ``c_g(q)``,
radius ``r_g``), and along the straight joint-space motion every point of
it moves by at most ``s_g = W[g] . |dq|``, proportionally to the time, so at
time ``t`` the geometry lies in the sphere of radius ``r_g + s_g t`` about
``c_g(q0)`` and in that of radius ``r_g + s_g (1 - t)`` about ``c_g(q1)``.
Geometries ``a`` (arm i) and ``b`` (arm k) moving on one common time grid
can then come within ``margin`` at some ``t`` only if
``d0 + d1 <= s_a + s_b + 2 margin``, where ``d0`` and ``d1`` are the gaps
between their spheres at the two ends (conservative advancement with sphere
bounds for distances). Pairs that fail the test on the whole motion get a
few bisections (the test on each part), and if some pair still fails, the
filter says nothing and the exact check decides.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import combinations

import numpy as np
import pinocchio as pin

from .certified import DEFAULT_MARGIN, bounding_sphere, conservative_object, displacement_weights

DEFAULT_MAX_PARTS = 16  # the per-motion test on at most this many equal parts
_TOL = 1e-9
_FEW = 8  # up to this many configurations, Pinocchio one by one beats the batched pass
_CACHE_SIZE = 8192  # sphere centres kept per arm (configurations recur in searches)
_MOTIONS_KEPT = 4096  # motion records kept per arm (with their inner ends: a few kB each)


def _key(q: np.ndarray) -> bytes:
    return np.ascontiguousarray(q, dtype=np.float64).tobytes()


def _make_room(cache: dict, size: int, adding: int = 1) -> None:
    """Empty ``cache`` if ``adding`` more entries would take it past ``size``: its
    entries are cheap to rebuild, and keeping the recent ones would cost more
    bookkeeping per lookup than the misses after a clear."""
    if len(cache) + adding > size:
        cache.clear()


class _Motion:
    """One arm's straight motion, as the filter tests it against the other arms."""

    __slots__ = ("ends", "parts", "q0", "q1", "sweep", "wait")

    def __init__(self, q0: np.ndarray, q1: np.ndarray, ends: np.ndarray, sweep: np.ndarray,
                 wait: bool):
        self.q0, self.q1 = q0, q1
        self.ends = ends  # (2, G, 3): the sphere centres at q0 and at q1
        self.sweep = sweep  # (G,): how far each geometry's points can move
        self.wait = wait
        self.parts: dict[int, np.ndarray] = {}  # n -> centres at the inner ends of n parts


class ArmSpheres:
    """Bounding spheres of one arm's conservative geometry, at any configuration."""

    def __init__(self, world, i: int):
        model, geom, _ = world.checked_model((i,), False, geometry=conservative_object)
        self.model = model
        weights = displacement_weights(model, geom)  # raises for joints it cannot bound
        centers, radii, parents = [], [], []
        for obj in geom.geometryObjects:
            c, r = bounding_sphere(obj.geometry)
            centers.append(obj.placement.act(c))
            radii.append(r)
            parents.append(obj.parentJoint)
        centers, radii = np.array(centers, dtype=float).reshape(-1, 3), np.array(radii, dtype=float)
        keep, weights = _drop_contained(centers, radii, parents, weights)
        self.weights = weights[keep]
        self.radius = radii[keep]
        self._local = centers[keep]
        parents = [parents[g] for g in keep]
        self._joints = sorted(set(parents))
        self._slot = np.searchsorted(self._joints, parents)
        # One frame per sphere centre on a copy of the model: Pinocchio places just those
        # (forwardKinematics, then updateFramePlacement each), ~3x cheaper than reading the
        # joints' placements back and moving the centres in numpy.
        self._fmodel = pin.Model(model)
        self._frames = [self._fmodel.addFrame(pin.Frame(f"sphere{g}", int(j), 0, pin.SE3(np.eye(3), c),
                                                        pin.FrameType.OP_FRAME), False)
                        for g, (j, c) in enumerate(zip(parents, self._local))]
        self._fdata = self._fmodel.createData()
        self._cache: dict[bytes, np.ndarray] = {}
        # Per motion (its ends' keys): both ends' centres, the sweep, inner ends by parts.
        self._motions: dict[tuple[bytes, bytes], _Motion] = {}
        self._chain = _JointChain(model)
        self.reach_center, self.reach_radius = self._reach(parents)

    def _reach(self, parents) -> tuple[np.ndarray, np.ndarray]:
        """Per geometry, a sphere that holds it at every configuration."""
        model = self.model
        fixed = self._place(pin.neutral(model))
        center, radius = fixed.copy(), self.radius.copy()
        for g, j in enumerate(parents):
            if j == 0:
                continue  # fixed to the world: its sphere where it is
            root = j
            while model.parents[root] != 0:
                root = model.parents[root]
            if not model.joints[root].shortname().startswith("JointModelR"):
                center[g], radius[g] = 0.0, np.inf  # a first joint that slides: no static bound
                continue
            # a revolute first joint turns about its own origin, fixed in the world
            center[g] = model.jointPlacements[root].translation
            radius[g] = self.weights[g, model.idx_qs[root]]
        return center, radius

    def centers(self, q: np.ndarray) -> np.ndarray:
        """Sphere centres (G, 3) in the world at configuration q."""
        return self._cached(q, _key(q))

    def motion(self, q0: np.ndarray, q1: np.ndarray) -> _Motion:
        """The record of the straight motion q0 -> q1: its ends' centres and its sweep,
        and its inner ends once asked for. An arm's motion is tested against every other
        arm (each arm of a CBS node's paths, the fallback's motions against every resting
        arm): the record is built once for all of them."""
        k0, k1 = _key(q0), _key(q1)
        rec = self._motions.get((k0, k1))
        if rec is None:
            _make_room(self._motions, _MOTIONS_KEPT)
            c0 = self._cached(q0, k0)
            wait = k0 == k1
            c1 = c0 if wait else self._cached(q1, k1)
            # copies: the record outlives the caller's arrays, which it must not follow
            q0, q1 = np.array(q0, dtype=float), np.array(q1, dtype=float)
            sweep = np.zeros_like(self.radius) if wait else self.weights @ np.abs(q1 - q0)
            rec = self._motions[k0, k1] = _Motion(q0, q1, np.stack((c0, c1)), sweep, wait)
        return rec

    def _cached(self, q: np.ndarray, key: bytes) -> np.ndarray:
        c = self._cache.get(key)
        if c is None:
            c = self._place(q)
            _make_room(self._cache, _CACHE_SIZE)
            self._cache[key] = c
        return c

    def split_centers(self, q0: np.ndarray, q1: np.ndarray, n: int) -> np.ndarray:
        """Sphere centres (n - 1, G, 3) at the inner ends of n equal parts of q0 -> q1."""
        return self.inner(self.motion(q0, q1), n)

    def inner(self, rec: _Motion, n: int) -> np.ndarray:
        """Sphere centres (n - 1, G, 3) at the inner ends of n equal parts of the motion
        ``rec`` (kept with the motion: other arms ask for the same parts)."""
        c = rec.parts.get(n)
        if c is None:
            if rec.wait:  # every inner end is the motion's one configuration
                c = np.broadcast_to(rec.ends[0], (n - 1, *self.radius.shape, 3))
            else:
                c = self.centers_many(rec.q0 + _parts(n) * (rec.q1 - rec.q0))
            rec.parts[n] = c
        return c

    def centers_many(self, Q: np.ndarray) -> np.ndarray:
        """Sphere centres (n, G, 3) at the configurations Q (n, nq), through the cache of
        :meth:`centers`: an arm's motion is split again for every other arm it is tested
        against (each arm of a CBS node's paths, the fallback's motions against every
        resting arm), into parts that share ends (1/2 is 2/4)."""
        cache = self._cache
        keys = [_key(q) for q in Q]
        found = [cache.get(k) for k in keys]
        missing: dict[bytes, int] = {}
        for j, c in enumerate(found):
            if c is None and keys[j] not in missing:
                missing[keys[j]] = j
        if missing:
            _make_room(cache, _CACHE_SIZE, len(missing))
            rows = list(missing.values())
            for j, c in zip(rows, self.place_many(Q[rows])):
                cache[keys[j]] = c
            found = [cache[k] for k in keys]
        return np.array(found)

    def _place(self, q: np.ndarray) -> np.ndarray:
        model, data = self._fmodel, self._fdata
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        place = pin.updateFramePlacement
        return np.array([place(model, data, f).translation for f in self._frames]).reshape(-1, 3)

    def place_many(self, Q: np.ndarray) -> np.ndarray:
        """Sphere centres (n, G, 3) at the configurations Q (n, nq)."""
        if len(Q) <= _FEW:
            return np.array([self._place(q) for q in Q])
        return self.place_batched(Q)

    def place_batched(self, Q: np.ndarray) -> np.ndarray:
        """Sphere centres (n, G, 3) at the configurations Q (n, nq), in one numpy pass."""
        R, p = self._chain.transforms(Q, self._joints)  # (n, J, 3, 3), (n, J, 3)
        R, p = R[:, self._slot], p[:, self._slot]
        return np.einsum("ngij,gj->ngi", R, self._local) + p

    def sweep(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """How far each geometry's points can move on the straight motion q0 -> q1."""
        return self.weights @ np.abs(np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float))


def _drop_contained(centers, radii, parents, weights):
    """Geometries whose sphere lies inside another sphere on the same joint are
    left out; a kept sphere that holds them takes the larger displacement
    weights (its sphere then bounds them all, and so does its sweep)."""

    def inside(g, h):  # sphere g inside sphere h, one of two equal ones kept
        return (h != g and parents[h] == parents[g]
                and np.linalg.norm(centers[g] - centers[h]) + radii[g] <= radii[h]
                and (radii[h] > radii[g] or h < g))

    n = len(radii)
    keep = [g for g in range(n) if not any(inside(g, h) for h in range(n))]
    weights = weights.copy()
    for g in set(range(n)) - set(keep):
        # containment is transitive, so some kept sphere holds g
        holder = next(h for h in keep if inside(g, h))
        weights[holder] = np.maximum(weights[holder], weights[g])
    return keep, weights


class _JointChain:
    """Batched forward kinematics of a tree of 1-DoF joints (numpy, many configurations at once).

    A revolute joint's own rotation by x is ``I + sin x K + (1 - cos x) K^2``
    (Rodrigues), so its rotation after the fixed placement ``P`` is
    ``P + sin x (P K) + (1 - cos x) (P K^2)``, the two products precomputed.
    """

    def __init__(self, model: pin.Model):
        self.parents = list(model.parents)
        self.idx = [model.idx_qs[j] for j in range(model.njoints)]
        data = model.createData()
        self.rot, self.trans, self.sin, self.cos, self.slide = [None], [None], [None], [None], [None]
        for j in range(1, model.njoints):
            # the joint's own motion, read off Pinocchio at one unit of its coordinate
            q = pin.neutral(model)
            q[self.idx[j]] += 1.0
            pin.forwardKinematics(model, data, q)
            P = model.jointPlacements[j]
            own = P.inverse() * data.liMi[j]
            self.rot.append(P.rotation.copy())
            self.trans.append(P.translation.copy())
            if model.joints[j].shortname().startswith("JointModelR"):
                k = pin.log3(own.rotation)
                K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
                self.sin.append(P.rotation @ K)
                self.cos.append(P.rotation @ K @ K)
                self.slide.append(None)
            else:
                self.sin.append(None)
                self.cos.append(None)
                self.slide.append(P.rotation @ own.translation)
        # A chain of revolute joints, each the child of the one before (every robot shipped):
        # every joint's own rotation in three array operations, then one product per joint.
        self.serial = model.njoints > 1 and all(
            self.sin[j] is not None and self.parents[j] == j - 1 for j in range(1, model.njoints))
        if self.serial:
            self._cols = self.idx[1:]
            self._rot = np.stack(self.rot[1:])
            self._sin = np.stack(self.sin[1:])
            self._cos = np.stack(self.cos[1:])
            self._trans = np.stack(self.trans[1:])

    def transforms(self, Q: np.ndarray, joints: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (n, J, 3, 3) and translations (n, J, 3) of ``joints`` at configurations Q."""
        n = len(Q)
        if self.serial:
            return self._serial(Q, joints)
        R = [np.broadcast_to(np.eye(3), (n, 3, 3))]
        p = [np.zeros((n, 3))]
        for j in range(1, len(self.parents)):
            x = Q[:, self.idx[j]]
            Rp, pp = R[self.parents[j]], p[self.parents[j]]
            if self.sin[j] is not None:
                local = self.rot[j] + np.sin(x)[:, None, None] * self.sin[j] \
                    + (1.0 - np.cos(x))[:, None, None] * self.cos[j]
                R.append(Rp @ local)
                p.append(pp + Rp @ self.trans[j])
            else:
                R.append(Rp @ self.rot[j])
                p.append(pp + np.einsum("nij,nj->ni", Rp, self.trans[j] + x[:, None] * self.slide[j]))
        return np.stack([R[j] for j in joints], axis=1), np.stack([p[j] for j in joints], axis=1)

    def _serial(self, Q: np.ndarray, joints: list[int]) -> tuple[np.ndarray, np.ndarray]:
        x = Q[:, self._cols]
        local = (self._rot + np.sin(x)[..., None, None] * self._sin
                 + (1.0 - np.cos(x))[..., None, None] * self._cos)  # (n, J, 3, 3)
        n = len(Q)
        R = np.empty((n, len(self.parents), 3, 3))
        p = np.empty((n, len(self.parents), 3))
        R[:, 0], p[:, 0] = np.eye(3), 0.0
        for j in range(1, len(self.parents)):
            Rp = R[:, j - 1]
            p[:, j] = p[:, j - 1] + Rp @ self._trans[j - 1]
            R[:, j] = Rp @ local[:, j - 1]
        return R[:, joints], p[:, joints]


@lru_cache(maxsize=64)
def _parts(n: int) -> np.ndarray:
    """The fractions 1/n .. (n - 1)/n, as a read-only column."""
    t = (np.arange(1, n) / n)[:, None]
    t.setflags(write=False)
    return t


def _gaps(ci: np.ndarray, ck: np.ndarray, rsum: np.ndarray) -> np.ndarray:
    """Gaps between the spheres of two arms (..., Gi, Gk): centre distance minus radii."""
    diff = ci[..., :, None, :] - ck[..., None, :, :]
    return np.sqrt(np.einsum("...j,...j->...", diff, diff)) - rsum


class PairFilter:
    """Sound "apart" answers for arm pairs of one world, without exact checks.

    ``can_touch(i, k)``: False when the arms' reach spheres never meet.
    ``apart(i, qi0, qi1, k, qk0, qk1)``: True only when arms i and k, moving
    straight and simultaneously (one common time grid), provably stay more
    than ``margin`` apart; False means "not proved" (ask the exact check).
    """

    def __init__(self, world, margin: float = DEFAULT_MARGIN, max_parts: int = DEFAULT_MAX_PARTS):
        self.margin = float(margin)
        self.max_parts = int(max_parts)
        self.arms = [ArmSpheres(world, i) for i in range(world.num_arms)]
        n = world.num_arms
        self._rsum = {}
        self._touch = np.ones((n, n), dtype=bool)
        for i, k in combinations(range(n), 2):
            a, b = self.arms[i], self.arms[k]
            self._rsum[i, k] = a.radius[:, None] + b.radius[None, :]
            gap = _gaps(a.reach_center, b.reach_center, a.reach_radius[:, None] + b.reach_radius[None, :])
            self._touch[i, k] = self._touch[k, i] = bool((gap <= self.margin + _TOL).any())

    def can_touch(self, i: int, k: int) -> bool:
        """Whether arms i and k can come within ``margin`` at any configurations."""
        return bool(self._touch[i, k])

    def apart(self, i: int, qi0: np.ndarray, qi1: np.ndarray,
              k: int, qk0: np.ndarray, qk1: np.ndarray) -> bool:
        """Arms i and k provably stay apart while moving simultaneously (i != k)."""
        if not self._touch[i, k]:
            return True
        if i > k:
            i, qi0, qi1, k, qk0, qk1 = k, qk0, qk1, i, qi0, qi1
        a, b = self.arms[i], self.arms[k]
        rsum = self._rsum[i, k]
        ma, mb = a.motion(qi0, qi1), b.motion(qk0, qk1)
        d0, d1 = _gaps(ma.ends, mb.ends, rsum)  # both ends in one pass
        sweep = ma.sweep[:, None] + mb.sweep[None, :]
        slack = 2.0 * self.margin + _TOL
        # (the ndarray methods any/all/clip go through Python wrappers: ufuncs and
        # count_nonzero here, a few microseconds a call on the scan's many calls)
        gi, gk = (d0 + d1 <= sweep + slack).nonzero()
        if not gi.size:
            return True
        d0, d1, sweep = d0[gi, gk], d1[gi, gk], sweep[gi, gk]
        lo = np.minimum(d0, d1)
        if np.count_nonzero(lo <= self.margin):
            return False  # spheres already touch at an end: subdividing cannot help
        # parts short enough that a pair about as far apart as at its ends passes
        need = float((sweep / np.maximum(2.0 * lo - slack, _TOL)).max())
        n = 2 ** max(1, int(np.ceil(np.log2(max(need, 1.0)))))
        if n > self.max_parts:
            return False
        return self._subdivided(a, b, ma, mb, n, gi, gk, d0, d1, sweep, rsum)

    def _subdivided(self, a: ArmSpheres, b: ArmSpheres, ma: _Motion, mb: _Motion, n: int,
                    gi, gk, d0, d1, sweep, rsum) -> bool:
        """The test on each of n equal parts of the motion, for the pairs (gi, gk) that
        failed it whole (their gaps ``d0``, ``d1`` at the ends and their ``sweep``)."""
        diff = a.inner(ma, n)[:, gi] - b.inner(mb, n)[:, gk]
        D = np.empty((n + 1, gi.size))  # gaps at the part ends
        D[0], D[n] = d0, d1
        D[1:n] = np.sqrt(np.einsum("tpj,tpj->tp", diff, diff)) - rsum[gi, gk]
        ok = D[:-1] + D[1:] > sweep / n + 2.0 * self.margin + _TOL
        return np.count_nonzero(ok) == ok.size
