import numpy as np
import pytest

from push_perception.crops import object_centred_crop, polygon_mask, transform_mask
from push_perception.features import mask_vcom_and_area

import synthetic


def _crop_centroid(crop):
    rows, cols = np.indices(crop.shape)
    return np.array([cols.ravel() @ crop.ravel(), rows.ravel() @ crop.ravel()]) / crop.sum()


@pytest.mark.parametrize("size", [128, 256])
def test_a_square_at_a_known_offset_appears_at_the_right_crop_pixel(size):
    cam = synthetic.camera(size)
    centre = np.array([0.05, -0.04])
    offset = np.array([0.03, 0.02])  # +x right, +y up in the crop
    square = 0.01 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) + centre + offset
    mask = polygon_mask(square, cam)
    crop = object_centred_crop([mask], cam, centre, width_m=0.2, size=64)
    assert crop.shape == (1, 64, 64) and crop.dtype == np.float32
    assert 0.0 <= crop.min() and crop.max() <= 1.0
    expected = np.array([31.5 + offset[0] / 0.2 * 64, 31.5 - offset[1] / 0.2 * 64])  # (column, row)
    np.testing.assert_allclose(_crop_centroid(crop[0]), expected, atol=0.3 * (0.6 / size) / (0.2 / 64) + 0.1)
    _, area = mask_vcom_and_area(mask, cam)  # bilinear sampling keeps area roughly
    assert crop[0].sum() * (0.2 / 64) ** 2 == pytest.approx(area, rel=0.08)


def test_both_masks_of_a_pair_share_the_window():
    cam = synthetic.camera(128)
    square = 0.01 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    crops = object_centred_crop([polygon_mask(square, cam), polygon_mask(square + [0.025, 0.0], cam)],
                                cam, (0.0, 0.0))
    shift = _crop_centroid(crops[1]) - _crop_centroid(crops[0])
    np.testing.assert_allclose(shift, [0.025 / 0.2 * 64, 0.0], atol=0.3)


def test_transform_mask_equals_the_moved_polygon():
    cam = synthetic.camera(256)
    rng = np.random.default_rng(4)
    shape = synthetic.random_shape(rng) + [0.05, 0.05]
    mask = polygon_mask(shape, cam)
    about, _ = mask_vcom_and_area(mask, cam)
    dtheta, dx, dy = np.deg2rad(17.0), 0.025, -0.01
    moved = transform_mask(mask, cam, dx, dy, dtheta, about)
    expected = polygon_mask(synthetic.rotate(shape - about, dtheta) + about + [dx, dy], cam)
    assert synthetic.iou(moved, expected) > 0.93
    vcom, _ = mask_vcom_and_area(moved, cam)
    np.testing.assert_allclose(vcom, about + [dx, dy], atol=0.3 * 0.6 / 256)


def test_bad_crop_arguments_name_the_field():
    cam = synthetic.camera(64)
    mask = np.zeros((64, 64), bool)
    with pytest.raises(ValueError, match="width_m"):
        object_centred_crop([mask], cam, (0, 0), width_m=0)
    with pytest.raises(ValueError, match="size"):
        object_centred_crop([mask], cam, (0, 0), size=0)
    with pytest.raises(ValueError, match=r"masks\[0\]"):
        object_centred_crop([np.zeros((32, 32), bool)], cam, (0, 0))
    with pytest.raises(ValueError, match="polygon"):
        polygon_mask(np.zeros((2, 2)), cam)
