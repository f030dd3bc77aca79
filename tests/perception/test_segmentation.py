import numpy as np
import pytest

from push_perception.crops import polygon_mask
from push_perception.segmentation import ObservationStatus, SegmentationParams, segment_object

import synthetic

SQUARE = 0.025 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)


def _assert_rejected(result, status):
    assert result.status == status, result.message
    assert result.mask is None and not result.ok  # nothing downstream can compute a VCOM
    assert result.message


@pytest.mark.parametrize("image, field", [
    (np.zeros((64, 64, 3), np.float32), "dtype"),
    (np.zeros((64, 64), np.uint8), "shape"),
    (np.zeros((64, 64, 4), np.uint8), "shape"),
    (np.zeros((0, 0, 3), np.uint8), "at least"),
    ([[1, 2, 3]], "numpy"),
])
def test_bad_images(image, field):
    result = segment_object(image)
    _assert_rejected(result, ObservationStatus.BAD_IMAGE)
    assert field in result.message


def test_unknown_encoding_is_a_bad_image():
    result = segment_object(np.zeros((8, 8, 3), np.uint8), encoding="mono8")
    _assert_rejected(result, ObservationStatus.BAD_IMAGE)
    assert "encoding" in result.message


def test_empty_table_has_no_object():
    cam = synthetic.camera(128)
    _assert_rejected(segment_object(synthetic.render(cam, [])), ObservationStatus.NO_OBJECT)


def test_pusher_alone_is_not_an_object():
    cam = synthetic.camera(128)
    _assert_rejected(segment_object(synthetic.render(cam, [], pusher_xy=(0.05, 0.0))), ObservationStatus.NO_OBJECT)


def test_two_objects():
    cam = synthetic.camera(128)
    image = synthetic.render(cam, [SQUARE + [-0.1, 0.0], SQUARE + [0.1, 0.05]])
    _assert_rejected(segment_object(image), ObservationStatus.MULTIPLE_OBJECTS)


@pytest.mark.parametrize("offset", [(0.29, 0.0), (0.0, -0.29), (-0.3, 0.3)])
def test_object_touching_the_border(offset):
    cam = synthetic.camera(128)
    _assert_rejected(segment_object(synthetic.render(cam, [SQUARE + offset])), ObservationStatus.TOUCHES_BORDER)


@pytest.mark.parametrize("size", [128, 256])
def test_clean_object_mask_is_the_rendered_top_face(size):
    cam = synthetic.camera(size)
    polygon = synthetic.rotate(SQUARE * [1.4, 0.8], 0.4) + [0.05, -0.08]
    result = segment_object(synthetic.render(cam, [polygon]))
    assert result.ok, result.message
    assert result.mask.dtype == bool and result.mask.shape == (size, size)
    assert synthetic.iou(result.mask, polygon_mask(polygon, cam)) > 0.99


@pytest.mark.parametrize("pusher_offset", [(0.031, 0.0), (0.026, 0.01), (0.0, 0.0), (0.01, -0.01)])
def test_pusher_next_to_or_over_the_object_barely_changes_the_mask(pusher_offset):
    cam = synthetic.camera(128)
    centre = np.array([0.02, 0.03])
    clean = polygon_mask(SQUARE + centre, cam)
    result = segment_object(synthetic.render(cam, [SQUARE + centre], pusher_xy=centre + pusher_offset))
    assert result.ok, result.message
    assert synthetic.iou(result.mask, clean) > 0.97


def test_bgr_and_rgba_encodings():
    cam = synthetic.camera(128)
    rgb = synthetic.render(cam, [SQUARE])
    reference = segment_object(rgb).mask
    assert np.array_equal(segment_object(rgb[..., ::-1].copy(), encoding="bgr8").mask, reference)
    rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)
    assert np.array_equal(segment_object(rgba, encoding="rgba8").mask, reference)


def test_the_perceiver_segments_with_the_thresholds_it_is_given():
    """The perception node hands its segmentation.* parameters to the Perceiver."""
    from push_common.dataclass_parameters import field_comments
    from push_perception.observation import Perceiver
    cam = synthetic.camera(128)
    image = synthetic.render(cam, [synthetic.disc((0.0, 0.0), 0.03)])
    assert Perceiver(cam).observe(image).ok
    strict = Perceiver(cam, segmentation=SegmentationParams(min_object_pixels=10_000))
    assert strict.observe(image).status == ObservationStatus.NO_OBJECT
    comments = field_comments(SegmentationParams)
    assert all(comments.get(name) for name in ('min_saturation', 'min_value', 'min_object_pixels')), comments
    assert not comments['min_object_pixels'].startswith(':')


def test_a_region_too_thin_to_outline_is_not_an_object():
    """A region one pixel wide traces to a line (2 contour points): reported as no
    object, with the reason, rather than as a contour no push can be planned against."""
    from push_perception.observation import Perceiver
    from push_perception.segmentation import SegmentationParams
    cam = synthetic.camera(128)
    line = np.array([[-0.04, -0.001], [0.04, -0.001], [0.04, 0.001], [-0.04, 0.001]]) + [0.013, 0.011]
    observation = Perceiver(cam, segmentation=SegmentationParams(min_object_pixels=1)).observe(
        synthetic.render(cam, [line], noise=0.0))
    assert observation.status == ObservationStatus.NO_OBJECT and observation.features is None
    assert 'too thin to outline: its contour has 2 points' in observation.message


# ------------------------------------------------------------ issue 15: a broken-up object

def _broken_bar(gap_px):
    """An orange 30 x 4 px bar on a grey table, cut across by a table-coloured gap."""
    image = np.full((64, 64, 3), 200, np.uint8)
    image[30:34, 15:45] = (255, 128, 0)
    image[30:34, 30:30 + gap_px] = 200
    return image


def test_a_part_broken_off_is_joined_when_the_gap_is_within_join_gap_px():
    from push_perception.segmentation import SegmentationParams
    image = _broken_bar(2)
    # As before by default: two regions are two objects.
    _assert_rejected(segment_object(image), ObservationStatus.MULTIPLE_OBJECTS)
    joined = segment_object(image, params=SegmentationParams(join_gap_px=2))
    assert joined.ok, joined.message
    rows, columns = np.nonzero(joined.mask)
    # Both parts whole and a bridge between them, nothing beyond the bar's box.
    assert (rows.min(), rows.max(), columns.min(), columns.max()) == (30, 33, 15, 44)
    assert joined.mask[30:34, 15:30].all() and joined.mask[30:34, 32:45].all()
    assert joined.mask[30:34, 30:32].any()


def test_regions_further_apart_than_join_gap_px_stay_several_objects():
    from push_perception.segmentation import SegmentationParams
    result = segment_object(_broken_bar(6), params=SegmentationParams(join_gap_px=2))
    _assert_rejected(result, ObservationStatus.MULTIPLE_OBJECTS)
    assert "more than 2 px apart" in result.message
    cam = synthetic.camera(128)
    two = synthetic.render(cam, [SQUARE + [-0.1, 0.0], SQUARE + [0.1, 0.05]])
    _assert_rejected(segment_object(two, params=SegmentationParams(join_gap_px=3)), ObservationStatus.MULTIPLE_OBJECTS)


def test_join_gap_px_out_of_range_is_refused():
    from push_perception.segmentation import SegmentationParams
    with pytest.raises(ValueError, match="join_gap_px"):
        SegmentationParams(join_gap_px=11)


def test_a_running_nodes_parameters_change_only_what_they_name_and_bad_values_are_refused():
    """config_with_parameters: what the perception node applies when its one writable
    segmentation parameter (outline_offset_px) is set."""
    from types import SimpleNamespace

    from push_common.dataclass_parameters import config_with_parameters
    params = SegmentationParams(min_saturation=70, join_gap_px=3)
    changed = config_with_parameters(params, [SimpleNamespace(name='segmentation.outline_offset_px', value=-2),
                                              SimpleNamespace(name='plane_height', value=0.5)], 'segmentation')
    assert changed == SegmentationParams(min_saturation=70, join_gap_px=3, outline_offset_px=-2)
    with pytest.raises(ValueError, match='outline_offset_px must be in'):
        config_with_parameters(params, [SimpleNamespace(name='segmentation.outline_offset_px', value=7)],
                               'segmentation')
    with pytest.raises(ValueError, match='expected an integer'):
        config_with_parameters(params, [SimpleNamespace(name='segmentation.outline_offset_px', value=1.5)],
                               'segmentation')
