"""The evaluator's certified check (inflated sampled certificates, the sampled
check, then conservative advancement) on 2500 random motions among boxes and
between two arms (Panda, iiwa14, UR5): everything it calls free is free under the independent
dense re-check at 1/16 of the resolution (URDF meshes, lazymapf.validate),
and it calls free at least the motions conservative advancement alone does
(the certified check before the cheaper certificates). The refined sampled
certificate is also asked on its own about every motion: what it certifies
the evaluator calls free (so the dense re-check covers it), and it certifies
at least what the first, uniform try does; the check of a screened motion
(the same steps, the refined certificate before the sampled check) gives the
same verdict."""

from __future__ import annotations

import numpy as np
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.validate import PairwiseChecker, dense_contacts
from lazymapf.world import World, make_obstacle, se3
from robots import load_robot

RESOLUTION = 0.05
FACTOR = 16  # the dense re-check samples at resolution / 16
MOTIONS = 500  # per robot and kind: 2 robots x (arm among boxes, arm pair) = 2000


def boxes(rng, k=8):
    return [make_obstacle("box", se3(rng.uniform([-0.7, -0.7, 0.05], [0.7, 0.7, 1.1]),
                                     rng.uniform(-np.pi, np.pi, 3)),
                          size=rng.uniform([0.02, 0.02, 0.02], [0.3, 0.3, 0.3])) for _ in range(k)]


def motion(robot, rng):
    q0 = robot.sample_uniform(rng)
    d = rng.normal(size=robot.dof)
    q1 = np.clip(q0 + d * rng.uniform(0.05, 0.3) / np.abs(d).max(), robot.lower, robot.upper)
    return q0, q1


def reference(ev: Evaluator, scope):
    """Conservative advancement alone (Coal distances), as the evaluator certified before."""
    from lazymapf.certified import certified_checker

    return certified_checker(ev.world, *scope)


def arm_contacts(checker, world, q0, q1, arms):
    """Dense contacts of the motion that involve only the checked scope."""
    paths = [np.stack([a, b]) for a, b in zip(q0, q1)]
    found = dense_contacts(world, paths, RESOLUTION, factor=FACTOR, checker=checker)
    if arms == "pair":  # arm-arm contacts only: self and obstacles are the edge check's
        found = [c for c in found if c.pair[0].split("/")[0] != c.pair[1].split("/")[0]]
    return found


@pytest.mark.parametrize("name", ["panda", "iiwa14", "ur5"])
@pytest.mark.parametrize("kind", ["arm", "pair"])
def test_certified_check_is_sound_and_no_stricter(name, kind, record_property):
    robot = load_robot(name)
    rng = np.random.default_rng({"panda": 1, "iiwa14": 2, "ur5": 3}[name] * 10 + (kind == "pair"))
    worlds = []
    if kind == "arm":
        for _ in range(5):
            worlds.append(World([(robot, se3([0, 0, 0]))], boxes(rng)))
    else:
        for gap in (0.35, 0.45, 0.55, 0.65, 0.75):
            worlds.append(World([(robot, se3([0, 0, 0])), (robot, se3([gap, 0, 0], [0, 0, np.pi]))]))
    cert_free = ref_free = contacts = first_free = refined_free = 0
    # The UR5 (no SRDF, wrist folded into its forearm's hull) exercises the close-pair split
    # and the meshes' own distances; fewer motions keep its share of CI time small.
    per_world = (MOTIONS if name != "ur5" else MOTIONS // 2) // len(worlds)
    for world in worlds:
        ev = Evaluator(world, resolution=RESOLUTION, cache=False, certified=True)
        scope = ((0,), True) if kind == "arm" else ((0, 1), False)
        ref = reference(ev, scope)
        checker = ev._motion_checker(scope)
        swept = checker.swept
        dense = PairwiseChecker(world)
        for _ in range(per_world):
            if kind == "arm":
                q0, q1 = motion(robot, rng)
                ok = ev.motion_valid(0, q0, q1)
                ends = ([q0], [q1])
                cat0, cat1 = q0, q1
            else:
                (a0, a1), (b0, b1) = motion(robot, rng), motion(robot, rng)
                ok = ev.arms_apart(0, a0, a1, 1, b0, b1)
                ends = ([a0, b0], [a1, b1])
                cat0, cat1 = np.r_[a0, b0], np.r_[a1, b1]
            was = ref.motion_free(cat0, cat1)[0]
            first, refined = swept.motion_free(cat0, cat1)[0], swept.refined_free(cat0, cat1)[0]
            assert ok or not refined, "the refined certificate certifies a motion the evaluator rejects"
            # a screened motion's certificate takes its steps in another order: same verdict
            assert checker.motion_free(cat0, cat1, screened=True)[0] == ok
            assert refined or not first, "the refined certificate rejects a motion the first try certifies"
            first_free += first
            refined_free += refined
            cert_free += ok
            ref_free += was
            assert ok or not was, "the evaluator rejects a motion conservative advancement certifies"
            if ok:
                hits = arm_contacts(dense, world, *ends, kind)
                contacts += len(hits)
                assert not hits, f"certified free, but in contact: {hits[0]}"
    record_property("free_evaluator", cert_free)
    record_property("free_reference", ref_free)
    record_property("free_first_try", first_free)
    record_property("free_refined", refined_free)
    print(f"{name} {kind}: {cert_free} free (evaluator), {ref_free} free (reference), "
          f"{refined_free} (refined sampled certificate), {first_free} (its first try) "
          f"of {per_world * len(worlds)}")
    assert cert_free >= ref_free
    assert 0 < cert_free < per_world * len(worlds)  # both outcomes exercised
