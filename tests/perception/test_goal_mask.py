"""check_goal_mask: a mask goal must picture the object being pushed."""
import cv2
import numpy as np
import pytest

from push_perception.goal_mask import check_goal_mask


def disc(shape=(120, 120), centre=(60, 60), radius=15):
    mask = np.zeros(shape, np.uint8)
    cv2.circle(mask, centre, radius, 1, -1)
    return mask > 0


def test_the_object_moved_elsewhere_is_a_valid_goal():
    check_goal_mask(disc(centre=(40, 70)), disc())
    check_goal_mask(disc(radius=17), disc())          # +28% area: perspective and edges


@pytest.mark.parametrize('target,message', [
    (np.zeros((120, 120), bool), 'no object pixel'),
    (np.ones((120, 120), bool), 'touches the image border'),
    (disc(centre=(10, 60)), 'touches the image border'),
    (disc() | disc(centre=(100, 100), radius=5), '2 separate regions'),
    (np.random.default_rng(0).random((120, 120)) < 0.5, 'separate regions'),
    (disc(radius=20), 'object area 177%'),
    (disc(radius=10), 'object area 45%'),
    (disc(shape=(100, 120)), '120x100 px, the camera image is 120x120 px'),
])
def test_what_is_not_the_object_is_rejected_with_the_reason(target, message):
    with pytest.raises(ValueError, match=message) as error:
        check_goal_mask(target, disc())
    assert str(error.value).startswith('target_mask: ')


def test_a_mask_goal_resolves_to_the_pose_that_takes_the_object_onto_it():
    from push_perception.camera import DEFAULT_PLANE_Z
    from push_perception.crops import polygon_mask
    from push_perception.features import compute_features
    from push_perception.goal_mask import target_of_goal_mask
    from push_perception.observation import Observation
    from push_perception.segmentation import ObservationStatus
    from synthetic import camera, rotate
    cam = camera(160)
    shape = np.array([[-0.04, -0.02], [0.04, -0.02], [0.04, 0.0], [0.0, 0.03], [-0.04, 0.0]])
    now = polygon_mask(shape, cam, DEFAULT_PLANE_Z)
    observation = Observation(ObservationStatus.OK, '', now, compute_features(now, cam, DEFAULT_PLANE_Z))
    goal_polygon = rotate(shape, 2.0) + [0.1, -0.05]
    (x, y), rotation = target_of_goal_mask(polygon_mask(goal_polygon, cam, DEFAULT_PLANE_Z), observation, cam)
    expected = compute_features(polygon_mask(goal_polygon, cam, DEFAULT_PLANE_Z), cam, DEFAULT_PLANE_Z).vcom
    assert np.hypot(x - expected[0], y - expected[1]) < 1e-6      # the target's VCOM
    assert abs(rotation - 2.0) < np.radians(2)
    with pytest.raises(ValueError, match='target_mask: no object pixel'):
        target_of_goal_mask(np.zeros_like(now), observation, cam)
