"""Load arms by name (example-robot-data or shipped here) or from a user's URDF/SRDF."""

from __future__ import annotations

import hashlib
import os
import re
import warnings
import xml.etree.ElementTree as ET
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from .robot import Robot, RobotSpec

# Joints that are not planned: grippers and fingers are locked at neutral.
PASSIVE_JOINT = re.compile(r"finger|gripper", re.IGNORECASE)

# Arms this project describes itself, shipped as package data.
SHIPPED = {"iiwa14": ("iiwa14.urdf", "iiwa14.srdf"), "iiwa": ("iiwa14.urdf", "iiwa14.srdf")}

# example-robot-data arms known to work as planning arms here.
ERD_ARMS = ("panda", "panda_collision", "ur3", "ur3_limited", "ur5", "ur5_limited", "ur10",
            "ur10_limited", "xarm7", "z1")


class RobotLoadError(ValueError):
    """A robot could not be loaded; the message says which and why."""


def known_robots() -> tuple[str, ...]:
    return tuple(sorted(set(ERD_ARMS) | set(SHIPPED)))


def _erd_paths(name: str) -> tuple[str, str | None, tuple[str, ...]]:
    from example_robot_data.robots_loader import ROBOTS

    if name not in ROBOTS:
        raise RobotLoadError(f"unknown robot {name!r}; known: {', '.join(known_robots())}")
    loader_cls = ROBOTS[name]
    # Instantiating a loader parses the URDF once; that is acceptable (cached below).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loader = loader_cls()
    srdf = getattr(loader, "srdf_path", None)
    model_path = loader.model_path
    return loader.df_path, srdf, (str(Path(model_path).parent.parent), str(model_path))


def resolve(spec: RobotSpec) -> tuple[str, str | None, tuple[str, ...]]:
    """URDF path, SRDF path and package dirs for a spec."""
    if spec.urdf:
        urdf = Path(spec.urdf)
        if not urdf.is_file():
            raise RobotLoadError(f"URDF file not found: {spec.urdf}")
        srdf = None
        if spec.srdf:
            if not Path(spec.srdf).is_file():
                raise RobotLoadError(f"SRDF file not found: {spec.srdf}")
            srdf = str(spec.srdf)
        return str(urdf), srdf, (str(urdf.parent), str(urdf.parent.parent))
    if not spec.name:
        raise RobotLoadError("a robot needs a name or a URDF path")
    if spec.name in SHIPPED:
        urdf_name, srdf_name = SHIPPED[spec.name]
        data = resources.files("robots") / "data"
        return str(data / urdf_name), str(data / srdf_name), (str(data),)
    return _erd_paths(spec.name)


def _srdf_disables_anything(srdf: str | None) -> bool:
    if not srdf:
        return False
    try:
        root = ET.parse(srdf).getroot()
    except ET.ParseError as exc:
        raise RobotLoadError(f"SRDF {srdf} is not valid XML: {exc}") from None
    return root.find("disable_collisions") is not None


def _remove_adjacent_pairs(model: pin.Model, geom: pin.GeometryModel) -> None:
    """Disable pairs between geometries on a joint and its parent joint."""
    keep = []
    for pair in geom.collisionPairs:
        j1 = geom.geometryObjects[pair.first].parentJoint
        j2 = geom.geometryObjects[pair.second].parentJoint
        if model.parents[j1] == j2 or model.parents[j2] == j1 or j1 == j2:
            continue
        keep.append((pair.first, pair.second))
    geom.removeAllCollisionPairs()
    for a, b in keep:
        geom.addCollisionPair(pin.CollisionPair(a, b))


def _identity(urdf: str, srdf: str | None, locked: list[str]) -> str:
    h = hashlib.sha256()
    h.update(Path(urdf).read_bytes())
    h.update(b"\0srdf\0")
    if srdf:
        h.update(Path(srdf).read_bytes())
    h.update(b"\0locked\0" + ",".join(locked).encode())
    return h.hexdigest()


def _joint_limits(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    # A joint without finite limits (continuous, or a URDF that gives none) spans [-pi, pi].
    unbounded = ~np.isfinite(lower) | ~np.isfinite(upper) | (upper <= lower) | (np.abs(lower) > 1e9)
    lower[unbounded] = -np.pi
    upper[unbounded] = np.pi
    return lower, upper


@lru_cache(maxsize=32)
def load_robot(spec: RobotSpec | str) -> Robot:
    """Load a robot by name or spec. Cached: the returned object is shared, do not mutate it."""
    if isinstance(spec, str):
        spec = RobotSpec(name=spec)
    urdf, srdf, package_dirs = resolve(spec)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            full = pin.buildModelFromUrdf(urdf)
            coll = pin.buildGeomFromUrdf(full, urdf, pin.COLLISION, list(package_dirs))
            vis = pin.buildGeomFromUrdf(full, urdf, pin.VISUAL, list(package_dirs))
    except Exception as exc:  # pinocchio raises plain RuntimeError/ValueError on bad files
        raise RobotLoadError(f"cannot load URDF {urdf}: {exc}") from None
    if any(full.joints[j].nq != 1 for j in range(1, full.njoints)):
        raise RobotLoadError(f"{urdf}: only arms with 1-DoF (revolute/prismatic) joints are supported")

    locked_ids = [j for j in range(1, full.njoints) if PASSIVE_JOINT.search(full.names[j])]
    locked = [full.names[j] for j in locked_ids]
    q_ref = np.clip(pin.neutral(full), full.lowerPositionLimit, full.upperPositionLimit)
    if locked_ids:
        model, (coll, vis) = pin.buildReducedModel(full, [coll, vis], locked_ids, q_ref)
    else:
        model = full
    if model.nq == 0:
        raise RobotLoadError(f"{urdf}: no active joints left to plan")

    coll.addAllCollisionPairs()
    if _srdf_disables_anything(srdf):
        pin.removeCollisionPairs(model, coll, srdf, False)
    else:
        _remove_adjacent_pairs(model, coll)

    lower, upper = _joint_limits(model)
    name = spec.name or Path(urdf).stem
    return Robot(
        spec=spec,
        name=name,
        model=model,
        collision_model=coll,
        visual_model=vis,
        lower=lower,
        upper=upper,
        joint_names=tuple(model.names[j] for j in range(1, model.njoints)),
        identity=_identity(urdf, srdf, locked),
        urdf_path=os.path.abspath(urdf),
        srdf_path=os.path.abspath(srdf) if srdf else None,
        package_dirs=package_dirs,
    )
