import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from push_perception.crops import polygon_mask
from push_perception.camera import overhead_camera
from push_perception.features import compute_features, mask_second_moments
from push_perception.geometry import signed_area
from push_perception.segmentation import segment_object

import synthetic


@pytest.mark.parametrize("size", [128, 256])
def test_vcom_area_and_contour_of_rendered_polygons(size):
    cam = synthetic.camera(size)
    pixel = 0.6 / size * (1.0 - 0.02)  # pixel side on the object-top plane
    rng = np.random.default_rng(size)
    errors = []
    for index in range(20):
        shape = synthetic.rotate(synthetic.random_shape(rng), rng.uniform(0, 2 * np.pi))
        polygon = shape + rng.uniform(-0.2, 0.2, 2)
        segmentation = segment_object(synthetic.render(cam, [polygon], seed=index))
        assert segmentation.ok, segmentation.message
        features = compute_features(segmentation.mask, cam)
        truth = Polygon(polygon)
        errors.append(np.linalg.norm(features.vcom - synthetic.centroid(polygon)))
        assert features.area == pytest.approx(truth.area, rel=0.08)
        assert signed_area(features.contour) > 0  # counter-clockwise in the table frame
        contour = Polygon(features.contour)
        # Not a Hausdorff bound: acute tips thinner than a pixel are lost in any mask.
        assert contour.intersection(truth).area / contour.union(truth).area > 0.85
    assert max(errors) < pixel  # the requirement: within one pixel's width
    assert np.median(errors) < 0.25 * pixel  # what sub-pixel centroids actually give


def test_bad_masks_are_rejected():
    cam = synthetic.camera(64)
    with pytest.raises(ValueError, match="bool"):
        compute_features(np.zeros((64, 64), np.uint8), cam)
    with pytest.raises(ValueError, match="64x64"):
        compute_features(np.ones((32, 64), bool), cam)
    with pytest.raises(ValueError, match="empty"):
        compute_features(np.zeros((64, 64), bool), cam)


@pytest.mark.parametrize("size", [128, 256])
def test_contour_of_a_rectangle_has_straight_edges_with_the_right_normals(size):
    cam = synthetic.camera(size)
    yaw = 0.3
    rectangle = synthetic.rotate(np.array([[-0.04, -0.02], [0.04, -0.02], [0.04, 0.02], [-0.04, 0.02]]), yaw)
    contour = compute_features(polygon_mask(rectangle, cam), cam).contour
    assert len(contour) < 16  # a few vertices per corner, none along the edges
    edges = np.roll(contour, -1, axis=0) - contour
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    directions = np.arctan2(edges[:, 1], edges[:, 0])
    deviation = np.rad2deg(np.abs((directions - yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4))
    long_edges = lengths > 0.015
    assert np.count_nonzero(long_edges) == 4
    assert np.all(deviation[long_edges] < 6.0)


def test_second_moments_of_a_rectangle_are_its_own():
    """A 10 x 4 cm rectangle turned 30 deg: Sxx, Syy, Sxy of its top face about the centre
    are the rectangle's (a^2/12 and b^2/12 along its axes, turned), to within the pixels."""
    camera = overhead_camera(400, view_width_m=0.6)
    angle = math.radians(30)
    c, s = math.cos(angle), math.sin(angle)
    corners = np.array([[0.05, 0.02], [-0.05, 0.02], [-0.05, -0.02], [0.05, -0.02]]) @ np.array([[c, s], [-s, c]])
    mask = polygon_mask(corners + [0.03, -0.01], camera)
    sxx, syy, sxy = mask_second_moments(mask, camera)
    along, across = 0.1 ** 2 / 12, 0.04 ** 2 / 12
    expected = (c * c * along + s * s * across, s * s * along + c * c * across, c * s * (along - across))
    np.testing.assert_allclose([sxx, syy, sxy], expected, atol=0.03 * along)
    # about the centre: moving the object leaves them as they were
    moved = mask_second_moments(polygon_mask(corners + [-0.1, 0.08], camera), camera)
    np.testing.assert_allclose(moved, [sxx, syy, sxy], atol=0.03 * along)
