"""PushWorld: physics of pushes, input validation, determinism and the camera model."""

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from push_sim import shapes
from push_sim.world import PushWorld, WorldConfig

R = WorldConfig().pusher_radius


@pytest.fixture(scope="module")
def world():
    with PushWorld() as w:
        yield w


def _left_edge_push(world, spawn, y, gap=0.005, length=0.025):
    """Push along +x from ``gap`` before the object's leftmost x, at height ``y``."""
    xmin = (world.object_polygon_world()[:, 0]).min()
    start = (xmin - R - gap, y)
    return world.push(start, (start[0] + length, y))


def _yaw_change(result):
    return math.remainder(result.pose[2] - result.pose_before[2], 2 * math.pi)


# l_shape: its left edge is a 6 cm straight face at yaw 0, perpendicular to +x pushes.
@pytest.mark.parametrize("pcom", [(0.0, 0.0), (-0.01, -0.01)])
def test_push_through_pcom_translates(world, pcom):
    spawn = world.reset("l_shape", pose=(0.0, 0.0, 0.0), pcom_offset=pcom)
    result = _left_edge_push(world, spawn, y=pcom[1])
    assert result.touched and not result.fell_off
    dx, dy = np.subtract(result.pose[:2], result.pose_before[:2])
    assert dx > 0.015
    assert abs(math.degrees(_yaw_change(result))) < 2.0
    assert abs(dy) < 0.002


@pytest.mark.parametrize("side", [+1, -1])
def test_offset_push_rotates_as_torque_predicts(world, side):
    pcom = np.array([0.0, -0.005])
    world.reset("l_shape", pose=(0.0, 0.0, 0.0), pcom_offset=pcom)
    y_contact = pcom[1] + side * 0.015
    result = _left_edge_push(world, None, y=y_contact)
    direction = np.array([1.0, 0.0])
    lever = np.array([result.start[0] + R, y_contact]) - pcom   # contact - pcom
    # Torque about z = lever x force = -(direction x lever): that is the rotation's sign.
    expected = -np.sign(direction[0] * lever[1] - direction[1] * lever[0])
    dyaw = _yaw_change(result)
    assert np.sign(dyaw) == expected and abs(math.degrees(dyaw)) > 2.0


def test_object_moves_no_more_than_pusher_after_contact(world):
    world.reset("object5", pose=(0.0, 0.0, 0.4))
    gap = 0.008
    result = _left_edge_push(world, None, y=world.object_pose()[1], gap=gap)
    moved = np.hypot(*np.subtract(result.pose[:2], result.pose_before[:2]))
    # The object can only be pushed, not thrown: no further than the pusher went
    # after touching it (+0.5 mm for Bullet's rounded collision corners).
    assert 0.0 < moved <= 0.025 - gap + 5e-4


def test_at_rest_when_push_returns(world):
    world.reset("object4", pose=(0.05, 0.0, 1.0), pcom_offset=(0.005, 0.0))
    result = _left_edge_push(world, None, y=0.005)
    assert result.settled and result.settle_steps < world.config.max_settle_steps
    lin, ang = world._client.getBaseVelocity(world._object)
    assert np.linalg.norm(lin) < world.config.settle_linear_speed
    assert np.linalg.norm(ang) < world.config.settle_angular_speed
    before = world.object_pose()
    for _ in range(120):
        world._client.stepSimulation()
    np.testing.assert_allclose(world.object_pose(), before, atol=2e-4)
    assert result.sim_time == pytest.approx(world.sim_time)


def test_pose_is_geometric_frame_and_pcom_world(world):
    spawn = world.reset("t_shape", pose=(0.1, -0.05, 0.7), pcom_offset=(0.01, -0.004))
    np.testing.assert_allclose(world.object_pose(), spawn.pose, atol=1e-4)
    c, s = math.cos(0.7), math.sin(0.7)
    expected = (0.1 + c * 0.01 + s * 0.004, -0.05 + s * 0.01 - c * 0.004)
    np.testing.assert_allclose(world.pcom_world(), expected, atol=1e-4)


def test_object_tilt_is_zero_lying_flat_and_the_angle_off_the_table_otherwise(world):
    world.reset("t_shape", pose=(0.05, 0.02, 0.4), pcom_offset=(0.01, -0.004))
    assert world.object_tilt() < math.radians(0.1)
    # Tip it by hand (30 deg about the table x axis) about its COM, as a glitch would.
    client, body = world._client, world._object
    position, orientation = client.getBasePositionAndOrientation(body)
    tipped = client.multiplyTransforms([0, 0, 0], client.getQuaternionFromEuler([math.radians(30), 0, 0]),
                                       [0, 0, 0], orientation)[1]
    client.resetBasePositionAndOrientation(body, position, tipped)
    assert world.object_tilt() == pytest.approx(math.radians(30), abs=1e-3)  # plus the settled ~0.01 deg


def test_non_convex_spawns_and_pushes(world):
    for name in ("object4", "object6", "arrow"):
        assert len(shapes.convex_decomposition(shapes.get_shape(name))) > 1
        world.reset(name, pose=(0.0, 0.0, 0.3))
        result = _left_edge_push(world, None, y=0.0)
        assert result.touched and not result.fell_off, name
        moved = np.hypot(*np.subtract(result.pose[:2], result.pose_before[:2]))
        assert moved > 0.002, (name, moved)


def test_custom_polygon_scaled(world):
    poly = [(0, 0), (0.06, 0), (0.06, 0.01), (0.02, 0.01), (0.01, 0.04), (0, 0.04)]
    spawn = world.reset(poly, scale=1.1, aspect=1.3, pose=(0.0, 0.1, 2.0))
    assert spawn.shape_name == "custom"
    assert spawn.area == pytest.approx(Polygon(poly).area * 1.21)
    assert _left_edge_push(world, None, y=0.1).touched


def test_push_off_the_edge_reports_fell_off(world):
    world.reset("right_triangle", pose=(0.24, 0.0, 0.0))
    result = world.push((0.195, 0.0), (0.295, 0.0))
    assert result.fell_off


@pytest.mark.parametrize("gap", [0.002, 0.005, 0.012])
def test_contact_travel_is_the_travel_before_the_face_is_met(world, gap):
    # l_shape's straight left face, met head on `gap` after the start (to the 0.2 mm a
    # step travels at the default speed, and the contact solver's fraction of a mm).
    world.reset("l_shape", pose=(0.0, 0.0, 0.0))
    result = _left_edge_push(world, None, y=0.0, gap=gap)
    assert result.touched and result.contact_travel == pytest.approx(gap, abs=0.0006)


def test_miss_reports_not_touched(world):
    world.reset("object1", pose=(0.0, 0.0, 0.0))
    result = world.push((-0.1, 0.1), (-0.075, 0.1))
    assert not result.touched and math.isnan(result.contact_travel)
    # Resting on a few corner contacts, an untouched object creeps by < 0.01 degree.
    np.testing.assert_allclose(result.pose, result.pose_before, atol=2e-4)


@pytest.mark.parametrize("kwargs, field", [
    (dict(start=(np.nan, 0.0), end=(0.0, 0.0)), "start"),
    (dict(start=(-0.1, 0.0), end=(np.inf, 0.0)), "end"),
    (dict(start=(-0.1, 0.0), end=(-0.1, 0.0)), "end: push length is zero"),
    (dict(start=(-0.35, 0.0), end=(-0.3, 0.0)), r"start: .* off the table.*\[-0.33, 0.33\]"),
    (dict(start=(0.25, 0.2), end=(0.34, 0.2)), r"end: .* off the table"),
    (dict(start=(-0.1, 0.0), end=(0.05, 0.0)), r"end: push length .* \(0, 0.1\]"),
    (dict(start=(0.0, 0.0), end=(0.02, 0.0)), "start: the pusher .* overlaps"),
    (dict(start=(-0.1, 0.0), end=(-0.08, 0.0), speed=0.0), r"speed: .*\[0.001, 0.5\]"),
])
def test_bad_push_raises(world, kwargs, field):
    world.reset("object3", pose=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=field):
        world.push(**kwargs)


@pytest.mark.parametrize("kwargs, field", [
    (dict(pose=(0.29, 0.0, 0.0)), r"pose: .*entirely on the table.*\[-0.3, 0.3\]"),
    (dict(pose=(0.0, np.nan, 0.0)), "pose"),
    (dict(pose=(0.0, 0.0)), "pose"),
    (dict(pcom_offset=(0.05, 0.0)), "pcom_offset: .* inside the object"),
    (dict(pcom_offset=(np.nan, 0.0)), "pcom_offset"),
    (dict(scale=-1.0), "scale"),
    (dict(scale=10.0), "polygon: area"),
    (dict(friction=-0.1), "friction"),
    (dict(mass=0.0), "mass"),
    (dict(table_friction=np.nan), "table_friction"),
    (dict(table_friction=3.0), "table_friction"),
])
def test_bad_reset_raises(world, kwargs, field):
    with pytest.raises(ValueError, match=field):
        world.reset("object3", **kwargs)


def test_a_scenes_table_friction_is_its_own_and_the_next_reset_has_the_configurations(world):
    def table_friction():
        return world._client.getDynamicsInfo(world._table, -1)[1]
    world.reset("object3", table_friction=0.9)
    assert table_friction() == pytest.approx(0.9)
    world.reset("object3")
    assert table_friction() == pytest.approx(world.config.table_friction)


def test_push_before_reset_is_an_error():
    with PushWorld() as w, pytest.raises(RuntimeError, match="reset"):
        w.push((0, 0), (0.01, 0))


def _episode(world):
    world.reset("object6", pose=(0.02, -0.01, 0.5), pcom_offset=(0.004, 0.002))
    poses = []
    for k in range(3):
        x, y, _ = world.object_pose()
        poses.append(world.push((x - 0.05, y + 0.003 * k), (x - 0.02, y + 0.003 * k)).pose)
    return poses


def test_determinism_bit_identical():
    with PushWorld() as a, PushWorld() as b:
        first = _episode(a)
        a.reset("object5", pose=(0.1, 0.1, 1.0))        # something else in between
        a.push((0.0, 0.1), (0.02, 0.1))
        b.reset("arrow")                                  # and another world around
        assert _episode(a) == first
        assert _episode(b) == first


# ------------------------------------------------------------------------ camera
def _project(world, pts_xyz):
    """Pinhole projection with the published intrinsics and optical-frame pose."""
    K = world.camera_intrinsics()["K"]
    pos, (qx, qy, qz, qw) = world.camera_pose()
    # Rotation matrix of the quaternion (columns: optical axes in `table`).
    Rm = np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
        [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
        [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]])
    cam = (np.asarray(pts_xyz) - pos) @ Rm          # R^T (X - C), row-wise
    uvw = cam @ K.T
    return uvw[:, :2] / uvw[:, 2:]


def _assert_region_matches(mask, polygon_px):
    """Every pixel whose centre is inside (outside) the projected polygon is drawn
    (not drawn), except pixels within 1 px of the projected boundary."""
    h, w = mask.shape
    vv, uu = np.mgrid[0:h, 0:w]
    poly = Polygon(polygon_px)
    boundary = poly.exterior
    inside = np.array([poly.contains(Point(u, v)) for u, v in zip(uu.ravel(), vv.ravel())])
    near = np.array([boundary.distance(Point(u, v)) <= 1.0
                     for u, v in zip(uu.ravel(), vv.ravel())])
    wrong = (inside != mask.ravel()) & ~near
    assert not wrong.any(), f"{wrong.sum()} pixels disagree beyond 1 px"
    assert mask.sum() > 0


def test_camera_projects_object_vertices_onto_rendered_pixels():
    cfg = WorldConfig(image_size=96)
    with PushWorld(cfg) as w:
        w.reset("object4", pose=(0.12, -0.08, 0.6))
        img = w.render().astype(int)
        top = np.c_[w.object_polygon_world(), np.full(len(w.spawn.polygon), cfg.object_thickness)]
        orange = (img[..., 0] - img[..., 2]) > 100
        _assert_region_matches(orange, _project(w, top))


def test_camera_projects_table_corners_onto_rendered_pixels():
    # A view wider than the table so its corners are in the image (table rendered).
    cfg = WorldConfig(image_size=64, view_size=0.8)
    with PushWorld(cfg) as w:
        w.reset("object1", pose=(0.0, 0.0, 0.0))
        img = w.render().astype(int)
        half = cfg.table_size / 2
        corners = [(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)]
        table = img.sum(-1) < 3 * 240                  # grey table or object, not the
        _assert_region_matches(table, _project(w, corners))  # white background


def test_camera_model_conventions(world):
    intr = world.camera_intrinsics()
    n = world.config.image_size
    assert intr["width"] == intr["height"] == n
    # Image top = +y edge, columns along +x; the optical axis where TinyRenderer puts it.
    uv = _project(world, [(0, 0, 0), (0.3, 0, 0), (0, 0.3, 0)])
    np.testing.assert_allclose(uv[0], [n / 2, n / 2 - 1])
    assert uv[1, 0] > uv[0, 0] and uv[2, 1] < uv[0, 1]


@pytest.mark.parametrize("pose", [(0.0, 0.0, 0.0), (0.2, -0.15, 1.0), (-0.22, 0.2, -2.0)])
def test_rendered_centroid_matches_the_projected_centroid_to_a_fraction_of_a_pixel(pose):
    # Sub-pixel agreement of K with the renderer: a half-pixel convention error (the
    # symmetric (n-1)/2 centre) shows up here as a 0.5 px offset.
    with PushWorld() as w:
        w.reset("object5", pose=pose)
        img = w.render().astype(int)
        orange = (img[..., 0] - img[..., 2]) > 100
        rows, cols = np.nonzero(orange)
        centroid_px = np.array([cols.mean(), rows.mean()])
        top = np.array([[pose[0], pose[1], w.config.object_thickness]])
        np.testing.assert_allclose(centroid_px, _project(w, top)[0], atol=0.3)


def test_fast_table_render_equals_full_render():
    images = []
    for fast in (True, False):
        with PushWorld(WorldConfig(fast_table_render=fast)) as w:
            w.reset("t_shape", pose=(-0.1, 0.05, 0.3))
            images.append(w.render())
            table_pixels = w._table_pixels
    differ = np.any(images[0] != images[1], axis=-1)
    # Only pixels on the table's edge may differ (the renderer's edge rule vs. the
    # pixel-centre test): every differing pixel has a neighbour on the other side.
    edge = table_pixels ^ np.roll(table_pixels, 1, 0) | table_pixels ^ np.roll(table_pixels, -1, 0) \
        | table_pixels ^ np.roll(table_pixels, 1, 1) | table_pixels ^ np.roll(table_pixels, -1, 1)
    assert not np.any(differ & ~edge), f'{int((differ & ~edge).sum())} pixels differ off the table edge'
    assert differ.sum() <= 4 * images[0].shape[0]


def test_image_colours_and_pusher_out_of_view(world):
    world.reset("object2", pose=(0.0, 0.0, 0.0))
    result = _left_edge_push(world, None, y=0.0)
    img = result.image
    n = world.config.image_size
    assert img.shape == (n, n, 3) and img.dtype == np.uint8
    centre = n // 2
    np.testing.assert_array_equal(img[centre - 25, centre - 25], [204, 204, 204])   # light grey table
    np.testing.assert_array_equal(img[0, 0], [255, 255, 255])   # beyond the table edge
    hsv_sat = (img.max(-1).astype(int) - img.min(-1)) / np.maximum(img.max(-1), 1)
    assert ((hsv_sat > 0.8).sum() > 50)                          # saturated object
    assert not ((img.max(-1) < 100).any())                       # no dark pusher
