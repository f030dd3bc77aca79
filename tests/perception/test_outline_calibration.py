"""The outline calibration: one image of a known object measures how far the
segmentation cuts into or spills past its outline, and the offset that undoes it."""
import numpy as np
import pytest

from push_perception.outline_calibration import calibrate_outline_offset
from push_perception.segmentation import ObservationStatus, SegmentationParams, offset_region, segment_object
from synthetic import OBJECT_RGB, TABLE_RGB, camera, render, rotate

PLANE_Z = 0.02
SQUARE = rotate(np.array([[-0.03, -0.03], [0.03, -0.03], [0.03, 0.03], [-0.03, 0.03]]), 0.3) + [0.04, -0.03]


def biased_image(cam, bias_px):
    """The square's image with its object region grown (> 0) or shrunk (< 0), as a
    biased segmentation would see it."""
    image = render(cam, [SQUARE], noise=0.0, plane_z=PLANE_Z)
    found = segment_object(image).mask
    changed = offset_region(found, bias_px)
    image[changed & ~found] = OBJECT_RGB
    image[found & ~changed] = TABLE_RGB
    return image


@pytest.mark.parametrize('bias_px', [-2, -1, 0, 1, 2])
def test_the_offset_found_undoes_the_bias(bias_px):
    cam = camera()
    calibration = calibrate_outline_offset(biased_image(cam, bias_px), cam, SQUARE, PLANE_Z)
    assert calibration.offset_px == -bias_px
    assert calibration.overlap[-bias_px] == max(calibration.overlap.values()) > 0.9
    assert sorted(calibration.overlap) == list(range(-5, 6))


def test_segmentation_with_the_offset_grows_or_shrinks_the_region():
    cam = camera()
    image = biased_image(cam, -2)
    found = segment_object(image).mask
    grown = segment_object(image, params=SegmentationParams(outline_offset_px=2))
    assert grown.ok and np.array_equal(grown.mask, offset_region(found, 2))
    assert np.count_nonzero(grown.mask) > np.count_nonzero(found)
    # A shrink that would leave nothing keeps the region as found (perception still sees it).
    tiny = segment_object(render(cam, [SQUARE * 0.25], noise=0.0, plane_z=PLANE_Z))
    kept = segment_object(render(cam, [SQUARE * 0.25], noise=0.0, plane_z=PLANE_Z),
                          params=SegmentationParams(outline_offset_px=-5))
    assert kept.ok and np.array_equal(kept.mask, tiny.mask)


def test_a_region_grown_to_the_image_border_is_reported_as_touching_it():
    cam = camera()
    # 2 px from the image's left edge (128 px over 0.6 m: 4.7 mm a pixel).
    near_edge = np.array([[-0.285, -0.02], [-0.25, -0.02], [-0.25, 0.02], [-0.285, 0.02]])
    image = render(cam, [near_edge], noise=0.0, plane_z=PLANE_Z)
    found = segment_object(image)
    assert found.ok and np.flatnonzero(found.mask.any(axis=0))[0] == 2
    assert segment_object(image, params=SegmentationParams(outline_offset_px=1)).ok
    grown = segment_object(image, params=SegmentationParams(outline_offset_px=4))
    assert grown.status == ObservationStatus.TOUCHES_BORDER and grown.mask is None


def test_a_region_at_the_image_border_still_touches_it_when_shrunk():
    cam = camera()
    at_edge = np.array([[-0.31, -0.02], [-0.25, -0.02], [-0.25, 0.02], [-0.31, 0.02]])
    image = render(cam, [at_edge], noise=0.0, plane_z=PLANE_Z)
    assert segment_object(image).status == ObservationStatus.TOUCHES_BORDER
    shrunk = segment_object(image, params=SegmentationParams(outline_offset_px=-2))
    assert shrunk.status == ObservationStatus.TOUCHES_BORDER and shrunk.mask is None


def test_bad_calibration_inputs_are_refused():
    cam = camera()
    blank = render(cam, [], noise=0.0)
    with pytest.raises(ValueError, match='calibration image: no saturated region'):
        calibrate_outline_offset(blank, cam, SQUARE, PLANE_Z)
    with pytest.raises(ValueError, match='covers no pixel'):
        calibrate_outline_offset(biased_image(cam, 0), cam, SQUARE + 5.0, PLANE_Z)
    with pytest.raises(ValueError, match='outline_offset_px'):
        SegmentationParams(outline_offset_px=6)
    assert segment_object(blank, params=SegmentationParams(outline_offset_px=2)).status == ObservationStatus.NO_OBJECT


def test_the_command_reads_files_and_prints_the_parameter(tmp_path, capsys):
    import json

    import cv2

    from push_perception.outline_calibration import main
    cam = camera()
    cv2.imwrite(str(tmp_path / 'image.png'), cv2.cvtColor(biased_image(cam, -2), cv2.COLOR_RGB2BGR))
    (tmp_path / 'camera.json').write_text(json.dumps({
        'k': cam.K.reshape(-1).tolist(), 'width': cam.width, 'height': cam.height,
        'position': cam.position.tolist(), 'quaternion_xyzw': cam.quaternion_xyzw.tolist()}))
    square = [[-0.03, -0.03], [0.03, -0.03], [0.03, 0.03], [-0.03, 0.03]]
    (tmp_path / 'square.json').write_text(json.dumps(square))
    args = [str(tmp_path / 'image.png'), '--camera', str(tmp_path / 'camera.json'), '--outline',
            str(tmp_path / 'square.json'), '--pose', '0.04', '-0.03', '0.3', '--plane-height', str(PLANE_Z)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert '+2 px  IoU' in out and '<- best' in out.splitlines()[7]
    assert 'segmentation.outline_offset_px: 2' in out
    (tmp_path / 'bad.json').write_text(json.dumps({'k': [1, 0, 0]}))
    with pytest.raises(SystemExit):
        main([*args[:2], str(tmp_path / 'bad.json'), *args[3:]])
    assert "missing ['width', 'height', 'position', 'quaternion_xyzw']" in capsys.readouterr().err
