"""Render a world and a multi-arm motion to one self-contained, offline HTML file.

meshcat's ``Visualizer`` normally talks to a meshcat-server subprocess over
ZeroMQ. Here it is given a :class:`RecordingWindow` instead, which keeps the
scene tree in-process (as the server would) and writes the static page
itself: meshcat's viewer JavaScript inlined, then every recorded command as a
base64 msgpack blob decoded synchronously, in order, so objects exist before
their properties and the animation are applied. The page loads nothing from
the network and needs no server.

Geometry is converted from the Pinocchio/Coal objects directly: primitives to
meshcat primitives (cylinders and capsules as triangle meshes along z, as Coal
has them), meshes from the Coal BVH (the vertices Pinocchio already scaled by
``meshScale``) as indexed triangle meshes, which are far smaller than the
mesh files. A mesh is converted once and reused for every arm and pose.
"""

from __future__ import annotations

import base64
import html as _html
import math
import warnings
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import umsgpack

# meshcat imports its zmq server module, which imports a deprecated pyzmq module
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.geometry as mg
    from meshcat.animation import Animation
    from meshcat.servers.tree import SceneTree, find_node, walk
    from meshcat.visualizer import Visualizer

from ..files import write_text_atomic
from ..world import World

__all__ = ["ARM_COLORS", "RecordingWindow", "render_html", "render_plan"]

#: Per-arm colours (0xRRGGBB), cycled when there are more arms.
ARM_COLORS = (0xD62728, 0x1F5FD6, 0x2CA02C, 0xFF7F0E,
              0x9467BD, 0x17BECF, 0xE377C2, 0x8C564B)
OBSTACLE_COLOR = 0x8A8F98


# --------------------------------------------------------------------------- window


class RecordingWindow:
    """A meshcat window that records commands into a scene tree, in-process.

    It mirrors what meshcat's ZMQ server keeps (last object, properties,
    transform and animation per path); :meth:`get_scene` replays it as a
    static HTML page, which ``Visualizer.static_html()`` returns.
    """

    def __init__(self, title: str = "lazymapf"):
        self.tree = SceneTree()
        self.animations: list[bytes] = []
        self.title = title
        self.camera_target: list[float] | None = None  # OrbitControls target, three.js frame

    @staticmethod
    def _pack(data: dict) -> bytes:
        return umsgpack.packb(data, force_float_precision="single")

    def send(self, command) -> None:
        data = command.lower()
        blob = self._pack(data)
        if data["type"] == "set_animation":
            self.animations = [blob]  # meshcat keeps one animation; apply it last
            return
        path = [p for p in data["path"].split("/") if p]
        if data["type"] == "delete":
            if path:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if data["type"] == "set_object":
            node.object, node.properties = blob, []
        elif data["type"] == "set_transform":
            node.transform = blob
        elif data["type"] == "set_property":
            node.properties.append(blob)

    def commands(self) -> list[bytes]:
        out = []
        for node in walk(self.tree):
            out += ([node.object] if node.object is not None else []) + node.properties
            out += [node.transform] if node.transform is not None else []
        return out + self.animations

    def get_scene(self) -> str:
        js = (Path(mg.__file__).parent / "viewer" / "dist" / "main.min.js").read_text("utf-8")
        blobs = ",\n".join(f'"{base64.b64encode(b).decode("ascii")}"' for b in self.commands())
        target = ""
        if self.camera_target is not None:
            x, y, z = self.camera_target
            target = f"viewer.controls.target.set({x!r}, {y!r}, {z!r}); viewer.controls.update();"
        return _PAGE.format(title=_html.escape(self.title), commands=blobs, target=target,
                            mainminjs=js.replace("</script", "<\\/script"))


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{mainminjs}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  function bytes(s) {{
    var b = atob(s), a = new Uint8Array(b.length);
    for (var i = 0; i < b.length; i++) a[i] = b.charCodeAt(i);
    return a;
  }}
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) viewer.handle_command_bytearray(bytes(commands[i]));
  {target}
  viewer.set_dirty();
}})();
</script>
</body>
</html>
"""


# --------------------------------------------------------------------------- geometry


class _Placed(mg.Geometry):
    """A meshcat geometry with a fixed intrinsic transform (e.g. y-up cylinder to z-up)."""

    def __init__(self, inner: mg.Geometry, matrix: np.ndarray):
        super().__init__()
        self.inner, self.matrix = inner, matrix
        self.uuid = inner.uuid

    def intrinsic_transform(self):
        return self.matrix

    def lower(self, object_data):
        return self.inner.lower(object_data)


def _revolved(radius: float, half: float, capsule: bool, n: int = 24, rings: int = 6):
    """Vertices/faces of a cylinder or capsule of radius and half-length along z."""
    profile = []  # (r, z) from bottom to top
    if capsule:
        for k in range(rings + 1):
            a = -math.pi / 2 + (math.pi / 2) * k / rings
            profile.append((radius * math.cos(a), -half + radius * math.sin(a)))
        for k in range(rings + 1):
            a = (math.pi / 2) * k / rings
            profile.append((radius * math.cos(a), half + radius * math.sin(a)))
    else:
        profile = [(0.0, -half), (radius, -half), (radius, half), (0.0, half)]
    th = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    verts, faces = [], []
    for r, z in profile:
        verts += [(r * math.cos(t), r * math.sin(t), z) for t in th]
    for i in range(len(profile) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            c, d = a + n, b + n
            faces += [(a, b, d), (a, d, c)]
    return np.array(verts), np.array(faces)


def _bvh_arrays(shape) -> tuple[np.ndarray, np.ndarray]:
    verts = np.asarray(shape.vertices(), dtype=float).reshape(-1, 3)
    faces = np.empty((shape.num_tris, 3), dtype=np.int64)
    for i in range(shape.num_tris):
        t = shape.tri_indices(i)
        faces[i] = (t[0], t[1], t[2])
    return verts, faces


def _convex_arrays(shape) -> tuple[np.ndarray, np.ndarray]:
    verts = np.asarray(shape.points(), dtype=float).reshape(-1, 3)
    faces = []
    for p in range(shape.num_polygons):
        poly = shape.polygons(p) if callable(shape.polygons) else shape.polygons[p]
        idx = [int(poly[k]) for k in range(poly.size())]
        faces += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    return verts, np.array(faces, dtype=np.int64).reshape(-1, 3)


class GeometryConverter:
    """Coal shapes to meshcat geometries; mesh arrays are computed once per shape/file."""

    _CYL_TO_Z = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)

    def __init__(self):
        self._arrays: dict = {}

    def _mesh(self, key, make) -> mg.Geometry:
        if key not in self._arrays:
            self._arrays[key] = make()
        verts, faces = self._arrays[key]
        return mg.TriangularMeshGeometry(verts, faces)

    def convert(self, shape, mesh_key=None) -> mg.Geometry | None:
        """A meshcat geometry for a Coal shape, in the shape's own frame, or None."""
        if isinstance(shape, coal.Box):
            return mg.Box(list(2.0 * np.asarray(shape.halfSide)))
        if isinstance(shape, coal.Sphere):
            return mg.Sphere(float(shape.radius))
        if isinstance(shape, coal.Cylinder):
            cyl = mg.Cylinder(2.0 * float(shape.halfLength), float(shape.radius))
            return _Placed(cyl, self._CYL_TO_Z)
        if isinstance(shape, coal.Capsule):
            r, h = float(shape.radius), float(shape.halfLength)
            return self._mesh(("capsule", r, h), lambda: _revolved(r, h, True))
        if isinstance(shape, coal.Cone):
            cone = mg.Cylinder(2.0 * float(shape.halfLength),  # apex at +z, as in Coal
                               radiusTop=0.0, radiusBottom=float(shape.radius))
            return _Placed(cone, self._CYL_TO_Z)
        if isinstance(shape, coal.Ellipsoid):
            return mg.Ellipsoid(list(np.asarray(shape.radii)))
        key = mesh_key if mesh_key is not None else id(shape)
        if isinstance(shape, coal.ConvexBase):
            return self._mesh(("convex", key), lambda: _convex_arrays(shape))
        if hasattr(shape, "tri_indices") and hasattr(shape, "num_vertices"):
            return self._mesh(("bvh", key), lambda: _bvh_arrays(shape))
        return None


def _mesh_key(go: pin.GeometryObject):
    path = getattr(go, "meshPath", "") or ""
    if path and path.upper() not in ("BOX", "SPHERE", "CYLINDER", "CAPSULE"):
        return (path, tuple(np.round(np.asarray(go.meshScale, dtype=float), 9)))
    return None


# --------------------------------------------------------------------------- scene


def _mat(color: int, opacity: float = 1.0) -> mg.MeshPhongMaterial:
    return mg.MeshPhongMaterial(color=color, opacity=opacity, transparent=opacity < 1.0,
                                depthWrite=opacity >= 1.0, reflectivity=0.3)


def _node_name(name: str, prefix: str) -> str:
    name = name.removeprefix(prefix)
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _parent_joints(geom: pin.GeometryModel) -> list[int]:
    return sorted({go.parentJoint for go in geom.geometryObjects})


def _draw_arm(vis: Visualizer, conv: GeometryConverter, arm, geom: pin.GeometryModel,
              material: mg.Material) -> None:
    """Arm geometry under ``vis``: one group per parent joint, geometries at their placements."""
    for go in geom.geometryObjects:
        g = conv.convert(go.geometry, _mesh_key(go))
        if g is None:
            continue
        node = vis[f"j{go.parentJoint}"][_node_name(go.name, arm.prefix)]
        node.set_object(g, material)
        node.set_transform(go.placement.homogeneous)


def _joint_poses(model: pin.Model, data: pin.Data, q: np.ndarray, joints: list[int]) -> dict:
    pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
    return {j: data.oMi[j].homogeneous.copy() for j in joints}


def _obstacle_radius(ob) -> float:
    p = ob.params
    if ob.kind == "box":
        return 0.5 * float(np.linalg.norm(p["size"]))
    if ob.kind == "sphere":
        return float(p["radius"])
    if ob.kind == "cylinder":
        return float(math.hypot(p["radius"], 0.5 * p["length"]))
    if ob.kind == "capsule":
        return float(p["radius"] + 0.5 * p["length"])
    ob.shape.computeLocalAABB()
    return float(ob.shape.aabb_radius) + float(np.linalg.norm(ob.shape.aabb_center))


def _frame_camera(vis: Visualizer, points: np.ndarray) -> None:
    """Aim the default camera at the box around ``points`` (N, 3), seen from the side."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    lo[2] = min(lo[2], 0.0)
    center = 0.5 * (lo + hi)
    ext = hi - lo
    radius = max(0.5 * float(np.linalg.norm(ext)), 0.3)
    # look across the longer horizontal extent so the arms stand side by side
    direction = np.array([0.45, -1.0, 0.55]) if ext[0] >= ext[1] else np.array([1.0, 0.45, 0.55])
    direction /= np.linalg.norm(direction)
    distance = radius / math.tan(math.radians(75.0 / 2)) * 0.95
    eye = center + direction * distance
    # three.js is y-up: meshcat's scene root and the camera's "rotated" frame
    # map (x, y, z) -> (x, z, -y)
    vis["/Cameras/default"].set_transform(np.eye(4))
    vis["/Cameras/default/rotated/<object>"].set_property("position", _three(eye))
    # OrbitControls looks at (and orbits about) its target, in three.js world coordinates;
    # meshcat has no command for it, so the page sets it after replaying the commands
    vis.window.camera_target = _three(center)


def _three(p) -> list[float]:
    return [float(p[0]), float(p[2]), float(-p[1])]


def render_html(world: World, paths: list[np.ndarray], out_path, *, geometry: str = "collision",
                fps: int = 30, seconds_per_step: float = 0.5, show_start_goal: bool = True,
                title: str | None = None, loop: bool = True, step_time: float = 0.2) -> Path:
    """Write the world and the arms' motion to one self-contained HTML file.

    ``paths[i]`` is arm i's (K, dof_i) waypoint array (all arms the same K);
    between waypoints the joints move linearly, ``seconds_per_step`` per step,
    keyed ``fps`` times a second. ``geometry`` picks the arms' collision
    (default, small) or visual geometry; start and goal ghosts always use the
    collision geometry. Moving obstacles (with a trajectory) are animated on
    the same frames, at their positions at simulation time ``k * step_time``
    for waypoint k (interpolated in between). Returns the written path.
    """
    if geometry not in ("collision", "visual"):
        raise ValueError(f"geometry must be 'collision' or 'visual', not {geometry!r}")
    if len(paths) != world.num_arms:
        raise ValueError(f"{len(paths)} paths for {world.num_arms} arms")
    paths = [np.atleast_2d(np.asarray(p, dtype=float)) for p in paths]
    ks = {len(p) for p in paths}
    if len(ks) != 1 or 0 in ks:
        raise ValueError(f"every path needs the same, non-zero number of waypoints; "
                         f"got {sorted(ks)}")
    K = ks.pop()
    for arm, p in zip(world.arms, paths):
        if p.shape[1] != arm.dof:
            raise ValueError(f"arm {arm.index}: path has {p.shape[1]} columns, "
                             f"arm has {arm.dof} dof")

    window = RecordingWindow(title or "lazymapf plan")
    vis = Visualizer(window=window)
    conv = GeometryConverter()
    root = vis["lazymapf"]
    points = []

    for ob in world.obstacles:
        key = ("obstacle", ob.params.get("path"), tuple(ob.params.get("scale", ())))
        g = conv.convert(ob.shape, key)
        if g is None:
            continue
        node = root["obstacles"][_node_name(ob.name, "")]
        node.set_object(g, _mat(OBSTACLE_COLOR))
        node.set_transform(ob.placement.homogeneous)
        r = _obstacle_radius(ob)
        points += [ob.placement.translation - r, ob.placement.translation + r]

    step_frames = max(1, int(round(fps * seconds_per_step)))
    anim = Animation(default_framerate=fps)
    for arm, path in zip(world.arms, paths):
        color = ARM_COLORS[arm.index % len(ARM_COLORS)]
        geom = arm.collision if geometry == "collision" else arm.visual
        data = arm.model.createData()
        joints = _parent_joints(geom)
        node = root[f"arm{arm.index}"]
        _draw_arm(node, conv, arm, geom, _mat(color))
        if show_start_goal:
            for tag, q, alpha in (("start", path[0], 0.18), ("goal", path[-1], 0.30)):
                ghost = root[f"arm{arm.index}_{tag}"]
                _draw_arm(ghost, conv, arm, arm.collision, _mat(color, alpha))
                cj = _parent_joints(arm.collision)
                for j, M in _joint_poses(arm.model, data, q, cj).items():
                    ghost[f"j{j}"].set_transform(M)
        for j, M in _joint_poses(arm.model, data, path[0], joints).items():
            node[f"j{j}"].set_transform(M)
        if K > 1:
            frame = 0
            for k in range(K - 1):
                last = k == K - 2
                for s in range(step_frames + (1 if last else 0)):
                    q = path[k] + (path[k + 1] - path[k]) * (s / step_frames)
                    poses = _joint_poses(arm.model, data, q, joints)
                    with anim.at_frame(node, frame) as f:
                        for j, M in poses.items():
                            if j != 0:
                                f[f"j{j}"].set_transform(M)
                    points += [M[:3, 3] for M in poses.values()]
                    frame += 1
        else:
            points += [M[:3, 3] for M in _joint_poses(arm.model, data, path[0], joints).values()]
        points.append(arm.base.translation)

    moving = [ob for ob in world.obstacles if ob.moving]
    if moving and K > 1:
        frames = np.arange((K - 1) * step_frames + 1)
        for ob in moving:
            node = root["obstacles"][_node_name(ob.name, "")]
            M = ob.placement.homogeneous.copy()
            for frame, p in zip(frames, ob.positions_at(frames / step_frames * step_time)):
                M[:3, 3] = p
                with anim.at_frame(node, int(frame)) as f:
                    f.set_transform(M)
            r = _obstacle_radius(ob)
            points += [ob.trajectory[:, 1:].min(axis=0) - r, ob.trajectory[:, 1:].max(axis=0) + r]

    # a light, neutral backdrop instead of meshcat's blue sky: the arms' colours stand out
    vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
    vis["/Background"].set_property("bottom_color", [0.78, 0.80, 0.83])
    pts = np.array(points, dtype=float).reshape(-1, 3)
    reach = 0.15  # links extend beyond their joint origins
    _frame_camera(vis, np.vstack([pts - reach, pts + reach]))
    if anim.clips:
        vis.set_animation(anim, play=True, repetitions=1_000_000 if loop else 1)

    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, vis.static_html())
    return out


def render_plan(scene_or_world, plan, out_path, **kw) -> Path:
    """:func:`render_html` for a :class:`~lazymapf.result.Plan`.

    ``scene_or_world`` is a :class:`~lazymapf.world.World` or anything with a
    ``world`` attribute (a scene, a problem).
    """
    world = scene_or_world if isinstance(scene_or_world, World) else scene_or_world.world
    if not plan.paths:
        raise ValueError(f"plan has no paths (status {plan.status})")
    return render_html(world, list(plan.paths), out_path, **kw)
