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
