"""Per-push samples on collected data: relative coordinates, ground-truth PCOM, pose deltas,
and the one crop function (`MaskPairCrop`) that training and run time share."""
from __future__ import annotations

import numpy as np
import pytest

from push_perception.camera import CameraModel
from push_learning.dataset.transitions import (CROP_SIZE, CROP_WIDTH_M, MaskPairCrop, camera_from_metadata,
                                              crop_fn_for_camera, make_crop_fn, rotate, sequence_transitions)


def test_fields_follow_the_conventions(reader, sequences):
    sequence = sequences[7]
    samples = sequence_transitions(sequence, make_crop_fn(reader.metadata), sequence_index=3)
    count = sequence.num_pushes
    assert samples["crops"].shape == (count, 2, CROP_SIZE, CROP_SIZE) and samples["crops"].dtype == np.uint8
    vcom = sequence.vcom
    np.testing.assert_allclose(samples["action_rel"][:, :2], sequence.action[:, :2] - vcom[:-1])
    np.testing.assert_allclose(samples["action_rel"][:, 2:], sequence.action[:, 2:] - vcom[:-1])
    np.testing.assert_allclose(samples["dvcom"], vcom[1:] - vcom[:-1])
    np.testing.assert_allclose(samples["contact_rel"], sequence.contact_point - vcom[:-1])
    # PCOM at t+1 of push t is PCOM at t of push t+1, shifted by the VCOM change.
    np.testing.assert_allclose(samples["pcom_rel_t1"][:-1], samples["pcom_rel_t"][1:])
    pose = sequence.gt_pose
    expected = rotate(pose[0, 2], sequence.pcom_offset) + pose[0, :2] - vcom[0]
    np.testing.assert_allclose(samples["pcom_rel_t"][0], expected)
    assert np.all(np.abs(samples["delta_pose"][:, 2]) <= np.pi)
    assert samples["sequence"].tolist() == [3] * count and samples["step"].tolist() == list(range(count))


def crop_centroid(image):
    """(column, row) of the mass centre of a crop channel, in crop pixels."""
    rows, cols = np.mgrid[:image.shape[0], :image.shape[1]]
    return np.array([(cols * image).sum(), (rows * image).sum()]) / image.sum()


def test_crops_are_object_centred_and_keep_area_and_motion(reader, sequences):
    """On every collected push: the window is centred on VCOM_t, holds the whole object
    (area preserved), and mask t + 1 sits where the VCOM moved, in the same window."""
    crop = make_crop_fn(reader.metadata)
    assert crop.config == {"width_m": CROP_WIDTH_M, "size": CROP_SIZE,
                           "plane_z": reader.metadata["simulator"]["object_thickness"]}
    step = CROP_WIDTH_M / CROP_SIZE  # metres per crop pixel
    middle = (CROP_SIZE - 1) / 2.0   # pixel centres at integer coordinates
    checked = 0
    for sequence in sequences[:20]:
        for t in range(sequence.num_pushes):
            window = crop(sequence.mask[t], sequence.mask[t + 1], sequence.vcom[t])
            assert window.shape == (2, CROP_SIZE, CROP_SIZE) and window.dtype == np.float32
            assert window.min() >= 0 and window.max() <= 1
            np.testing.assert_allclose(window.sum(axis=(1, 2)) * step ** 2, sequence.area[t:t + 2], rtol=0.03)
            np.testing.assert_allclose(crop_centroid(window[0]), [middle, middle], atol=0.25)
            dx, dy = sequence.vcom[t + 1] - sequence.vcom[t]
            np.testing.assert_allclose(crop_centroid(window[1]), [middle + dx / step, middle - dy / step], atol=0.25)
            checked += 1
    assert checked > 50


def test_run_time_crop_from_a_camera_info_matches_training(reader, sequences, transitions):
    """What the planner / PPE node do: CameraInfo K + /camera/pose + the checkpoint's crop config."""
    training = make_crop_fn(reader.metadata)
    camera = reader.metadata["camera"]
    run_time_camera = CameraModel.from_camera_info(np.ravel(camera["K"]), camera["width"], camera["height"],
                                                   camera["position"], camera["quaternion_xyzw"])
    run_time = crop_fn_for_camera(run_time_camera, dict(training.config))
    sequence = sequences[0]
    np.testing.assert_array_equal(run_time(sequence.mask[1], sequence.mask[2], sequence.vcom[1]),
                                  training(sequence.mask[1], sequence.mask[2], sequence.vcom[1]))
    # ... and the stored (uint8) training crops are these crops, quantised.
    np.testing.assert_allclose(transitions.crops_as_float(slice(0, sequence.num_pushes)),
                               [training(sequence.mask[t], sequence.mask[t + 1], sequence.vcom[t])
                                for t in range(sequence.num_pushes)], atol=0.5 / 255 + 1e-6)


def test_crop_errors_are_clear(reader, sequences):
    metadata = reader.metadata
    with pytest.raises(ValueError, match=r"camera: missing \['K'"):
        camera_from_metadata({"metres_per_pixel": 0.004, "origin_xy": [0.0, 0.0]})  # the old stand-in camera
    camera = camera_from_metadata(metadata["camera"])
    with pytest.raises(ValueError, match="dataset_info\\['crop'\\]"):
        crop_fn_for_camera(camera, None)   # a checkpoint without a recorded crop
    with pytest.raises(ValueError, match=r"missing \['plane_z'\]"):
        crop_fn_for_camera(camera, {"width_m": 0.2, "size": 64})
    with pytest.raises(ValueError, match="width_m"):
        MaskPairCrop(camera, width_m=0.0)
    with pytest.raises(ValueError, match="size"):
        MaskPairCrop(camera, size=2.5)
    with pytest.raises(ValueError, match="object_thickness"):
        make_crop_fn({**metadata, "simulator": {}})
    crop = make_crop_fn(metadata)
    with pytest.raises(ValueError, match="height x width of the camera"):
        crop(sequences[0].mask[0][:-1], sequences[0].mask[1][:-1], sequences[0].vcom[0])
