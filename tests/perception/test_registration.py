import numpy as np
import pytest

from push_perception.crops import polygon_mask
from push_perception.registration import register_masks

import synthetic


def _random_case(rng, cam, max_rotation_deg):
    shape = synthetic.rotate(synthetic.random_shape(rng), rng.uniform(0, 2 * np.pi))
    start = rng.uniform(-0.15, 0.15, 2)
    rotation = np.deg2rad(rng.uniform(-max_rotation_deg, max_rotation_deg))
    shift = rng.uniform(-0.03, 0.03, 2)
    before = polygon_mask(shape + start, cam)
    after = polygon_mask(synthetic.rotate(shape, rotation) + start + shift, cam)
    return before, after, rotation, shift


@pytest.mark.parametrize("size", [128, 256])
def test_rotation_accuracy_on_random_shapes(size):
    cam = synthetic.camera(size)
    rng = np.random.default_rng(size + 1)
    rotation_errors, shift_errors = [], []
    for _ in range(25):
        before, after, rotation, shift = _random_case(rng, cam, 40.0)
        dx, dy, dtheta = register_masks(before, after, cam)
        rotation_errors.append(abs(np.rad2deg(dtheta - rotation)))
        shift_errors.append(np.hypot(dx - shift[0], dy - shift[1]))
    assert np.median(rotation_errors) < 1.0
    assert np.percentile(rotation_errors, 90) < 2.5
    assert np.median(shift_errors) < 0.25 * 0.6 / size  # VCOM change: sub-pixel


def test_full_search_registers_a_goal_mask_rotated_by_up_to_180_degrees():
    cam = synthetic.camera(128)
    shape = np.array([[-0.04, -0.02], [0.05, -0.02], [0.0, 0.03], [-0.04, 0.02]])  # no symmetry
    shape = shape - synthetic.centroid(shape)
    current = polygon_mask(shape, cam)
    for degrees in (-175.0, -120.0, 95.0, 170.0):
        goal = polygon_mask(synthetic.rotate(shape, np.deg2rad(degrees)) + [0.1, -0.05], cam)
        dx, dy, dtheta = register_masks(current, goal, cam, max_rotation=np.pi)
        assert np.rad2deg(dtheta) == pytest.approx(degrees, abs=1.5)
        assert (dx, dy) == pytest.approx((0.1, -0.05), abs=0.002)


def test_symmetric_shape_prefers_the_rotation_nearest_the_initial_guess():
    cam = synthetic.camera(128)
    square = 0.025 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    before = polygon_mask(square, cam)
    after = polygon_mask(synthetic.rotate(square, np.deg2rad(30.0)), cam)
    # 30 and -60 degrees look the same for a square; the search centre decides.
    assert np.rad2deg(register_masks(before, after, cam)[2]) == pytest.approx(30.0, abs=1.5)
    near_minus_60 = (0.0, 0.0, np.deg2rad(-55.0))
    assert np.rad2deg(register_masks(before, after, cam, initial=near_minus_60)[2]) == pytest.approx(-60.0, abs=1.5)


@pytest.mark.parametrize("kwargs, field", [
    (dict(max_rotation=0.0), "max_rotation"),
    (dict(max_rotation=4.0), "max_rotation"),
    (dict(initial=(0.0, 0.0)), "initial"),
    (dict(coarse_step=1.0), "coarse_step"),
])
def test_bad_arguments_name_the_field(kwargs, field):
    cam = synthetic.camera(64)
    mask = polygon_mask(synthetic.disc((0, 0), 0.03, 5), cam)
    with pytest.raises(ValueError, match=field):
        register_masks(mask, mask, cam, **kwargs)


def test_refining_several_candidates_in_one_call_gives_each_one_s_own_answer():
    # register_shapes refines all coarse minima in one vectorised cost call: each angle's
    # cost must not depend on the angles evaluated with it (bit for bit).
    from push_perception.registration import MaskShape, _AlignmentCost, _refine_all
    cam = synthetic.camera(184)
    rng = np.random.default_rng(5)
    before, after, _, _ = _random_case(rng, cam, 40.0)
    source, target = MaskShape.from_mask(before, cam), MaskShape.from_mask(after, cam)
    cost = _AlignmentCost(source.fine, target.fine, 3.0 * source.pixel_m)
    intervals = [(-0.7, -0.6), (-0.05, 0.02), (0.3, 0.37), (2.0, 2.1)]
    together = _refine_all(cost, intervals)
    assert together == [_refine_all(cost, [interval])[0] for interval in intervals]
    assert all(low <= angle <= high for (angle, _), (low, high) in zip(together, intervals))
