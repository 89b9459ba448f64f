"""Proofs that an arm has no path: a joint value every path crosses, where a link always collides.

Joint space is a box and a path in it is continuous, so when an arm's start
and goal have joint ``j`` on either side of a value ``t``, every path passes
``q_j = t``. If a link whose pose depends only on joint ``j`` and at most one
other joint ``k`` meets a static obstacle for *every* value of ``q_k`` at
``q_j = t``, no collision-free path exists. A UR5 standing on the floor is the
common case: its joints span +-2 pi, and at two values of the shoulder lift
the upper arm points into the floor, whatever the base joint does.

The certificate, per interval of ``q_k`` (centre ``c``, half-width ``h``): a
vertex of the link's URDF collision mesh lies inside an obstacle (box or
sphere) at depth ``p`` at ``(t, c)``, and within the interval no point of the
link moves farther than ``W[k] * h`` (the displacement bound of
:mod:`lazymapf.certified`), so for ``p > W[k] * h`` that vertex stays inside
the obstacle: the mesh meets it throughout. Intervals that fail are halved,
down to a floor, then the value ``t`` is given up. The test errs only
towards "no wall": every wall it reports is a proof.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from .certified import displacement_weights, joint_chains

STEP = 0.05  # rad between the joint values tried
MIN_HALF_WIDTH = 0.02  # rad: the narrowest interval of q_k certified
MARGIN = 1e-4  # m: a vertex this deep, or less, does not count


@dataclass(frozen=True)
class Wall:
    """Joint ``joint`` (0-based; its URDF name ``joint_name``) of arm ``arm`` at ``value``:
    ``link`` meets ``obstacle`` there, named as the scene file counts (``[[obstacles]] #1 (box)``;
    ``... or [[obstacles]] #4 (box)`` when it meets one for some values of the other joint and
    another elsewhere)."""

    arm: int
    joint: int
    value: float
    link: str
    obstacle: str
    joint_name: str = ""

    def text(self, start: float, goal: float) -> str:
        joint = f"joint {self.joint + 1}" + (f" ({self.joint_name})" if self.joint_name else "")
        return (f"every configuration with {joint} at {self.value:.2f} rad has "
                f"{self.link} inside {self.obstacle}, and a path from the start "
                f"({start:.2f}) to the goal ({goal:.2f}) must pass that value")


class _Solids:
    """The boxes and spheres among the static obstacles, stacked for one vectorised depth test."""

    def __init__(self, obstacles: list[tuple]):
        boxes = [(n, o) for n, o in enumerate(obstacles) if o[0] == "box"]
        balls = [(n, o) for n, o in enumerate(obstacles) if o[0] == "sphere"]
        self.box_ids = np.array([n for n, _ in boxes], dtype=np.int64)
        self.R = np.array([o[1] for _, o in boxes]).reshape(-1, 3, 3)
        self.p = np.array([o[2] for _, o in boxes]).reshape(-1, 3)
        self.half = np.array([o[3] for _, o in boxes]).reshape(-1, 3)
        self.ball_ids = np.array([n for n, _ in balls], dtype=np.int64)
        self.c = np.array([o[2] for _, o in balls]).reshape(-1, 3)
        self.r = np.array([o[3] for _, o in balls], dtype=float)
        self.box_reach = np.linalg.norm(self.half, axis=1)

    def depth(self, points: np.ndarray, center: np.ndarray, radius: float) -> tuple[float, int]:
        """Deepest point's depth inside any obstacle, and that obstacle's index (-1: none).

        ``points`` (a callable giving them) lie within ``radius`` of ``center``: only the
        obstacles that sphere reaches are tested, and none reached costs no points.
        """
        boxes = np.flatnonzero(np.linalg.norm(self.p - center, axis=1) <= radius + self.box_reach)
        balls = np.flatnonzero(np.linalg.norm(self.c - center, axis=1) <= radius + self.r)
        best, which = -np.inf, -1
        if not boxes.size and not balls.size:
            return best, which
        points = points()
        if boxes.size:
            local = np.einsum("bvk,bkj->bvj", points[None] - self.p[boxes][:, None], self.R[boxes])
            d = (self.half[boxes][:, None, :] - np.abs(local)).min(axis=2).max(axis=1)
            k = int(np.argmax(d))
            best, which = float(d[k]), int(self.box_ids[boxes[k]])
        if balls.size:
            d = self.r[balls] - np.linalg.norm(points[None] - self.c[balls][:, None], axis=2).min(axis=1)
            k = int(np.argmax(d))
            if d[k] > best:
                best, which = float(d[k]), int(self.ball_ids[balls[k]])
        return best, which


def find_wall(world, arm: int, start: np.ndarray, goal: np.ndarray,
              deadline: float = float("inf")) -> Wall | None:
    """A wall between ``start`` and ``goal`` of arm ``arm`` among the static obstacles, if
    one is found before ``deadline`` (see the module doc); None says nothing."""
    from .scene import _geometry_label  # obstacles named as the scene file numbers them

    obstacles, names = [], []
    for ob in world.obstacle_objects():
        shape, M = ob.geometry, ob.placement
        if isinstance(shape, coal.Box):
            obstacles.append(("box", M.rotation, M.translation, np.asarray(shape.halfSide, float)))
        elif isinstance(shape, coal.Sphere):
            obstacles.append(("sphere", M.rotation, M.translation, float(shape.radius)))
        else:
            continue
        names.append(_geometry_label(world, ob.name))
    if not obstacles:
        return None
    solids = _Solids(obstacles)
    model, geom, _ = world.checked_model((arm,), False)
    data = model.createData()
    W = displacement_weights(model, geom)
    chains, idx = joint_chains(model), list(model.idx_qs)
    lo, hi = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    for g, obj in enumerate(geom.geometryObjects):
        shape = obj.geometry
        if obj.parentJoint == 0 or shape.getObjectType() != coal.OBJECT_TYPE.OT_BVH:
            continue
        upstream = [idx[j] for j in chains[obj.parentJoint]]
        if len(upstream) > 2:
            continue
        verts = np.asarray(shape.vertices(), float)
        mid = 0.5 * (verts.min(axis=0) + verts.max(axis=0))
        reach = float(np.linalg.norm(verts - mid, axis=1).max())

        def inside(q: np.ndarray, parent=obj.parentJoint, local=obj.placement, verts=verts,
                   mid=mid, reach=reach) -> tuple[float, int]:
            pin.forwardKinematics(model, data, q)
            M = data.oMi[parent] * local  # this link's placement only
            R, t = M.rotation, M.translation
            return solids.depth(lambda: verts @ R.T + t, R @ mid + t, reach)

        for j in upstream:
            a, b = sorted((start[j], goal[j]))
            others = [k for k in upstream if k != j]
            for t in np.arange(a + STEP, b - STEP / 2, STEP):
                if time.perf_counter() >= deadline:
                    return None
                q = start.copy()
                q[j] = t
                hit = _wall_at(q, others, lo, hi, W[g], inside)
                if hit is not None:
                    # The link meets one obstacle for some values of the other joint and
                    # another elsewhere: all of them are named.
                    met = " or ".join(names[n] for n in hit)
                    return Wall(arm, j, float(t), obj.name.split("/")[-1], met,
                                world.arms[arm].robot.joint_names[j])
    return None


def _wall_at(q: np.ndarray, others: list[int], lo, hi, weights, inside) -> list[int] | None:
    """The obstacles the link is always inside one of at ``q`` whatever the joints ``others``
    (at most one) do (each interval of ``q_k`` certifies one), or None."""
    if not others:
        depth, which = inside(q)
        return [which] if depth > MARGIN else None
    k = others[0]
    found: set[int] = set()
    stack = [(0.5 * (lo[k] + hi[k]), 0.5 * (hi[k] - lo[k]))]
    while stack:
        c, h = stack.pop()
        q[k] = c
        depth, which = inside(q)
        if depth > weights[k] * h + MARGIN:
            found.add(which)
            continue
        if depth <= MARGIN or h / 2 < MIN_HALF_WIDTH:
            return None  # not inside here, or too close to the surface to certify
        stack += [(c - h / 2, h / 2), (c + h / 2, h / 2)]
    return sorted(found)
