"""The shipped KUKA LBR iiwa 14 R820 model (robots/data/iiwa14.urdf + .srdf)."""

import coal
import numpy as np
import pinocchio as pin
import pytest

from robots import load_robot

LIMITS_DEG = np.array([170, 120, 170, 120, 170, 120, 175], dtype=float)
PRIMITIVES = (coal.Capsule, coal.Cylinder, coal.Sphere)


@pytest.fixture(scope="module")
def iiwa():
    return load_robot("iiwa14")


def _collides(robot, q):
    data = robot.model.createData()
    gdata = pin.GeometryData(robot.collision_model)
    return bool(pin.computeCollisions(robot.model, data, robot.collision_model, gdata, q, True))


def test_both_names_load_the_same_arm(iiwa):
    assert load_robot("iiwa").identity == iiwa.identity
    assert iiwa.srdf_path is not None and iiwa.srdf_path.endswith("iiwa14.srdf")


def test_dof_and_joint_names(iiwa):
    assert iiwa.dof == 7
    assert iiwa.joint_names == tuple(f"iiwa_joint_{i}" for i in range(1, 8))


def test_limits_as_published(iiwa):
    np.testing.assert_allclose(iiwa.upper, np.deg2rad(LIMITS_DEG), atol=1e-9)
    np.testing.assert_allclose(iiwa.lower, -np.deg2rad(LIMITS_DEG), atol=1e-9)
    assert np.all(iiwa.model.velocityLimit > 0) and np.all(iiwa.model.effortLimit > 0)


def test_flange_height_at_zero(iiwa):
    model = iiwa.model
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(7))
    pin.updateFramePlacements(model, data)
    flange = data.oMf[model.getFrameId("iiwa_link_ee")].translation
    np.testing.assert_allclose(flange, [0.0, 0.0, 1.306], atol=1e-9)
    # A2, A4, A6 at the published heights.
    heights = [data.oMi[model.getJointId(f"iiwa_joint_{i}")].translation[2] for i in (2, 4, 6)]
    np.testing.assert_allclose(heights, [0.360, 0.780, 1.180], atol=1e-9)


def test_collision_geometry_is_primitives_only(iiwa):
    for geom_model in (iiwa.collision_model, iiwa.visual_model):
        assert geom_model.ngeoms > 0
        for obj in geom_model.geometryObjects:
            assert isinstance(obj.geometry, PRIMITIVES), (obj.name, type(obj.geometry))
    links = {iiwa.model.frames[o.parentFrame].name for o in iiwa.collision_model.geometryObjects}
    assert links == {f"link_{i}" for i in range(8)} | {"iiwa_link_ee"}


def test_straight_up_is_free(iiwa):
    assert len(iiwa.collision_model.collisionPairs) > 0
    assert not _collides(iiwa, np.zeros(7))
    assert not _collides(iiwa, iiwa.neutral)


def test_folded_onto_base_collides(iiwa):
    # A2 and A4 folded back so the wrist drops onto the base: must be caught.
    assert _collides(iiwa, np.array([0.0, -2.0, 0.0, 2.0, 0.0, -2.0, 0.0]))
    assert _collides(iiwa, np.array([0.0, 2.0, 0.0, -2.0, 0.0, 2.0, 0.0]))


def test_self_collision_fraction(iiwa):
    # The iiwa's in-line joints and +-120 deg limits on A2/A4/A6 keep the arm
    # almost always clear of itself; only the wrist folded onto the base or
    # A1 link collides. Measured ~0.2% with the shipped capsules.
    q = iiwa.sample_uniform(np.random.default_rng(12345), 500)
    frac = np.mean([_collides(iiwa, x) for x in q])
    assert 0.0 <= frac <= 0.05, frac
