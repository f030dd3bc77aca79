import numpy as np
import pytest

from push_perception.crops import polygon_mask
from push_perception.tracking import PoseTracker

import synthetic


# Per-step and median yaw bounds (degrees): a small object at 128 px across the table
# is ~10 px wide, and the measured registration error tail there reaches ~3 degrees.
@pytest.mark.parametrize("size, step_bound, median_bound", [(128, 4.0, 1.5), (256, 2.0, 0.75)])
def test_tracker_follows_ten_random_pushes_without_drift(size, step_bound, median_bound):
    cam = synthetic.camera(size)
    rng = np.random.default_rng(7)
    shape = synthetic.random_shape(rng, min_area=25e-4)
    position, yaw = np.array([-0.1, 0.05]), 0.3
    tracker = PoseTracker(cam)
    pose = tracker.reset(polygon_mask(synthetic.rotate(shape, yaw) + position, cam), initial_yaw=yaw)
    assert pose[:2] == pytest.approx(tuple(position), abs=0.6 / size)
    errors = []
    for _ in range(10):
        position = position + rng.uniform(-0.025, 0.025, 2)
        yaw += np.deg2rad(rng.uniform(-30.0, 30.0))
        x, y, estimate = tracker.update(polygon_mask(synthetic.rotate(shape, yaw) + position, cam))
        assert np.hypot(x - position[0], y - position[1]) < 0.6 / size
        errors.append(abs(np.rad2deg(estimate - yaw)))  # continuous yaw, not wrapped
    assert max(errors) < step_bound
    assert np.median(errors) < median_bound
    assert tracker.pose == (x, y, estimate)


def test_tracker_yaw_is_continuous_past_pi():
    cam = synthetic.camera(128)
    shape = np.array([[-0.04, -0.02], [0.05, -0.02], [0.0, 0.03], [-0.04, 0.02]])
    tracker = PoseTracker(cam)
    tracker.reset(polygon_mask(shape, cam))
    for step in range(1, 9):  # 8 x 30 degrees = 240 degrees
        yaw = tracker.update(polygon_mask(synthetic.rotate(shape, np.deg2rad(30.0 * step)), cam))[2]
    assert np.rad2deg(yaw) == pytest.approx(240.0, abs=2.0)


def test_update_before_reset_raises():
    cam = synthetic.camera(64)
    with pytest.raises(RuntimeError, match="reset"):
        PoseTracker(cam).update(np.ones((64, 64), bool))


def test_update_registers_against_the_reference_mask_exactly_as_register_masks_does():
    # The tracker outlines its reference mask once (at reset) instead of every frame:
    # the poses must be the very numbers registering the two masks afresh gives.
    from push_perception.registration import register_masks
    cam = synthetic.camera(128)
    rng = np.random.default_rng(3)
    shape = synthetic.random_shape(rng, min_area=25e-4)
    reference = polygon_mask(shape, cam)
    tracker = PoseTracker(cam)
    x0, y0, _ = tracker.reset(reference)
    for step in range(1, 4):
        previous_yaw = tracker.pose[2]
        mask = polygon_mask(synthetic.rotate(shape, 0.2 * step) + rng.uniform(-0.02, 0.02, 2), cam)
        dx, dy, dtheta = register_masks(reference, mask, cam, initial=(0.0, 0.0, previous_yaw),
                                        max_rotation=tracker.max_step_rotation)
        assert tracker.update(mask) == (x0 + dx, y0 + dy, dtheta)


def test_reset_refuses_a_bad_mask_by_name():
    cam = synthetic.camera(64)
    with pytest.raises(ValueError, match="mask is empty"):
        PoseTracker(cam).reset(np.zeros((64, 64), bool))


def test_the_benchmark_times_tracker_updates():
    from push_perception.benchmark import time_tracking
    assert 0.0 < time_tracking(image_size=96, repeats=3) < 10_000.0
