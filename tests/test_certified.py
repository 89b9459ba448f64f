"""Certified motion checks: grazes between samples are caught, nothing the
dense check sees is certified free, the geometry and the displacement bound
are conservative, and planning works with the switch on."""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

from lazymapf.certified import certified_checker, conservative_geometry, conservative_shape
from lazymapf.evaluator import CollisionChecker, Evaluator
from lazymapf.world import World, make_obstacle, se3
from robots import RobotSpec, load_robot

ROBOTS = ["panda", "iiwa14"]


def checker_pairs(cc) -> list[tuple[str, str]]:
    names = [g.name for g in cc.geom.geometryObjects]
    return [(names[p.first], names[p.second]) for p in cc.geom.collisionPairs]


def dense_collides(cc, q0, q1, step=1e-3) -> bool:
    """Sampled check on the same conservative geometry, samples at most ``step``
    metres apart for every point (by the displacement bound)."""
    dense = CollisionChecker(cc.model, cc.geom.copy(), checker_pairs(cc))
    reach = float((cc.W @ np.abs(q1 - q0)).max(initial=0.0))
    n = max(2, int(np.ceil(reach / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    hit, _ = dense.first_collision(q0 + t * (q1 - q0))
    return hit


def random_boxes(rng, k=8):
    return [make_obstacle("box", se3(rng.uniform([-0.7, -0.7, 0.05], [0.7, 0.7, 1.1]),
                                     rng.uniform(-np.pi, np.pi, 3)),
                          size=rng.uniform([0.02, 0.02, 0.02], [0.3, 0.3, 0.3])) for _ in range(k)]


# -- a graze between two samples -------------------------------------------
def grazing_world():
    """iiwa14's tip sphere swings (joint 2) past a 2 mm box; the box touches it
    only around the middle of a 0.05 rad motion, whose only samples are its ends."""
    robot = load_robot("iiwa14")
    qm = np.array([0.0, 0.9, 0.0, -0.3, 0.0, 0.4, 0.0])
    arm = World([(robot, se3([0, 0, 0]))]).arms[0]
    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, qm)
    gdata = arm.collision.createData()
    pin.updateGeometryPlacements(arm.model, data, arm.collision, gdata)
    axis_o = data.oMi[2].translation
    axis = data.oMi[2].rotation[:, 2]
    best = None
    for g, obj in enumerate(arm.collision.geometryObjects):
        if isinstance(obj.geometry, coal.Sphere) and obj.parentJoint >= 3:
            c = gdata.oMg[g].translation
            radial = (c - axis_o) - axis * np.dot(c - axis_o, axis)
            far = np.linalg.norm(radial) + obj.geometry.radius
            if best is None or far > best[0]:
                best = (far, c, radial / np.linalg.norm(radial), obj.geometry.radius)
    _, c, u, rho = best
    e = np.zeros(7)
    e[1] = 0.025
    # The outermost position along a ray (radial first) at which a 2 mm box still
    # touches the arm at qm, kept if the box misses the arm at both ends.
    rng = np.random.default_rng(0)
    rays = [u] + [u + 0.5 * v for v in rng.normal(size=(40, 3))]
    def free(box, q):
        return Evaluator(World([(robot, se3([0, 0, 0]))], [box])).config_valid(0, q)
    for ray in rays:
        ray = ray / np.linalg.norm(ray)
        for s in np.arange(rho + 0.05, 0.0, -2.5e-4):
            box = make_obstacle("box", se3(c + ray * s), size=[0.002, 0.002, 0.002])
            if not free(box, qm):
                break
        if free(box, qm - e) and free(box, qm + e):
            break
    else:
        raise AssertionError("no grazing placement found")
    return World([(robot, se3([0, 0, 0]))], [box]), qm - e, qm + e, qm


def test_graze_between_samples_is_caught():
    world, q0, q1, qm = grazing_world()
    plain = Evaluator(world, resolution=0.05, cache=False)
    assert plain.config_valid(0, q0) and plain.config_valid(0, q1)
    assert not plain.config_valid(0, qm)  # the graze is real
    assert plain.motion_valid(0, q0, q1)  # and the samples miss it
    cert = Evaluator(world, resolution=0.05, cache=False, certified=True)
    assert not cert.motion_valid(0, q0, q1)
    assert cert.counters.edge_evaluations == 1
    # Away from the box, the same swing is certified free.
    far = World([(world.arms[0].robot, se3([0, 0, 0]))],
                [make_obstacle("box", se3([2.0, 2.0, 0.5]), size=[0.1, 0.1, 0.1])])
    assert Evaluator(far, certified=True).motion_valid(0, q0, q1)


# -- soundness on random motions ---------------------------------------------
@pytest.mark.parametrize("name", ROBOTS)
def test_never_free_where_dense_check_finds_contact(name):
    rng = np.random.default_rng(7)
    robot = load_robot(name)
    free = contact = 0
    for trial in range(4):
        world = World([(robot, se3([0, 0, 0]))], random_boxes(rng))
        cc = certified_checker(world, (0,))
        for _ in range(10):
            q0 = robot.sample_uniform(rng)
            d = rng.normal(size=robot.dof)
            q1 = np.clip(q0 + d * rng.uniform(0.05, 0.6) / np.abs(d).max(), robot.lower, robot.upper)
            ok, _ = cc.motion_free(q0, q1)
            hit = dense_collides(cc, q0, q1)
            assert not (ok and hit), (trial, q0, q1)
            free += ok
            contact += hit
    assert free > 0 and contact > 0  # both outcomes were exercised


def test_arms_apart_and_composite_are_sound(two_panda_world, panda):
    rng = np.random.default_rng(3)
    pair = certified_checker(two_panda_world, (0, 1), environment=False)
    comp = certified_checker(two_panda_world, (0, 1))
    seen = set()
    for _ in range(25):
        qa0, qb0 = panda.sample_uniform(rng), panda.sample_uniform(rng)
        qa1 = np.clip(qa0 + rng.uniform(-0.4, 0.4, 7), panda.lower, panda.upper)
        qb1 = np.clip(qb0 + rng.uniform(-0.4, 0.4, 7), panda.lower, panda.upper)
        q0, q1 = np.r_[qa0, qb0], np.r_[qa1, qb1]
        for cc in (pair, comp):
            ok, _ = cc.motion_free(q0, q1)
            hit = dense_collides(cc, q0, q1, step=2e-3)
            assert not (ok and hit)
            seen.add(ok)
    assert seen == {True, False}


# -- conservative geometry ----------------------------------------------------
def _robot_or_urdf(name: str):
    """A known robot, or example-robot-data's primitives-only panda_collision.urdf (not a
    planning robot: it self-collides everywhere as read, but its geometry is all primitives)."""
    if name != "panda_collision":
        return load_robot(name)
    urdf = Path(load_robot("panda").urdf_path).with_name("panda_collision.urdf")
    return load_robot(RobotSpec(urdf=str(urdf)))


@pytest.mark.parametrize("name", ROBOTS + ["panda_collision"])
def test_certified_geometry_contains_urdf_geometry(name):
    world = World([(_robot_or_urdf(name), se3([0, 0, 0]))])
    geom = conservative_geometry(world.arms[0].collision)
    urdf = world.arms[0].collision
    assert geom.ngeoms == urdf.ngeoms
    probe = coal.Sphere(1e-6)
    req, hulls = coal.DistanceRequest(), 0
    for src, dst in zip(urdf.geometryObjects, geom.geometryObjects):
        assert (src.name, src.parentJoint) == (dst.name, dst.parentJoint)
        assert src.placement.isApprox(dst.placement)
        if src.geometry.getObjectType() == coal.OBJECT_TYPE.OT_GEOM:
            assert conservative_shape(src.geometry) == src.geometry  # primitives are kept
            assert type(dst.geometry) is type(src.geometry) and dst.geometry == src.geometry
            continue
        hulls += 1
        assert isinstance(dst.geometry, coal.ConvexBase)
        verts = np.asarray(src.geometry.vertices(), dtype=float)
        normals = np.asarray(dst.geometry.normals(), dtype=float)
        offsets = np.asarray(dst.geometry.offsets(), dtype=float).ravel()
        # Coal's faces are halfspaces n . x + offset <= 0: every mesh vertex is inside every face.
        assert (verts @ normals.T + offsets <= 1e-9).all()
        for v in verts[:: max(1, len(verts) // 20)]:
            res = coal.DistanceResult()
            d = coal.distance(dst.geometry, coal.Transform3s(), probe,
                              coal.Transform3s(np.eye(3), v), req, res)
            assert d <= 1e-6
    assert hulls == (9 if name == "panda" else 0)


def sample_points(obj, rng, n=24) -> np.ndarray:
    """Points of a geometry, in its parent joint's frame (surface/vertices)."""
    shape = obj.geometry
    if isinstance(shape, coal.ConvexBase):
        local = np.asarray(shape.points(), dtype=float)
    else:
        dirs = rng.normal(size=(n, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        if isinstance(shape, coal.Sphere):
            local = dirs * shape.radius
        elif isinstance(shape, coal.Box):
            local = np.sign(dirs) * shape.halfSide
        elif isinstance(shape, (coal.Cylinder, coal.Capsule)):
            r = shape.radius
            local = np.c_[dirs[:, :2] / np.linalg.norm(dirs[:, :2], axis=1, keepdims=True) * r,
                          np.sign(dirs[:, 2]) * shape.halfLength]
            if isinstance(shape, coal.Capsule):
                local[:, 2] += np.sign(dirs[:, 2]) * r
        else:
            raise TypeError(type(shape))
    return local @ obj.placement.rotation.T + obj.placement.translation


@pytest.mark.parametrize("name", ROBOTS)
def test_displacement_bound_is_conservative(name):
    rng = np.random.default_rng(11)
    robot = load_robot(name)
    world = World([(robot, se3([0.1, -0.2, 0.3], [0, 0, 0.7]))])
    cc = certified_checker(world, (0,))
    model, data = cc.model, cc.model.createData()
    points = [sample_points(obj, rng) for obj in cc.geom.geometryObjects]
    tight = 0.0
    for _ in range(15):
        q0 = robot.sample_uniform(rng)
        q1 = robot.sample_uniform(rng)
        path = np.zeros(len(points))
        prev = None
        for t in np.linspace(0.0, 1.0, 101):
            pin.forwardKinematics(model, data, q0 + t * (q1 - q0))
            now = [(pts @ data.oMi[obj.parentJoint].rotation.T + data.oMi[obj.parentJoint].translation)
                   for obj, pts in zip(cc.geom.geometryObjects, points)]
            if prev is not None:
                path += [np.linalg.norm(a - b, axis=1).max() for a, b in zip(now, prev)]
            prev = now
        bound = cc.geometry_weights @ np.abs(q1 - q0)
        assert (path <= bound + 1e-9).all()
        moving = bound > 0
        tight = max(tight, float((path[moving] / bound[moving]).max()))
    assert tight > 0.3  # and not vacuous


# -- switch --------------------------------------------------------------------
def test_certified_cbls_plans_a_small_two_arm_problem(panda, tmp_path_factory):
    from lazymapf.planners import make_planner
    from lazymapf.problem import Problem
    from lazymapf.roadmap import RoadmapParams, get_roadmap
    from lazymapf.settings import CBSSettings

    roadmap = get_roadmap(panda, RoadmapParams.for_robot(panda, n=300),
                          cache_dir=tmp_path_factory.mktemp("roadmaps"), progress=False)
    # Two facing Pandas swap sides over a table: the direct sweeps collide when simultaneous.
    world = World([(panda, se3([-0.5, 0, 0])), (panda, se3([0.5, 0, 0], [0, 0, np.pi]))],
                  [make_obstacle("box", se3([0.0, 0.0, -0.03]), size=[2.0, 1.0, 0.04])])
    a = np.array([1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8])
    b = np.array([-1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8])
    problem = Problem(world, [a, a], [b, b])
    ev = Evaluator(world, certified=True)
    result = make_planner("cbls", [roadmap, roadmap]).plan(problem, ev, CBSSettings(time_limit=30.0))
    assert result.solved, result.status
    assert ev.counters.edge_evaluations > 0 and ev.counters.pair_checks > 0
    steps = len(result.paths[0])
    assert all(len(p) == steps for p in result.paths)
    for t in range(steps - 1):
        a0, a1 = result.paths[0][t], result.paths[0][t + 1]
        b0, b1 = result.paths[1][t], result.paths[1][t + 1]
        assert ev.motion_valid(0, a0, a1) and ev.motion_valid(1, b0, b1)
        assert ev.arms_apart(0, a0, a1, 1, b0, b1)


SCENE = """
[[arms]]
robot = "iiwa14"
base = [0.0, 0.0, 0.0]
start = [0.0, 0.5, 0.0, -1.0, 0.0, 0.5, 0.0]
goal = [0.8, 0.3, 0.2, -1.2, 0.1, 0.6, 0.3]

[planner]
name = "rrtconnect"
"""


@pytest.mark.parametrize("how,expected", [("default", True), ("flag", True), ("scene", True),
                                          ("no-flag", False), ("scene-off", False),
                                          ("flag-over-scene-off", True)])
def test_cli_switch_is_reported(how, expected, tmp_path):
    import json

    from lazymapf.cli import main

    text = SCENE + {"scene": "certified = true\n", "scene-off": "certified = false\n",
                    "flag-over-scene-off": "certified = false\n"}.get(how, "")
    (tmp_path / "scene.toml").write_text(text)
    argv = ["plan", str(tmp_path / "scene.toml"), "--json", str(tmp_path / "out.json"), "-q"]
    flags = {"flag": ["--certified"], "no-flag": ["--no-certified"],
             "flag-over-scene-off": ["--certified"]}.get(how, [])
    assert main(argv + flags) == 0
    stats = json.loads((tmp_path / "out.json").read_text())["stats"]
    assert stats["certified"] is expected


def test_scene_certified_must_be_a_bool(tmp_path, capsys):
    from lazymapf.cli import main

    (tmp_path / "scene.toml").write_text(SCENE + 'certified = "yes"\n')
    assert main(["plan", str(tmp_path / "scene.toml"), "-q"]) == 2
    assert "[planner] .certified" in capsys.readouterr().err


# -- hulls that touch around meshes that do not ---------------------------------
def test_touching_hulls_fall_back_to_the_meshes():
    """A UR5 with its wrist folded into the hull of its forearm: the sampled check calls the
    configuration free, and so must the certified one, or no certified motion could leave
    it (a valid start would be reported enclosed). Motions certified from it pass the dense
    re-check of the URDF meshes."""
    from lazymapf.certified import CertifiedChecker, conservative_object
    from lazymapf.validate import dense_contacts

    world = World([(load_robot("ur5"), se3([0, 0, 0]))])
    hulls_only = CertifiedChecker(*world.checked_model((0,), True,
                                                       geometry=conservative_object))
    with_meshes = certified_checker(world, (0,))
    sampled = Evaluator(world, certified=False, cache=False)
    rng = np.random.default_rng(7)
    robot = world.arms[0].robot
    folded = None
    for _ in range(4000):
        q = robot.sample_uniform(rng)
        if sampled.config_valid(0, q) and not hulls_only.config_free(q):
            folded = q
            break
    assert folded is not None, "no UR5 configuration with touching hulls and apart meshes found"
    assert with_meshes.config_free(folded)
    certified = 0
    for _ in range(30):
        d = rng.normal(size=folded.shape)
        q1 = folded + 0.1 * d / np.abs(d).max()
        if with_meshes.motion_free(folded, q1)[0]:
            certified += 1
            assert not hulls_only.motion_free(folded, q1)[0]
            assert not dense_contacts(world, [np.array([folded, q1])], 0.05, factor=16)
    assert certified > 0


def test_split_certifies_close_pairs_of_one_arm():
    """A UR5's wrist and flange are 2 cm apart in every configuration: inflating each by its
    own sweep never certifies a long motion, the refined certificate, with the close pairs
    split (each with its own margin), does, and it certifies every motion the first try does."""
    from lazymapf.certified import swept_certifier

    world = World([(load_robot("ur5"), se3([0, 0, 0]))])
    swept = swept_certifier(world, (0,), True)
    assert swept.splits
    sampled = Evaluator(world, certified=False, cache=False)
    robot = world.arms[0].robot
    rng = np.random.default_rng(3)
    whole = split = 0
    for _ in range(40):
        q0, q1 = robot.sample_uniform(rng), robot.sample_uniform(rng)
        q1 = q0 + (q1 - q0) * 1.5 / np.abs(q1 - q0).sum()
        if not sampled.motion_valid(0, q0, q1):
            continue
        a, b = swept.motion_free(q0, q1)[0], swept.refined_free(q0, q1)[0]
        assert b or not a
        whole += a
        split += b
    assert split > whole + 10


def _first_grid_motions(kind: str, rng, count: int):
    """Motions whose first inflated try fails: Panda arm among boxes (close pairs split) or
    two facing Pandas (no split), with their sampled certifier."""
    from lazymapf.certified import swept_certifier

    robot = load_robot("panda")
    out = []
    while len(out) < count:
        if kind == "arm":
            world = World([(robot, se3([0, 0, 0]))], random_boxes(rng))
            swept = swept_certifier(world, (0,), True)
        else:
            world = World([(robot, se3([0, 0, 0])), (robot, se3([0.5, 0, 0], [0, 0, np.pi]))])
            swept = swept_certifier(world, (0, 1), False)
        for _ in range(40):
            if kind == "arm":
                q0, q1 = robot.sample_uniform(rng), robot.sample_uniform(rng)
                q1 = q0 + (q1 - q0) * 0.3 / np.abs(q1 - q0).max()
            else:
                a0, b0 = robot.sample_uniform(rng), robot.sample_uniform(rng)
                d = rng.normal(size=14)
                q0 = np.r_[a0, b0]
                q1 = np.clip(q0 + 0.3 * d / np.abs(d).max(), np.r_[robot.lower, robot.lower],
                             np.r_[robot.upper, robot.upper])
            ok, _, first = swept.first_try(q0, q1)
            if not ok:
                out.append((swept, q0, q1, first))
    return out[:count]


@pytest.mark.parametrize("kind", ["arm", "pair"])
def test_refinement_reuses_the_first_grid_with_the_same_verdict(kind):
    """The refined certificate started from the first try's verdicts (its passed samples,
    and without split pairs its touch) certifies exactly the motions it certifies from
    scratch, checking fewer configurations; the evaluator's certificate goes that way."""
    rng = np.random.default_rng(11 if kind == "arm" else 12)
    certified = saved = 0
    for swept, q0, q1, first in _first_grid_motions(kind, rng, 60):
        assert swept.splits == (kind == "arm")
        fresh, n_fresh = swept.refined_free(q0, q1)
        reused, n_reused = swept.refined_free(q0, q1, first=first)
        assert fresh == reused
        assert n_reused == n_fresh - len(first.passed) - (not swept.splits)
        certified += reused
        saved += n_fresh - n_reused
    assert 0 < certified < 60  # both verdicts exercised
    assert saved > 0


def test_first_grid_of_another_grid_or_motion_never_certifies():
    """Verdicts of the first try are of its own motion and grid only: handed to the
    refinement of another motion, or claimed for a coarser grid of this one, they are
    refused, not trusted (trusted, they would certify a motion whose samples collide)."""
    from lazymapf.certified import FirstGrid, swept_certifier

    robot = load_robot("panda")
    world = World([(robot, se3([0, 0, 0])), (robot, se3([0.5, 0, 0], [0, 0, np.pi]))])
    swept = swept_certifier(world, (0, 1), False)
    sampled = Evaluator(world, certified=False, cache=False)
    rng = np.random.default_rng(5)
    found = None
    for _ in range(400):
        (a0, a1), (b0, b1) = [(robot.sample_uniform(rng), robot.sample_uniform(rng)) for _ in "ab"]
        if (sampled.pair_config_valid(0, a0, 1, b0) and sampled.pair_config_valid(0, a1, 1, b1)
                and not sampled.arms_apart(0, a0, a1, 1, b0, b1)):
            found = np.r_[a0, b0], np.r_[a1, b1]
            break
    assert found is not None, "no pair motion colliding only between its ends"
    q0, q1 = found
    ok, _, first = swept.first_try(q0, q1)
    assert not ok
    assert not swept.refined_free(q0, q1, first=first)[0]
    # every sample of a coarser grid "passed": the refinement must not take it for this grid
    coarse = first.n // 2
    claim = FirstGrid(first.q0, first.q1, coarse, np.arange(coarse + 1), -1)
    with pytest.raises(ValueError):
        swept.refined_free(q0, q1, first=claim)
    # this grid's verdicts, trusted blindly as all passed, would certify the colliding motion:
    # the refinement believes what it is given, so what it is given must be of this motion
    assert swept.refined_free(q0, q1, first=first._replace(passed=np.arange(first.n + 1),
                                                           touched=-1))[0]
    # the reversed motion, or another one, is another grid's samples
    with pytest.raises(ValueError):
        swept.refined_free(q1, q0, first=first)
    with pytest.raises(ValueError):
        swept.refined_free(q0, 0.5 * (q0 + q1), first=first)
