"""PyBullet pushing world: a 0.6 m table, one extruded-polygon object, a cylinder
pusher moved kinematically along straight lines, and an overhead camera.

Plain library (no rclpy). Frames, units and colours follow docs/contracts.md: world
frame ``table`` (origin at the table centre, z up, table top at z = 0); object poses are
(x, y, yaw) of the object's *geometric* frame (origin at the polygon's area centroid),
never Bullet's centre-of-mass frame.

Each ``PushWorld`` owns its own Bullet client in DIRECT mode and passes it everywhere,
so several worlds in one process do not interfere. ``reset`` rebuilds the scene from
scratch after ``resetSimulation``, which is what makes runs bit-identical (Bullet's
``saveState``/``restoreState`` is fragile with compound shapes).
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from typing import ClassVar, Optional, Sequence, Tuple, Union

import numpy as np
import pybullet as pb
from pybullet_utils import bullet_client
from shapely.geometry import Point, Polygon

from push_common import workspace
from push_common.dataclass_parameters import check_ranges, config_from_file

from . import shapes as shp
from .mesh_folders import make_mesh_folder

PolygonLike = Union[str, np.ndarray, Sequence[Sequence[float]]]


@dataclass
class WorldConfig:
    """Simulator parameters. Defaults give quasi-static pushes of small objects."""

    # Image: 160 px across the 0.6 m table = 3.75 mm/px. Measured on this machine with
    # push_sim.benchmark (one core, TinyRenderer, ER_NO_SEGMENTATION_MASK, the table
    # painted in, see render()): 128 px 0.6 ms, 160 px 0.9 ms, 192 px 1.35 ms,
    # 256 px 3.3 ms per frame, against ~3.4 ms of physics for a 2.5 cm push.
    # Precision: the smallest novel object (14 cm^2) covers ~100 px at 160 (~64 at
    # 128); a 1.5 deg yaw change moves its far corners ~0.9 mm = 0.25 px, resolved only
    # by averaging over the ~40 boundary pixels it flips, so 128 px is marginal.
    # 192 px already drops a core below 150 pushes/s (measured 147/s), so ~3.8 mm
    # per pixel is the finest resolution that keeps the budget.
    # The view is 5 cm wider than the table on each side: the paper's targets reach
    # +/-0.28 m, where a large object overhangs the table edge, and perception must
    # still see all of it (an object cut by the image border has no valid VCOM).
    # 184 px over 0.7 m keeps the pixel of 160 px over 0.6 m (3.8 mm).
    image_size: int = 184
    table_size: float = 2 * workspace.TABLE_HALF_SIZE   # m, square, centred
    table_thickness: float = 0.05      # m
    view_size: float = 0.7             # m of the table plane the image spans (square)
    camera_height: float = 10.0        # m; far + narrow FOV ~ orthographic
    object_thickness: float = workspace.OBJECT_THICKNESS   # m; top face at z = thickness
    object_mass: float = 0.1           # kg
    object_friction: float = 0.5       # lateral friction coefficient of the object
    table_friction: float = 0.5        # Bullet multiplies the two: mu = 0.25 default
    pusher_friction: float = 0.3       # object-pusher mu = 0.15 (times object_friction)
    pusher_radius: float = workspace.PUSHER_RADIUS         # m
    pusher_length: float = 0.20        # m (paper: 20 cm)
    pusher_height: float = 0.005       # m, bottom tip above the table top
    pusher_max_force: float = 200.0    # N, constraint force holding the pusher
    push_speed: float = 0.05           # m/s, quasi-static
    max_push_length: float = workspace.MAX_PUSH_LENGTH     # m
    pusher_reach_beyond_table: float = workspace.PUSHER_REACH_BEYOND_TABLE  # m past the edge
    time_step: float = 1.0 / 240.0     # s
    settle_linear_speed: float = 1e-3  # m/s, object "at rest" below this ...
    settle_angular_speed: float = 1e-2  # rad/s ... and this
    settle_consecutive_steps: int = 3  # ... for this many steps in a row
    max_settle_steps: int = 480        # 2 s of simulated time
    push_deceleration: float = 1.0     # m/s^2 ramp-down at the end of a push: below
    #   the friction deceleration (mu*g ~ 2.5 m/s^2), so the object stops with the
    #   pusher instead of coasting on after it is lifted.
    mesh_collision_margin: float = 0.001  # m, Bullet's margin around convex hulls
    fast_table_render: bool = True     # see PushWorld.render
    park_position: Tuple[float, float, float] = (0.0, 0.0, 2.0)  # pusher out of view
    table_rgba: Tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    object_rgba: Tuple[float, float, float, float] = (1.0, 0.45, 0.0, 1.0)
    pusher_rgba: Tuple[float, float, float, float] = (0.2, 0.2, 0.2, 1.0)

    # Every other field is a parameter world.<field> of the sim node (push_common.
    # dataclass_parameters). Not these: the colours are the camera's contract with
    # perception, which segments the object by them (docs/contracts.md), and the park
    # position only keeps the pusher out of view.
    NOT_PARAMETERS: ClassVar[tuple] = ('park_position', 'table_rgba', 'object_rgba', 'pusher_rgba')
    # Accepted ranges (SI units), checked by validate() and given to the parameters.
    RANGES: ClassVar[dict] = dict(
        image_size=(64, 1024), table_size=(0.2, 5.0), table_thickness=(0.001, 0.5), view_size=(0.1, 10.0),
        camera_height=(0.5, 100.0), object_thickness=(0.005, 0.2), object_mass=(1e-3, 10.0),
        object_friction=(0.01, 2.0), table_friction=(0.01, 2.0), pusher_friction=(0.0, 2.0),
        pusher_radius=(0.001, 0.05), pusher_length=(0.01, 1.0), pusher_height=(0.0, 0.05),
        pusher_max_force=(1.0, 1e4), push_speed=(1e-3, 1.0), max_push_length=(0.01, 1.0),
        pusher_reach_beyond_table=(0.0, 0.5), time_step=(1e-4, 0.1), settle_linear_speed=(1e-6, 1.0),
        settle_angular_speed=(1e-6, 10.0), settle_consecutive_steps=(1, 1000), max_settle_steps=(1, 100000),
        push_deceleration=(0.01, 100.0), mesh_collision_margin=(0.0, 0.01))

    def validate(self) -> 'WorldConfig':
        """Raise ValueError naming the first field outside its range (RANGES)."""
        return check_ranges(self)


def world_config_from_file(path) -> WorldConfig:
    """WorldConfig from the sim node's world.* parameters in a graph parameter file
    (push_bringup's config/graph.yaml form); ValueError naming a bad one."""
    return config_from_file(WorldConfig, path, node='sim', prefix='world')


@dataclass
class SpawnResult:
    """What ``reset`` put on the table."""

    shape_name: str                 # shipped name, or "custom" for a user polygon
    polygon: np.ndarray             # (K, 2) object frame, after scaling, CCW, centred
    pose: Tuple[float, float, float]         # x, y, yaw of the geometric frame
    pcom_offset: Tuple[float, float]         # object frame, relative to VCOM
    area: float                     # m^2
    friction: float
    mass: float


@dataclass
class PushResult:
    """Outcome of one ``push``."""

    start: Tuple[float, float]      # executed pusher-centre start, table frame
    end: Tuple[float, float]        # executed pusher-centre end
    touched: bool                   # the pusher touched the object during the push
    pose_before: Tuple[float, float, float]
    pose: Tuple[float, float, float]  # settled pose (geometric frame)
    image: np.ndarray = field(repr=False)  # (H, W, 3) uint8, rendered after settling
    fell_off: bool                  # the object left the table (episode is over)
    sim_time: float                 # s of simulated time since reset
    settle_steps: int               # steps stepped after the pusher was lifted
    settled: bool                   # False only if max_settle_steps was reached
    # m of pusher travel from the start to its first contact with the object (where the
    # pusher was at the simulation step that first saw a normal force); NaN if it never
    # touched. What a robot with a force sensor would report.
    contact_travel: float = math.nan


def _check_finite_pair(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected 2 finite numbers (x, y) in metres, got {value!r}")
    return arr


def _yaw_of(quat) -> float:
    x, y, z, w = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _prism_mesh(poly: np.ndarray, thickness: float):
    """Vertices and triangle indices of a polygon extruded to z in [-t/2, t/2]; the
    top face is triangulated by ear clipping so non-convex outlines render right."""
    k = len(poly)
    half = thickness / 2.0
    verts = [[x, y, half] for x, y in poly] + [[x, y, -half] for x, y in poly]
    idx = []
    for a, b, c in shp.triangulate(poly):
        idx += [a, b, c]                     # top, CCW seen from above
        idx += [c + k, b + k, a + k]         # bottom, CCW seen from below
    for i in range(k):
        j = (i + 1) % k
        idx += [i, i + k, j + k, i, j + k, j]  # side quad, facing outward
    return verts, idx


class PushWorld:
    """A table, one object, a pusher and a camera in a private Bullet client."""

    def __init__(self, config: Optional[WorldConfig] = None, seed: int = 0):
        self.config = config or WorldConfig()
        self.seed = seed  # reserved: the physics is deterministic, nothing is random
        self._client = bullet_client.BulletClient(connection_mode=pb.DIRECT)
        self._mesh_dir = make_mesh_folder()
        self._spawn: Optional[SpawnResult] = None
        self._object = self._pusher = self._constraint = None
        self._inertial_offset = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        self._steps = 0
        self._setup_camera()

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Disconnect the Bullet client (also done when the object is collected)."""
        if self._client is not None:
            self._client.disconnect()
            self._client = None
            self._mesh_dir.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may already be gone
            pass

    @property
    def spawn(self) -> Optional[SpawnResult]:
        """The current object, as returned by the last ``reset``."""
        return self._spawn

    @property
    def sim_time(self) -> float:
        return self._steps * self.config.time_step

    # ---------------------------------------------------------------------- scene
    def reset(self, polygon_or_shape_name: PolygonLike, scale: float = 1.0,
              aspect: float = 1.0, pose: Sequence[float] = (0.0, 0.0, 0.0),
              pcom_offset: Sequence[float] = (0.0, 0.0),
              friction: Optional[float] = None, mass: Optional[float] = None,
              table_friction: Optional[float] = None) -> SpawnResult:
        """Rebuild the scene with one object.

        ``polygon_or_shape_name``: a shipped shape name (shapes.ALL_SHAPES) or a simple
        polygon (K, 2) in metres (re-centred on its area centroid). ``scale``/``aspect``
        as in shapes.scaled. ``pose`` = (x, y, yaw) of the geometric frame; the whole
        polygon must lie on the table. ``pcom_offset`` = PCOM in the object frame
        relative to VCOM; it must lie inside the polygon (or be (0, 0): uniform
        density). Raises ValueError naming the field and its allowed range.
        """
        cfg = self.config
        if isinstance(polygon_or_shape_name, str):
            name, base = polygon_or_shape_name, shp.get_shape(polygon_or_shape_name)
        else:
            name, base = "custom", shp.validate_polygon(polygon_or_shape_name)
        poly = shp.scaled(base, scale, aspect)
        shp.validate_polygon(poly)
        pose_arr = np.asarray(pose, dtype=float).reshape(-1)
        if pose_arr.shape != (3,) or not np.all(np.isfinite(pose_arr)):
            raise ValueError(f"pose: expected 3 finite numbers (x, y, yaw), got {pose!r}")
        x, y, yaw = (float(v) for v in pose_arr)
        half = cfg.table_size / 2.0
        world_poly = self._to_world(poly, (x, y, yaw))
        if np.any(np.abs(world_poly) > half):
            raise ValueError(
                f"pose: the object must lie entirely on the table, x and y of every "
                f"vertex in [-{half}, {half}] m; got vertices up to "
                f"{np.abs(world_poly).max():.3f} m at pose ({x:.3f}, {y:.3f}, {yaw:.3f})")
        pcom = _check_finite_pair("pcom_offset", pcom_offset)
        # A uniform object's COM is its VCOM even where that lies outside a non-convex
        # outline, so the default is always allowed; any other PCOM must be inside.
        if np.any(pcom != 0.0) and not Polygon(poly).contains(Point(pcom)):
            bmin, bmax = poly.min(axis=0), poly.max(axis=0)
            raise ValueError(
                f"pcom_offset: ({pcom[0]:.4f}, {pcom[1]:.4f}) m must lie inside the object "
                f"polygon (object frame, bounding box x in [{bmin[0]:.4f}, {bmax[0]:.4f}], "
                f"y in [{bmin[1]:.4f}, {bmax[1]:.4f}] m)")
        friction = cfg.object_friction if friction is None else float(friction)
        if not (math.isfinite(friction) and 0.0 <= friction <= 2.0):
            raise ValueError(f"friction: must be in [0, 2], got {friction}")
        mass = cfg.object_mass if mass is None else float(mass)
        if not (math.isfinite(mass) and 1e-3 <= mass <= 10.0):
            raise ValueError(f"mass: must be in [0.001, 10] kg, got {mass}")
        # This scene's table only (domain randomisation); the next reset without it
        # has the configuration's again.
        table_friction = cfg.table_friction if table_friction is None else float(table_friction)
        if not (math.isfinite(table_friction) and 0.01 <= table_friction <= 2.0):
            raise ValueError(f"table_friction: must be in [0.01, 2], got {table_friction}")

        self._build_scene(poly, (x, y, yaw), pcom, friction, mass, table_friction)
        self._spawn = SpawnResult(name, poly, (x, y, yaw), (float(pcom[0]), float(pcom[1])),
                                  float(Polygon(poly).area), friction, mass)
        return self._spawn

    def _build_scene(self, poly, pose, pcom, friction, mass, table_friction) -> None:
        cfg, c = self.config, self._client
        c.resetSimulation()
        # resetSimulation forgets every engine parameter: set them again, every time.
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(cfg.time_step)
        c.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        self._steps = 0

        half = cfg.table_size / 2.0
        table = c.createMultiBody(
            baseMass=0,
            baseCollisionShapeIndex=c.createCollisionShape(
                pb.GEOM_BOX, halfExtents=[half, half, cfg.table_thickness / 2]),
            baseVisualShapeIndex=c.createVisualShape(
                pb.GEOM_BOX, halfExtents=[half, half, cfg.table_thickness / 2],
                # Invisible (skipped by TinyRenderer) when render() paints it instead.
                rgbaColor=(0, 0, 0, 0) if self._paint_table else cfg.table_rgba),
            basePosition=[0, 0, -cfg.table_thickness / 2])
        self._table = table

        # Object: compound of convex prisms (Bullet only moves convex shapes), one
        # visual mesh for the whole outline. Link frame = geometric frame at mid-height.
        t = cfg.object_thickness
        col = self._collision_shape(poly, t)
        verts, idx = _prism_mesh(poly, t)
        vis = c.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=idx,
                                  rgbaColor=cfg.object_rgba)
        x, y, yaw = pose
        self._object = c.createMultiBody(
            baseMass=mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
            basePosition=[x, y, t / 2],
            baseOrientation=c.getQuaternionFromEuler([0, 0, yaw]),
            baseInertialFramePosition=[float(pcom[0]), float(pcom[1]), 0.0])
        dyn = c.getDynamicsInfo(self._object, -1)
        self._inertial_offset = (dyn[3], dyn[4])

        # Pusher: floating cylinder held by a fixed constraint and driven through it;
        # much less penetration than teleporting it (which also zeroes velocities).
        r, length = cfg.pusher_radius, cfg.pusher_length
        self._pusher = c.createMultiBody(
            baseMass=1.0,
            baseCollisionShapeIndex=c.createCollisionShape(
                pb.GEOM_CYLINDER, radius=r, height=length),
            baseVisualShapeIndex=c.createVisualShape(
                pb.GEOM_CYLINDER, radius=r, length=length, rgbaColor=cfg.pusher_rgba),
            basePosition=cfg.park_position)
        self._constraint = c.createConstraint(
            self._pusher, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
            cfg.park_position)
        c.changeConstraint(self._constraint, cfg.park_position,
                           maxForce=cfg.pusher_max_force)
        c.setCollisionFilterPair(self._pusher, table, -1, -1, 0)

        for body, mu in ((table, table_friction), (self._object, friction),
                         (self._pusher, cfg.pusher_friction)):
            c.changeDynamics(body, -1, lateralFriction=mu, rollingFriction=0.0,
                             spinningFriction=0.0, restitution=0.0,
                             activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING)
        # Let the object come to rest on its contacts before the first push.
        self._settle()
        self._steps = 0

    def _collision_shape(self, poly: np.ndarray, thickness: float) -> int:
        """Compound of convex prisms, one per piece of the convex decomposition.

        createCollisionShapeArray takes meshes only as files (its ``vertices`` argument
        does not exist), so each piece is written as an OBJ named by a hash of its
        content: Bullet caches meshes by file name, and the same name must never hold
        a different mesh.
        """
        margin = self.config.mesh_collision_margin
        paths = []
        for piece in shp.convex_decomposition(poly):
            # Inset by the margin Bullet adds around hulls: the collision surface is
            # then the polygon itself (corners rounded by the margin radius).
            inset = Polygon(piece).buffer(-margin, join_style=2)
            inner = (shp.simplified(np.asarray(inset.exterior.coords)[:-1])
                     if inset.geom_type == "Polygon" and not inset.is_empty else piece)
            verts, idx = _prism_mesh(inner, thickness - 2 * margin)
            text = "".join(f"v {vx:.17g} {vy:.17g} {vz:.17g}\n" for vx, vy, vz in verts)
            text += "".join(f"f {idx[i] + 1} {idx[i + 1] + 1} {idx[i + 2] + 1}\n"
                            for i in range(0, len(idx), 3))
            digest = hashlib.sha1(text.encode()).hexdigest()
            path = os.path.join(self._mesh_dir.name, digest + ".obj")
            if not os.path.exists(path):
                with open(path, "w") as fh:
                    fh.write(text)
            paths.append(path)
        c = self._client
        return c.createCollisionShapeArray(shapeTypes=[pb.GEOM_MESH] * len(paths),
                                           fileNames=paths)

    # ---------------------------------------------------------------------- state
    def _require_object(self):
        if self._object is None:
            raise RuntimeError("no object: call reset() first")

    def object_pose(self) -> Tuple[float, float, float]:
        """(x, y, yaw) of the object's geometric frame in ``table``."""
        return tuple(self._geometric_pose3d()[i] for i in (0, 1, 3))

    def object_tilt(self) -> float:
        """Angle (rad) between the object's up axis and the table's z: ~0 while it lies
        flat; an object that tipped onto its side (~pi/2) no longer matches its 2D
        outline, so its pose and mask mean nothing in the object's own terms."""
        _, orn = self._geometric_frame()
        up_z = self._client.getMatrixFromQuaternion(orn)[8]   # R[2, 2]
        return float(math.acos(max(-1.0, min(1.0, up_z))))

    def _geometric_frame(self):
        """(position, quaternion) of the geometric frame (Bullet reports the COM frame)."""
        self._require_object()
        c = self._client
        com_pos, com_orn = c.getBasePositionAndOrientation(self._object)
        inv_pos, inv_orn = c.invertTransform(*self._inertial_offset)
        return c.multiplyTransforms(com_pos, com_orn, inv_pos, inv_orn)

    def _geometric_pose3d(self):
        """(x, y, z, yaw) of the geometric frame."""
        pos, orn = self._geometric_frame()
        return pos[0], pos[1], pos[2], _yaw_of(orn)

    def pcom_world(self) -> Tuple[float, float]:
        """PCOM (the true centre of mass) in ``table``, x and y."""
        self._require_object()
        pos, _ = self._client.getBasePositionAndOrientation(self._object)
        return pos[0], pos[1]

    def object_polygon_world(self) -> np.ndarray:
        """The object's outline at its current pose, in ``table``."""
        self._require_object()
        return self._to_world(self._spawn.polygon, self.object_pose())

    @staticmethod
    def _to_world(poly: np.ndarray, pose) -> np.ndarray:
        x, y, yaw = pose
        cy, sy = math.cos(yaw), math.sin(yaw)
        return poly @ np.array([[cy, sy], [-sy, cy]]) + np.array([x, y])

    # ---------------------------------------------------------------------- push
    def _validate_push(self, start, end, speed) -> Tuple[np.ndarray, np.ndarray, float]:
        cfg = self.config
        s = _check_finite_pair("start", start)
        e = _check_finite_pair("end", end)
        # The pusher may reach a little past the table edge: an object near the edge
        # overhangs it and can only be turned from there (a robot's pusher is above
        # the table plane, nothing stops it).
        half = cfg.table_size / 2.0 + cfg.pusher_reach_beyond_table
        for name, pt in (("start", s), ("end", e)):
            if np.any(np.abs(pt) > half):
                raise ValueError(f"{name}: ({pt[0]:.4f}, {pt[1]:.4f}) is off the table; "
                                 f"x and y must be in [-{half:g}, {half:g}] m")
        length = float(np.linalg.norm(e - s))
        if length < 1e-6:
            raise ValueError("end: push length is zero; end must differ from start "
                             f"(length in (0, {cfg.max_push_length}] m)")
        if length > cfg.max_push_length:
            raise ValueError(f"end: push length {length:.4f} m exceeds the allowed range "
                             f"(0, {cfg.max_push_length}] m")
        speed = cfg.push_speed if speed is None else float(speed)
        if not (math.isfinite(speed) and 1e-3 <= speed <= 0.5):
            raise ValueError(f"speed: must be in [0.001, 0.5] m/s, got {speed}")
        outline = Polygon(self.object_polygon_world())
        gap = outline.distance(Point(s))
        if gap < cfg.pusher_radius:
            raise ValueError(
                f"start: the pusher (radius {cfg.pusher_radius} m) overlaps the object at "
                f"({s[0]:.4f}, {s[1]:.4f}); the start must be at least the pusher radius "
                f"from the object (distance is {gap:.4f} m)")
        return s, e, speed

    def push(self, start, end, speed: Optional[float] = None) -> PushResult:
        """Move the pusher centre from ``start`` to ``end`` (table frame, metres) in a
        straight line at a fixed height and ``speed`` (default config.push_speed), lift
        it clear, let the object come to rest and render the image.

        Raises ValueError (naming the field and allowed range) for non-finite values,
        a zero or too long push, a start or end off the table, or a start at which the
        pusher would overlap the object. Check ``fell_off`` on the result: if the
        object left the table, the episode cannot continue until ``reset``.
        """
        self._require_object()
        cfg, c = self.config, self._client
        s, e, speed = self._validate_push(start, end, speed)
        pose_before = self.object_pose()
        z = cfg.pusher_height + cfg.pusher_length / 2.0

        # Place the pusher at the start (it is parked, so nothing is in the way).
        c.resetBasePositionAndOrientation(self._pusher, [s[0], s[1], z], [0, 0, 0, 1])
        touched, contact_travel = False, math.nan
        length = float(np.linalg.norm(e - s))
        # Bound to this client once: BulletClient's per-call attribute lookup costs as
        # much as a short push's physics (profiled: ~0.7 ms of ~7 ms per push).
        cid = c._client
        step, change, contacts = pb.stepSimulation, pb.changeConstraint, pb.getContactPoints
        for travelled in self._push_profile(length, speed):
            target = s + (e - s) * travelled
            change(self._constraint, [target[0], target[1], z], maxForce=cfg.pusher_max_force,
                   physicsClientId=cid)
            step(physicsClientId=cid)
            self._steps += 1
            # Bullet also lists points that are merely close: require a normal force.
            if not touched and any(pt[9] > 0.0 for pt in
                                   contacts(self._pusher, self._object, physicsClientId=cid)):
                # Where the pusher is, not its target: the constraint drags it ~1 mm behind.
                at = np.asarray(c.getBasePositionAndOrientation(self._pusher)[0][:2])
                touched, contact_travel = True, float(np.dot(at - s, (e - s) / length))

        # Lift clear: park it far above the table, out of the camera's view.
        c.resetBasePositionAndOrientation(self._pusher, cfg.park_position, [0, 0, 0, 1])
        c.changeConstraint(self._constraint, cfg.park_position,
                           maxForce=cfg.pusher_max_force)
        settle_steps, settled = self._settle()
        fell_off = self._fell_off()
        return PushResult(
            start=(float(s[0]), float(s[1])), end=(float(e[0]), float(e[1])),
            touched=touched, pose_before=pose_before, pose=self.object_pose(),
            image=self.render(), fell_off=fell_off, sim_time=self.sim_time,
            settle_steps=settle_steps, settled=settled, contact_travel=contact_travel)

    def _push_profile(self, length: float, speed: float):
        """Fractions of the push travelled at each step: constant ``speed``, then a
        ramp down at ``push_deceleration`` so the object does not coast on."""
        cfg = self.config
        dt, decel = cfg.time_step, cfg.push_deceleration
        d = 0.0
        while d < length:
            v = min(speed, math.sqrt(2.0 * decel * (length - d)))
            d = min(length, d + max(v, decel * dt) * dt)
            yield d / length

    def _settle(self) -> Tuple[int, bool]:
        """Step until the object is at rest for a few steps in a row (or has fallen
        off the table, or max_settle_steps). Returns (steps, came to rest)."""
        cfg, cid = self.config, self._client._client
        calm = 0
        for step in range(1, cfg.max_settle_steps + 1):
            pb.stepSimulation(physicsClientId=cid)
            self._steps += 1
            lin, ang = pb.getBaseVelocity(self._object, physicsClientId=cid)
            if (math.hypot(*lin) < cfg.settle_linear_speed
                    and math.hypot(*ang) < cfg.settle_angular_speed):
                calm += 1
                if calm >= cfg.settle_consecutive_steps:
                    return step, True
            else:
                calm = 0
            # Every 12 steps (50 ms) is soon enough to notice a fall; every step cost
            # ~0.5 ms per push.
            if step % 12 == 0 and self._fell_off():
                return step, False
        return cfg.max_settle_steps, False

    def _fell_off(self) -> bool:
        """The object's centre is past the table edge or below the table top."""
        x, y, z, _ = self._geometric_pose3d()
        half = self.config.table_size / 2.0
        return abs(x) > half or abs(y) > half or z < 0.0

    # --------------------------------------------------------------------- camera
    def _setup_camera(self) -> None:
        cfg = self.config
        self._paint_table = cfg.fast_table_render
        # The table top faces the light: ambient + diffuse * cos(0).
        shade = self._LIGHT["lightAmbientCoeff"] + self._LIGHT["lightDiffuseCoeff"]
        self._table_rgb = np.round(np.clip(np.asarray(cfg.table_rgba[:3]) * shade, 0, 1)
                                   * 255).astype(np.uint8)
        h, n = cfg.camera_height, cfg.image_size
        # Vertical FOV such that the image spans view_size metres of the table plane.
        fov = 2.0 * math.degrees(math.atan(cfg.view_size / 2.0 / h))
        self._view = pb.computeViewMatrix([0, 0, h], [0, 0, 0], [0, 1, 0])
        self._proj = pb.computeProjectionMatrixFOV(fov, 1.0, h - 1.0, h + 1.0)
        f = n * h / cfg.view_size
        # K in the ROS/OpenCV convention (pixel centres at integer coordinates), fitted
        # to where TinyRenderer actually draws: it samples column u at u (not u + 0.5)
        # of its [0, n) raster and flips rows, so the optical axis falls at column n/2
        # and row n/2 - 1. The symmetric (n - 1)/2 put every perceived VCOM half a
        # pixel (1.9 mm at 160 px) off in +x and +y; measured with
        # push_learning.evaluation.perception_accuracy.
        self._K = np.array([[f, 0.0, n / 2.0], [0.0, f, n / 2.0 - 1.0], [0.0, 0.0, 1.0]])
        # Pixels whose centre sees the table top (the rest see the renderer's white
        # background): where render() paints the table in.
        cols, rows = np.meshgrid(np.arange(n), np.arange(n))
        x = (cols - self._K[0, 2]) * h / f
        y = -(rows - self._K[1, 2]) * h / f
        half = cfg.table_size / 2.0
        self._table_pixels = (np.abs(x) <= half) & (np.abs(y) <= half)

    def camera_intrinsics(self) -> dict:
        """dict(width, height, K) of the pinhole camera (K 3x3, pixels)."""
        n = self.config.image_size
        return {"width": n, "height": n, "K": self._K.copy()}

    def camera_pose(self) -> Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]:
        """Optical frame pose in ``table``: position and quaternion (x, y, z, w).

        REP 103 optical frame: z forward (down to the table), x along +x of the table,
        y along -y: a rotation of pi about x.
        """
        return (0.0, 0.0, float(self.config.camera_height)), (1.0, 0.0, 0.0, 0.0)

    # Light straight down, mostly ambient: top faces keep a uniform colour, which keeps
    # the perception's colour threshold simple.
    _LIGHT = dict(lightDirection=[0, 0, 1], lightAmbientCoeff=0.8,
                  lightDiffuseCoeff=0.2, lightSpecularCoeff=0.0, shadow=0)

    def render(self) -> np.ndarray:
        """RGB image (H, W, 3) uint8 from the overhead camera (TinyRenderer).

        TinyRenderer spends ~90% of a frame shading the two table triangles that fill
        most of the image. So the table is made invisible, and every pixel the renderer
        leaves empty (depth at the far plane) whose centre sees the table top is painted
        with the table's shaded colour, the others with the renderer's white background
        (the same image up to pixels on the table edge, tested; 128 px: 2.6 ms -> 0.35 ms).
        """
        n = self.config.image_size
        _, _, rgba, depth, _ = self._client.getCameraImage(
            n, n, self._view, self._proj, renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_NO_SEGMENTATION_MASK, **self._LIGHT)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(n, n, 4)[:, :, :3].copy()
        if self._paint_table:
            empty = np.asarray(depth).reshape(n, n) >= 1.0
            rgb[empty & self._table_pixels] = self._table_rgb
            rgb[empty & ~self._table_pixels] = 255
        return rgb
