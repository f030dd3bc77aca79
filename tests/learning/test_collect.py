"""The dataset collector (paper §IV): deterministic, resumable, and records only what the
models should learn from: touching pushes that move a flat object, masks that match it."""
from __future__ import annotations

import json
import math
import re
import shutil

import numpy as np
import pytest

from learning_support import COLLECT_SEED, assert_same_data, stored

from push_perception.crops import polygon_mask
from push_learning.dataset.card import CARD_FILE, write_dataset_card
from push_learning.dataset.collect import CollectionConfig, collect, pose_changed
from push_learning.dataset.collect import main as collect_main
from push_learning.dataset.format import INDEX_FILE, DatasetReader
from push_learning.dataset.transitions import camera_from_metadata, rotate
from push_sim import shapes

# Pose changes below 1.5 cm and 8 deg count as "no change" and every slot gets one try,
# so about a third of the slots store nothing: resuming must cope with the gaps.
FLAKY = CollectionConfig(min_pose_change=(0.015, math.radians(8)), max_tries_per_sequence=1)


def test_same_seed_same_data_whatever_the_processes_and_shards(reader, tmp_path):
    # The session dataset: 1 process, 16 per shard. Again with 2 processes, 5 per shard.
    collect(tmp_path / "again", sequences=12, seed=COLLECT_SEED, processes=2, shard_size=5, progress=False)
    again = DatasetReader(tmp_path / "again")
    assert len(again) >= 10
    for i, sequence in enumerate(again):
        original = reader[i]
        assert sequence.seed == original.seed < 12
        np.testing.assert_array_equal(sequence.mask, original.mask)
        for name in ("vcom", "area", "gt_pose", "action", "contact_point", "normal", "pcom_offset"):
            np.testing.assert_array_equal(getattr(sequence, name), getattr(original, name), err_msg=name)
        assert (sequence.shape_name, sequence.scale, sequence.aspect) == (original.shape_name, original.scale,
                                                                          original.aspect)

    collect(tmp_path / "other", sequences=4, seed=COLLECT_SEED + 1, processes=1, progress=False)
    other = DatasetReader(tmp_path / "other")
    for sequence in other:
        original = reader[sequence.seed]  # the session dataset stores every one of its first slots
        assert original.seed == sequence.seed
        assert sequence.scale != original.scale and not np.array_equal(sequence.gt_pose[0], original.gt_pose[0])


def test_resume_gives_the_data_of_one_run(tmp_path):
    one_go = tmp_path / "one_go"
    collect(one_go, sequences=20, processes=1, shard_size=4, config=FLAKY, progress=False)
    slots = DatasetReader(one_go).load_all().seed
    assert 5 <= len(slots) <= 18, "FLAKY should make some, not all, slots fail"

    resumed = tmp_path / "resumed"
    collect(resumed, sequences=10, processes=1, shard_size=4, config=FLAKY, progress=False)
    first = DatasetReader(resumed)
    assert len(first) < 10 and first.load_all().seed.max() < 10
    # A crash: the last shard never made it to disk (nor to the index).
    index = json.loads((resumed / INDEX_FILE).read_text())
    (resumed / index[-1]["file"]).unlink()
    (resumed / INDEX_FILE).write_text(json.dumps(index[:-1]))
    collect(resumed, sequences=15, processes=1, shard_size=4, config=FLAKY, progress=False)
    collect(resumed, sequences=20, processes=1, shard_size=4, config=FLAKY, progress=False)
    collect(resumed, sequences=20, processes=1, shard_size=4, config=FLAKY, progress=False)  # done: a no-op
    result = stored(resumed)
    assert np.all(np.diff(result["seed"]) > 0), "a slot was collected twice"
    # Shard boundaries differ (the crash cut one short), so compare the concatenated arrays.
    assert_same_data(result, stored(one_go))


def test_every_push_touches_and_moves_the_object(reader, transitions):
    config = CollectionConfig(**reader.metadata["collection"])
    assert transitions.in_contact.all()
    for sequence in reader:
        action = sequence.action
        np.testing.assert_allclose(np.hypot(*(action[:, 2:] - action[:, :2]).T), config.push_length)
        assert np.all(sequence.travel_before_contact >= 0) and np.all(sequence.travel_before_contact < config.push_length)
        for before, after in zip(sequence.gt_pose[:-1], sequence.gt_pose[1:]):
            assert pose_changed(before, after, config.min_pose_change), (sequence.seed, before, after)


def test_long_pushes_are_drawn_from_their_range_and_recorded(tmp_path):
    """`--long-pushes MIN MAX`: about `long_push_share` of the pushes have a length drawn
    from the range, the rest the paper's 2.5 cm; the metadata rebuilds the config. A
    dataset collected without the option records neither field (below)."""
    config = CollectionConfig(long_push_range=(0.05, 0.09), long_push_share=0.5)
    out = tmp_path / "long"
    collect(out, sequences=8, processes=1, config=config, progress=False)
    reader = DatasetReader(out)
    recorded = reader.metadata["collection"]
    assert (recorded["long_push_range"], recorded["long_push_share"]) == ([0.05, 0.09], 0.5)
    assert CollectionConfig(**recorded).long_push_range == [0.05, 0.09]
    lengths = np.concatenate([np.hypot(*(s.action[:, 2:] - s.action[:, :2]).T) for s in reader])
    short = np.isclose(lengths, config.push_length)
    assert np.all(short | ((lengths >= 0.05 - 1e-9) & (lengths <= 0.09 + 1e-9))), lengths
    assert 0.2 < short.mean() < 0.8, f"{short.sum()} of {len(lengths)} pushes at 2.5 cm"
    assert len(np.unique(np.round(lengths[~short], 5))) == (~short).sum(), "long pushes share a length"


@pytest.mark.parametrize("arguments, message", [
    (["--long-pushes", "0.05", "0.2"], "need 0 < MIN <= MAX <= 0.1 m"),
    (["--long-pushes", "0.09", "0.05"], "need 0 < MIN <= MAX"),
    (["--long-pushes", "0.05", "0.09", "--long-push-share", "0"], "--long-push-share: need 0 < P <= 1"),
])
def test_bad_long_push_arguments_are_refused_before_collecting(tmp_path, capsys, arguments, message):
    with pytest.raises(SystemExit) as exit_info:
        collect_main(["--out", str(tmp_path / "never"), "--sequences", "2"] + arguments)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "never").exists()


def test_a_dataset_without_long_pushes_does_not_record_them(reader):
    assert "long_push_range" not in reader.metadata["collection"]
    assert "long_push_share" not in reader.metadata["collection"]


def test_masks_and_vcom_match_the_ground_truth_pose(reader, sequences):
    """Perception saw the object where it was: VCOM within 2 mm of the geometric frame's
    origin (the area centroid), the mask is the true outline rasterised at the gt pose
    (which also fails if the object tipped onto its side), and the area is right."""
    camera = camera_from_metadata(reader.metadata["camera"])
    plane_z = reader.metadata["simulator"]["object_thickness"]
    for sequence in sequences:
        outline = shapes.scaled(shapes.get_shape(sequence.shape_name), sequence.scale, sequence.aspect)
        true_area = shapes.polygon_area(outline)
        for pose, mask, vcom, area in zip(sequence.gt_pose, sequence.mask, sequence.vcom, sequence.area):
            assert np.hypot(*(vcom - pose[:2])) < 2e-3, (sequence.seed, vcom, pose)
            expected = polygon_mask(rotate(pose[2], outline) + pose[:2], camera, plane_z)
            iou = (expected & mask).sum() / (expected | mask).sum()
            assert iou > 0.9, (sequence.seed, iou)
            assert abs(area / true_area - 1) < 0.1, (sequence.seed, area, true_area)


def test_only_training_shapes_are_collected(sequences):
    names = {sequence.shape_name for sequence in sequences}
    assert names <= set(shapes.TRAINING_SHAPES) and not names & set(shapes.NOVEL_SHAPES)
    assert len(names) >= 6  # 80 draws from 9 shapes: a mix, not one shape


def test_a_user_shape_set_is_collected_and_recorded(tmp_path):
    """`--shape-set FILE`: the sequences push the file's shapes, and the metadata names the
    set with its hash (the default dataset records the shipped `train` set)."""
    shape_file = tmp_path / 'workshop.json'
    shape_file.write_text(json.dumps({'name': 'workshop', 'units': 'cm',
                                      'shapes': {'block': [[0, 0], [6, 0], [6, 3], [0, 3]],
                                                 'ell': [[0, 0], [5, 0], [5, 2], [2, 2], [2, 5], [0, 5]]}}))
    out = tmp_path / 'user'
    collect(out, sequences=6, processes=1, config=CollectionConfig(shape_set=str(shape_file)), progress=False)
    reader = DatasetReader(out)
    assert len(reader) >= 4
    names = {reader[i].shape_name for i in range(len(reader))}
    assert names == {'block', 'ell'}
    recorded = reader.metadata['shape_set']
    assert recorded['name'] == 'workshop' and recorded['shapes'] == ['block', 'ell'] and len(recorded['sha256']) == 64


def test_dataset_card_counts(dataset_dir, reader, tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(dataset_dir, root)  # the session dataset stays as collected
    path = write_dataset_card(root)
    assert path == root / CARD_FILE
    text = path.read_text()
    counts = reader.metadata["counts"]
    assert f"- sequences: {counts['sequences']}, pushes: {counts['pushes']}" in text
    assert f"- seed: {COLLECT_SEED}," in text
    shape_rows = dict(re.findall(r"^\| (\w+) \| (\d+) \|$", text, flags=re.MULTILINE))
    expected = {name: sum(s.shape_name == name for s in reader) for name in {s.shape_name for s in reader}}
    assert {name: int(count) for name, count in shape_rows.items()} == expected
    card = json.loads((root / "card.json").read_text())
    assert card["sequences"] == counts["sequences"] and card["pushes"] == counts["pushes"]
    assert sum(card["pushes_per_sequence"].values()) == counts["sequences"]
    assert abs(card["push_length_mm"]["median"] - 25.0) < 1e-6
