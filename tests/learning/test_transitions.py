"""Per-push samples: relative coordinates, ground-truth PCOM, pose deltas and crops."""
from __future__ import annotations

import numpy as np

from synthetic_data import METRES_PER_PIXEL, ORIGIN_XY, synthetic_sequence

from push_planner.dataset.transitions import rotate, sequence_transitions, simple_crop


def crop(mask_t, mask_t1, centre):
    return simple_crop(mask_t, mask_t1, centre, metres_per_pixel=METRES_PER_PIXEL, origin_xy=ORIGIN_XY)


def test_fields_follow_the_conventions():
    sequence = synthetic_sequence(7)
    samples = sequence_transitions(sequence, crop, sequence_index=3)
    count = sequence.num_pushes
    assert samples["crops"].shape == (count, 2, 64, 64)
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


def test_simple_crop_centres_the_window_on_vcom():
    mask = np.zeros((128, 128), bool)
    mask[40, 70] = True
    centre = (ORIGIN_XY[0] + 70 * METRES_PER_PIXEL, ORIGIN_XY[1] - 40 * METRES_PER_PIXEL)
    window = crop(mask, mask, centre)
    assert window.shape == (2, 64, 64) and window.dtype == np.float32
    assert window[0, 32, 32] == 1 and window.sum() == 2
    near_corner = np.zeros((128, 128), bool)
    near_corner[10, 20] = True
    corner = crop(near_corner, mask, ORIGIN_XY)  # centred on pixel (0, 0): hangs off the image, zero padded
    assert corner[0, 32 + 10, 32 + 20] == 1 and corner[0].sum() == 1 and corner[1].sum() == 0
