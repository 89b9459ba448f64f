"""The evaluator's arm-arm pre-filter (lazymapf.pairfilter) on real robots.

Sound: every motion pair it calls apart has no arm-arm contact under the
independent dense re-check (URDF meshes, lazymapf.validate) at 1/16 of the
resolution, and every URDF mesh vertex stays inside its arm's reach spheres.
Useful: it answers most far pairs, and arms out of each other's reach are
never checked. Invisible: the evaluator's answers, and a planner's paths,
are the same with and without it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.pairfilter import PairFilter
from lazymapf.planners import make_planner
from lazymapf.problem import Problem
from lazymapf.validate import PairwiseChecker, dense_contacts
from lazymapf.world import World, make_obstacle, se3
from robots import load_robot

RESOLUTION = 0.05
FACTOR = 16
GAPS = (0.3, 0.45, 0.6, 0.8, 1.1)  # base distances (m), from overlapping to mostly apart
MOTIONS = 60  # per robot and gap


def pair_world(robot, gap, yaw=np.pi):
    return World([(robot, se3([0, 0, 0])), (robot, se3([gap, 0.1 * gap, 0], [0, 0, yaw]))])


def motion(robot, rng, longest=0.4):
    q0 = robot.sample_uniform(rng)
    d = rng.normal(size=robot.dof)
    q1 = np.clip(q0 + d * rng.uniform(0.05, longest) / np.abs(d).max(), robot.lower, robot.upper)
    return q0, q1


def arm_arm_contacts(checker, world, a, b):
    found = dense_contacts(world, [np.stack(a), np.stack(b)], RESOLUTION, factor=FACTOR, checker=checker)
    return [c for c in found if c.pair[0].split("/")[0] != c.pair[1].split("/")[0]]


@pytest.mark.parametrize("name", ["panda", "iiwa14", "ur5"])
def test_filtered_pairs_have_no_contact(name, record_property):
    robot = load_robot(name)
    rng = np.random.default_rng({"panda": 3, "iiwa14": 4, "ur5": 5}[name])
    filtered = checked = 0
    for gap in GAPS:
        world = pair_world(robot, gap)
        pf = PairFilter(world)
        dense = PairwiseChecker(world)
        for _ in range(MOTIONS):
            a, b = motion(robot, rng), motion(robot, rng)
            checked += 1
            if pf.apart(0, *a, 1, *b):
                filtered += 1
                hits = arm_arm_contacts(dense, world, a, b)
                assert not hits, f"{name} at {gap} m: filtered apart, but in contact: {hits[0]}"
    record_property("filtered", filtered)
    print(f"{name}: {filtered} of {checked} motion pairs filtered apart, all clean at 1/{FACTOR}")
    assert 0 < filtered < checked  # both answers exercised


def test_the_recheck_catches_an_unsound_filter(panda):
    """The soundness test above can fail: a filter whose spheres are too small
    (a quarter of the bounding radius) calls touching motions apart, and the
    dense re-check sees it."""
    rng = np.random.default_rng(7)
    world = pair_world(panda, 0.45)
    loose = PairFilter(world)
    for arm in loose.arms:
        arm.radius *= 0.25
    loose._rsum[0, 1] = loose.arms[0].radius[:, None] + loose.arms[1].radius[None, :]
    dense = PairwiseChecker(world)
    for _ in range(300):
        a, b = motion(panda, rng), motion(panda, rng)
        if loose.apart(0, *a, 1, *b) and arm_arm_contacts(dense, world, a, b):
            return
    pytest.fail("an unsound filter went unnoticed")


@pytest.mark.parametrize("name", ["panda", "iiwa14", "ur5"])
def test_reach_spheres_hold_every_mesh_vertex(name):
    """At random configurations, every vertex of every URDF collision mesh (and
    every primitive's bounding sphere) lies within a reach sphere of its arm;
    the batched kinematics of the per-motion test agrees with Pinocchio's."""
    from lazymapf.certified import bounding_sphere

    robot = load_robot(name)
    world = World([(robot, se3([0.3, -0.2, 0.1], [0, 0, 0.7]))])
    arm = world.arms[0]
    spheres = PairFilter(world).arms[0]
    data, gdata = arm.model.createData(), arm.collision.createData()
    rng = np.random.default_rng(9)
    worst = -np.inf
    Q = np.array([robot.sample_uniform(rng) for _ in range(100)])
    for q in Q:
        pin.updateGeometryPlacements(arm.model, data, arm.collision, gdata, q)
        for g, obj in enumerate(arm.collision.geometryObjects):
            M = gdata.oMg[g]
            if hasattr(obj.geometry, "vertices"):
                pts, r = np.asarray(obj.geometry.vertices()) @ M.rotation.T + M.translation, 0.0
            else:
                c, r = bounding_sphere(obj.geometry)
                pts = M.act(c)[None]
            out = (np.linalg.norm(pts[:, None] - spheres.reach_center[None], axis=2) + r
                   - spheres.reach_radius[None]).min(axis=1)  # against the best sphere
            worst = max(worst, out.max())
    assert worst <= 1e-9, f"a point {worst:.4f} m outside every reach sphere"
    assert worst > -0.4  # the bound is not slack beyond reason
    np.testing.assert_allclose(spheres.place_batched(Q), [spheres.centers(q) for q in Q], atol=1e-9)
    # Every shipped robot is a serial chain of revolute joints (the fast path); the
    # general tree walk must agree with it.
    assert spheres._chain.serial
    serial = spheres.place_batched(Q)
    spheres._chain.serial = False
    np.testing.assert_allclose(spheres.place_batched(Q), serial, atol=1e-12)


def test_far_pairs_are_mostly_filtered(panda, record_property):
    """Two Pandas 1.2 m apart (within reach of each other): most random motion
    pairs are answered without an exact check."""
    rng = np.random.default_rng(12)
    world = pair_world(panda, 1.2)
    ev = Evaluator(world, certified=True, cache=False)
    n = 200
    for _ in range(n):
        ev.arms_apart(0, *motion(panda, rng), 1, *motion(panda, rng))
    s = ev.stats()
    assert ev.arms_can_touch(0, 1)
    assert s.pair_filtered + s.pair_checks == n
    record_property("filtered_share", s.pair_filtered / n)
    print(f"1.2 m apart: {s.pair_filtered} of {n} filtered")
    assert s.pair_filtered >= 0.8 * n


def test_arms_out_of_reach_are_never_checked(panda):
    ur5 = load_robot("ur5")
    world = World([(panda, se3([0, 0, 0])), (ur5, se3([2.5, 0, 0])), (panda, se3([3.2, 0, 0]))])
    ev = Evaluator(world, certified=True)
    assert not ev.arms_can_touch(0, 1) and not ev.arms_can_touch(0, 2) and ev.arms_can_touch(1, 2)
    ev.prepare(pairs=True)
    assert ((0, 1), False) not in ev._motions and ((1, 2), False) in ev._motions
    rng = np.random.default_rng(2)
    for _ in range(20):
        assert ev.arms_apart(0, *motion(panda, rng), 1, *motion(ur5, rng))
        assert ev.arms_apart(2, *motion(panda, rng), 0, *motion(panda, rng))
    s = ev.stats()
    assert s.pair_checks == 0 and s.pair_filtered == 40
    # conflict detection skips the pair outright (not one question asked)
    from lazymapf.multi.conflicts import step_conflicts

    before = ev.stats()
    far = [np.stack(motion(panda, rng)), np.stack(motion(ur5, rng)), np.stack(motion(panda, rng))]
    step_conflicts(ev, far, 0)
    after = ev.stats().minus(before)
    assert after.pair_filtered + after.pair_checks + after.pair_cache_hits == 1


@pytest.mark.parametrize("certified", [False, True])
def test_answers_are_those_of_the_exact_check(panda, certified):
    rng = np.random.default_rng(21 + certified)
    for gap in (0.4, 0.7, 1.0):
        world = pair_world(panda, gap)
        on = Evaluator(world, certified=certified, cache=False)
        off = Evaluator(world, certified=certified, cache=False, pair_filter=False)
        for _ in range(40):
            a, b = motion(panda, rng), motion(panda, rng)
            assert on.arms_apart(0, *a, 1, *b) == off.arms_apart(0, *a, 1, *b)
        assert off.stats().pair_filtered == 0
        assert on.stats().pair_checks + on.stats().pair_filtered == off.stats().pair_checks


def test_cbls_paths_unchanged(panda, panda_roadmap):
    """CBLS on three Pandas in a row: the same paths with and without the filter,
    fewer exact pair checks with it."""
    table = make_obstacle("box", se3([0.0, 0.0, -0.03]), size=[3.0, 1.0, 0.04])
    world = World([(panda, se3([-0.9, 0, 0])), (panda, se3([0.0, 0, 0])),
                   (panda, se3([0.9, 0, 0], [0, 0, np.pi]))], [table])
    rng = np.random.default_rng(5)
    starts, goals = [], []
    probe = Evaluator(world)
    for i in range(3):
        for want in (starts, goals):
            while True:
                q = panda.sample_uniform(rng)
                if probe.config_valid(i, q) and all(probe.arms_apart(i, q, q, k, p, p)
                                                    for k, p in enumerate(want)):
                    want.append(q)
                    break
    problem = Problem(world, starts, goals)
    plans = []
    for flag in (False, True):
        ev = Evaluator(world, certified=True, pair_filter=flag)
        planner = make_planner("cbls", [panda_roadmap] * 3)
        plans.append((planner.plan(problem, ev, planner.settings_type(time_limit=60.0, seed=0)), ev))
    (p0, e0), (p1, e1) = plans
    assert p0.status == p1.status
    assert p0.solved
    for a, b in zip(p0.paths, p1.paths):
        np.testing.assert_array_equal(a, b)
    assert e1.stats().pair_filtered > 0
    assert e1.stats().pair_checks < e0.stats().pair_checks



def _sphere_gap(pf, i, qi0, qi1, k, qk0, qk1, t):
    """The least gap between the two arms' spheres at fraction t of their motions,
    from Pinocchio's placements (no kept centres)."""
    a, b = pf.arms[i], pf.arms[k]
    ci = a._place(qi0 + t * (qi1 - qi0))
    ck = b._place(qk0 + t * (qk1 - qk0))
    d = np.linalg.norm(ci[:, None] - ck[None], axis=2) - a.radius[:, None] - b.radius[None, :]
    return d.min()


def test_kept_centres_keep_the_filter_sound(panda):
    """The centres a filter keeps (motion ends, the inner ends of split motions, an
    arm that waits) do not loosen it: three close Pandas whose motions are each tested
    against both other arms, in both argument orders, some of them waits; whenever it
    answers apart, their spheres placed by Pinocchio at 65 points of the motions keep
    more than the margin apart, swings whose middle only touches are never called
    apart, and every kept centre and motion record (ends, sweep, inner ends) is
    Pinocchio's for its key, also after the callers changed their arrays in place. Fails
    with the inner ends of a moving arm taken as those of a wait (its start's centres),
    or with a record that keeps the caller's arrays instead of copies."""
    rng = np.random.default_rng(31)
    world = World([(panda, se3([0, 0, 0])), (panda, se3([0.55, 0.05, 0], [0, 0, np.pi])),
                   (panda, se3([0.25, 0.5, 0], [0, 0, -np.pi / 2]))])
    kept = PairFilter(world)
    answers = {True: 0, False: 0}
    for _ in range(60):
        moves = []
        for _ in range(3):
            q0, q1 = motion(panda, rng, rng.choice([0.4, 1.5]))
            moves.append((q0, q0.copy()) if rng.random() < 0.3 else (q0, q1))
        for i, k in ((0, 1), (1, 0), (0, 2), (2, 1), (1, 2)):
            got = kept.apart(i, *moves[i], k, *moves[k])
            answers[got] += 1
            if got:
                worst = min(_sphere_gap(kept, i, *moves[i], k, *moves[k], t)
                            for t in np.linspace(0.0, 1.0, 65))
                assert worst > kept.margin, f"arms {i}, {k} called apart with spheres {worst:.4f} m apart"
        for q0, q1 in moves:  # callers may reuse their arrays: what the filter keeps must not follow
            q0 += 0.01
            q1 -= 0.01
    # Swings of one arm's first joint across the other arm 1.1 m away, which waits
    # reaching towards it: the ends are apart and the middle is not, so only the
    # inner ends can tell; each is asked twice, in both orders (kept centres then).
    swing = PairFilter(pair_world(panda, 1.1))
    reach = np.array([0.0, 0.6, 0.0, -1.5, 0.0, 2.0, 0.8])
    for amplitude in (1.6, 2.0, 2.4):
        q0, q1 = reach.copy(), reach.copy()
        q0[0], q1[0] = -amplitude, 1.2
        for i, k, a, b in 2 * ((0, 1, (q0, q1), (reach, reach)), (1, 0, (reach, reach), (q0, q1))):
            assert min(_sphere_gap(swing, i, *a, k, *b, t) for t in (0.0, 1.0)) > swing.margin
            assert min(_sphere_gap(swing, i, *a, k, *b, t) for t in np.linspace(0, 1, 65)) < 0.0
            assert not swing.apart(i, *a, k, *b)
    record = 0
    for arm in (*kept.arms, *swing.arms):
        for key, c in arm._cache.items():
            np.testing.assert_allclose(c, arm._place(np.frombuffer(key)), atol=1e-12)
            record += 1
        for (k0, k1), rec in arm._motions.items():
            q0, q1 = np.frombuffer(k0), np.frombuffer(k1)
            assert rec.q0.tobytes() == k0 and rec.q1.tobytes() == k1
            np.testing.assert_allclose(rec.ends, [arm._place(q0), arm._place(q1)], atol=1e-12)
            np.testing.assert_allclose(rec.sweep, arm.weights @ np.abs(q1 - q0), atol=1e-12)
            for n, c in rec.parts.items():
                inner = [arm._place(q0 + (j / n) * (q1 - q0)) for j in range(1, n)]
                np.testing.assert_allclose(c, inner, atol=1e-12)
    print(f"apart {answers[True]}, not proved {answers[False]}, {record} centres kept")
    assert answers[True] > 50 and answers[False] > 50  # both answers, often
