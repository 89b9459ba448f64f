"""Certified motion checks: no contact anywhere on a straight joint-space motion.

Two certificates live here, both on the conservative geometry below: a
batched sampled check of that geometry inflated by how far it can move
between samples (:class:`SweptSampleCertifier`, cheap, may leave a free
motion uncertified), and conservative advancement with Coal distances
(:class:`CertifiedChecker`, the final word). The evaluator tries them in
that order (``lazymapf.evaluator.CertifiedMotions``).

Conservative advancement:

After Schwarzer, Saha and Latombe, "Exact collision checking of robot paths"
(WAFR 2002; IEEE T-RO 2005). Along a straight motion from ``qa`` to ``qb``
every point of the geometry ``g`` moves by at most ``w_g . |qb - qa|``: a
revolute joint ``j`` upstream of ``g`` moves a point ``p`` at speed
``|dq_j| * dist(p, axis_j) <= |dq_j| * |p - o_j|``, and ``|p - o_j|`` is
bounded, whatever the configuration, by the length of the kinematic chain from
joint ``j``'s origin to the farthest point of ``g`` (joint offsets plus the
geometry's extent); a prismatic joint moves it by ``|dq_j|``. A pair of
geometries that are ``d(qa)`` and ``d(qb)`` apart at the ends of a segment
cannot touch on it while ``d(qa) + d(qb) > w_pair . |qb - qa|`` (contact at
``t`` needs ``d(qa) <= w . |q(t) - qa|`` and ``d(qb) <= w . |qb - q(t)|``).
Segments on which some pair fails that test are bisected, only for the failing
pairs, until every pair is certified, a visited configuration collides, or a
segment gets shorter than ``min_step`` (then the motion is reported in
collision: conservative, so the check always terminates).

Pair weights: two geometries of one arm share their common upstream joints,
which move them rigidly together and cannot change their distance, so those
joints are left out; for anything else (an arm and an obstacle, two arms) the
weights add.

The check runs on conservative geometry that contains the URDF collision
geometry: primitives (boxes, spheres, cylinders, capsules) as they are, and
every mesh replaced by its convex hull (Qhull), which contains the mesh and
answers distance queries fast (GJK) where the mesh's BVH would not. A
configuration visited by the check is in collision when a pair is closer than
``margin`` (default 0.1 mm: Qhull and GJK round-off), so a motion certified
free is free for the URDF geometry. A hull is larger than its mesh where the
mesh is concave, so two hulls can touch while their meshes are apart (a UR5
wrist folded into its forearm's hull): where a pair's hulls are closer than
``margin``, the distance of the URDF geometry itself (Coal's mesh distance) is
used instead (at most ``MESH_BUDGET`` of them per check, the hulls' answer
standing after that). Without it such a configuration, which the sampled
check calls free, could not be left by any certified motion. Distances are first bounded from below by
bounding spheres (one vectorised pass over all pairs); Coal distance queries
are made only for the pairs that this bound does not already certify.
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from .interpolation import bisection_order

DEFAULT_MARGIN = 1e-4  # m
DEFAULT_MIN_STEP = 1e-4  # rad, max-norm
DEFAULT_INFLATION = 0.05  # m: largest swept-sphere inflation of the sampled certificate
# Configurations the refined sampled certificate may check on one motion before
# conservative advancement takes over (at ~10 us each, a few ms).
REFINE_BUDGET = 2048
# Mesh distances (a few ms each) one check may make where hulls touch; past them the
# hulls' answer stands (not free: conservative), so a motion that grazes a concave link
# all along costs a bounded time.
MESH_BUDGET = 32
_TOL = 1e-9

_HULLS: dict[tuple, coal.ConvexBase] = {}
_HULL_OF: dict[int, tuple] = {}
_POINTS: dict[int, tuple] = {}


def _points(shape: coal.ConvexBase) -> np.ndarray:
    """A convex shape's points (hulls are shared and never change: read them once)."""
    known = _POINTS.get(id(shape))
    if known is None or known[0] is not shape:
        known = _POINTS[id(shape)] = (shape, np.asarray(shape.points(), dtype=float))
    return known[1]


# -- conservative geometry ---------------------------------------------------
def _is_mesh(shape) -> bool:
    return shape.getObjectType() == coal.OBJECT_TYPE.OT_BVH


def convex_hull(shape) -> coal.ConvexBase:
    """The convex hull of a Coal BVH mesh (its vertices, as loaded and scaled)."""
    # Every checker of every arm pair asks again for the same loaded shapes: look them up by
    # identity first (the entry keeps the shape alive, so its id is not reused).
    known = _HULL_OF.get(id(shape))
    if known is not None and known[0] is shape:
        return known[1]
    verts = np.asarray(shape.vertices(), dtype=float)
    key = (verts.shape, hash(verts.tobytes()))
    hull = _HULLS.get(key)
    if hull is None:
        points = coal.StdVec_Vec3s()
        points.extend(list(verts))
        hull = coal.Convex.convexHull(points, False, "Qt")
        _HULLS[key] = hull
    _HULL_OF[id(shape)] = (shape, hull)
    return hull


def conservative_shape(shape) -> coal.CollisionGeometry:
    """A shape containing ``shape`` that answers distance queries fast."""
    if _is_mesh(shape):
        return convex_hull(shape)
    if shape.getObjectType() != coal.OBJECT_TYPE.OT_GEOM:
        raise TypeError(f"certified checks need primitive or mesh geometry, got {type(shape).__name__}")
    return shape


def conservative_object(obj: pin.GeometryObject) -> pin.GeometryObject:
    return pin.GeometryObject(obj.name, obj.parentJoint, obj.parentFrame, obj.placement,
                              conservative_shape(obj.geometry))


def conservative_geometry(geom: pin.GeometryModel) -> pin.GeometryModel:
    """A copy of ``geom`` (no pairs) with every mesh replaced by its convex hull."""
    out = pin.GeometryModel()
    for obj in geom.geometryObjects:
        out.addGeometryObject(conservative_object(obj))
    return out


# -- bounds ------------------------------------------------------------------
def bounding_sphere(shape) -> tuple[np.ndarray, float]:
    """Center (in the shape's frame) and radius of a sphere containing ``shape``."""
    if isinstance(shape, coal.Sphere):
        return np.zeros(3), float(shape.radius)
    if isinstance(shape, coal.Box):
        return np.zeros(3), float(np.linalg.norm(shape.halfSide))
    if isinstance(shape, coal.Capsule):
        return np.zeros(3), float(shape.radius + shape.halfLength)
    if isinstance(shape, coal.Cylinder):
        return np.zeros(3), float(np.hypot(shape.radius, shape.halfLength))
    if isinstance(shape, coal.ConvexBase):
        pts = _points(shape)
        center = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        return center, float(np.linalg.norm(pts - center, axis=1).max())
    shape.computeLocalAABB()
    box = shape.aabb_local
    lo, hi = np.asarray(box.min_, float), np.asarray(box.max_, float)
    return 0.5 * (lo + hi), float(0.5 * np.linalg.norm(hi - lo))


def extent(obj: pin.GeometryObject) -> float:
    """Largest distance of a point of ``obj`` from its parent joint's origin."""
    shape = obj.geometry
    if isinstance(shape, coal.ConvexBase):
        pts = _points(shape)
        world = pts @ obj.placement.rotation.T + obj.placement.translation
        return float(np.linalg.norm(world, axis=1).max())
    c, r = bounding_sphere(shape)
    return float(np.linalg.norm(obj.placement.act(c)) + r)


def joint_chains(model: pin.Model) -> list[list[int]]:
    """For every joint j: j and its ancestors, universe excluded, root first."""
    parents = list(model.parents)
    chains: list[list[int]] = [[] for _ in range(model.njoints)]
    for j in range(1, model.njoints):
        chains[j] = chains[parents[j]] + [j]
    return chains


def _kind(model: pin.Model, j: int) -> str:
    name = model.joints[j].shortname()
    if model.joints[j].nq != 1:
        raise ValueError(f"certified checks need 1-DoF joints, joint {model.names[j]} is {name}")
    if name.startswith("JointModelP"):
        return "P"
    if name.startswith("JointModelR"):
        return "R"
    raise ValueError(f"unsupported joint {model.names[j]} ({name})")


def displacement_weights(model: pin.Model, geom: pin.GeometryModel,
                         chains: list[list[int]] | None = None) -> np.ndarray:
    """Matrix W (ngeoms x nq): a point of geometry g moves by at most ``W[g] . |dq|``.

    For revolute joint j upstream of g's joint k: ``W[g, j]`` is the chain
    length from j's origin to the farthest point of g, i.e. the sum of the
    joint offsets ``|t_i|`` for the joints i after j up to k (plus the travel of
    prismatic joints among them) and g's extent from k's origin. Prismatic
    joints get weight 1. Geometry fixed to the world gets zeros. ``chains``:
    :func:`joint_chains` of ``model``, when the caller has them already.
    """
    lo, hi = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
    kinds = ["R"] + [_kind(model, i) for i in range(1, model.njoints)]
    idx = list(model.idx_qs)
    placements = list(model.jointPlacements)
    offset = np.zeros(model.njoints)
    for i in range(1, model.njoints):
        offset[i] = np.linalg.norm(placements[i].translation)
        if kinds[i] == "P":
            offset[i] += max(abs(lo[idx[i]]), abs(hi[idx[i]]))
    chains = joint_chains(model) if chains is None else chains
    W = np.zeros((geom.ngeoms, model.nq))
    for g, obj in enumerate(geom.geometryObjects):
        chain = chains[obj.parentJoint]
        reach = extent(obj)
        # walk from the geometry's joint towards the root, accumulating the chain length
        for j in reversed(chain):
            W[g, idx[j]] = 1.0 if kinds[j] == "P" else reach
            reach += offset[j]
    return W


def pair_weights(model: pin.Model, geom: pin.GeometryModel, ids: list[tuple[int, int]],
                 weights: np.ndarray | None = None,
                 chains: list[list[int]] | None = None) -> np.ndarray:
    """Matrix (npairs x nq): geometries a and b of a pair approach each other by at most
    ``row . |dq|``. Joints upstream of both move them rigidly together and get zero.
    ``weights`` and ``chains``: :func:`displacement_weights` and :func:`joint_chains`
    of the model, when the caller has them already."""
    chains = joint_chains(model) if chains is None else chains
    Wg = displacement_weights(model, geom, chains) if weights is None else weights
    if not ids:
        return np.zeros((0, model.nq))
    idx = list(model.idx_qs)
    upstream = np.zeros((geom.ngeoms, model.nq), dtype=bool)
    for g, obj in enumerate(geom.geometryObjects):
        upstream[g, [idx[j] for j in chains[obj.parentJoint]]] = True
    a, b = np.array(ids, dtype=np.int64).T
    return (Wg[a] + Wg[b]) * ~(upstream[a] & upstream[b])


# -- the check ---------------------------------------------------------------
class _Node:
    __slots__ = ("exact", "lb", "q")

    def __init__(self, q: np.ndarray, lb: np.ndarray):
        self.q = q
        self.lb = lb
        self.exact = np.full(lb.shape, np.nan)


class CertifiedChecker:
    """Certified straight-motion checks for one model, conservative geometry and pair set."""

    certified = True

    def __init__(self, model: pin.Model, geom: pin.GeometryModel, pairs: list[tuple[str, str]],
                 margin: float = DEFAULT_MARGIN, min_step: float = DEFAULT_MIN_STEP,
                 exact_geom: pin.GeometryModel | None = None):
        self.model = model
        self.geom = geom
        self.margin = float(margin)
        self.min_step = float(min_step)
        geom.removeAllCollisionPairs()
        ids = [(geom.getGeometryId(a), geom.getGeometryId(b)) for a, b in pairs]
        for a, b in ids:
            geom.addCollisionPair(pin.CollisionPair(a, b))
        self.num_pairs = len(ids)
        self.data = model.createData()
        self.gdata = geom.createData()
        # The URDF geometry itself, object for object: where two hulls touch, the meshes
        # they contain may still be apart (a folded wrist inside its forearm's hull).
        self.exact_geom = exact_geom
        if exact_geom is not None:
            exact_geom.removeAllCollisionPairs()
            for a, b in pairs:
                exact_geom.addCollisionPair(pin.CollisionPair(exact_geom.getGeometryId(a),
                                                              exact_geom.getGeometryId(b)))
            self.exact_gdata = exact_geom.createData()
        self._exact_placed = False
        self._mesh_budget = MESH_BUDGET
        self._pa = np.array([a for a, _ in ids], dtype=np.int64)
        self._pb = np.array([b for _, b in ids], dtype=np.int64)
        chains = joint_chains(model)
        self.geometry_weights = Wg = displacement_weights(model, geom, chains)
        self.W = pair_weights(model, geom, ids, Wg, chains)
        centers, radii = [], []
        for obj in geom.geometryObjects:
            c, r = bounding_sphere(obj.geometry)
            centers.append(obj.placement.act(c))
            radii.append(r)
        self._center = np.array(centers).reshape(-1, 3)
        self._rsum = (np.array(radii)[self._pa] + np.array(radii)[self._pb]) if self.num_pairs else np.zeros(0)
        self._lb_offset = self._rsum + self.margin
        parent = [obj.parentJoint for obj in geom.geometryObjects]
        self._joints = sorted(set(parent))
        self._slot = np.searchsorted(self._joints, parent)
        self._at: _Node | None = None
        self._placed = False
        self.all_pairs = np.arange(self.num_pairs)

    # distances at one configuration
    def _node(self, q: np.ndarray) -> _Node:
        pin.forwardKinematics(self.model, self.data, q)
        oMi = self.data.oMi
        # Indexing oMi is several times faster than iterating over it.
        H = np.array([oMi[j].homogeneous for j in self._joints])[self._slot]
        c = np.einsum("gij,gj->gi", H[:, :3, :3], self._center) + H[:, :3, 3]
        diff = c[self._pa] - c[self._pb]
        lb = np.sqrt(np.einsum("pi,pi->p", diff, diff)) - self._lb_offset
        node = _Node(q, lb)
        self._at = node
        self._placed = self._exact_placed = False
        return node

    def _exact(self, node: _Node, idx: np.ndarray) -> np.ndarray:
        todo = idx[np.isnan(node.exact[idx])]
        if todo.size:
            if self._at is not node:
                pin.forwardKinematics(self.model, self.data, node.q)
                self._at = node
                self._placed = self._exact_placed = False
            if not self._placed:
                pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
                self._placed = True
            for p in todo:
                node.exact[p] = pin.computeDistance(self.geom, self.gdata, int(p)).min_distance - self.margin
            if self.exact_geom is not None and self._mesh_budget > 0:
                touching = todo[node.exact[todo] <= 0.0][:self._mesh_budget]
                if touching.size:
                    self._mesh_budget -= touching.size
                    node.exact[touching] = self._mesh_distances(touching)
        return node.exact[idx]

    def _mesh_distances(self, pairs: np.ndarray) -> np.ndarray:
        """Distances (less the margin) of the URDF geometry of ``pairs`` at the current
        placement: a lower bound where the hulls' is not positive."""
        if not self._exact_placed:
            pin.updateGeometryPlacements(self.model, self.data, self.exact_geom, self.exact_gdata)
            self._exact_placed = True
        return np.array([pin.computeDistance(self.exact_geom, self.exact_gdata, int(p)).min_distance
                         for p in pairs]) - self.margin

    def config_free(self, q: np.ndarray) -> bool:
        """No pair closer than ``margin`` at q."""
        self._mesh_budget = MESH_BUDGET
        node = self._node(np.asarray(q, dtype=float))
        idx = self.all_pairs[node.lb <= 0.0]
        return not bool((self._exact(node, idx) <= 0.0).any())

    def motion_free(self, q0: np.ndarray, q1: np.ndarray) -> tuple[bool, int]:
        """Whether the straight motion q0 -> q1 is certified free, and configurations visited."""
        if not self.num_pairs:
            return True, 0
        self._mesh_budget = MESH_BUDGET
        a = self._node(np.asarray(q0, dtype=float))
        b = self._node(np.asarray(q1, dtype=float))
        visited = 2
        queue = deque([(a, b, self.all_pairs)])
        while queue:
            a, b, P = queue.popleft()
            dq = np.abs(b.q - a.q)
            bound = self.W[P] @ dq + _TOL
            fail = a.lb[P] + b.lb[P] <= bound
            if not fail.any():
                continue
            P, bound = P[fail], bound[fail]
            da = self._exact(a, P)
            if (da <= 0.0).any():
                return False, visited
            db = self._exact(b, P)
            if (db <= 0.0).any():
                return False, visited
            fail = da + db <= bound
            if not fail.any():
                continue
            if dq.max() < self.min_step:
                return False, visited  # grazing: give up, conservatively
            m = self._node(0.5 * (a.q + b.q))
            visited += 1
            P = P[fail]
            queue.append((a, m, P))
            queue.append((m, b, P))
        return True, visited


class FirstGrid(NamedTuple):
    """What :meth:`SweptSampleCertifier.first_try` found on one motion's first grid."""

    q0: bytes  # the motion's ends, as float64 bytes: the verdicts are of this motion only
    q1: bytes
    n: int  # the grid: samples k / n of the motion, k = 0..n, each geometry inflated for it
    passed: np.ndarray  # grid indices k that passed, every pair inflated per geometry
    touched: int  # the grid index that touched (-1: none did)


class SweptSampleCertifier:
    """Certifies a motion with batched collision checks (no distances).

    The samples are close enough that no geometry moves more than
    ``2 * max_inflation`` between two of them, and each moving geometry is
    inflated (Coal's swept-sphere radius, which the broadphase bounding boxes
    include) by half of how far it can move between two samples, ``W_g . |dq|
    / (2 n)``, plus half the margin (geometry fixed to the world: half the
    margin). If no inflated pair touches at any sample, every pair is farther
    apart at both ends of every interval than ``margin`` plus half of how much
    their points can approach within it: the certificate of conservative
    advancement, with the distances replaced by those lower bounds. A touch
    says nothing (the motion may still be free): :meth:`refined_free` then
    halves the intervals next to the touching samples only, and the caller
    certifies exactly what that leaves.

    Two links of one arm share the joints upstream of both, which move them
    together: inflating each by its own sweep counts that motion twice, and a
    pair that always stays close (a UR5's wrist and flange, 2 cm apart in
    every configuration) would never be certified. :meth:`refined_free` checks
    the pairs whose approach bound (:func:`pair_weights`) is under ``RELATIVE``
    of the two geometries' sweeps apart, in a second batch without a
    broadphase, each with its own margin (Coal's security margin): half its
    approach bound per interval, plus ``margin``. That batch costs more per
    sample, so it is not the first try.
    """

    RELATIVE = 0.5

    def __init__(self, model: pin.Model, geom: pin.GeometryModel, pairs: list[tuple[str, str]],
                 max_inflation: float = DEFAULT_INFLATION, margin: float = DEFAULT_MARGIN,
                 min_step: float = DEFAULT_MIN_STEP):
        self.max_inflation = float(max_inflation)
        self.margin = float(margin)
        self.min_step = float(min_step)
        self.num_pairs = len(pairs)
        ids = [(geom.getGeometryId(a), geom.getGeometryId(b)) for a, b in pairs]
        chains = joint_chains(model)
        W = displacement_weights(model, geom, chains)
        Wp = pair_weights(model, geom, ids, W, chains)
        ia = np.array([a for a, _ in ids], dtype=np.int64)
        ib = np.array([b for _, b in ids], dtype=np.int64)
        close = Wp.sum(axis=1) < self.RELATIVE * (W[ia] + W[ib]).sum(axis=1)
        self._moving = np.flatnonzero(W.any(axis=1))
        self._fixed = np.flatnonzero(~W.any(axis=1))
        self._W = W[self._moving]
        self._Wrel = Wp[close]
        # Every pair inflated per geometry (the cheap first try), and for the refined try
        # the pairs apart from the close ones, which get a batch of their own.
        far_geom, rel_geom = geom.copy(), geom.copy()
        for g in (geom, far_geom, rel_geom):
            g.removeAllCollisionPairs()
        for (a, b), rel in zip(ids, close.tolist()):
            geom.addCollisionPair(pin.CollisionPair(a, b))
            (rel_geom if rel else far_geom).addCollisionPair(pin.CollisionPair(a, b))
        self._all = self._inflatable(model, geom)
        self._far = self._inflatable(model, far_geom) if self._Wrel.size and (~close).any() else None
        if self._Wrel.size:
            self._rel_pool = pin.GeometryPool(model, rel_geom, 1)
            self._requests = list(self._rel_pool.getGeometryData(0).collisionRequests)

    def _inflatable(self, model: pin.Model, geom: pin.GeometryModel):
        # The pool holds its own copies of the shapes: those are the ones inflated. Fixed
        # geometry takes its half of the margin once; moving geometry's changes per call.
        pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(model, geom, 1)
        objects = pool.getGeometryModel(0).geometryObjects
        for g in self._fixed:
            objects[int(g)].geometry.setSweptSphereRadius(0.5 * self.margin)
            objects[int(g)].geometry.computeLocalAABB()
        return pool, [objects[int(g)].geometry for g in self._moving]

    @property
    def splits(self) -> bool:
        """Whether some pairs are close enough to be checked apart by :meth:`refined_free`."""
        return bool(self._Wrel.size)

    def _grid(self, q0: np.ndarray, q1: np.ndarray):
        """(q0, q1 - q0, per-geometry sweep, segments): the first grid of a motion."""
        q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        dq = q1 - q0
        sweep = self._W @ np.abs(dq)
        # The sweep alone sets the grid: a certificate needs no samples at the resolution
        # (its inflation covers what lies between), and the refinement adds them where needed.
        n = max(1, int(np.ceil(float(sweep.max(initial=0.0)) / (2.0 * self.max_inflation))))
        return q0, dq, sweep, n

    def _inflate(self, shapes: list, sweep: np.ndarray, n: int) -> None:
        for shape, r in zip(shapes, (sweep / (2 * n) + 0.5 * self.margin).tolist()):
            shape.setSweptSphereRadius(r)
            shape.computeLocalAABB()

    def motion_free(self, q0: np.ndarray, q1: np.ndarray) -> tuple[bool, int]:
        """(certified free, configurations checked) on the motion's first grid, every pair
        inflated per geometry, stopping at the first touch; False only means "not certified"."""
        ok, checked, _ = self.first_try(q0, q1)
        return ok, checked

    def first_try(self, q0: np.ndarray, q1: np.ndarray) -> tuple[bool, int, FirstGrid | None]:
        """:meth:`motion_free`, and what it found on a first grid that did not certify
        (None when certified), for :meth:`refined_free` to start from instead of checking
        those samples again."""
        if not self.num_pairs:
            return True, 0, None
        q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        q0, dq, sweep, n = self._grid(q0, q1)
        order = bisection_order(n)
        samples = np.asfortranarray((q0 + (order / n)[:, None] * dq).T)
        pool, shapes = self._all
        self._inflate(shapes, sweep, n)
        idx = np.flatnonzero(pin.computeCollisionsInParallel(1, pool, samples, True, True))
        # One thread checks the samples in their order: every one before the first touch passed.
        if idx.size:
            k = int(idx[0])
            return False, k + 1, FirstGrid(q0.tobytes(), q1.tobytes(), n, order[:k], int(order[k]))
        return True, n + 1, None

    def _passing(self, q0: np.ndarray, dq: np.ndarray, t: np.ndarray, sweep: np.ndarray,
                 rel: np.ndarray | None, n: int) -> np.ndarray:
        """Which of the configurations ``q0 + t dq`` pass with the inflation of intervals
        1/n of the motion long (every one checked: no early stop)."""
        samples = np.asfortranarray((q0 + t[:, None] * dq).T)
        ok = np.ones(len(t), dtype=bool)
        inflated = self._all if rel is None else self._far
        if inflated is not None:
            pool, shapes = inflated
            self._inflate(shapes, sweep, n)
            ok = ~np.asarray(pin.computeCollisionsInParallel(1, pool, samples, True, False), dtype=bool)
        if rel is not None and ok.any():
            for request, r in zip(self._requests, (rel / (2 * n) + self.margin).tolist()):
                request.security_margin = r
            ok[ok] = ~np.asarray(pin.computeCollisionsInParallel(
                1, self._rel_pool, np.asfortranarray(samples[:, ok]), True, False), dtype=bool)
        return ok

    def refined_free(self, q0: np.ndarray, q1: np.ndarray, budget: int = REFINE_BUDGET,
                     first: FirstGrid | None = None) -> tuple[bool, int]:
        """(certified free, configurations checked): :meth:`motion_free`'s certificate
        on a grid that is halved only where it fails (close pairs split, if any).

        The motion's first grid (as :meth:`motion_free`'s) is checked whole; every
        interval one of whose ends touches is halved, and the ends of the halves
        that have not passed yet are checked with the halves' smaller inflation, and
        so on. An interval is certified when both its ends pass at its own length's
        inflation (a sample that passes at some inflation passes at any smaller one),
        the motion when all are. So a motion passing within a few mm of something
        costs samples only near that place. False (not certified) when a touching
        sample touches at no inflation at all (the hulls themselves), when an
        interval would get shorter than ``min_step`` or past ``budget``
        configurations (counting those ``first`` holds): conservative advancement
        decides then.

        ``first``: what :meth:`first_try` found on this motion's first grid. Its
        passed samples are not checked again: every pair inflated per geometry is
        at least the inflation the split test gives the close pairs (their approach
        bound is at most the two sweeps), and the same for the others. Without close
        pairs its touching sample is the same test's touch too. The same verdict as
        without it, with fewer configurations checked. A ``first`` of another motion or
        grid raises ValueError (its verdicts say nothing about this grid's samples).
        """
        if not self.num_pairs:
            return True, 0
        q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        q0, dq, sweep, n = self._grid(q0, q1)
        rel = self._Wrel @ np.abs(dq) if self.splits else None
        step = float(np.abs(dq).max(initial=0.0))
        t = np.arange(n + 1)
        if first is None:
            ok = self._passing(q0, dq, t / n, sweep, rel, n)
            reused = 0
        else:
            if first.n != n or first.q0 != q0.tobytes() or first.q1 != q1.tobytes():
                raise ValueError("first-grid verdicts of another motion or grid")
            ok = np.zeros(n + 1, dtype=bool)
            ok[first.passed] = True
            todo = ~ok
            if first.touched >= 0 and not self.splits:
                todo[first.touched] = False  # the same test touched there
            reused = n + 1 - int(todo.sum())
            if reused <= n:
                ok[todo] = self._passing(q0, dq, t[todo] / n, sweep, rel, n)
        checked = n + 1  # the budget counts the first grid whole, reused or not
        if ok.all():
            return True, checked - reused
        # a sample whose hulls touch with no inflation fails at every level: give up now
        bad = t[~ok]
        if not self._passing(q0, dq, bad / n, 0.0 * sweep, None if rel is None else 0.0 * rel, 1).all():
            return False, checked + bad.size - reused
        checked += bad.size
        passed = set(t[ok].tolist())
        # intervals [p, p + 1] of the current grid not certified yet, by left end (a few:
        # plain Python sets beat numpy's set routines here)
        left = np.flatnonzero(~(ok[:-1] & ok[1:])).tolist()
        while left:
            if step / n < self.min_step:  # as conservative advancement: no shorter split
                return False, checked - reused
            n *= 2
            passed = {2 * p for p in passed}
            left = [h for p in left for h in (2 * p, 2 * p + 1)]
            todo = np.array(sorted({e for p in left for e in (p, p + 1)} - passed), dtype=np.int64)
            checked += todo.size
            if checked > budget:
                return False, checked - reused
            good = self._passing(q0, dq, todo / n, sweep, rel, n)
            passed.update(todo[good].tolist())
            left = [p for p in left if p not in passed or p + 1 not in passed]
        return True, checked - reused


def certified_checker(world, arms: tuple[int, ...], environment: bool = True,
                      margin: float = DEFAULT_MARGIN, min_step: float = DEFAULT_MIN_STEP) -> CertifiedChecker:
    """The certified checker of ``arms`` (with their ``environment``: self and
    obstacles) on conservative geometry; pairs as :meth:`World.checked_model` rules."""
    model, geom, pairs = world.checked_model(arms, environment, geometry=conservative_object)
    _, exact, _ = world.checked_model(arms, environment)
    return CertifiedChecker(model, geom, pairs, margin, min_step, exact_geom=exact)


def swept_certifier(world, arms: tuple[int, ...], environment: bool,
                    max_inflation: float = DEFAULT_INFLATION) -> SweptSampleCertifier:
    """The sampled certificate of ``arms`` on conservative geometry (pairs as
    :meth:`World.checked_model` rules)."""
    model, geom, pairs = world.checked_model(arms, environment, geometry=conservative_object)
    return SweptSampleCertifier(model, geom, pairs, max_inflation)
