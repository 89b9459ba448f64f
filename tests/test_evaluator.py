"""The edge evaluator against independent Coal checks, on real robots."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.scenegen import random_boxes
from lazymapf.world import World, make_obstacle, se3
from robots import load_robot


def direct_collides(world: World, i: int, q: np.ndarray) -> bool:
    """Self + obstacle collision by calling coal.collide on every pair: no broadphase."""
    arm = world.arms[i]
    model, geom = arm.model, arm.collision
    data, gdata = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    objs = {g.name: (g.geometry, gdata.oMg[k]) for k, g in enumerate(geom.geometryObjects)}
    pairs = list(arm.self_pairs)
    pairs += [(g, f"obs{k}") for g in arm.moving_geometry() for k in range(len(world.obstacles))]
    for k, ob in enumerate(world.obstacles):
        objs[f"obs{k}"] = (ob.shape, ob.placement)
    req = coal.CollisionRequest()
    for a, b in pairs:
        (ga, Ma), (gb, Mb) = objs[a], objs[b]
        res = coal.CollisionResult()
        if coal.collide(ga, coal.Transform3s(Ma.rotation, Ma.translation),
                        gb, coal.Transform3s(Mb.rotation, Mb.translation), req, res):
            return True
    return False


@pytest.mark.parametrize("name", ["panda", "ur5", "iiwa14"])
def test_agrees_with_direct_pairwise_coal(name):
    robot = load_robot(name)
    rng = np.random.default_rng(7)
    world = World([(robot, se3([0.0, 0.0, 0.0]))], random_boxes(rng, 8))
    ev = Evaluator(world, cache=False)
    qs = robot.sample_uniform(rng, 500)
    ours = np.array([not ev.config_valid(0, q) for q in qs])
    theirs = np.array([direct_collides(world, 0, q) for q in qs])
    assert (ours == theirs).all(), f"{(ours != theirs).sum()} disagreements"
    # Both outcomes occur, so the comparison means something.
    assert 0.05 < ours.mean() < 0.95


def test_thin_obstacle_between_samples_endpoints_free():
    """A 1 cm plate crossed by the motion is found, though both endpoints are free."""
    robot = load_robot("panda")
    q0 = np.array([-0.8, 0.3, 0.0, -1.6, 0.0, 1.9, 0.8])
    q1 = q0.copy()
    q1[0] = 0.8
    # The hand sweeps around the z axis; put a plate across its way at joint 1 = 0.
    pose = World([(robot, se3([0, 0, 0]))]).arms[0].frame_pose(np.where(np.arange(7) == 0, 0.0, q0), "panda_hand")
    plate = make_obstacle("box", se3(pose.translation), size=[0.4, 0.01, 0.4])
    world = World([(robot, se3([0, 0, 0]))], [plate])
    ev = Evaluator(world)
    assert ev.config_valid(0, q0) and ev.config_valid(0, q1)
    assert not ev.motion_valid(0, q0, q1)
    # Counted once, then answered from the cache.
    assert ev.motion_valid(0, q1, q0) is False
    assert ev.counters.edge_evaluations == 1 and ev.counters.cache_hits == 1


def test_resolution_bounds_sample_spacing():
    from lazymapf.interpolation import motion_samples

    q0, q1 = np.zeros(7), np.array([1.0, -0.3, 0.2, 0.0, 0.5, 0.0, 0.12])
    s = np.sort(motion_samples(q0, q1, 0.05), axis=0)
    assert np.allclose(s[0], np.minimum(q0, q1)) and np.allclose(s[-1], np.maximum(q0, q1))
    assert np.abs(np.diff(s, axis=0)).max() <= 0.05 + 1e-12


def test_many_motions_batched_agree_with_one_by_one():
    """The batched check of many motions (roadmap building) answers each as motion_valid does."""
    from lazymapf.interpolation import many_motion_samples, motion_samples

    robot = load_robot("panda")
    rng = np.random.default_rng(3)
    world = World([(robot, se3([0.0, 0.0, 0.0]))], random_boxes(rng, 8))
    ev = Evaluator(world, cache=False)
    q0, q1 = robot.sample_uniform(rng, 150), robot.sample_uniform(rng, 150)
    q1 = q0 + 0.4 * (q1 - q0)  # roadmap-like lengths: some motions free, some not
    one = np.array([ev.motion_valid(0, a, b) for a, b in zip(q0, q1)])
    assert 0.1 < one.mean() < 0.9
    assert (ev.motions_valid(0, q0, q1) == one).all()
    samples, starts = many_motion_samples(q0[:3], q1[:3], 0.05)
    for k in range(3):  # the same configurations as the one-by-one grid, in order
        mine = samples[starts[k]:starts[k + 1]]
        assert np.allclose(np.sort(mine, axis=0), np.sort(motion_samples(q0[k], q1[k], 0.05), axis=0))
        assert np.allclose(mine[0], q0[k]) and np.allclose(mine[-1], q1[k])
    certified = Evaluator(world, cache=False, certified=True)
    assert (certified.motions_valid(0, q0[:20], q1[:20])
            == [certified.motion_valid(0, a, b) for a, b in zip(q0[:20], q1[:20])]).all()


def test_base_placement_moves_geometry(panda):
    base = se3([0.4, -0.3, 0.1], [0.1, -0.2, 1.0])
    world = World([(panda, se3([0, 0, 0])), (panda, base)])
    q = panda.sample_uniform(np.random.default_rng(1))
    unplaced = world.arms[0].frame_pose(q, "panda_hand")
    placed = world.arms[1].frame_pose(q, "panda_hand")
    assert np.allclose((base * unplaced).homogeneous, placed.homogeneous, atol=1e-12)


def test_arm_pair_check_detects_contact(two_panda_world, panda):
    ev = Evaluator(two_panda_world)
    reach = np.array([0.0, 1.2, 0.0, -0.3, 0.0, 1.5, 0.8])  # arm 0 stretched along +x
    home = np.array([1.57, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])  # folded, facing sideways
    # Arm 1 faces -x: both stretched meet in the middle.
    assert not ev.arms_apart(0, reach, reach, 1, reach, reach)
    assert ev.arms_apart(0, home, home, 1, home, home)
    # Moving from home into reach collides on the way, found by the common grid.
    assert not ev.arms_apart(0, home, reach, 1, home, reach)
    # Composite check agrees with the per-part checks.
    assert not ev.composite_config_valid(np.concatenate([reach, reach]))
    assert ev.composite_config_valid(np.concatenate([home, home]))


def test_pair_config_check_agrees_with_the_report(two_panda_world):
    ev = Evaluator(two_panda_world)
    reach = np.array([0.0, 1.2, 0.0, -0.3, 0.0, 1.5, 0.8])
    home = np.array([1.57, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    rng = np.random.default_rng(3)
    configs = [reach, home] + [reach + rng.uniform(-0.4, 0.4, 7) for _ in range(20)]
    seen = set()
    for qa in configs:
        for qb in configs[:6]:
            touching = bool(ev.pair_report(0, qa, 1, qb))
            assert ev.pair_config_valid(0, qa, 1, qb) is not touching
            assert ev.pair_config_valid(1, qb, 0, qa) is not touching  # either order
            seen.add(touching)
    assert seen == {True, False}


def test_cache_switch(two_panda_world):
    ev = Evaluator(two_panda_world, cache=False)
    q0, q1 = np.zeros(7), np.full(7, 0.1)
    ev.motion_valid(0, q0, q1)
    ev.motion_valid(0, q0, q1)
    assert ev.counters.edge_evaluations == 2 and ev.counters.cache_hits == 0


def test_samples_free_is_the_sampled_motion_check(two_panda_world, panda):
    """``samples_free`` / ``pair_samples_free`` at the resolution answer exactly as the
    sampled evaluator's motion checks; coarser, a refusal is a real collision, and a
    certified evaluator keeps it as the motion's answer."""
    rng = np.random.default_rng(11)
    home = np.array([1.57, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    reach = np.array([0.0, 1.2, 0.0, -0.3, 0.0, 1.5, 0.8])
    sampled = Evaluator(two_panda_world, cache=False, pair_filter=False)
    certified = Evaluator(two_panda_world, certified=True)
    seen, coarse_refusals = set(), 0
    for _ in range(40):
        q0 = home + rng.uniform(-0.5, 0.5, 7)
        q1 = reach + rng.uniform(-0.5, 0.5, 7)
        p0, p1 = home + rng.uniform(-0.5, 0.5, 7), reach + rng.uniform(-0.5, 0.5, 7)
        for i in (0, 1):
            free = sampled.samples_free(i, q0, q1)
            assert free == sampled.motion_valid(i, q0, q1)
            seen.add(free)
        apart = sampled.pair_samples_free(0, q0, q1, 1, p0, p1)
        assert apart == sampled.arms_apart(0, q0, q1, 1, p0, p1)
        assert apart == sampled.pair_samples_free(1, p0, p1, 0, q0, q1)  # either order
        seen.add(apart)
        if not certified.samples_free(0, q0, q1, spacing=0.4):
            coarse_refusals += 1
            assert not sampled.motion_valid(0, q0, q1)
            evaluations = certified.counters.edge_evaluations
            assert certified.motion_valid(0, q0, q1) is False  # kept, not checked again
            assert certified.counters.edge_evaluations == evaluations
    assert seen == {True, False} and coarse_refusals > 0
