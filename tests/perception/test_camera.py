import numpy as np
import pytest

from push_perception.camera import CameraModel, overhead_camera

import synthetic


def test_overhead_camera_orientation_follows_the_contract():
    cam = overhead_camera(128, view_width_m=0.6, camera_z=1.0)
    centre, right, up = cam.table_to_pixel(np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]]), plane_z=0.0)
    np.testing.assert_allclose(centre, [63.5, 63.5])  # pixel centres at integers
    assert right[0] > centre[0] and right[1] == pytest.approx(centre[1])  # +x -> columns
    assert up[1] < centre[1] and up[0] == pytest.approx(centre[0])  # +y -> image top
    # The image width spans 0.6 m on the table top.
    np.testing.assert_allclose(cam.table_to_pixel([0.3, 0.3], 0.0), [[127.5, -0.5]])


def test_projection_round_trip_for_a_tilted_camera():
    angle = np.deg2rad(20.0)
    # Optical frame looking down, tilted about the table x axis.
    base = np.array([1.0, 0.0, 0.0, 0.0])
    tilt = np.array([np.sin(angle / 2), 0.0, 0.0, np.cos(angle / 2)])
    x1, y1, z1, w1 = tilt
    x2, y2, z2, w2 = base
    quat = np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])
    cam = CameraModel.from_camera_info([300, 0, 160, 0, 300, 120, 0, 0, 1], 320, 240, [0.0, -0.3, 0.9], quat)
    points = np.random.default_rng(0).uniform(-0.25, 0.25, (50, 2))
    back = cam.pixel_to_table(cam.table_to_pixel(points, 0.02), 0.02)
    np.testing.assert_allclose(back, points, atol=1e-10)


def test_pixel_area_is_the_squared_pixel_size_for_an_overhead_camera():
    cam = synthetic.camera(128)
    side = 0.6 / 128 * (1.0 - 0.02)  # the plane z = 0.02 is nearer the camera
    np.testing.assert_allclose(cam.pixel_area_m2([[10.5, 20.5], [64.0, 64.0]], 0.02), side ** 2)


@pytest.mark.parametrize("kwargs, field", [
    (dict(K=np.eye(2)), "K"),
    (dict(K=np.diag([-1.0, 1.0, 1.0])), "focal"),
    (dict(width=0), "width"),
    (dict(position=[0, 0]), "position"),
    (dict(quaternion_xyzw=[0, 0, 0, 0]), "quaternion"),
])
def test_bad_camera_arguments_name_the_field(kwargs, field):
    arguments = dict(K=np.diag([100.0, 100.0, 1.0]), width=64, height=64, position=[0, 0, 1],
                     quaternion_xyzw=[1, 0, 0, 0])
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=field):
        CameraModel(**arguments)


def test_bad_point_arrays_are_rejected():
    cam = synthetic.camera(64)
    with pytest.raises(ValueError, match="xy"):
        cam.table_to_pixel(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="uv"):
        cam.pixel_to_table([np.nan, 1.0])


def test_plane_homographies_are_kept_read_only_and_per_plane():
    cam = synthetic.camera(64)
    forward, inverse = cam.pixel_from_table_homography(0.02), cam.table_from_pixel_homography(0.02)
    assert cam.pixel_from_table_homography(0.02) is forward      # computed once per plane
    np.testing.assert_allclose(forward @ inverse, np.eye(3), atol=1e-9)
    assert not cam.pixel_from_table_homography(0.0) is forward
    with pytest.raises(ValueError, match="read-only"):
        forward[0, 0] = 1.0
    # The same numbers as mapping points one by one.
    points = np.array([[0.1, -0.05], [0.0, 0.2]])
    homogeneous = np.column_stack([points, np.ones(2)]) @ forward.T
    np.testing.assert_allclose(cam.table_to_pixel(points, 0.02), homogeneous[:, :2] / homogeneous[:, 2:])


def test_a_plane_seen_edge_on_has_no_inverse():
    # A camera at height 1 looking horizontally sees the plane z = 1 edge-on.
    quat = np.array([-0.5, 0.5, -0.5, 0.5])     # optical z along table x
    cam = CameraModel(np.diag([100.0, 100.0, 1.0]), 64, 64, [0.0, 0.0, 1.0], quat)
    cam.pixel_from_table_homography(1.0)
    with pytest.raises(ValueError, match="edge-on"):
        cam.table_from_pixel_homography(1.0)
